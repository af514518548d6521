//! The default weights of a run table (`score`, `compare`).

use std::path::Path;

use anyhow::Context;
use polars::prelude::DataFrame;

use dpbench::score::{ScoreVersion, Weights};

/// The weights of the version a run table's first row names (without a scenario to take them from),
/// or of the hardware stage its logged experiments name; `path` names the table in errors.
pub(super) fn weights_of_runs(runs: &DataFrame, path: &Path) -> anyhow::Result<Weights> {
    let first =
        |name: &str| runs.column(name).ok().and_then(|c| c.str().ok().and_then(|s| s.get(0).map(str::to_string)));
    // logged experiments: the stage is their `scenario`
    if first("criterion").as_deref() == Some(dpbench::schema::CriterionKind::Hardware.key()) {
        let stage = first("scenario").unwrap_or_default();
        let stage =
            dpbench::schema::HardwareStage::parse(&stage).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        return Ok(Weights::hardware(stage));
    }
    let version = first("version").with_context(|| format!("{}: no `version` column", path.display()))?;
    Ok(Weights::for_version(ScoreVersion::parse(&version).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?))
}
