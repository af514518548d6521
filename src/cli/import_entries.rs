//! `dpbench import-entries DIR --out FOLDER`: reference leaderboard entries (`con_*.py`) as submission
//! folders, one per entry (`docs/icra2025.md`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use dpbench::entries::{import_entries, ImportOptions};
use dpbench::model::Robot;

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// The entries' folder: a reference leaderboard folder such as leaderboard/acrobot/simulation_v3, or any
    /// folder of con_*.py files with a `leaderboard_config` dict.
    dir: PathBuf,
    /// Where the submission folders go, one per entry, named after its `simple_name` (else `name`).
    #[arg(long)]
    out: PathBuf,
    /// The robot (default: from a leaderboard/<robot>/ part of DIR).
    #[arg(long)]
    robot: Option<Robot>,
    /// The interpreter that reads the configs and runs the entries: a name on PATH or a path (a venv's
    /// bin/python).
    #[arg(long, default_value = "python3")]
    python: String,
    /// The reference's root, whose src/python goes on the entries' PYTHONPATH (default: the nearest folder
    /// above DIR that holds src/python/double_pendulum).
    #[arg(long)]
    reference: Option<PathBuf>,
}

/// dpbench's own `python/` folder (the `dpbench_client` package), of the source tree it was built from.
const CLIENT_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/python");

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let opts = ImportOptions {
        dir: a.dir.clone(),
        out: a.out.clone(),
        robot: a.robot,
        python: a.python,
        reference: a.reference,
        client: PathBuf::from(CLIENT_DIR),
    };
    let report = import_entries(&opts).with_context(|| format!("import-entries {}", a.dir.display()))?;
    for line in &report.lines {
        eprintln!("{line}");
    }
    let root = report.reference.as_ref().map_or("none".into(), |r| r.display().to_string());
    println!(
        "imported {} entries for the {} into {} (reference root {root}):",
        report.imported.len(),
        report.robot,
        a.out.display()
    );
    for i in &report.imported {
        let readme = if i.readme.is_some() { "" } else { " (no readme)" };
        println!("  {} <- {}{readme}", i.name, i.file);
    }
    Ok(ExitCode::SUCCESS)
}
