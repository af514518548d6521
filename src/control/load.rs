use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{Controller, ControllerSpec, Filter, FilterSpec, Filtered, ReplaySpec, TorqueTable, ZeroSpec};
use crate::model::{ModelParams, Robot};
use crate::toml_reader::{read_table, KeyError, TableReader};

/// Error loading a controller file: one line naming the file and the key.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    #[error(transparent)]
    Key(#[from] KeyError),
    #[error("{0}")]
    Artifact(String),
}

/// What a controller designs on unless its TOML names its own model: the scenario's (or
/// `simulate --model`) nominal model and robot, and the run's start time.
#[derive(Debug, Clone)]
pub struct DesignContext {
    pub model: ModelParams,
    pub robot: Robot,
    pub t0: f64,
}

/// A controller file, loaded once: its name, type, leaderboard metadata and the spec that builds
/// a fresh instance per run.
#[derive(Debug, Clone)]
pub struct LoadedController {
    /// File stem, or the folder name for `controllers/submissions/<name>/controller.toml`.
    pub name: String,
    pub path: PathBuf,
    pub kind: String,
    /// Robots the controller supports (`None`: not restricted).
    pub robots: Option<Vec<Robot>>,
    /// The leaderboard's "Username" column.
    pub username: String,
    /// The leaderboard's "Short Controller Description" column.
    pub description: String,
    pub spec: Arc<dyn ControllerSpec>,
}

/// The name of a controller file: its stem, or its folder's name when the file is
/// `controller.toml`.
pub fn controller_name(path: &Path) -> String {
    let stem = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    if stem == "controller" {
        if let Some(dir) = path.parent().and_then(|p| p.file_name()) {
            return dir.to_string_lossy().to_string();
        }
    }
    stem
}

/// Load `path` (a controller TOML). Paths inside it are relative to the file.
pub fn load_controller(path: &Path, ctx: &DesignContext) -> Result<LoadedController, ControllerError> {
    let table = read_table(path)?;
    let file = path.display().to_string();
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut r = TableReader::new(file.clone(), &table);
    let kind = r.str("type")?.to_string();
    let robots = match r.opt_str_array("robots")? {
        None => None,
        Some(names) => Some(
            names.iter().map(|n| n.parse::<Robot>().map_err(|e| r.error("robots", e))).collect::<Result<Vec<_>, _>>()?,
        ),
    };
    if let Some(list) = &robots {
        if !list.contains(&ctx.robot) {
            return Err(r.error("robots", format!("the controller does not support the {} (it lists {list:?})", ctx.robot)).into());
        }
    }
    let username = r.opt_str("username")?.unwrap_or("").to_string();
    let description = r.opt_str("description")?.unwrap_or("").to_string();
    let filter = match r.opt_table("filter")? {
        None => None,
        Some(f) => Some(read_filter(f)?),
    };
    let inner: Arc<dyn ControllerSpec> = match kind.as_str() {
        "zero" => Arc::new(ZeroSpec),
        "replay" => {
            let trace = dir.join(r.str("trace")?);
            let table = TorqueTable::load(&trace).map_err(ControllerError::Artifact)?;
            table.check_start(ctx.t0, &trace.display().to_string()).map_err(ControllerError::Artifact)?;
            Arc::new(ReplaySpec { table: Arc::new(table) })
        }
        "sac" => Arc::new(super::policy::SacPolicySpec::from_toml(&mut r, dir, ctx.robot)?),
        other => return Err(r.error("type", format!("unknown controller type `{other}`; expected one of zero, replay, sac")).into()),
    };
    r.finish()?;
    let spec = match filter {
        None => inner,
        Some((spec, cut)) => Arc::new(WithFilter { filter: spec, velocity_cut: cut, inner }),
    };
    Ok(LoadedController { name: controller_name(path), path: path.to_path_buf(), kind, robots, username, description, spec })
}

/// `[filter]`: `type = "identity" | "lowpass" | "running_mean"`, `velocity_cut` (default 0,
/// disabled), `alpha` and `x0` (lowpass), `window` (running mean).
fn read_filter(mut f: TableReader<'_>) -> Result<(FilterSpec, f64), KeyError> {
    let kind = f.str("type")?;
    let cut = f.opt_f64("velocity_cut")?.unwrap_or(0.0);
    let spec = match kind {
        "identity" => FilterSpec::Identity,
        "lowpass" => {
            let alpha = f.opt_f64_array("alpha", Some(4))?.unwrap_or(vec![1.0, 1.0, 0.3, 0.3]);
            if alpha.iter().any(|a| !(0.0..=1.0).contains(a)) {
                return Err(f.error("alpha", "expected values in [0, 1]"));
            }
            let x0 = f.opt_f64_array("x0", Some(4))?.unwrap_or(vec![0.0; 4]);
            FilterSpec::Lowpass { alpha: alpha.try_into().unwrap(), x0: x0.try_into().unwrap() }
        }
        "running_mean" => {
            let window = f.opt_u64("window")?.unwrap_or(10);
            if window == 0 {
                return Err(f.error("window", "expected an integer >= 1"));
            }
            FilterSpec::RunningMean { window: window as usize }
        }
        other => return Err(f.error("type", format!("unknown filter `{other}`; expected identity, lowpass or running_mean"))),
    };
    f.finish()?;
    Ok((spec, cut))
}

/// A controller spec behind a filter stage.
#[derive(Debug)]
struct WithFilter {
    filter: FilterSpec,
    velocity_cut: f64,
    inner: Arc<dyn ControllerSpec>,
}

impl ControllerSpec for WithFilter {
    fn build(&self, seed: u64) -> Box<dyn Controller> {
        Box::new(Filtered::new(Filter::new(self.filter.clone(), self.velocity_cut), self.inner.build(seed)))
    }
}
