//! Trajectory optimisation: iLQR swing-up trajectories (`dpbench trajopt`).

pub mod config;
mod ilqr;

pub use config::TrajoptConfig;
pub use ilqr::{solve, IlqrCost, IlqrOptions, IlqrProblem, IlqrSolution, IterationInfo, StopReason};
