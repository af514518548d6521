//! The leaderboard as a website (`docs/site.md`): per report directory the board page
//! (`index.html`), a page per controller, the downloads, the reference site's CSVs and
//! `report.toml` ([`write_report_site`]); over many report directories the site with an index of
//! every board ([`build_site`]).

mod assemble;
mod controller_page;
mod data;
mod meta;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use polars::prelude::DataFrame;

pub use assemble::{build_site, SiteError, SiteSummary, MANIFEST};
pub use controller_page::{render_controller_page, ControllerPage};
pub use data::{
    nominal_traces, runs_csv_file, runs_parquet_file, trajectory_csv, trajectory_file, Animation, NominalTrace,
    TRAJECTORY_HEADER,
};
pub use meta::{score_rules, MetaError, ReportMeta, RobotMeta, REPORT_TOML};

use super::leaderboard::{
    bar_chart_file, controller_page_file, margins_file, reference_csv_file, report_board, timeseries_file,
    ControllerInfos, Figures, Html, Leaderboard, ReferenceCsv, Renderer, RobotBoard,
};
use super::{criterion_curves, robot_title, write_file, ReportError};
use crate::schema::CriterionKind;
use crate::score::{hardware_controllers, ScoreTable, Weights};

/// A criterion's short label and its success curves, one per controller (name, curve).
type CriterionCurves = (String, Vec<(String, Vec<super::Curve>)>);

/// Write the site files of a report into `dir` (after the plots, which they show): `index.html`,
/// `controller_<robot>_<controller>.html`, `data/…` downloads, `leaderboard_<robot>.csv` and
/// `report.toml`. `meta` brings what the scenario knows (source, rules, robot geometry); the
/// score rules, version and file list are filled in here. Returns the report's files (those of
/// `report.toml`'s list).
pub fn write_report_site(
    dir: &Path,
    scores: &DataFrame,
    runs: &DataFrame,
    traces: Option<&DataFrame>,
    weights: &Weights,
    infos: &ControllerInfos,
    meta: &ReportMeta,
) -> Result<Vec<PathBuf>, ReportError> {
    let (board, figures) = report_board(dir, &ScoreTable::from_frame(scores)?, runs, weights, infos)?;
    let site = Site {
        dir,
        runs,
        board: &board,
        figures: &figures,
        infos,
        traces: match traces {
            Some(t) => nominal_traces(t)?,
            None => Vec::new(),
        },
        best: best_experiments(runs, weights)?,
    };
    let mut files: Vec<String> = Vec::new();
    let mut pages: BTreeSet<(String, String)> = BTreeSet::new();
    let mut robots_meta = Vec::new();
    let mut downloads = Vec::new();
    for robot in &board.robots {
        let r = robot.robot.as_str();
        let controllers = robot.controllers();
        let geometry = meta.robots.iter().find(|m| m.robot == r).cloned().unwrap_or_default();
        let csv_file = site.write_robot(robot, &controllers, &geometry, &mut files)?;
        pages.extend(controllers.iter().map(|k| (r.to_string(), k.clone())));
        downloads.push((format!("{} board as the reference site's CSV", robot.title), csv_file));
        robots_meta.push(RobotMeta {
            robot: r.to_string(),
            title: robot_title(r),
            controllers: controllers.len(),
            leader: controllers.first().cloned().unwrap_or_default(),
            ..geometry
        });
    }
    let mut rules = meta.rules.clone();
    rules.extend(score_rules(weights));
    let html =
        Html { rules: rules.iter().map(|[a, b]| (a.clone(), b.clone())).collect(), controller_pages: pages, downloads };
    site.write("index.html".to_string(), html.render(&board).as_bytes(), &mut files)?;
    // the figures the pages show are part of the report too
    files.extend(shown_figures(&board, &figures));
    if dir.join("leaderboard.md").is_file() {
        files.push("leaderboard.md".to_string());
    }
    files.push(REPORT_TOML.to_string());
    files.sort();
    files.dedup();
    let out = ReportMeta {
        scenario: board.scenario.clone(),
        version: board.version.clone(),
        source: meta.source.clone(),
        rules,
        robots: robots_meta,
        files,
    };
    let mut written: Vec<PathBuf> = out.files.iter().map(|f| dir.join(f)).collect();
    write_file(&dir.join(REPORT_TOML), out.to_toml().as_bytes())?;
    written.sort();
    Ok(written)
}

