//! The leaderboard: a typed model ([`Leaderboard`]: sections, ranked rows, typed cells, notes)
//! built once from the scores, and renderers behind one trait that see only the model — Markdown
//! (`leaderboard.md`), HTML (the site's board page) and the reference site's CSV, one file each.

mod build;
mod html;
mod markdown;
mod model;
mod notes;
mod passive;
mod reference_csv;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use polars::prelude::DataFrame;

pub use build::margins_file;
pub(crate) use build::{bar_chart_file, criterion_plot_file, timeseries_file};
pub use build::{ControllerInfo, ControllerInfos};
pub(crate) use html::{cell_html, page_end, page_start};
pub use html::{controller_page_file, esc, file_safe, href, Html, SITE_NAV};
pub use markdown::Markdown;
pub use model::{
    Align, Cell, Column, Gallery, Leaderboard, Link, Note, Number, PassiveUse, RobotBoard, Section, Table, TableKind,
};
pub use passive::passive_uses;
pub use reference_csv::{reference_csv_file, ReferenceCsv};

use super::{write_file, ReportError};
use crate::score::{board_runs, NominalRun, RunOutcomes, ScoreTable, SeedSpread, Weights};

/// The seed-spread table of `dpbench run --seeds N` in a report directory; the leaderboard shows
/// it when present.
pub const SEED_SPREAD: &str = "seed_spread.parquet";

/// The seed-spread table of the report in `dir`, if it has one.
pub fn read_seed_spread(dir: &Path) -> Result<Option<SeedSpread>, ReportError> {
    let path = dir.join(SEED_SPREAD);
    if !path.is_file() {
        return Ok(None);
    }
    let problem = |e: &dyn std::fmt::Display| ReportError::SeedSpread {
        path: path.display().to_string(),
        problem: e.to_string(),
    };
    // the guarded reader: a corrupt file is an error naming it, never a panic
    let df = super::read_parquet(&path)?;
    SeedSpread::from_frame(&df).map(Some).map_err(|e| problem(&e))
}

/// A leaderboard output format.
pub trait Renderer {
    /// The leaderboard as the format's text.
    fn render(&self, board: &Leaderboard) -> String;
}

/// SVG file names present next to the leaderboard, which it links to.
pub type Figures = BTreeSet<String>;

/// The leaderboard as markdown: a section per robot (sorted by name), each with the robustness,
/// performance and combined tables that have data. No figures are linked.
pub fn leaderboard_markdown(
    scores: &ScoreTable,
    nominal: &[NominalRun],
    weights: &Weights,
    infos: &ControllerInfos,
) -> String {
    leaderboard_markdown_linked(scores, nominal, weights, infos, &Figures::new())
}

/// [`leaderboard_markdown`], showing the robustness bar chart and linking the criterion plots and
/// time series among `figures` (file names relative to the leaderboard).
pub fn leaderboard_markdown_linked(
    scores: &ScoreTable,
    nominal: &[NominalRun],
    weights: &Weights,
    infos: &ControllerInfos,
    figures: &Figures,
) -> String {
    Markdown.render(&Leaderboard::build(scores, nominal, weights, infos, figures))
}

/// Write `dir/leaderboard.md` atomically from the scores and run tables; returns its path. The SVG
/// files already in `dir` with the names of `docs/formats.md` are shown or linked, so write the plots
/// first.
pub fn write_leaderboard_md(
    dir: &Path,
    scores: &DataFrame,
    runs: &DataFrame,
    weights: &Weights,
    infos: &ControllerInfos,
) -> Result<PathBuf, ReportError> {
    let table = ScoreTable::from_frame(scores)?;
    if !table.version.is_empty() && table.version != weights.version.name() {
        return Err(ReportError::LeaderboardVersion { found: table.version, weights: weights.version });
    }
    let (board, _) = report_board(dir, &table, runs, weights, infos)?;
    let path = dir.join("leaderboard.md");
    write_file(&path, Markdown.render(&board).as_bytes())?;
    Ok(path)
}

/// The SVG file names in `dir` (none when it cannot be read).
fn figures_in(dir: &Path) -> Figures {
    match std::fs::read_dir(dir) {
        Ok(entries) => {
            entries.filter_map(|e| e.ok()?.file_name().into_string().ok()).filter(|n| n.ends_with(".svg")).collect()
        }
        Err(_) => Figures::new(),
    }
}

