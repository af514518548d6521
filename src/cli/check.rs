//! `dpbench check`: compare scores with a committed baseline (the CI gate).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use dpbench::report::{
    compare_with_baseline, has_regression, read_baseline, read_parquet, render_differences, write_baseline,
};
use dpbench::score::ScoreTable;

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// Baseline CSV (robot,controller,score,value).
    #[arg(long)]
    baseline: PathBuf,
    /// A scores.parquet written by `dpbench run` or `dpbench score`.
    scores: PathBuf,
    /// Allowed drop below a baseline score.
    #[arg(long, default_value_t = 1e-9)]
    tolerance: f64,
    /// Write the baseline from the scores instead of comparing (after an intended change).
    #[arg(long)]
    update: bool,
}

/// Exit 1 when any score is more than the tolerance below its baseline, or a baseline row is
/// missing from the scores; print the differences as a table.
pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let scores = read_parquet(&a.scores)?;
    // the scores file's own problems name it; what remains below is about the baseline
    ScoreTable::from_frame(&scores).with_context(|| a.scores.display().to_string())?;
    if a.update {
        write_baseline(&a.baseline, &scores)?;
        println!("wrote {}", a.baseline.display());
        return Ok(ExitCode::SUCCESS);
    }
    let baseline = read_baseline(&a.baseline)?;
    let differences = compare_with_baseline(&baseline, &scores, a.tolerance)?;
    print!("{}", render_differences(&differences, a.tolerance));
    Ok(if has_regression(&differences) { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
