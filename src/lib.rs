//! dpbench — robustness benchmarking and leaderboard harness for the underactuated double pendulum
//! (acrobot and pendubot) of the AI Olympics / RealAIGym competitions.
//!
//! The pipeline flows one way: model parameters → plant → simulator (with the competition's
//! imperfections) → traces → success tests and scores. See `docs/` and the README.

pub mod bench;
pub mod control;
pub mod csv_input;
pub mod entries;
pub mod gym;
pub mod hardware;
pub mod io;
pub mod job;
pub mod model;
pub mod report;
pub mod rl;
pub mod schema;
pub mod score;
pub mod seed;
pub mod sim;
pub mod test_hooks;
pub mod toml_reader;
pub mod trajopt;

/// State `x = [q1, q2, q̇1, q̇2]` (rad, rad, rad/s, rad/s); angles are never wrapped in the plant.
pub type State = nalgebra::Vector4<f64>;
/// Torque vector `u = [u1, u2]` (N·m), both entries always present.
pub type Torque = nalgebra::Vector2<f64>;
