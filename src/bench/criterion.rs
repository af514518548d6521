//! The robustness criteria, one type each behind one expansion interface (their keys, labels and
//! pooling rules are [`crate::schema::CriterionKind`]'s).

use super::Grid;
pub use crate::schema::CriterionKind;
use crate::sim::{DelayMode, Imperfections};

/// Which measured components get noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseMode {
    /// σ on q̇1, q̇2 only (the benchmark's mode).
    Vel,
    /// σ on all four components.
    Posvel,
}

/// Settings of the perturbation criterion (the v2 random Gaussian pulses).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseSettings {
    /// Pulses per joint in each run (`per_joint`, default 3), ≥ 1.
    pub per_joint: usize,
    /// Least time between consecutive pulse centres, and before the first (s, `min_t_dist`, default 1).
    pub min_t_dist: f64,
    /// `[min, max]` of each pulse's Gaussian width σ, drawn uniformly (s, default `[0.05, 0.1]`).
    pub sigma: [f64; 2],
    /// `[min, max]` of each pulse's peak torque magnitude, its sign drawn too (N·m, default `[0.5, 5]`).
    pub amplitude: [f64; 2],
}

/// One criterion of a scenario with its grid.
#[derive(Debug, Clone, PartialEq)]
pub enum Criterion {
    /// One model parameter at a time; grids may be relative to the nominal value.
    Model {
        /// `(parameter name, grid)` in the order of `parameters` in the file.
        parameters: Vec<(String, Grid)>,
    },
    /// Gaussian noise on the measured state.
    MeasurementNoise {
        /// The σ levels (rad/s on velocities; rad on positions with [`NoiseMode::Posvel`]).
        values: Grid,
        /// Which state components get the noise.
        mode: NoiseMode,
        /// Runs per σ, each with its own noise draw.
        repetitions: usize,
    },
    /// Gaussian noise on the actuated joint's torque.
    UNoise {
        /// The σ levels (N·m).
        values: Grid,
        /// Runs per σ, each with its own noise draw.
        repetitions: usize,
    },
    /// A motor that follows the command only in part: `u = u_last + k·(u_cmd − u_last)` each step
    /// (k < 1 lags, k > 1 overshoots).
    UResponsiveness {
        /// The factors `k` (1: ideal response).
        values: Grid,
    },
    /// A delayed measurement, rounded down to whole time steps.
    Delay {
        /// The delays (s).
        values: Grid,
        /// Which state components are delayed.
        mode: DelayMode,
    },
    /// Random Gaussian torque pulses on both joints (v2), drawn per run from its seed.
    Perturbation {
        /// Runs, each with its own draw of pulses (default 50).
        repetitions: usize,
        /// How the pulses are drawn.
        pulses: PulseSettings,
    },
}

impl Criterion {
    /// The criterion's key and pooling identity (the column value of `runs.parquet`).
    pub fn kind(&self) -> CriterionKind {
        match self {
            Criterion::Model { .. } => CriterionKind::Model,
            Criterion::MeasurementNoise { .. } => CriterionKind::MeasurementNoise,
            Criterion::UNoise { .. } => CriterionKind::UNoise,
            Criterion::UResponsiveness { .. } => CriterionKind::UResponsiveness,
            Criterion::Delay { .. } => CriterionKind::Delay,
            Criterion::Perturbation { .. } => CriterionKind::Perturbation,
        }
    }

    /// Imperfections of one run of a simulator criterion at `value` (none for `model`, whose
    /// variation is in the plant, and for `perturbation`, drawn per run from its seed).
    pub fn imperfections(&self, value: f64, actuated_joint: usize) -> Imperfections {
        let mut imp = Imperfections::default();
        match self {
            Criterion::MeasurementNoise { mode, .. } => {
                imp.meas_noise_sigma = match mode {
                    NoiseMode::Vel => [0.0, 0.0, value, value],
                    NoiseMode::Posvel => [value; 4],
                }
            }
            Criterion::UNoise { .. } => imp.torque_noise_sigma[actuated_joint] = value,
            Criterion::UResponsiveness { .. } => imp.response = value,
            Criterion::Delay { mode, .. } => {
                imp.delay_s = value;
                imp.delay_mode = *mode;
            }
            Criterion::Model { .. } | Criterion::Perturbation { .. } => {}
        }
        imp
    }
}