/// Logged controllers (a hardware scenario): `(robot, controller, experiment)` of each one's best
/// experiment, for the animation's heading and the log's download; none for a simulated scenario.
fn best_experiments(runs: &DataFrame, weights: &Weights) -> Result<Vec<(String, String, String)>, ReportError> {
    if weights.hardware.is_none() {
        return Ok(Vec::new());
    }
    Ok(hardware_controllers(runs, weights)?
        .into_iter()
        .map(|c| {
            let e = &c.experiments[c.best()];
            (c.robot.clone(), c.controller.clone(), e.experiment.clone())
        })
        .collect())
}

/// The SVG files among `figures` that the board's pages show: each robot's bar chart, criterion plots,
/// time series and margins chart.
fn shown_figures(board: &Leaderboard, figures: &Figures) -> Vec<String> {
    figures
        .iter()
        .filter(|f| {
            board.robots.iter().any(|r| {
                **f == bar_chart_file(&r.robot)
                    || f.starts_with(&format!("criterion_{}_", r.robot))
                    || f.starts_with(&format!("timeseries_{}_", r.robot))
                    || **f == margins_file(&r.robot)
            })
        })
        .cloned()
        .collect()
}

/// What every page of one report's site is made from.
struct Site<'a> {
    dir: &'a Path,
    runs: &'a DataFrame,
    board: &'a Leaderboard,
    figures: &'a Figures,
    infos: &'a ControllerInfos,
    traces: Vec<NominalTrace>,
    /// [`best_experiments`].
    best: Vec<(String, String, String)>,
}

