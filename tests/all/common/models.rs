//! The shipped model parameter files (`scenarios/models/`) the tests use, and design contexts on them.

use std::path::PathBuf;

use dpbench::control::DesignContext;
use dpbench::model::{ModelParams, Robot};

/// The pendubot's v1 leaderboard model (design A.0, model 2.0).
pub(crate) const PENDUBOT_V1: &str = "design_A.0_model_2.0_leaderboard.toml";
/// The acrobot's v1 leaderboard model (design C.0, model 3.0).
pub(crate) const ACROBOT_V1: &str = "design_C.0_model_3.0_leaderboard.toml";
/// The v2 leaderboards' model of both robots (design C.1, model 1.0).
pub(crate) const V2: &str = "design_C.1_model_1.0_leaderboard.toml";
/// The simulation-v3 model of both robots (design C.1, model 1.1; no motor inertia, friction).
pub(crate) const V3: &str = "design_C.1_model_1.1_v3.toml";

/// `root()/scenarios/models/<name>`.
pub(crate) fn path(name: &str) -> PathBuf {
    super::root().join("scenarios/models").join(name)
}

/// Loads `scenarios/models/<name>`.
pub(crate) fn load(name: &str) -> ModelParams {
    ModelParams::load(&path(name)).unwrap()
}

/// The file name of a robot's v1 leaderboard model.
pub(crate) fn v1_file(robot: Robot) -> &'static str {
    match robot {
        Robot::Acrobot => ACROBOT_V1,
        Robot::Pendubot => PENDUBOT_V1,
    }
}

/// A robot's v1 leaderboard model.
pub(crate) fn v1(robot: Robot) -> ModelParams {
    load(v1_file(robot))
}

/// The v2 leaderboards' model (both robots).
pub(crate) fn v2() -> ModelParams {
    load(V2)
}

/// The design context (defaults besides model and robot) of a robot on its v1 leaderboard model.
pub(crate) fn v1_ctx(robot: Robot) -> DesignContext {
    DesignContext::new(v1(robot), robot)
}
