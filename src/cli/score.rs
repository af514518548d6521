//! `dpbench score`: recompute scores, tables and plots from a runs.parquet.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use dpbench::bench::Scenario;
use dpbench::hardware::HardwareScenario;
use dpbench::report::{read_parquet, write_parquet};
use dpbench::score::score_runs;

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// A runs.parquet written by `dpbench run`.
    runs: PathBuf,
    /// Take the score weights from this scenario (default: the weights of the runs' version).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Write scores.parquet and the report here (default: beside runs.parquet).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Recompute scores, tables and plots from a run table, without simulating.
pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let runs = read_parquet(&a.runs)?;
    // a hardware scenario gives only the weights (`docs/hardware.md`)
    let hardware = a.scenario.as_deref().filter(|p| HardwareScenario::is_hardware(p));
    let hardware = hardware.map(HardwareScenario::load).transpose()?;
    let scenario = match hardware {
        Some(_) => None,
        None => a.scenario.as_deref().map(Scenario::load).transpose()?,
    };
    let infos = scenario.as_ref().map(dpbench::job::controller_infos).unwrap_or_default();
    let meta = dpbench::job::report_meta(scenario.as_ref());
    let weights = match (scenario, hardware) {
        (Some(s), _) => s.weights,
        (None, Some(h)) => h.weights(),
        (None, None) => super::report_outputs::weights_of_runs(&runs, &a.runs)?,
    };
    let mut scores = score_runs(&runs, &weights).with_context(|| format!("scoring {}", a.runs.display()))?;
    let dir = a.out.clone().unwrap_or_else(|| a.runs.parent().map(PathBuf::from).unwrap_or_default());
    super::stale::clear_dirs(&[&dir]);
    write_parquet(&mut scores, &dir.join("scores.parquet"))?;
    let traces_path = a.runs.with_file_name("traces.parquet");
    let traces = if traces_path.is_file() { Some(read_parquet(&traces_path)?) } else { None };
    dpbench::report::write_report_with_site(&dir, &scores, &runs, traces.as_ref(), &weights, &infos, &meta)?;
    println!("{scores}");
    Ok(ExitCode::SUCCESS)
}
