//! The criteria: key (as in scenario files and the `criterion` column), leaderboard labels,
//! plot colour and pooling rule of each, in the benchmark's canonical order.

/// Criterion keys: the reference's score keys, plus `nominal` for the ideal run, `resets` for
/// the runs of a v3 scenario (one per reset schedule) and `hardware` for a logged real-robot
/// experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CriterionKind {
    /// The ideal run: nominal model, no imperfection; supplies the performance metrics and time series.
    Nominal,
    /// One model parameter at a time varied over its grid, the others nominal (pooled over all runs).
    Model,
    /// Gaussian noise of standard deviation σ on the measured state (velocities only in mode `vel`).
    MeasurementNoise,
    /// Gaussian noise of standard deviation σ (N·m) on the actuated joint's torque, before clipping.
    UNoise,
    /// Torque response factor k of `u = u_last + k (u_cmd − u_last)` (k < 1 lags, k > 1 overshoots).
    UResponsiveness,
    /// Measurement delay (s, rounded down to whole steps).
    Delay,
    /// Random Gaussian torque pulses, a fresh draw per repetition (robustness v2).
    Perturbation,
    /// One run per random reset schedule (simulation v3).
    Resets,
    /// One logged real-robot experiment (`dpbench score-logs`).
    Hardware,
}

/// How the runs of a criterion become its robustness score (`docs/scores.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pooling {
    /// No robustness score (the nominal run supplies the performance metrics; the `resets` runs
    /// the v3 uptime scores).
    None,
    /// All runs pooled: successes / runs.
    Pooled,
    /// Each value passes iff strictly more than half of its repetitions succeed; passed / values.
    Majority,
}

/// Everything the code knows about one criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriterionDef {
    /// The criterion this entry describes.
    pub kind: CriterionKind,
    /// Key in scenario files, the `criterion` column and `scores.parquet` (`measurement_noise`).
    pub key: &'static str,
    /// Column label of the published robustness leaderboards (the unit is
    /// [`CRITERION_SCORE`](super::CRITERION_SCORE)'s).
    pub label: &'static str,
    /// Short legend name (the reference's bar-chart names).
    pub short: &'static str,
    /// Plot title (the reference's per-criterion figure titles).
    pub title: &'static str,
    /// x-axis label of the criterion's grid (σ is a standard deviation; the reference's "Noise
    /// Variance" label is wrong). `model` plots one panel per parameter, named after it.
    pub axis: &'static str,
    /// Bar colour: the reference's (red, blue, green, purple, orange, magenta), slightly muted.
    pub color: [u8; 3],
    /// How its runs become its robustness score.
    pub pooling: Pooling,
    /// Whether it has a value axis to plot success against (`perturbation` draws random pulse
    /// sets, so it has none).
    pub plotted: bool,
}

