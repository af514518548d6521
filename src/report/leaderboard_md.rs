//! `leaderboard.md`: per robot, the robustness table, the performance table and the combined
//! score, ranked, with the columns and rounding of the published leaderboards
//! (`benchmark-and-scores.md` §3, §5.1, §5.3; `docs/formats.md`).
//!
//! Rounding: criteria as `100 × score` with one decimal, overall robustness 3 decimals; metrics 2
//! decimals (smoothness 3), RealAI 3. A failed swing-up shows "—" for its swing-up time (the metric
//! is the last time stamp or +∞ there, not a swing-up time), a non-finite metric (diverged run)
//! "—", and a note under the table says why. Ties keep the controllers' name order.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::Result;
use polars::prelude::DataFrame;

use super::labels::{criterion_column, criterion_short, robot_title};
use super::write_atomic;
use crate::score::{nominal_runs, NominalRun, PerformanceMetric, ScoreTable, Weights, CRITERIA};

/// Who submitted a controller and what it is (the leaderboards' Username and Short Controller
/// Description columns).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ControllerInfo {
    pub username: String,
    pub description: String,
}

/// Controller name → its info. A controller without an entry gets empty cells.
pub type ControllerInfos = BTreeMap<String, ControllerInfo>;

/// A swing-up time at or below this (s) means the pendulum was up from the first examined rows: the
/// run started upright (e.g. a stabilisation scenario), which the performance table must say.
const STARTS_UP_S: f64 = 0.01;

/// A markdown table under construction.
struct Table {
    header: Vec<String>,
    right: Vec<bool>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn new(columns: &[(&str, bool)]) -> Self {
        Table {
            header: columns.iter().map(|c| c.0.to_string()).collect(),
            right: columns.iter().map(|c| c.1).collect(),
            rows: vec![],
        }
    }
    fn render(&self, out: &mut String) {
        let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
        out.push_str(&line(&self.header));
        let rule: Vec<String> = self.right.iter().map(|r| if *r { "---:".into() } else { "---".into() }).collect();
        out.push_str(&line(&rule));
        for row in &self.rows {
            out.push_str(&line(row));
        }
    }
}

/// Markdown-safe table cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

fn fixed(v: Option<f64>, decimals: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.decimals$}"),
        _ => "—".into(),
    }
}

/// Controllers sorted by a score, descending (missing last), ties by name; with competition ranks.
fn ranked<'a>(controllers: &[&'a str], score: impl Fn(&str) -> Option<f64>) -> Vec<(usize, &'a str)> {
    let mut c: Vec<(&str, Option<f64>)> = controllers.iter().map(|c| (*c, score(c))).collect();
    c.sort_by(|a, b| match (a.1, b.1) {
        (Some(x), Some(y)) => y.total_cmp(&x).then(a.0.cmp(b.0)),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => a.0.cmp(b.0),
    });
    let mut out = Vec::with_capacity(c.len());
    for (i, (name, s)) in c.iter().enumerate() {
        let rank = if i > 0 && c[i - 1].1 == *s { out.last().map_or(1, |(r, _)| *r) } else { i + 1 };
        out.push((rank, *name));
    }
    out
}

/// SVG file names present next to the leaderboard, which it links to.
pub type Figures = BTreeSet<String>;

/// A relative markdown link target (spaces escaped).
fn target(file: &str) -> String {
    file.replace(' ', "%20")
}

/// The robustness bar chart as an image and links to the criterion plots, for those that exist
/// and belong to criteria with scores (a stale file of an earlier run is not linked).
fn figures_section(out: &mut String, robot: &str, scores: &ScoreTable, figures: &Figures) {
    let controllers = scores.controllers(robot);
    let ran = |c: &str| controllers.iter().any(|k| scores.get(robot, k, c).is_some());
    let chart = format!("robustness_{robot}.svg");
    if figures.contains(&chart) && CRITERIA.iter().any(|c| ran(c)) {
        writeln!(
            out,
            "![{} robustness]({})
",
            robot_title(robot),
            target(&chart)
        )
        .unwrap();
    }
    let links: Vec<String> = CRITERIA
        .iter()
        .filter(|c| ran(c))
        .filter_map(|c| {
            let f = format!("criterion_{robot}_{c}.svg");
            figures.contains(&f).then(|| format!("[{}]({})", criterion_short(c), target(&f)))
        })
        .collect();
    if !links.is_empty() {
        writeln!(out, "Success against the varied value: {}.\n", links.join(" · ")).unwrap();
    }
}

