//! `dpbench compare`: paired comparison of two controllers on a run table.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use dpbench::bench::Scenario;
use dpbench::report::{read_parquet, render_comparison, write_comparison};
use dpbench::score::{compare, RunOutcomes};

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// A runs.parquet written by `dpbench run`.
    runs: PathBuf,
    /// Controller A.
    a: String,
    /// Controller B.
    b: String,
    /// Only this robot (default: every robot both controllers ran).
    #[arg(long)]
    robot: Option<String>,
    /// Take the weights, seed and resamples from this scenario (default: the runs' version
    /// weights, seed 0, 2000 resamples).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Also write the comparison table here: .parquet or .csv.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Compare A with B per criterion and overall; print the table, write it with `--out`.
pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    if let Some(out) = &a.out {
        if !matches!(out.extension().and_then(|e| e.to_str()), Some("parquet" | "csv")) {
            anyhow::bail!("{}: unknown comparison format; expected a .csv or .parquet extension", out.display());
        }
    }
    if !a.runs.is_file() {
        anyhow::bail!("{}: no such file", a.runs.display());
    }
    let runs = read_parquet(&a.runs)?;
    let weights = match a.scenario.as_deref().map(Scenario::load).transpose()? {
        Some(s) => s.weights,
        None => super::report_outputs::weights_of_runs(&runs, &a.runs)?,
    };
    let outcomes = RunOutcomes::from_runs(&runs).with_context(|| a.runs.display().to_string())?;
    let comparisons =
        compare(&outcomes, a.robot.as_deref(), &a.a, &a.b, &weights).with_context(|| a.runs.display().to_string())?;
    print!("{}", render_comparison(&comparisons, weights.bootstrap.resamples));
    if let Some(out) = &a.out {
        super::stale::clear_files(&[out]);
        write_comparison(&comparisons, out)?;
        println!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}
