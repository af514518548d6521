use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use dpbench::bench::{expand, filter, run_plan, Only, Scenario};
use dpbench::report::{timings_dataframe, traces_dataframe, write_parquet};
use dpbench::score::{runs_dataframe, score_runs};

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
    let mut traces = traces_dataframe(&scenario, &sweep.traces)?;
    write_parquet(&mut traces, &results.join("traces.parquet"))?;
    let mut scores = score_runs(&runs, &scenario.weights)?;
    write_parquet(&mut scores, &results.join("scores.parquet"))?;
    write_parquet(&mut timings_dataframe(&sweep.rows, &sweep.wall_times_s)?, &results.join("timings.parquet"))?;
    dpbench::report::write_report(
        &report,
        &scores,
        &runs,
        Some(&traces),
        &scenario.weights,
        &super::report_outputs::controller_infos(&scenario),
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
    Ok(ExitCode::SUCCESS)
}
