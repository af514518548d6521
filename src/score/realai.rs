//! The RealAI performance score of the simulation leaderboards (`benchmark-and-scores.md` §4.3).
//!
//! With metric values `c_i`, weights `w_i` and normalisations `n_i`:
//!
//! * v1: `S = success · (1 − Σ_i w_i c_i / n_i)` — not clamped, can be negative;
//! * v2: `S = success · (1 − (1/K) Σ_i tanh(π w_i c_i / n_i))`, `K` = number of non-zero weights,
//!   so `S ∈ [0, 1]`.
//!
//! A failed swing-up scores exactly 0 (the reference gives NaN for `0 · ∞` in v1; its published
//! numbers equal 0). A run whose weighted metrics are not all finite (a diverged run) is a failure.

use super::Metrics;

/// Score version of a leaderboard: `v1` (IJCAI 2023) or `v2` (later rounds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ScoreVersion {
    V1,
    V2,
}

impl ScoreVersion {
    /// `"v1"` / `"v2"`, as in scenario files and the `version` column.
    pub fn name(self) -> &'static str {
        match self {
            ScoreVersion::V1 => "v1",
            ScoreVersion::V2 => "v2",
        }
    }

    /// Parse `"v1"` / `"v2"`; the error says what was expected.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "v1" => Ok(ScoreVersion::V1),
            "v2" => Ok(ScoreVersion::V2),
            _ => Err(format!("unknown score version `{s}`; expected \"v1\" or \"v2\"")),
        }
    }
}

impl std::fmt::Display for ScoreVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The seven performance metrics, in the leaderboards' column order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PerformanceMetric {
    SwingupTime,
    Energy,
    MaxTorque,
    IntegratedTorque,
    TorqueCost,
    TorqueSmoothness,
    VelocityCost,
}

impl PerformanceMetric {
    /// All seven, in the leaderboards' column order.
    pub const ALL: [PerformanceMetric; 7] = [
        PerformanceMetric::SwingupTime,
        PerformanceMetric::Energy,
        PerformanceMetric::MaxTorque,
        PerformanceMetric::IntegratedTorque,
        PerformanceMetric::TorqueCost,
        PerformanceMetric::TorqueSmoothness,
        PerformanceMetric::VelocityCost,
    ];

    /// Position in [`PerformanceMetric::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Column of `runs.parquet` (`docs/formats.md`).
    pub fn column(self) -> &'static str {
        match self {
            PerformanceMetric::SwingupTime => "swingup_time_s",
            PerformanceMetric::Energy => "energy_j",
            PerformanceMetric::MaxTorque => "max_torque_nm",
            PerformanceMetric::IntegratedTorque => "integrated_torque_nms",
            PerformanceMetric::TorqueCost => "torque_cost_n2m2s",
            PerformanceMetric::TorqueSmoothness => "torque_smoothness_nm",
            PerformanceMetric::VelocityCost => "velocity_cost_rad2_s",
        }
    }

    /// Column header of the published performance leaderboards.
    pub fn label(self) -> &'static str {
        match self {
            PerformanceMetric::SwingupTime => "Swingup Time [s]",
            PerformanceMetric::Energy => "Energy [J]",
            PerformanceMetric::MaxTorque => "Max. Torque [Nm]",
            PerformanceMetric::IntegratedTorque => "Integrated Torque [Nms]",
            PerformanceMetric::TorqueCost => "Torque Cost [N²m²]",
            PerformanceMetric::TorqueSmoothness => "Torque Smoothness [Nm]",
            PerformanceMetric::VelocityCost => "Velocity Cost [m²/s²]",
        }
    }

    /// Decimals of the published tables: 2, smoothness 3.
    pub fn decimals(self) -> usize {
        match self {
            PerformanceMetric::TorqueSmoothness => 3,
            _ => 2,
        }
    }
}

/// What the RealAI score is computed from: the height-based swing-up success and the seven
/// metrics of the nominal run, indexed by [`PerformanceMetric::index`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Performance {
    pub swingup_success: bool,
    pub values: [f64; 7],
}

