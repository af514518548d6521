//! Controller files: [`load_controller`] reads a controller TOML's common keys (`type`,
//! `robots`, `username`, `description`, `[filter]`) and builds its spec through the one table of
//! controller types, [`TYPES`] (`type` name → reader).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::context::{BuiltSpec, ControllerTypes, DesignContext};
use super::error::ControllerError;
use super::filter::{Filter, FilterSpec};
use super::lqr::LqrSpec;
use super::replay::{ReplaySpec, TorqueTable};
use super::zero::ZeroSpec;
use super::{load_classical, Controller, ControllerSpec, Filtered};
use crate::model::Robot;
use crate::toml_reader::{read_table, KeyError, TableReader};

/// A controller file, loaded once: its name, type, leaderboard metadata and the spec that builds
/// a fresh instance per run.
#[derive(Debug, Clone)]
pub struct LoadedController {
    /// File stem, or the folder name for `controllers/submissions/<name>/controller.toml`.
    pub name: String,
    /// The controller file, as given.
    pub path: PathBuf,
    /// The file's `type` key (`zero`, `lqr`, `tvlqr`, `sac`, `external`, …).
    pub kind: String,
    /// Robots the controller supports (`None`: not restricted).
    pub robots: Option<Vec<Robot>>,
    /// The leaderboard's "Username" column.
    pub username: String,
    /// The leaderboard's "Short Controller Description" column.
    pub description: String,
    /// Builds a fresh controller per run (behind the file's `[filter]`, if it has one).
    pub spec: Arc<dyn ControllerSpec>,
}

/// The name of a controller file: its stem, or its folder's name when the file is
/// `controller.toml`.
pub(super) fn controller_name(path: &Path) -> String {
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
    let built = TYPES.build(&kind, &mut r, dir, ctx)?;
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

/// The controller types, as named by the `type` key, with their readers.
pub(super) const TYPES: ControllerTypes = ControllerTypes(&[
    ("zero", read_zero),
    ("replay", read_replay),
    ("lqr", read_lqr),
    ("tvlqr", read_tvlqr),
    ("combined", read_combined),
    ("energy_lqr", read_energy_lqr),
    ("sac", read_sac),
    ("sac_lqr", read_sac_lqr),
    ("external", read_external),
]);

fn read_zero(
    _: &mut TableReader<'_>,
    _: &Path,
    _: &DesignContext,
    _: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    Ok(BuiltSpec::new(Arc::new(ZeroSpec)))
}

fn read_replay(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    _: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    let trace = dir.join(r.str("trace")?);
    let table = TorqueTable::load(&trace)?;
    table.check_start(ctx.sim.t0, &trace.display().to_string())?;
    Ok(BuiltSpec::new(Arc::new(ReplaySpec { table: Arc::new(table) })))
}

fn read_lqr(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    _: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    let lqr = load_classical::read_lqr(r, dir, ctx)?;
    Ok(BuiltSpec { spec: Arc::new(lqr), lqr: Some(lqr) })
}

fn read_tvlqr(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    _: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    Ok(BuiltSpec::new(load_classical::read_tvlqr(r, dir, ctx)?))
}

fn read_combined(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    types: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    Ok(BuiltSpec::new(Arc::new(load_classical::read_combined(r, dir, ctx, types)?)))
}

fn read_energy_lqr(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    _: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    Ok(BuiltSpec::new(Arc::new(super::energy::read_energy_lqr(r, dir, ctx)?)))
}

fn read_sac(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    _: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    Ok(BuiltSpec::new(Arc::new(super::policy::SacPolicySpec::from_toml(r, dir, ctx.robot, ctx.sim.dt)?)))
}

fn read_sac_lqr(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    _: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    Ok(BuiltSpec::new(Arc::new(super::sac_lqr::read_sac_lqr(r, dir, ctx)?)))
}

fn read_external(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    _: &ControllerTypes,
) -> Result<BuiltSpec, ControllerError> {
    let name = controller_name(Path::new(&r.file));
    Ok(BuiltSpec::new(Arc::new(super::external::read_external(r, dir, &name, ctx)?)))
}

/// Load an LQR controller file (`type = "lqr"`) and return its design, e.g. for the
/// region-of-attraction estimate.
pub fn load_lqr(path: &Path, ctx: &DesignContext) -> Result<(LoadedController, LqrSpec), ControllerError> {
    match load_file(path, ctx)? {
        (loaded, Some(lqr)) => Ok((loaded, lqr)),
        (loaded, None) => Err(KeyError::new(
            path.display().to_string(),
            "type",
            format!("expected an `lqr` controller, found `{}`", loaded.kind),
        )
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
    fn draws_from_seed(&self) -> bool {
        self.inner.draws_from_seed()
    }
}
