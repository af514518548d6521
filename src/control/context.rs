//! What the controller readers share: the [`DesignContext`] a controller designs on, the
//! [`BuiltSpec`] a controller table builds, and the [`ControllerTypes`] table that maps a `type`
//! name to its reader (passed down, so nested tables are read without the readers importing the
//! table's module).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::error::ControllerError;
use super::lqr::LqrSpec;
use super::ControllerSpec;
use crate::model::{ModelParams, Robot};
use crate::sim::SimConfig;
use crate::toml_reader::TableReader;

/// What a controller designs on unless its TOML names its own model: the scenario's (or
/// `simulate --model`) nominal model and robot, and the runs' simulation settings (start time,
/// step, start state; without imperfections).
#[derive(Debug, Clone)]
pub struct DesignContext {
    /// The nominal model a controller designs on when its file has no `model` key (also the
    /// model an external controller is told about).
    pub model: ModelParams,
    /// The robot the controller drives; a file whose `robots` list lacks it is refused.
    pub robot: Robot,
    /// The runs' simulation settings: its `dt` (s) is the control step, `t0` (s) the start time
    /// a replayed table must cover, `x0` the start state.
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

/// What a controller table builds: the spec, and the design itself when the type is `lqr` (a
/// combined controller's cost-to-go condition and the region-of-attraction estimate need `S`).
#[derive(Debug, Clone)]
pub(super) struct BuiltSpec {
    pub spec: Arc<dyn ControllerSpec>,
    pub lqr: Option<LqrSpec>,
}

impl BuiltSpec {
    pub(super) fn new(spec: Arc<dyn ControllerSpec>) -> Self {
        BuiltSpec { spec, lqr: None }
    }
}

/// The reader of one controller type: its type-specific keys of table `r` (paths relative to
/// `dir`), with the type table for nested controller tables.
pub(super) type ReadFn =
    fn(&mut TableReader<'_>, &Path, &DesignContext, &ControllerTypes) -> Result<BuiltSpec, ControllerError>;

/// The controller types: `type` name → reader, in the order the error message lists them.
#[derive(Debug, Clone, Copy)]
pub(super) struct ControllerTypes(pub &'static [(&'static str, ReadFn)]);

impl ControllerTypes {
    /// The type names, comma-separated (`zero, replay, …`).
    pub(super) fn names(&self) -> String {
        self.0.iter().map(|(name, _)| *name).collect::<Vec<_>>().join(", ")
    }

    /// Build the spec of a controller table of type `kind` (its type-specific keys; the common
    /// keys belong to the file). An unknown type is an error on key `type` listing the types.
    pub(super) fn build(
        &self,
        kind: &str,
        r: &mut TableReader<'_>,
        dir: &Path,
        ctx: &DesignContext,
    ) -> Result<BuiltSpec, ControllerError> {
        match self.0.iter().find(|(name, _)| *name == kind) {
            Some((_, read)) => read(r, dir, ctx, self),
            None => Err(r
                .error("type", format!("unknown controller type `{kind}`; expected one of {}", self.names()))
                .into()),
        }
    }

    /// A nested controller table `key` (with its own `type`), read strictly.
    pub(super) fn read_child(
        &self,
        r: &mut TableReader<'_>,
        key: &str,
        dir: &Path,
        ctx: &DesignContext,
    ) -> Result<BuiltSpec, ControllerError> {
        let mut c =
            r.opt_table(key)?.ok_or_else(|| r.error(key, "missing (expected a controller table with a `type` key)"))?;
        let kind = c.str("type")?;
        let built = self.build(kind, &mut c, dir, ctx)?;
        c.finish()?;
        Ok(built)
    }
}
