use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use dpbench::bench::{expand, filter, run_plan, Only, Scenario};
use dpbench::report::{timings_dataframe, traces_dataframe, write_parquet};
use dpbench::score::{runs_dataframe, score_runs, RunRow};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Write results and report into this folder instead of results/<scenario>/ and report/<scenario>/.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Only runs with robot=…, controller=… or criterion=… (repeatable; the same key twice means either).
    #[arg(long, value_parser = clap::value_parser!(Only))]
    only: Vec<Only>,
}

/// Output folders: `results/<scenario>/` and `report/<scenario>/`, or both `--out`.
pub fn output_dirs(name: &str, out: &Option<PathBuf>) -> (PathBuf, PathBuf) {
    match out {
        Some(dir) => (dir.clone(), dir.clone()),
        None => (PathBuf::from("results").join(name), PathBuf::from("report").join(name)),
    }
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    let stem = a.scenario.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let (results, report) = output_dirs(&stem, &a.out);
    let scenario = Scenario::load_with_logs(&a.scenario, Some(&results.join("logs")))?;
    let plan = filter(expand(&scenario), &scenario, &a.only);
    anyhow::ensure!(!plan.is_empty(), "{}: no run matches the --only filters", a.scenario.display());
    let sweep = run_plan(&scenario, &plan, a.threads)?;
    let mut runs = runs_dataframe(&sweep.rows)?;
    write_parquet(&mut runs, &results.join("runs.parquet"))?;
    let named: Vec<_> = sweep
        .traces
        .iter()
        .map(|(ri, ci, trace)| {
            let entry = &scenario.robots[*ri];
            (entry.robot.name(), entry.controllers[*ci].name.as_str(), trace)
        })
        .collect();
    let mut traces = traces_dataframe(&named)?;
    write_parquet(&mut traces, &results.join("traces.parquet"))?;
    let mut scores = score_runs(&runs, &scenario.weights)?;
    write_parquet(&mut scores, &results.join("scores.parquet"))?;
    write_parquet(&mut timings_dataframe(&sweep.rows, &sweep.wall_times_s)?, &results.join("timings.parquet"))?;
    dpbench::report::write_report_with_site(
        &report,
        &scores,
        &runs,
        Some(&traces),
        &scenario.weights,
        &super::report_outputs::controller_infos(&scenario),
        &super::report_outputs::report_meta(Some(&scenario)),
    )?;
    let failed = sweep.rows.iter().filter(|r| r.failure_reason.is_some()).count();
    eprintln!(
        "{}: {} runs in {:.2} s ({} failed); results in {}, report in {}",
        scenario.name,
        plan.len(),
        start.elapsed().as_secs_f64(),
        failed,
        results.display(),
        report.display()
    );
    for line in failure_summary(&sweep.rows, &results.join("logs")) {
        eprintln!("  {line}");
    }
    Ok(ExitCode::SUCCESS)
}

/// One line per robot, controller and reason of the failed runs, most frequent first, with the
/// time of failure left out (`controller failed: …`, `diverged: …`); a submitted controller's line
/// points to its stderr log.
fn failure_summary(rows: &[RunRow], logs: &Path) -> Vec<String> {
    let mut counts: BTreeMap<(&str, &str, String), usize> = BTreeMap::new();
    for r in rows {
        if let Some(reason) = &r.failure_reason {
            let without_time =
                match reason.split_once(" at t = ").and_then(|(what, rest)| Some((what, rest.split_once(": ")?.1))) {
                    Some((what, why)) => format!("{what}: {why}"),
                    None => reason.clone(),
                };
            *counts.entry((r.robot.as_str(), r.controller.as_str(), without_time)).or_default() += 1;
        }
    }
    let mut lines: Vec<(usize, String)> = counts
        .into_iter()
        .map(|((robot, controller, why), n)| {
            let log = logs.join(format!("{controller}.{robot}.stderr.log"));
            let see = if log.is_file() { format!(" (stderr: {})", log.display()) } else { String::new() };
            (n, format!("{controller} on the {robot}: {n} × {why}{see}"))
        })
        .collect();
    lines.sort_by(|a, b| b.0.cmp(&a.0));
    lines.into_iter().map(|(_, line)| line).collect()
}
