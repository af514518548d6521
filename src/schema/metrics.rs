//! The seven performance metrics of the leaderboards: `runs.parquet` column, label, unit and
//! decimals of the published tables, in the leaderboards' column order.

/// The seven performance metrics, in the leaderboards' column order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PerformanceMetric {
    /// Swing-up time (s): start of the final uninterrupted stretch with the end effector above
    /// 0.9 (l1 + l2) reaching the second-to-last row; the last time stamp when not up there, +∞ when
    /// the trace ends before 0.99 t_final.
    SwingupTime,
    /// Energy (J): `Σ_k |(q1,k+1 − q1,k) u1,k| + |(q2,k+1 − q2,k) u2,k|`.
    Energy,
    /// Max torque (N·m): the largest `|u|` over all rows and both joints.
    MaxTorque,
    /// Integrated torque (N·m·s): `Σ_k (|u1,k| + |u2,k|) Δt_k`.
    IntegratedTorque,
    /// Torque cost (N²·m²·s): `Σ_k Δt_k (u1,k² + u2,k²)` (the leaderboards' label says N²m²).
    TorqueCost,
    /// Torque smoothness (N·m): `std(Δu1) + std(Δu2)` over the step-to-step torque changes
    /// (population std).
    TorqueSmoothness,
    /// Velocity cost (rad²/s): `Σ_k Δt_k (q̇1,k² + q̇2,k²)` (the leaderboards' label says m²/s²).
    VelocityCost,
}

/// Everything the code knows about one metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricDef {
    /// The metric this entry describes.
    pub metric: PerformanceMetric,
    /// Column of `runs.parquet`.
    pub column: &'static str,
    /// Label of the published performance leaderboards, without the unit.
    pub label: &'static str,
    /// Unit label of the published tables (the reference's: `s`, `J`, `Nm`, `Nms`, `N²m²`, `m²/s²`).
    pub unit: &'static str,
    /// Decimals of the published tables.
    pub decimals: usize,
}

/// Indexed by `PerformanceMetric as usize`.
const DEFS: [MetricDef; PerformanceMetric::COUNT] = [
    MetricDef {
        metric: PerformanceMetric::SwingupTime,
        column: "swingup_time_s",
        label: "Swingup Time",
        unit: "s",
        decimals: 2,
    },
    MetricDef { metric: PerformanceMetric::Energy, column: "energy_j", label: "Energy", unit: "J", decimals: 2 },
    MetricDef {
        metric: PerformanceMetric::MaxTorque,
        column: "max_torque_nm",
        label: "Max. Torque",
        unit: "Nm",
        decimals: 2,
    },
    MetricDef {
        metric: PerformanceMetric::IntegratedTorque,
        column: "integrated_torque_nms",
        label: "Integrated Torque",
        unit: "Nms",
        decimals: 2,
    },
    MetricDef {
        metric: PerformanceMetric::TorqueCost,
        column: "torque_cost_n2m2s",
        label: "Torque Cost",
        unit: "N²m²",
        decimals: 2,
    },
    MetricDef {
        metric: PerformanceMetric::TorqueSmoothness,
        column: "torque_smoothness_nm",
        label: "Torque Smoothness",
        unit: "Nm",
        decimals: 3,
    },
    MetricDef {
        metric: PerformanceMetric::VelocityCost,
        column: "velocity_cost_rad2_s",
        label: "Velocity Cost",
        unit: "m²/s²",
        decimals: 2,
    },
];

impl PerformanceMetric {
    /// How many there are (the length of per-metric arrays).
    pub const COUNT: usize = 7;

    /// All of them, in the leaderboards' column order.
    pub const ALL: [PerformanceMetric; Self::COUNT] = [
        PerformanceMetric::SwingupTime,
        PerformanceMetric::Energy,
        PerformanceMetric::MaxTorque,
        PerformanceMetric::IntegratedTorque,
        PerformanceMetric::TorqueCost,
        PerformanceMetric::TorqueSmoothness,
        PerformanceMetric::VelocityCost,
    ];

    /// Its entry.
    pub const fn def(self) -> &'static MetricDef {
        &DEFS[self as usize]
    }

    /// Position in [`PerformanceMetric::ALL`] (and in per-metric arrays).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Column of `runs.parquet` (`docs/formats.md`).
    pub const fn column(self) -> &'static str {
        self.def().column
    }

    /// Column header of the published performance leaderboards: label and unit.
    pub fn header(self) -> String {
        format!("{} [{}]", self.def().label, self.def().unit)
    }

    /// Decimals of the published tables: 2, smoothness 3.
    pub const fn decimals(self) -> usize {
        self.def().decimals
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_are_indexed_by_metric() {
        for (i, m) in PerformanceMetric::ALL.iter().enumerate() {
            assert_eq!(m.index(), i);
            assert_eq!(m.def().metric, *m);
        }
        assert_eq!(PerformanceMetric::TorqueCost.column(), "torque_cost_n2m2s");
        assert_eq!(PerformanceMetric::VelocityCost.header(), "Velocity Cost [m²/s²]");
    }
}
