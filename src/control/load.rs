use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{
    load_classical, Controller, ControllerSpec, Filter, FilterSpec, Filtered, LqrSpec, ReplaySpec, TorqueTable,
    ZeroSpec,
};
use crate::model::{ModelParams, Robot};
use crate::sim::SimConfig;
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
/// `simulate --model`) nominal model and robot, and the runs' simulation settings (start time,
/// step, start state; without imperfections).
#[derive(Debug, Clone)]
pub struct DesignContext {
    pub model: ModelParams,
    pub robot: Robot,
    pub sim: SimConfig,
    /// Where external controllers' stderr logs go (`None`: dpbench's own stderr).
    pub log_dir: Option<PathBuf>,
}

impl DesignContext {
    /// The leaderboards' simulation settings (`SimConfig::leaderboard`), no log folder.
    pub fn new(model: ModelParams, robot: Robot) -> Self {
        DesignContext { model, robot, sim: SimConfig::leaderboard(), log_dir: None }
    }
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
    Ok(load_file(path, ctx)?.0)
}

fn load_file(path: &Path, ctx: &DesignContext) -> Result<(LoadedController, Option<LqrSpec>), ControllerError> {
    let table = read_table(path)?;
    let file = path.display().to_string();
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut r = TableReader::new(file.clone(), &table);
    let kind = r.str("type")?.to_string();
    let robots = match r.opt_str_array("robots")? {
        None => None,
        Some(names) => Some(
            names
                .iter()
                .map(|n| n.parse::<Robot>().map_err(|e| r.error("robots", e)))
                .collect::<Result<Vec<_>, _>>()?,
        ),
    };
    if let Some(list) = &robots {
        if !list.contains(&ctx.robot) {
            return Err(r
                .error("robots", format!("the controller does not support the {} (it lists {list:?})", ctx.robot))
                .into());
        }
    }
    let username = r.opt_str("username")?.unwrap_or("").to_string();
    let description = r.opt_str("description")?.unwrap_or("").to_string();
    let filter = match r.opt_table("filter")? {
        None => None,
        Some(f) => Some(read_filter(f)?),
    };
    let built = build_spec(&kind, &mut r, dir, ctx)?;
    let inner = built.spec;
    r.finish()?;
    let spec = match filter {
        None => inner,
        Some((spec, cut)) => Arc::new(WithFilter { filter: spec, velocity_cut: cut, inner }),
    };
    let loaded = LoadedController {
        name: controller_name(path),
        path: path.to_path_buf(),
        kind,
        robots,
        username,
        description,
        spec,
    };
    Ok((loaded, built.lqr))
}

/// What a controller table builds: the spec, and the design itself when the type is `lqr` (a
/// combined controller's cost-to-go condition and the region-of-attraction estimate need `S`).
#[derive(Debug, Clone)]
pub struct BuiltSpec {
    pub spec: Arc<dyn ControllerSpec>,
    pub lqr: Option<LqrSpec>,
}

impl BuiltSpec {
    pub fn new(spec: Arc<dyn ControllerSpec>) -> Self {
        BuiltSpec { spec, lqr: None }
    }
}

/// The controller types, as named by the `type` key.
pub const CONTROLLER_TYPES: &str = "zero, replay, lqr, tvlqr, combined, energy_lqr, sac, sac_lqr, external";

/// Build the spec of a controller table of type `kind` (its type-specific keys; the common keys
/// belong to the file). `dir` is the folder paths are relative to. Nested controller tables (the
/// children of `combined`) are read by the same function.
pub fn build_spec(
    kind: &str,
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
) -> Result<BuiltSpec, ControllerError> {
    Ok(match kind {
        "zero" => BuiltSpec::new(Arc::new(ZeroSpec)),
        "replay" => {
            let trace = dir.join(r.str("trace")?);
            let table = TorqueTable::load(&trace).map_err(ControllerError::Artifact)?;
            table.check_start(ctx.sim.t0, &trace.display().to_string()).map_err(ControllerError::Artifact)?;
            BuiltSpec::new(Arc::new(ReplaySpec { table: Arc::new(table) }))
        }
        "lqr" => {
            let lqr = load_classical::read_lqr(r, dir, ctx)?;
            BuiltSpec { spec: Arc::new(lqr), lqr: Some(lqr) }
        }
        "tvlqr" => BuiltSpec::new(load_classical::read_tvlqr(r, dir, ctx)?),
        "combined" => BuiltSpec::new(Arc::new(load_classical::read_combined(r, dir, ctx)?)),
        "energy_lqr" => BuiltSpec::new(Arc::new(super::energy::read_energy_lqr(r, dir, ctx)?)),
        "sac" => BuiltSpec::new(Arc::new(super::policy::SacPolicySpec::from_toml(r, dir, ctx.robot)?)),
        "sac_lqr" => BuiltSpec::new(Arc::new(super::sac_lqr::read_sac_lqr(r, dir, ctx)?)),
        "external" => {
            let name = controller_name(Path::new(&r.file));
            BuiltSpec::new(Arc::new(super::external::read_external(r, dir, &name, ctx)?))
        }
        other => {
            return Err(r
                .error("type", format!("unknown controller type `{other}`; expected one of {CONTROLLER_TYPES}"))
                .into())
        }
    })
}

/// A nested controller table `key` (with its own `type`), read strictly.
pub fn read_child(
    r: &mut TableReader<'_>,
    key: &str,
    dir: &Path,
    ctx: &DesignContext,
) -> Result<BuiltSpec, ControllerError> {
    let mut c =
        r.opt_table(key)?.ok_or_else(|| r.error(key, "missing (expected a controller table with a `type` key)"))?;
    let kind = c.str("type")?;
    let built = build_spec(kind, &mut c, dir, ctx)?;
    c.finish()?;
    Ok(built)
}

/// Load an LQR controller file (`type = "lqr"`) and return its design, e.g. for the
/// region-of-attraction estimate.
pub fn load_lqr(path: &Path, ctx: &DesignContext) -> Result<(LoadedController, LqrSpec), ControllerError> {
    match load_file(path, ctx)? {
        (loaded, Some(lqr)) => Ok((loaded, lqr)),
        (loaded, None) => Err(KeyError {
            file: path.display().to_string(),
            key: "type".into(),
            problem: format!("expected an `lqr` controller, found `{}`", loaded.kind),
        }
        .into()),
    }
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
        other => {
            return Err(f.error("type", format!("unknown filter `{other}`; expected identity, lowpass or running_mean")))
        }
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
