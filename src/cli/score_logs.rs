//! `dpbench score-logs DIR --robot R --stage STAGE`, and `dpbench run` on a hardware scenario:
//! logged real-robot experiments scored into the outputs of a scenario (`docs/hardware.md`), and
//! with `--simulate` the gap between them and a simulation.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;

use dpbench::control::{load_controller, DesignContext, LoadedController};
use dpbench::hardware::{
    gap_csv, gap_markdown, gap_table, log_trace, score_folder, simulate_logs, stage_model, GapTable, HardwareScenario,
    Log, ScoredLogs,
};
use dpbench::io::write_atomic;
use dpbench::model::{ModelParams, Robot};
use dpbench::report::site::{ReportMeta, RobotMeta};
use dpbench::report::{plot_overlay, traces_dataframe, write_parquet, ControllerInfo, ControllerInfos, Overlay};
use dpbench::schema::{HardwareStage, HARDWARE_LINKS_M};
use dpbench::score::{hardware_controllers, runs_dataframe, score_runs, RunRow, Weights};
use dpbench::sim::SimConfig;

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// A `src_data`-style folder: one subfolder per controller holding `experimentNN/trajectory.csv`.
    dir: PathBuf,
    /// The robot the logs come from.
    #[arg(long)]
    robot: Robot,
    /// The stage whose rules score the logs: real_hardware_v1, real_hardware_v2 or real_hardware_perturbed_v2.
    #[arg(long)]
    stage: HardwareStage,
    /// Write runs, scores and report into this folder [default: results/<stage>/ and report/<stage>/].
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    options: Options,
}

/// What `score-logs` and `run` on a hardware scenario share.
#[derive(clap::Args, Debug, Clone)]
pub(super) struct Options {
    /// Also simulate this controller file from each log's initial state for its duration and write
    /// the gap table and overlay plots; `FOLDER=FILE` against that controller folder's logs only
    /// (repeatable).
    #[arg(long, value_name = "[FOLDER=]CONTROLLER.toml")]
    simulate: Vec<String>,
    /// Simulate on this model file instead of the stage's (design C.1 / model 1.0 as identified, 6 N·m).
    #[arg(long, value_name = "MODEL.toml", requires = "simulate")]
    sim_model: Option<PathBuf>,
    /// Refuse a log larger than this (MiB).
    #[arg(long, default_value_t = dpbench::hardware::DEFAULT_MAX_LOG_BYTES >> 20)]
    max_log_mb: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options { simulate: Vec::new(), sim_model: None, max_log_mb: dpbench::hardware::DEFAULT_MAX_LOG_BYTES >> 20 }
    }
}

/// One robot's logs to score.
struct Source {
    robot: Robot,
    dir: PathBuf,
}

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let (results, report) = dpbench::job::output_dirs(a.stage.name(), &a.out);
    let weights = Weights::hardware(a.stage);
    let sources = vec![Source { robot: a.robot, dir: a.dir.clone() }];
    score_and_write(a.stage, weights, &sources, &results, &report, &a.options, &a.dir.display().to_string())
}

/// `dpbench run` on a scenario with a `[hardware]` table.
pub(super) fn run_scenario(path: &Path, out: &Option<PathBuf>, options: &Options) -> anyhow::Result<ExitCode> {
    let s = HardwareScenario::load(path)?;
    let stem = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let (results, report) = dpbench::job::output_dirs(&stem, out);
    let weights = s.weights();
    let sources: Vec<Source> = s.robots.iter().map(|(robot, dir)| Source { robot: *robot, dir: dir.clone() }).collect();
    score_and_write(s.stage, weights, &sources, &results, &report, options, &path.display().to_string())
}