fn info<'a>(infos: &'a ControllerInfos, controller: &str) -> (String, String) {
    infos
        .get(controller)
        .map_or((String::new(), String::new()), |i: &'a ControllerInfo| (cell(&i.description), cell(&i.username)))
}

fn robustness_section(out: &mut String, robot: &str, scores: &ScoreTable, weights: &Weights, infos: &ControllerInfos) {
    let controllers = scores.controllers(robot);
    let criteria: Vec<&str> = CRITERIA
        .iter()
        .copied()
        .filter(|c| weights.robustness_weight(c) > 0.0 || controllers.iter().any(|k| scores.get(robot, k, c).is_some()))
        .collect();
    if !controllers.iter().any(|k| criteria.iter().any(|c| scores.get(robot, k, c).is_some())) {
        return;
    }
    let mut columns = vec![("Rank", true), ("Controller", false), ("Short Controller Description", false)];
    columns.extend(criteria.iter().map(|c| (criterion_column(c), true)));
    columns.extend([("Overall Robustness Score", true), ("Username", false)]);
    let mut table = Table::new(&columns);
    for (rank, k) in ranked(&controllers, |k| scores.get(robot, k, "robustness")) {
        let (description, username) = info(infos, k);
        let mut row = vec![rank.to_string(), cell(k), description];
        row.extend(criteria.iter().map(|c| fixed(scores.get(robot, k, c).map(|v| 100.0 * v), 1)));
        row.extend([fixed(scores.get(robot, k, "robustness"), 3), username]);
        table.rows.push(row);
    }
    writeln!(out, "### Robustness\n").unwrap();
    table.render(out);
    let missing: Vec<&str> =
        criteria.iter().copied().filter(|c| controllers.iter().all(|k| scores.get(robot, k, c).is_none())).collect();
    if !missing.is_empty() {
        writeln!(out, "\n\"—\": criterion not run in this scenario ({}); the overall score is the weighted mean of the criteria that ran.", missing.join(", ")).unwrap();
    }
    out.push('\n');
}

fn performance_section(
    out: &mut String,
    robot: &str,
    nominal: &[&NominalRun],
    scores: &ScoreTable,
    weights: &Weights,
    infos: &ControllerInfos,
    figures: &Figures,
) {
    if nominal.is_empty() {
        return;
    }
    let metrics = match weights.version {
        crate::score::ScoreVersion::V1 => PerformanceMetric::ALL.to_vec(),
        crate::score::ScoreVersion::V2 => weights.realai.weighted_metrics(),
    };
    let mut columns =
        vec![("Rank", true), ("Controller", false), ("Short Controller Description", false), ("Swingup Success", true)];
    columns.extend(metrics.iter().map(|m| (m.label(), true)));
    columns.extend([("RealAI Score", true), ("Username", false)]);
    let series = |k: &str| format!("timeseries_{robot}_{k}.svg");
    let linked = nominal.iter().any(|n| figures.contains(&series(&n.controller)));
    if linked {
        columns.push(("Data", false));
    }
    let mut table = Table::new(&columns);
    let names: Vec<&str> = nominal.iter().map(|n| n.controller.as_str()).collect();
    let realai = |k: &str| scores.get(robot, k, "realai");
    let mut notes = Vec::new();
    for (rank, k) in ranked(&names, realai) {
        let n = nominal.iter().find(|n| n.controller == k).expect("ranked names come from the nominal runs");
        let p = &n.performance;
        let (description, username) = info(infos, k);
        let mut row =
            vec![rank.to_string(), cell(k), description, if p.swingup_success { "1/1".into() } else { "0/1".into() }];
        for m in &metrics {
            let v = p.get(*m);
            let shown = if *m == PerformanceMetric::SwingupTime && !p.swingup_success { None } else { Some(v) };
            row.push(fixed(shown, m.decimals()));
        }
        row.extend([fixed(realai(k), 3), username]);
        if linked {
            row.push(if figures.contains(&series(k)) {
                format!("[time series]({})", target(&series(k)))
            } else {
                String::new()
            });
        }
        table.rows.push(row);
        match (&n.failure_reason, p.swingup_success) {
            (Some(reason), _) => notes.push(format!("`{k}` failed ({}); its RealAI score is 0.", cell(reason))),
            (None, false) => notes.push(format!("`{k}` did not swing up (end effector not above 0.9 (l1 + l2) through the end of the run); its RealAI score is 0.")),
            (None, true) if p.get(PerformanceMetric::SwingupTime) <= STARTS_UP_S => notes.push(format!(
                "`{k}` is up from the start (swing-up time {:.3} s): the run starts in the upright region, so its swing-up metrics and RealAI score measure holding the pendulum up, not swinging it up.",
                p.get(PerformanceMetric::SwingupTime)
            )),
            (None, true) => {}
        }
    }
    writeln!(out, "### Performance\n").unwrap();
    table.render(out);
    for note in notes {
        writeln!(out, "\n{note}").unwrap();
    }
    out.push('\n');
}

fn combined_section(out: &mut String, robot: &str, scores: &ScoreTable, infos: &ControllerInfos) {
    let controllers: Vec<&str> =
        scores.controllers(robot).into_iter().filter(|k| scores.get(robot, k, "combined").is_some()).collect();
    if controllers.is_empty() {
        return;
    }
    let mut table = Table::new(&[
        ("Rank", true),
        ("Controller", false),
        ("RealAI Score", true),
        ("Overall Robustness Score", true),
        ("Combined Score", true),
        ("Username", false),
    ]);
    for (rank, k) in ranked(&controllers, |k| scores.get(robot, k, "combined")) {
        let s = |key| fixed(scores.get(robot, k, key), 3);
        table.rows.push(vec![rank.to_string(), cell(k), s("realai"), s("robustness"), s("combined"), info(infos, k).1]);
    }
    writeln!(out, "### Combined\n").unwrap();
    table.render(out);
    writeln!(out, "\nCombined = ½ (RealAI + overall robustness), the rule inferred from the seed paper's numbers.\n")
        .unwrap();
}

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
    let mut out = String::new();
    writeln!(out, "# Leaderboard: {} (score version {})\n", cell(&scores.scenario), weights.version).unwrap();
    let mut robots: Vec<&str> = scores.scores.keys().map(String::as_str).collect();
    robots.extend(nominal.iter().map(|n| n.robot.as_str()));
    robots.sort();
    robots.dedup();
    for robot in robots {
        writeln!(out, "## {}\n", robot_title(robot)).unwrap();
        robustness_section(&mut out, robot, scores, weights, infos);
        figures_section(&mut out, robot, scores, figures);
        let nominal: Vec<&NominalRun> = nominal.iter().filter(|n| n.robot == robot).collect();
        performance_section(&mut out, robot, &nominal, scores, weights, infos, figures);
        combined_section(&mut out, robot, scores, infos);
    }
    while out.ends_with("\n\n") {
        out.pop();
    }
    out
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
) -> Result<PathBuf> {
    let table = ScoreTable::from_frame(scores)?;
    if !table.version.is_empty() && table.version != weights.version.name() {
        anyhow::bail!(
            "scores table: version `{}` does not match the {} weights the leaderboard is rendered with",
            table.version,
            weights.version
        );
    }
    let nominal = nominal_runs(runs)?;
    let figures: Figures = match std::fs::read_dir(dir) {
        Ok(entries) => {
            entries.filter_map(|e| e.ok()?.file_name().into_string().ok()).filter(|n| n.ends_with(".svg")).collect()
        }
        Err(_) => Figures::new(),
    };
    let path = dir.join("leaderboard.md");
    write_atomic(&path, leaderboard_markdown_linked(&table, &nominal, weights, infos, &figures).as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{metrics, run, runs};
    use crate::score::{score_runs, RunRow};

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
            ControllerInfo { username: "fwiebe".into(), description: "TVLQR on an iLQR trajectory".into() },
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