impl Performance {
    pub fn get(&self, m: PerformanceMetric) -> f64 {
        self.values[m.index()]
    }
}

impl From<&Metrics> for Performance {
    fn from(m: &Metrics) -> Self {
        Performance {
            swingup_success: m.swingup_success,
            values: [
                m.swingup_time_s,
                m.energy_j,
                m.max_torque_nm,
                m.integrated_torque_nms,
                m.torque_cost,
                m.torque_smoothness_nm,
                m.velocity_cost,
            ],
        }
    }
}

/// Weights `w_i` and normalisations `n_i` of the RealAI score, indexed by
/// [`PerformanceMetric::index`], and the formula version.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealAiWeights {
    pub version: ScoreVersion,
    pub weights: [f64; 7],
    pub norms: [f64; 7],
}

impl RealAiWeights {
    /// Simulation leaderboard v1: time 0.2/10 s, energy 0.1/100 J, max torque 0.1/6 N·m,
    /// integrated torque 0.1/60 N·m·s, torque cost 0.1/360, smoothness 0.2/12, velocity cost 0.2/1000.
    pub fn v1() -> Self {
        RealAiWeights {
            version: ScoreVersion::V1,
            weights: [0.2, 0.1, 0.1, 0.1, 0.1, 0.2, 0.2],
            norms: [10.0, 100.0, 6.0, 60.0, 360.0, 12.0, 1000.0],
        }
    }