fn score_and_write(
    stage: HardwareStage,
    weights: Weights,
    sources: &[Source],
    results: &Path,
    report: &Path,
    options: &Options,
    source: &str,
) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    let max_bytes = options.max_log_mb.saturating_mul(1 << 20);
    let mut scored: Vec<(Robot, ScoredLogs)> = Vec::new();
    for s in sources {
        let logs = score_folder(&s.dir, s.robot, stage, max_bytes)?;
        for e in &logs.bad {
            eprintln!("error: {e}");
        }
        for c in logs.controllers.iter().filter(|c| !c.missing.is_empty()) {
            eprintln!(
                "note: {}/{}: no {}; using the folder name `{}`",
                s.dir.display(),
                c.folder,
                c.missing.join(", "),
                c.folder
            );
        }
        scored.push((s.robot, logs));
    }
    let rows: Vec<RunRow> = scored.iter().flat_map(|(_, s)| s.rows.iter().cloned()).collect();
    let mut runs = runs_dataframe(&rows)?;
    let best_logs = best_logs(&runs, &weights, &scored)?;
    let traces: Vec<_> = best_logs.iter().map(|(r, c, log)| (r.name(), c.as_str(), log_trace(log))).collect();
    let named: Vec<_> = traces.iter().map(|(r, c, t)| (*r, *c, t)).collect();
    let mut traces_df = traces_dataframe(&named)?;
    let mut scores = score_runs(&runs, &weights)?;
    write_parquet(&mut runs, &results.join("runs.parquet"))?;
    write_parquet(&mut traces_df, &results.join("traces.parquet"))?;
    write_parquet(&mut scores, &results.join("scores.parquet"))?;
    let infos = infos(&scored);
    let meta = meta(stage, source, sources);
    dpbench::report::write_report_with_site(report, &scores, &runs, Some(&traces_df), &weights, &infos, &meta)?;
    let (model, model_text) = match &options.sim_model {
        Some(p) => (ModelParams::load(p)?, format!("the model `{}`", p.display())),
        None => (stage_model(), "the stage's model (design C.1 / model 1.0 as identified, 6 N·m limit)".to_string()),
    };
    let mut gaps = Vec::new();
    for spec in &options.simulate {
        gaps.extend(simulate_against(stage, spec, model, &scored, &best_logs, report)?);
    }
    if !gaps.is_empty() {
        write_atomic(&report.join("gap.md"), gap_markdown(stage, &model_text, &gaps).as_bytes())?;
        write_atomic(&report.join("gap.csv"), gap_csv(&gaps).as_bytes())?;
    }
    let bad: usize = scored.iter().map(|(_, s)| s.bad.len()).sum();
    eprintln!(
        "{stage}: {} experiments of {} controllers scored in {:.2} s ({bad} bad logs); results in {}, report in {}",
        rows.len(),
        scored.iter().map(|(_, s)| s.controllers.len()).sum::<usize>(),
        start.elapsed().as_secs_f64(),
        results.display(),
        report.display()
    );
    Ok(if bad > 0 { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

/// Each controller's best experiment's log (robot, controller name, log).
fn best_logs<'a>(
    runs: &polars::prelude::DataFrame,
    weights: &Weights,
    scored: &'a [(Robot, ScoredLogs)],
) -> anyhow::Result<Vec<(Robot, String, &'a Log)>> {
    let mut out = Vec::new();
    for c in hardware_controllers(runs, weights)? {
        let best = &c.experiments[c.best()];
        let found = scored.iter().find_map(|(robot, s)| {
            (robot.name() == c.robot).then_some(())?;
            let i = s.rows.iter().position(|r| r.controller == c.controller && r.repetition == best.repetition)?;
            Some((*robot, s.logs[i].as_ref()?))
        });
        if let Some((robot, log)) = found {
            out.push((robot, c.controller.clone(), log));
        }
    }
    Ok(out)
}

/// Description, username and missing files of every controller, by name and by `robot/name`.
fn infos(scored: &[(Robot, ScoredLogs)]) -> ControllerInfos {
    let mut out = ControllerInfos::new();
    for (robot, s) in scored {
        for c in &s.controllers {
            let info = ControllerInfo {
                username: c.username.clone(),
                description: c.description.clone(),
                missing: c.missing.clone(),
            };
            out.insert(format!("{}/{}", robot.name(), c.name), info.clone());
            out.insert(c.name.clone(), info);
        }
    }
    out
}

/// The board page's rules of a hardware report and the robots' geometry.
fn meta(stage: HardwareStage, source: &str, sources: &[Source]) -> ReportMeta {
    let [l1, l2] = HARDWARE_LINKS_M;
    let mut rules = vec![
        ["Source".to_string(), source.to_string()],
        ["Stage".to_string(), format!("{stage} (score version {})", stage.version())],
    ];
    for s in sources {
        rules.push([format!("Logs ({})", s.robot.name()), s.dir.display().to_string()]);
    }
    rules.push([
        "Data".to_string(),
        "per experiment the log's measured state (pos_meas, vel_meas), commanded torque (tau_con) and time stamps"
            .into(),
    ]);
    let robots = sources
        .iter()
        .map(|s| RobotMeta {
            robot: s.robot.name().to_string(),
            model: "design C.1 / model 1.0 (height test)".into(),
            l1,
            l2,
            torque_limit: 6.0,
            actuated_joint: s.robot.actuated_joint() + 1,
            ..Default::default()
        })
        .collect();
    ReportMeta { source: source.to_string(), rules, robots, ..Default::default() }
}

/// `[q1, q2, u_a]` of states and torques.
fn series(x: &[dpbench::State], u: &[dpbench::Torque], a: usize) -> [Vec<f64>; 3] {
    [x.iter().map(|x| x[0]).collect(), x.iter().map(|x| x[1]).collect(), u.iter().map(|u| u[a]).collect()]
}

/// `--simulate [FOLDER=]FILE`: the controller simulated against the logs of every controller (or
/// of FOLDER) of each robot it supports; one gap table per pair, the overlay of each logged
/// controller's best experiment.
fn simulate_against(
    stage: HardwareStage,
    spec: &str,
    model: ModelParams,
    scored: &[(Robot, ScoredLogs)],
    best: &[(Robot, String, &Log)],
    report: &Path,
) -> anyhow::Result<Vec<GapTable>> {
    let (folder, file) = match spec.split_once('=') {
        Some((f, file)) => (Some(f), PathBuf::from(file)),
        None => (None, PathBuf::from(spec)),
    };
    let mut out = Vec::new();
    let mut matched = false;
    for (robot, s) in scored {
        let ctx =
            DesignContext { model, robot: *robot, sim: SimConfig::leaderboard(), log_dir: Some(report.join("logs")) };
        let controller: LoadedController =
            load_controller(&file, &ctx).with_context(|| format!("--simulate {spec}: the {robot}"))?;
        if controller.robots.as_ref().is_some_and(|r| !r.contains(robot)) {
            continue;
        }
        for c in &s.controllers {
            if folder.is_some_and(|f| f != c.folder && f != c.name) {
                continue;
            }
            matched = true;
            let picks: Vec<usize> = (0..s.rows.len()).filter(|i| s.rows[*i].controller == c.name).collect();
            let logs: Vec<Option<&Log>> = picks.iter().map(|i| s.logs[*i].as_ref()).collect();
            let sims = simulate_logs(&controller, model, *robot, &logs, 0);
            let triples: Vec<_> = picks
                .iter()
                .zip(&logs)
                .zip(&sims)
                .filter_map(|((i, l), s2)| Some((&s.rows[*i].metrics, (*l)?, s2.as_ref()?)))
                .collect();
            out.push(gap_table(*robot, stage, (c.name.as_str(), controller.name.as_str()), &triples));
            // the overlay of the best experiment
            let Some((_, _, best_log)) = best.iter().find(|(r, n, _)| r == robot && *n == c.name) else { continue };
            let Some(k) = logs.iter().position(|l| l.is_some_and(|l| std::ptr::eq(l, *best_log))) else { continue };
            let Some(sim) = &sims[k] else { continue };
            let a = robot.actuated_joint();
            let t0 = best_log.t[0];
            let overlay = Overlay {
                title: format!(
                    "{} {}: {} ({}) measured against {} simulated",
                    robot.name(),
                    stage,
                    c.name,
                    s.rows[picks[k]].hardware.as_ref().map_or("", |h| h.experiment.as_str()),
                    controller.name
                ),
                t: best_log.t.iter().map(|t| t - t0).collect(),
                measured: series(&best_log.x, &best_log.u, a),
                simulated: series(&sim.x_at_log, &sim.u_at_log, a),
                actuated_joint: a + 1,
            };
            let name = format!(
                "overlay_{}_{}_{}.svg",
                robot.name(),
                dpbench::report::leaderboard::file_safe(&c.name),
                dpbench::report::leaderboard::file_safe(&controller.name)
            );
            plot_overlay(&overlay, &report.join(name))?;
        }
    }
    anyhow::ensure!(matched, "--simulate {spec}: no logged controller matches (folder `{}`)", folder.unwrap_or("*"));
    Ok(out)
}
