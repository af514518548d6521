//! The double-pendulum model: parameters, robot variants, plant equations, linearisation and
//! angle wrapping (`docs/simulator.md`).

mod linearize;
mod params;
mod plant;
mod robot;
pub mod variation;
pub mod wrap;

pub use linearize::Linearization;
pub use params::{ModelError, ModelParams, PARAM_KEYS};
pub use plant::{end_effector_height, Plant};
pub use robot::{Robot, UnknownRobot};