impl Site<'_> {
    /// Write `dir/name` atomically and list it among the report's `files`.
    fn write(&self, name: String, bytes: &[u8], files: &mut Vec<String>) -> Result<(), ReportError> {
        write_file(&self.dir.join(&name), bytes)?;
        files.push(name);
        Ok(())
    }

    /// The pages and downloads of every controller of `robot`, then its board as the reference site's
    /// CSV; returns the CSV's file name.
    fn write_robot(
        &self,
        robot: &RobotBoard,
        controllers: &[String],
        geometry: &RobotMeta,
        files: &mut Vec<String>,
    ) -> Result<String, ReportError> {
        let r = robot.robot.as_str();
        let criteria: Vec<CriterionCurves> = CriterionKind::ROBUSTNESS
            .iter()
            .filter(|c| c.def().plotted)
            .map(|c| Ok((c.def().short.to_string(), criterion_curves(self.runs, r, c.key())?)))
            .collect::<Result<_, ReportError>>()?;
        let mut csv = ReferenceCsv { robot: r.to_string(), ..Default::default() };
        for k in controllers {
            let (page_file, data_links) = self.write_controller(r, k, &criteria, geometry, files)?;
            csv.pages.insert(k.clone(), page_file);
            csv.data.insert(k.clone(), data_links);
        }
        let csv_file = reference_csv_file(r);
        self.write(csv_file.clone(), csv.render(self.board).as_bytes(), files)?;
        Ok(csv_file)
    }

    /// Controller `k`'s downloads (its runs; its trace, when there is one) and its page; returns the
    /// page's file name and the reference CSV's data links of the controller.
    fn write_controller(
        &self,
        r: &str,
        k: &str,
        criteria: &[CriterionCurves],
        geometry: &RobotMeta,
        files: &mut Vec<String>,
    ) -> Result<(String, Vec<(String, String)>), ReportError> {
        let [runs_csv, runs_parquet] = data::write_runs_downloads(self.dir, self.runs, r, k)?;
        files.extend([runs_csv.clone(), runs_parquet.clone()]);
        let mut downloads = vec![("runs (CSV)".to_string(), runs_csv), ("runs (Parquet)".to_string(), runs_parquet)];
        let mut data_links = Vec::new();
        let best = self.best.iter().find(|(br, bk, _)| br == r && bk == k).map(|(_, _, e)| e.as_str());
        let trace = self.traces.iter().find(|t| t.robot == r && t.controller == k);
        let animation = trace.map(|t| {
            Animation::of(t, geometry.l1, geometry.l2, geometry.actuated_joint, geometry.torque_limit).to_json()
        });
        if let Some(t) = trace {
            let file = trajectory_file(r, k);
            self.write(file.clone(), trajectory_csv(t).as_bytes(), files)?;
            let what = match best {
                Some(e) => format!("best experiment's log ({e}, CSV, reference trajectory columns)"),
                None => "nominal trace (CSV, reference trajectory columns)".to_string(),
            };
            downloads.push((what, file.clone()));
            data_links.push(("data".to_string(), file));
        }
        let ts = timeseries_file(r, k);
        let timeseries = self.figures.contains(&ts).then_some(ts);
        if let Some(ts) = &timeseries {
            data_links.push(("plot".to_string(), ts.clone()));
        }
        let curves = criteria
            .iter()
            .flat_map(|(title, panels)| {
                panels.iter().filter_map(move |(parameter, curves)| {
                    curves.iter().find(|c| c.controller == k).map(|c| (title.clone(), parameter.clone(), c.clone()))
                })
            })
            .collect();
        let info = self.infos.get(k).cloned().unwrap_or_default();
        let page = ControllerPage {
            robot: r.to_string(),
            controller: k.to_string(),
            description: info.description,
            username: info.username,
            animation,
            has_resets: trace.is_some_and(|t| t.reset.is_some()),
            animation_title: best.map(|e| format!("Best experiment ({e}, as logged)")),
            timeseries,
            curves,
            downloads,
        };
        let page_file = controller_page_file(r, k);
        self.write(page_file.clone(), render_controller_page(self.board, &page).as_bytes(), files)?;
        data_links.push(("page".to_string(), page_file.clone()));
        Ok((page_file, data_links))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::score_runs;
    use crate::score::testing::{run, runs};
    use polars::prelude::{Column, DataFrame};

    /// A nominal trace of `n` rows with a `reset` column (as simulation v3 writes), and its run table.
    fn fixture(n: usize) -> (DataFrame, DataFrame) {
        let mut rows = vec![run("lqr", "nominal", "nominal", 0, 0, true)];
        for i in 0..3 {
            rows.push(run("lqr", "delay", "delay", i, 0, i < 2));
        }
        let f = |name: &str, v: Vec<f64>| Column::new(name.into(), v);
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.002).collect();
        let traces = DataFrame::new(
            n,
            vec![
                Column::new("robot".into(), vec!["acrobot"; n]),
                Column::new("controller".into(), vec!["lqr"; n]),
                f("t", t.clone()),
                f("q1", t.iter().map(|x| x.sin()).collect()),
                f("q2", vec![0.0; n]),
                f("dq1", vec![0.0; n]),
                f("dq2", vec![0.0; n]),
                f("u1", vec![0.0; n]),
                f("u2", vec![1.0; n]),
                Column::new("reset".into(), (0..n).map(|i| i32::from(i >= n / 2)).collect::<Vec<i32>>()),
            ],
        )
        .unwrap();
        (runs(rows), traces)
    }

    #[test]
    fn writes_pages_downloads_csv_and_report_toml_and_shades_resets() {
        let (runs, traces) = fixture(200);
        let scores = score_runs(&runs, &Weights::v1()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let meta = ReportMeta {
            robots: vec![RobotMeta {
                robot: "acrobot".into(),
                l1: 0.2,
                l2: 0.3,
                torque_limit: 6.0,
                actuated_joint: 2,
                ..Default::default()
            }],
            rules: ReportMeta::unknown_scenario_rules(),
            ..Default::default()
        };
        write_report_site(dir.path(), &scores, &runs, Some(&traces), &Weights::v1(), &ControllerInfos::new(), &meta)
            .unwrap();
        let read = ReportMeta::read(&dir.path().join(REPORT_TOML)).unwrap();
        assert_eq!(read.scenario, "test");
        assert_eq!(read.robots[0].leader, "lqr");
        for f in &read.files {
            assert!(dir.path().join(f).is_file(), "{f}");
        }
        assert!(read.files.contains(&"controller_acrobot_lqr.html".to_string()));
        let page = std::fs::read_to_string(dir.path().join("controller_acrobot_lqr.html")).unwrap();
        assert!(page.contains("\"reset\":[0,") && page.contains("a reset moves the pendulum"), "{page}");
        assert!(page.contains("data/acrobot_lqr_trajectory.csv"));
        let traj = std::fs::read_to_string(dir.path().join("data/acrobot_lqr_trajectory.csv")).unwrap();
        assert_eq!(traj.lines().count(), 201);
        let runs_csv = std::fs::read_to_string(dir.path().join("data/acrobot_lqr_runs.csv")).unwrap();
        assert_eq!(runs_csv.lines().count(), 5, "header and the controller's 4 runs");
        let board = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
        assert!(board.contains("unknown: this report was scored") && board.contains("RealAI = 1 − Σ"));
        let csv = std::fs::read_to_string(dir.path().join("leaderboard_acrobot.csv")).unwrap();
        assert!(csv.starts_with("Controller,Short Controller Description,Model [%],"), "{csv}");
    }
}
