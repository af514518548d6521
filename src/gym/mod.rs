//! The engine of the Python package's Gymnasium environments (`docs/python.md`): the benchmark's
//! plant stepped through the simulator's own [`crate::sim::Episode`] (integrator, imperfections,
//! resets of simulation v3), with the reward of the shipped SAC policies, one environment
//! ([`GymEnv`]) or many stepped in parallel ([`GymVec`]).

mod config;
mod env;
mod vec;

pub use config::{shipped_model, GymConfig, MAX_EPISODE_STEPS, SHIPPED_MODELS};
pub use env::{GymEnv, StepError, StepOut};
pub use vec::{GymVec, VecError, MAX_ENVS};
