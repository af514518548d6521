//! The default weights of a run table (`score`, `compare`).

use std::path::Path;

use anyhow::Context;
use polars::prelude::DataFrame;

use dpbench::score::{ScoreVersion, Weights};

/// The weights of the version a run table's first row names (without a scenario to take them from);
/// `path` names the table in errors.
pub fn weights_of_runs(runs: &DataFrame, path: &Path) -> anyhow::Result<Weights> {
    let version = runs
        .column("version")
        .ok()
        .and_then(|c| c.str().ok().and_then(|s| s.get(0).map(str::to_string)))
        .with_context(|| format!("{}: no `version` column", path.display()))?;
    Ok(Weights::for_version(ScoreVersion::parse(&version).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?))
}