/// Indexed by `CriterionKind as usize`.
const DEFS: [CriterionDef; 9] = [
    CriterionDef {
        kind: CriterionKind::Nominal,
        key: "nominal",
        label: "nominal",
        short: "nominal",
        title: "nominal",
        axis: "nominal",
        color: [64, 64, 64],
        pooling: Pooling::None,
        plotted: false,
    },
    CriterionDef {
        kind: CriterionKind::Model,
        key: "model",
        label: "Model",
        short: "model",
        title: "Model Robustness",
        axis: "model",
        color: [214, 39, 40],
        pooling: Pooling::Pooled,
        plotted: true,
    },
    CriterionDef {
        kind: CriterionKind::MeasurementNoise,
        key: "measurement_noise",
        label: "Velocity Noise",
        short: "velocity noise",
        title: "Velocity Noise Robustness",
        axis: "velocity noise σ [rad/s]",
        color: [31, 119, 180],
        pooling: Pooling::Majority,
        plotted: true,
    },
    CriterionDef {
        kind: CriterionKind::UNoise,
        key: "u_noise",
        label: "Torque Noise",
        short: "torque noise",
        title: "Torque Noise Robustness",
        axis: "torque noise σ [Nm]",
        color: [44, 160, 44],
        pooling: Pooling::Majority,
        plotted: true,
    },
    CriterionDef {
        kind: CriterionKind::UResponsiveness,
        key: "u_responsiveness",
        label: "Torque Step Response",
        short: "torque response",
        title: "Motor Responsiveness Robustness",
        axis: "responsiveness factor k",
        color: [148, 103, 189],
        pooling: Pooling::Majority,
        plotted: true,
    },
    CriterionDef {
        kind: CriterionKind::Delay,
        key: "delay",
        label: "Time delay",
        short: "time delay",
        title: "Time Delay Robustness",
        axis: "time delay [s]",
        color: [255, 127, 14],
        pooling: Pooling::Majority,
        plotted: true,
    },
    CriterionDef {
        kind: CriterionKind::Perturbation,
        key: "perturbation",
        label: "Perturbations",
        short: "perturbations",
        title: "Perturbation Robustness",
        axis: "perturbation draw",
        color: [227, 119, 194],
        pooling: Pooling::Pooled,
        plotted: false,
    },
    CriterionDef {
        kind: CriterionKind::Resets,
        key: "resets",
        label: "Resets",
        short: "resets",
        title: "Random resets (v3)",
        axis: "reset schedule",
        color: [23, 190, 207],
        pooling: Pooling::None,
        plotted: false,
    },
    CriterionDef {
        kind: CriterionKind::Hardware,
        key: "hardware",
        label: "Hardware",
        short: "hardware",
        title: "Real-robot experiments",
        axis: "experiment",
        color: [140, 86, 75],
        pooling: Pooling::None,
        plotted: false,
    },
];

impl CriterionKind {
    /// The robustness criteria, in the canonical order of the benchmark.
    pub const ROBUSTNESS: [CriterionKind; 6] = [
        CriterionKind::Model,
        CriterionKind::MeasurementNoise,
        CriterionKind::UNoise,
        CriterionKind::UResponsiveness,
        CriterionKind::Delay,
        CriterionKind::Perturbation,
    ];

    /// Its entry.
    pub const fn def(self) -> &'static CriterionDef {
        &DEFS[self as usize]
    }

    /// Its key.
    pub const fn key(self) -> &'static str {
        self.def().key
    }

    /// The criterion of a key (`nominal`, `resets` and `hardware` included).
    pub fn from_key(key: &str) -> Option<Self> {
        DEFS.iter().find(|d| d.key == key).map(|d| d.kind)
    }

    /// Every criterion key [`CriterionKind::from_key`] accepts, in the enum's order.
    pub fn all_keys() -> impl Iterator<Item = &'static str> {
        DEFS.iter().map(|d| d.key)
    }

    /// The robustness criterion of a key (one of [`CriterionKind::ROBUSTNESS`]: not `nominal`,
    /// not `resets`).
    pub fn robustness(key: &str) -> Option<Self> {
        Self::from_key(key).filter(|k| Self::ROBUSTNESS.contains(k))
    }

    /// The keys of [`CriterionKind::ROBUSTNESS`].
    pub const fn robustness_keys() -> [&'static str; 6] {
        let mut keys = [""; 6];
        let mut i = 0;
        while i < keys.len() {
            keys[i] = Self::ROBUSTNESS[i].key();
            i += 1;
        }
        keys
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_are_indexed_by_kind() {
        for (i, d) in DEFS.iter().enumerate() {
            assert_eq!(d.kind as usize, i);
            assert_eq!(CriterionKind::from_key(d.key), Some(d.kind));
        }
        assert_eq!(CriterionKind::robustness("nominal"), None);
        assert_eq!(CriterionKind::robustness("resets"), None);
        assert_eq!(CriterionKind::from_key("resets"), Some(CriterionKind::Resets));
        assert_eq!(CriterionKind::robustness_keys()[4], "delay");
        assert_eq!(CriterionKind::all_keys().count(), DEFS.len());
    }
}
