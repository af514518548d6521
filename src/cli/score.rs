//! `dpbench score`: recompute scores, tables and plots from a runs.parquet.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use dpbench::bench::Scenario;
use dpbench::report::{read_parquet, write_parquet};
use dpbench::score::{score_runs, Weights};

#[derive(clap::Args, Debug)]
pub struct Args {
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
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let runs = read_parquet(&a.runs)?;
    let hardware = a.scenario.as_deref().filter(|p| dpbench::hardware::HardwareScenario::is_hardware(p));
    let scenario = match hardware {
        Some(_) => None,
        None => a.scenario.as_deref().map(Scenario::load).transpose()?,
    };
    let infos = scenario.as_ref().map(super::report_outputs::controller_infos).unwrap_or_default();
    let meta = super::report_outputs::report_meta(scenario.as_ref());
    let weights = match scenario {
        Some(s) => s.weights,
        None => super::report_outputs::weights_of_runs(&runs, &a.runs)?,
    };
    let weights = match hardware.map(dpbench::hardware::HardwareScenario::load).transpose()? {
        Some(h) => {
            let mut w = Weights::hardware(h.stage);
            w.bootstrap.seed = h.seed;
            w.bootstrap.resamples = h.resamples.unwrap_or(w.bootstrap.resamples);
            w
        }
        None => weights,
    };
    let mut scores = score_runs(&runs, &weights).with_context(|| format!("scoring {}", a.runs.display()))?;
    let dir = a.out.clone().unwrap_or_else(|| a.runs.parent().map(PathBuf::from).unwrap_or_default());
    write_parquet(&mut scores, &dir.join("scores.parquet"))?;
    let traces_path = a.runs.with_file_name("traces.parquet");
    let traces = if traces_path.is_file() { Some(read_parquet(&traces_path)?) } else { None };
    dpbench::report::write_report_with_site(&dir, &scores, &runs, traces.as_ref(), &weights, &infos, &meta)?;
    println!("{scores}");
    Ok(ExitCode::SUCCESS)
}
