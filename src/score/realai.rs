//! The RealAI performance score of the simulation leaderboards (`docs/scores.md`).
//!
//! With metric values `c_i`, weights `w_i` and normalisations `n_i`:
//!
//! * v1: `S = success · (1 − Σ_i w_i c_i / n_i)` — not clamped, can be negative;
//! * v2: `S = success · (1 − (1/K) Σ_i tanh(π w_i c_i / n_i))`, `K` = number of non-zero weights,
//!   so `S ∈ [0, 1]`.
//!
//! * v3: `S = 1.0 · uptime / 60` ([`realai_v3`]), from the uptime of a run with resets.
//!
//! A failed swing-up scores exactly 0 (the reference gives NaN for `0 · ∞` in v1; its published
//! numbers equal 0). A run whose weighted metrics are not all finite (a diverged run) is a failure.

use super::Metrics;
use crate::schema::{PerformanceMetric, ScoreVersion};

/// What the RealAI score is computed from: the height-based swing-up success and the seven
/// metrics of the nominal run, indexed by [`PerformanceMetric::index`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Performance {
    /// Height-based swing-up success of the run.
    pub swingup_success: bool,
    /// The seven metric values, indexed by [`PerformanceMetric::index`] (units of [`PerformanceMetric`]).
    pub values: [f64; PerformanceMetric::COUNT],
}

impl Performance {
    /// The value of metric `m`.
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
    /// Which formula: v1 (linear), v2 (tanh) or v3 (uptime).
    pub version: ScoreVersion,
    /// Weights `w_i`.
    pub weights: [f64; PerformanceMetric::COUNT],
    /// Normalisations `n_i`, in the metric's unit.
    pub norms: [f64; PerformanceMetric::COUNT],
}

impl RealAiWeights {
    /// Simulation leaderboard v1 (weights in [`crate::schema::VersionDef`]).
    pub fn v1() -> Self {
        Self::for_version(ScoreVersion::V1)
    }

    /// Simulation leaderboard v2 (weights in [`crate::schema::VersionDef`]).
    pub fn v2() -> Self {
        Self::for_version(ScoreVersion::V2)
    }

    /// The leaderboard weights of a version.
    pub fn for_version(version: ScoreVersion) -> Self {
        let d = version.def();
        RealAiWeights { version, weights: d.realai_weights, norms: d.realai_norms }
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
            // v3 scores the uptime ([`realai_v3`]), not the metrics
            ScoreVersion::V3 => 0.0,
        }
    }
}

/// RealAI v3 of a run: `weight · uptime / norm` with the v3 entry of [`crate::schema::VersionDef`]
/// (1.0 and 60 s: uptime / 60).
pub fn realai_v3(uptime_s: f64) -> f64 {
    let w = ScoreVersion::V3.def().uptime.expect("v3 has an uptime weight");
    w.weight * uptime_s / w.norm
}

#[cfg(test)]
mod tests {
    use super::*;

    fn perf(success: bool, values: [f64; PerformanceMetric::COUNT]) -> Performance {
        Performance { swingup_success: success, values }
    }

    #[test]
    fn v2_reproduces_the_published_acrobot_tvlqr_score() {
        // acrobot simulation v2 TVLQR (the published table): 4.046 s, 10.433 J, torque cost 1.869,
        // smoothness 0.01554, velocity cost 105.83 → 0.50423 published. The inputs are published with
        // 4–5 significant digits; propagating their rounding through the tanh terms bounds the error
        // by about 5e-5, hence the tolerance.
        let p = perf(true, [4.046, 10.433, 5.9, 7.7, 1.869, 0.01554, 105.83]);
        let s = RealAiWeights::v2().score(&p);
        assert!((s - 0.50423).abs() < 6e-5, "{s}");
    }

    #[test]
    fn v1_reproduces_the_published_pendubot_hardware_rows() {
        // pendubot real_hardware_v1 leaderboard.csv (published), v1 formula with the simulation-v1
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
    fn weighted_metrics_of_v2() {
        assert_eq!(RealAiWeights::v2().weighted_metrics().len(), 5);
    }
}
