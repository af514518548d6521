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
    pub per_joint: usize,
    pub min_t_dist: f64,
    pub sigma: [f64; 2],
    pub amplitude: [f64; 2],
}

/// One criterion of a scenario with its grid.
#[derive(Debug, Clone, PartialEq)]
pub enum Criterion {
    /// One model parameter at a time; grids may be relative to the nominal value.
    Model {
        parameters: Vec<(String, Grid)>,
    },
    MeasurementNoise {
        values: Grid,
        mode: NoiseMode,
        repetitions: usize,
    },
    UNoise {
        values: Grid,
        repetitions: usize,
    },
    UResponsiveness {
        values: Grid,
    },
    Delay {
        values: Grid,
        mode: DelayMode,
    },
    Perturbation {
        repetitions: usize,
        pulses: PulseSettings,
    },
}

impl Criterion {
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