    /// Simulation leaderboard v2: weight 1 on time (norm 20), energy (60), torque cost (20),
    /// smoothness (0.1), velocity cost (400); max torque and integrated torque weight 0.
    pub fn v2() -> Self {
        RealAiWeights {
            version: ScoreVersion::V2,
            weights: [1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            norms: [20.0, 60.0, 1.0, 1.0, 20.0, 0.1, 400.0],
        }
    }

    /// The leaderboard weights of a version.
    pub fn for_version(version: ScoreVersion) -> Self {
        match version {
            ScoreVersion::V1 => Self::v1(),
            ScoreVersion::V2 => Self::v2(),
        }
    }

    /// Metrics with a non-zero weight (the columns the published v2 tables keep), in column order.
    pub fn weighted_metrics(&self) -> Vec<PerformanceMetric> {
        PerformanceMetric::ALL.into_iter().filter(|m| self.weights[m.index()] != 0.0).collect()
    }

    /// The RealAI score of one run (see the module doc); never NaN.
    pub fn score(&self, p: &Performance) -> f64 {
        let weighted = self.weighted_metrics();
        if !p.swingup_success || weighted.iter().any(|m| !p.get(*m).is_finite()) {
            return 0.0;
        }
        let term = |m: &PerformanceMetric| self.weights[m.index()] * p.get(*m) / self.norms[m.index()];
        match self.version {
            ScoreVersion::V1 => 1.0 - weighted.iter().map(term).sum::<f64>(),
            ScoreVersion::V2 => {
                let k = weighted.len().max(1) as f64;
                1.0 - weighted.iter().map(|m| (std::f64::consts::PI * term(m)).tanh()).sum::<f64>() / k
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn perf(success: bool, values: [f64; 7]) -> Performance {
        Performance { swingup_success: success, values }
    }

    #[test]
    fn v2_reproduces_the_published_acrobot_tvlqr_score() {
        // acrobot simulation v2 TVLQR (spec §4.3): 4.046 s, 10.433 J, torque cost 1.869,
        // smoothness 0.01554, velocity cost 105.83 → 0.50423 published. The inputs are published with
        // 4–5 significant digits; propagating their rounding through the tanh terms bounds the error
        // by about 5e-5, hence the tolerance.
        let p = perf(true, [4.046, 10.433, 5.9, 7.7, 1.869, 0.01554, 105.83]);
        let s = RealAiWeights::v2().score(&p);
        assert!((s - 0.50423).abs() < 6e-5, "{s}");
    }

    #[test]
    fn v1_reproduces_the_published_pendubot_hardware_rows() {
        // pendubot real_hardware_v1 leaderboard.csv (spec §6.1), v1 formula with the simulation-v1
        // weights: metrics of the best experiment → Best RealAI Score. The metrics are published with
        // 2–3 decimals; their rounding moves the score by at most ≈ 3e-4, the score's own rounding
        // by 5e-4, hence the tolerance.
        let rows = [
            ([1.37, 11.66, 4.99, 3.72, 8.93, 0.54, 84.61], 0.843),
            ([4.12, 34.02, 5.0, 19.06, 51.88, 0.643, 242.34], 0.695),
            ([0.67, 37.12, 5.0, 24.87, 78.7, 0.774, 114.04], 0.767),
        ];
        for (values, published) in rows {
            let s = RealAiWeights::v1().score(&perf(true, values));
            assert!((s - published).abs() < 8e-4, "{s} vs {published}");
            assert_eq!(format!("{s:.3}"), format!("{published:.3}"));
        }
    }

    #[test]
    fn v2_ignores_zero_weight_metrics_and_stays_in_unit_interval() {
        let w = RealAiWeights::v2();
        let a = w.score(&perf(true, [4.0, 10.0, 1.0, 1.0, 2.0, 0.02, 100.0]));
        let b = w.score(&perf(true, [4.0, 10.0, 6.0, 60.0, 2.0, 0.02, 100.0]));
        assert_eq!(a, b);
        let huge = w.score(&perf(true, [1e9; 7]));
        assert!((0.0..=1.0).contains(&huge) && huge < 1e-9);
        assert_eq!(w.score(&perf(true, [0.0; 7])), 1.0);
    }

    #[test]
    fn v1_is_the_weighted_linear_sum() {
        // each metric at its norm: 1 − (0.2 + 0.1·4 + 0.2·2) = 0.0
        let w = RealAiWeights::v1();
        let at_norm = perf(true, w.norms);
        assert!(w.score(&at_norm).abs() < 1e-15);
        let p = perf(true, [2.0, 20.0, 6.0, 12.0, 36.0, 0.6, 100.0]);
        let want = 1.0 - (0.2 * 0.2 + 0.1 * 0.2 + 0.1 * 1.0 + 0.1 * 0.2 + 0.1 * 0.1 + 0.2 * 0.05 + 0.2 * 0.1);
        assert!((w.score(&p) - want).abs() < 1e-15);
        // unbounded below, as the reference
        assert!(w.score(&perf(true, [100.0; 7])) < 0.0);
    }

    #[test]
    fn failure_and_divergence_score_zero_never_nan() {
        for w in [RealAiWeights::v1(), RealAiWeights::v2()] {
            assert_eq!(w.score(&perf(false, [f64::INFINITY, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])), 0.0);
            assert_eq!(w.score(&perf(false, [1.0; 7])), 0.0);
            assert_eq!(w.score(&perf(true, [1.0, f64::NAN, 1.0, 1.0, 1.0, 1.0, 1.0])), 0.0);
        }
        // a non-finite zero-weight metric does not matter in v2
        let p = perf(true, [1.0, 1.0, f64::NAN, 1.0, 1.0, 0.01, 1.0]);
        assert!(RealAiWeights::v2().score(&p) > 0.0);
    }

    #[test]
    fn versions_parse_and_columns_match_formats() {
        assert_eq!(ScoreVersion::parse("v2"), Ok(ScoreVersion::V2));
        assert!(ScoreVersion::parse("V2").unwrap_err().contains("expected \"v1\" or \"v2\""));
        assert_eq!(RealAiWeights::v2().weighted_metrics().len(), 5);
        assert_eq!(PerformanceMetric::TorqueCost.column(), "torque_cost_n2m2s");
        for (i, m) in PerformanceMetric::ALL.iter().enumerate() {
            assert_eq!(m.index(), i);
        }
    }
}