/// The board of the report in `dir`, as `leaderboard.md` and the site show it: built from the scores
/// and the run table with its robustness ranks tested, the passive-joint notes, and the seed spread
/// when `dir` has one; with the figures in `dir` it links.
pub(crate) fn report_board(
    dir: &Path,
    scores: &ScoreTable,
    runs: &DataFrame,
    weights: &Weights,
    infos: &ControllerInfos,
) -> Result<(Leaderboard, Figures), ReportError> {
    let nominal = board_runs(runs, weights)?;
    let figures = figures_in(dir);
    let outcomes = RunOutcomes::from_runs(runs)?;
    let mut board = Leaderboard::build_tested(scores, &nominal, weights, infos, &figures, Some(&outcomes))
        .with_passive_notes(&passive_uses(runs)?);
    if let Some(spread) = read_seed_spread(dir)? {
        board = board.with_seed_spread(&spread);
    }
    Ok((board, figures))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{metrics, run, runs};
    use crate::score::{nominal_runs, score_runs, RunRow};

    fn fixture() -> (DataFrame, DataFrame) {
        let mut rows = Vec::new();
        for (k, wins, t) in [("tvlqr", 19u32, 2.5), ("lqr", 4, f64::INFINITY), ("pid|x", 19, 4.0)] {
            rows.push(RunRow { metrics: metrics(t), ..run(k, "nominal", "nominal", 0, 0, t.is_finite()) });
            for i in 0..21u32 {
                rows.push(run(k, "delay", "delay", i, 0, i < wins));
            }
        }
        let runs = runs(rows);
        (score_runs(&runs, &Weights::v1()).unwrap(), runs)
    }

    #[test]
    fn tables_are_ranked_rounded_and_honest_about_failures() {
        let (scores, runs) = fixture();
        let mut infos = ControllerInfos::new();
        infos.insert(
            "tvlqr".into(),
            ControllerInfo {
                username: "fwiebe".into(),
                description: "TVLQR on an iLQR trajectory".into(),
                ..Default::default()
            },
        );
        let md = leaderboard_markdown(
            &ScoreTable::from_frame(&scores).unwrap(),
            &nominal_runs(&runs).unwrap(),
            &Weights::v1(),
            &infos,
        );
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines[0], "# Leaderboard: test (score version v1)");
        let header = "| Rank | Controller | Short Controller Description | Model [%] | Velocity Noise [%] | Torque Noise [%] | Torque Step Response [%] | Time delay [%] | Overall Robustness Score | Username |";
        let at = lines.iter().position(|l| *l == header).expect(&md);
        // tie between pid|x and tvlqr (19/21 each) keeps name order and shares rank 1
        assert_eq!(lines[at + 2], "| 1 | pid\\|x |  | — | — | — | — | 90.5 | 0.905 |  |");
        assert_eq!(
            lines[at + 3],
            "| 1 | tvlqr | TVLQR on an iLQR trajectory | — | — | — | — | 90.5 | 0.905 | fwiebe |"
        );
        assert_eq!(lines[at + 4], "| 3 | lqr |  | — | — | — | — | 19.0 | 0.190 |  |");
        assert!(md.contains("criterion not run in this scenario (model, measurement_noise, u_noise, u_responsiveness)"));
        let perf = "| Rank | Controller | Short Controller Description | Swingup Success | Swingup Time [s] | Energy [J] | Max. Torque [Nm] | Integrated Torque [Nms] | Torque Cost [N²m²] | Torque Smoothness [Nm] | Velocity Cost [m²/s²] | RealAI Score | Username |";
        let at = lines.iter().position(|l| *l == perf).expect(&md);
        assert!(lines[at + 2].starts_with("| 1 | tvlqr | TVLQR on an iLQR trajectory | 1/1 | 2.50 | 10.00 | 5.00 | 8.00 | 2.00 | 0.020 | 100.00 | 0."), "{}", lines[at + 2]);
        assert_eq!(lines[at + 4], "| 3 | lqr |  | 0/1 | — | 10.00 | 5.00 | 8.00 | 2.00 | 0.020 | 100.00 | 0.000 |  |");
        assert!(md.contains("`lqr` did not swing up"));
        assert!(md.contains("### Combined") && md.contains("| Combined Score |"));
        assert!(!md.contains("up from the start"));
    }

    #[test]
    fn existing_figures_are_shown_and_linked() {
        let (scores, runs) = fixture();
        let dir = tempfile::tempdir().unwrap();
        for f in [
            "robustness_acrobot.svg",
            "criterion_acrobot_delay.svg",
            "criterion_acrobot_model.svg",
            "timeseries_acrobot_lqr.svg",
        ] {
            std::fs::write(dir.path().join(f), "<svg/>").unwrap();
        }
        let md = std::fs::read_to_string(
            write_leaderboard_md(dir.path(), &scores, &runs, &Weights::v1(), &ControllerInfos::new()).unwrap(),
        )
        .unwrap();
        assert!(md.contains("![Acrobot robustness](robustness_acrobot.svg)"), "{md}");
        // the model figure is stale (model did not run): not linked
        assert!(md.contains("Success against the varied value: [time delay](criterion_acrobot_delay.svg)."), "{md}");
        assert!(md.contains("| RealAI Score | Username | Data |"));
        assert!(md.contains("| 0.000 |  | [time series](timeseries_acrobot_lqr.svg) |"), "{md}");
        // without the files: no image, no links, no Data column
        let plain = leaderboard_markdown(
            &ScoreTable::from_frame(&scores).unwrap(),
            &nominal_runs(&runs).unwrap(),
            &Weights::v1(),
            &ControllerInfos::new(),
        );
        assert!(!plain.contains("](") && !plain.contains("| Data |"));
    }

    #[test]
    fn a_run_that_starts_upright_is_flagged() {
        let runs = runs(vec![RunRow { metrics: metrics(0.002), ..run("lqr", "nominal", "nominal", 0, 0, true) }]);
        let scores = score_runs(&runs, &Weights::v1()).unwrap();
        let md = leaderboard_markdown(
            &ScoreTable::from_frame(&scores).unwrap(),
            &nominal_runs(&runs).unwrap(),
            &Weights::v1(),
            &ControllerInfos::new(),
        );
        assert!(md.contains("`lqr` is up from the start (swing-up time 0.002 s)"), "{md}");
    }

    #[test]
    fn v2_drops_zero_weight_columns_and_adds_perturbations() {
        let mut rows =
            vec![run("lqr", "nominal", "nominal", 0, 0, true), run("lqr", "perturbation", "perturbation", 0, 0, true)];
        for r in &mut rows {
            r.version = "v2".into();
        }
        rows[0].failure_reason = Some("non-finite state at t = 1.2 s".into());
        rows[0].metrics.swingup_success = false;
        rows[0].metrics.energy_j = f64::NAN;
        let runs = runs(rows);
        let scores = score_runs(&runs, &Weights::v2()).unwrap();
        let md = leaderboard_markdown(
            &ScoreTable::from_frame(&scores).unwrap(),
            &nominal_runs(&runs).unwrap(),
            &Weights::v2(),
            &ControllerInfos::new(),
        );
        assert!(md.contains("| Time delay [%] | Perturbations [%] | Overall Robustness Score |"), "{md}");
        assert!(md.contains("| Swingup Success | Swingup Time [s] | Energy [J] | Torque Cost [N²m²] | Torque Smoothness [Nm] | Velocity Cost [m²/s²] | RealAI Score |"), "{md}");
        assert!(!md.contains("Max. Torque"));
        assert!(md.contains("| 1 | lqr |  | 0/1 | — | — | 2.00 | 0.020 | 100.00 | 0.000 |  |"), "{md}");
        assert!(md.contains("`lqr` failed (non-finite state at t = 1.2 s); its RealAI score is 0."));
    }

    #[test]
    fn a_lead_that_is_not_significant_is_marked_and_intervals_are_explained() {
        // a and b: identical runs (a tie, not significant); b ahead of c on every delay value
        let mut rows = Vec::new();
        for (k, delay_wins) in [("a", 21u32), ("b", 21), ("c", 0)] {
            for i in 0..21u32 {
                rows.push(run(k, "delay", "delay", i, 0, i < delay_wins));
            }
            for level in 0..3u32 {
                for rep in 0..10u32 {
                    rows.push(run(k, "u_noise", "u_noise", level, rep, rep < 6 + level));
                }
            }
        }
        let runs = runs(rows);
        let scores = score_runs(&runs, &Weights::v1()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = write_leaderboard_md(dir.path(), &scores, &runs, &Weights::v1(), &ControllerInfos::new()).unwrap();
        let md = std::fs::read_to_string(path).unwrap();
        let rank_of = |k: &str| {
            let row = md.lines().find(|l| l.contains(&format!(" | {k} |"))).unwrap_or_else(|| panic!("{md}"));
            row.split(" | ").next().unwrap().trim_start_matches("| ").to_string()
        };
        assert_eq!((rank_of("a"), rank_of("b"), rank_of("c")), ("1 ≈".into(), "1".into(), "3".into()), "{md}");
        assert!(md.contains("≈ after a rank") && md.contains("5 % level"), "{md}");
        // u_noise levels at 6/10 are undecided: its score has brackets; delay (a grid) has none
        assert!(md.contains("| 100.0 [") && md.contains("Brackets: 95 % percentile-bootstrap"), "{md}");
        assert!(md.contains("| 100.0 | 1.000 ["), "delay without brackets, overall with: {md}");
        // without the run table nothing is tested
        let plain = leaderboard_markdown(
            &ScoreTable::from_frame(&scores).unwrap(),
            &nominal_runs(&runs).unwrap(),
            &Weights::v1(),
            &ControllerInfos::new(),
        );
        assert!(!plain.contains('≈'), "{plain}");
    }

    #[test]
    fn written_atomically_into_the_directory() {
        let (scores, runs) = fixture();
        let dir = tempfile::tempdir().unwrap();
        let path =
            write_leaderboard_md(&dir.path().join("report"), &scores, &runs, &Weights::v1(), &ControllerInfos::new())
                .unwrap();
        assert_eq!(path, dir.path().join("report/leaderboard.md"));
        assert!(std::fs::read_to_string(&path).unwrap().starts_with("# Leaderboard: test"));
        assert_eq!(std::fs::read_dir(dir.path().join("report")).unwrap().count(), 1, "no temporary file left");
        let e = write_leaderboard_md(dir.path(), &scores, &runs, &Weights::v2(), &ControllerInfos::new()).unwrap_err();
        assert!(e.to_string().contains("version `v1` does not match the v2 weights"), "{e}");
    }
}
