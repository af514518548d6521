//! `dpbench site`: report directories into one static site (`docs/site.md`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// Report directories written by `dpbench run` or `dpbench score` (each has a report.toml).
    #[arg(required = true)]
    reports: Vec<PathBuf>,
    /// Output folder of the site.
    #[arg(long)]
    out: PathBuf,
    /// Write into an output folder that holds files dpbench did not write (nothing is deleted).
    #[arg(long)]
    force: bool,
}

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    super::stale::clear_dirs(&[&a.out]);
    let s = dpbench::report::site::build_site(&a.reports, &a.out, a.force)?;
    eprintln!(
        "site of {} report(s) in {}: {} files, {:.2} MB ({:.2} MB of them downloads) in {:.2} s",
        a.reports.len(),
        a.out.display(),
        s.files.len(),
        s.bytes as f64 / 1e6,
        s.download_bytes as f64 / 1e6,
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
