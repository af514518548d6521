//! Score versions: name (as in scenario files and the `version` column), score keys and the weights
//! of each — the robustness weight of every criterion, the RealAI weight and normalisation of every
//! metric, v3's uptime weight (`docs/scores.md`). The formulas are in `score`.

use super::{CriterionKind, PerformanceMetric, COMBINED, REALAI, ROBUSTNESS, SWINGUPS, UPTIME_S};

/// Score version of a leaderboard: `v1` (IJCAI 2023), `v2` (later rounds) or `v3` (ICRA 2025:
/// uptime over random resets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ScoreVersion {
    /// IJCAI 2023: robustness 0.2 on each of five criteria; RealAI v1 (linear, not clamped).
    V1,
    /// Later rounds: robustness 1/6 on each of six criteria (with perturbation); RealAI v2 (tanh).
    V2,
    /// ICRA 2025 simulation: RealAI v3 from the uptime over random resets; no robustness criteria.
    V3,
}

/// The RealAI score of v3: `weight · uptime / norm` (uptime in s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UptimeWeight {
    /// Weight of the uptime (1 in v3).
    pub weight: f64,
    /// Normalisation (s) the uptime is divided by (60 s in v3, the run length).
    pub norm: f64,
}

/// The weights of one version.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VersionDef {
    /// The version this entry describes.
    pub version: ScoreVersion,
    /// Name in scenario files and the `version` column (`v1`).
    pub name: &'static str,
    /// `(criterion, weight)` in canonical order; a criterion absent has weight 0.
    pub robustness: &'static [(CriterionKind, f64)],
    /// RealAI weights `w_i`, indexed by [`PerformanceMetric::index`].
    pub realai_weights: [f64; PerformanceMetric::COUNT],
    /// RealAI normalisations `n_i`, indexed by [`PerformanceMetric::index`].
    pub realai_norms: [f64; PerformanceMetric::COUNT],
    /// Whether the performance leaderboard shows the metrics of RealAI weight 0 (the published
    /// v1 tables do, the v2 tables leave them out).
    pub shows_unweighted_metrics: bool,
    /// v3 only: RealAI from the uptime instead of the metrics.
    pub uptime: Option<UptimeWeight>,
    /// The score keys of `scores.parquet` this version writes, in row order.
    pub score_keys: &'static [&'static str],
}

/// Indexed by `ScoreVersion as usize`.
const DEFS: [VersionDef; 3] = [
    // Robustness v1 (IJCAI 2023): 0.2 on each of model, measurement_noise, u_noise,
    // u_responsiveness, delay. RealAI v1: time 0.2/10 s, energy 0.1/100 J, max torque 0.1/6 N·m,
    // integrated torque 0.1/60 N·m·s, torque cost 0.1/360, smoothness 0.2/12, velocity cost 0.2/1000.
    VersionDef {
        version: ScoreVersion::V1,
        name: "v1",
        robustness: &[
            (CriterionKind::Model, 0.2),
            (CriterionKind::MeasurementNoise, 0.2),
            (CriterionKind::UNoise, 0.2),
            (CriterionKind::UResponsiveness, 0.2),
            (CriterionKind::Delay, 0.2),
        ],
        realai_weights: [0.2, 0.1, 0.1, 0.1, 0.1, 0.2, 0.2],
        realai_norms: [10.0, 100.0, 6.0, 60.0, 360.0, 12.0, 1000.0],
        shows_unweighted_metrics: true,
        uptime: None,
        score_keys: &V12_SCORE_KEYS,
    },
    // Robustness v2: 1/6 on each of the six criteria (with perturbation). RealAI v2: weight 1 on
    // time (norm 20), energy (60), torque cost (20), smoothness (0.1), velocity cost (400); max
    // torque and integrated torque weight 0.
    VersionDef {
        version: ScoreVersion::V2,
        name: "v2",
        robustness: &[
            (CriterionKind::Model, 1.0 / 6.0),
            (CriterionKind::MeasurementNoise, 1.0 / 6.0),
            (CriterionKind::UNoise, 1.0 / 6.0),
            (CriterionKind::UResponsiveness, 1.0 / 6.0),
            (CriterionKind::Delay, 1.0 / 6.0),
            (CriterionKind::Perturbation, 1.0 / 6.0),
        ],
        realai_weights: [1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        realai_norms: [20.0, 60.0, 1.0, 1.0, 20.0, 0.1, 400.0],
        shows_unweighted_metrics: false,
        uptime: None,
        score_keys: &V12_SCORE_KEYS,
    },
    // v3 (ICRA 2025, simulation): no robustness criteria, no metric weights; RealAI = 1.0 · uptime / 60 s
    // (the reference's weights {"uptime": 1.0} and normalisation {"uptime": 60}). Scores: mean uptime,
    // mean #swing-ups and mean RealAI over the reset schedules.
    VersionDef {
        version: ScoreVersion::V3,
        name: "v3",
        robustness: &[],
        realai_weights: [0.0; PerformanceMetric::COUNT],
        realai_norms: [1.0; PerformanceMetric::COUNT],
        shows_unweighted_metrics: false,
        uptime: Some(UptimeWeight { weight: 1.0, norm: 60.0 }),
        score_keys: &[UPTIME_S.key, SWINGUPS.key, REALAI.key],
    },
];

/// The score keys of v1 and v2: the robustness criteria, then the aggregates.
const V12_SCORE_KEYS: [&str; 9] = [
    "model",
    "measurement_noise",
    "u_noise",
    "u_responsiveness",
    "delay",
    "perturbation",
    ROBUSTNESS.key,
    REALAI.key,
    COMBINED.key,
];

/// A version name that is not one of [`ScoreVersion::ALL`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown score version `{given}`; expected {expected}")]
pub struct UnknownVersion {
    /// The name as given.
    pub given: String,
    /// The known names, quoted: `"v1" or "v2"`.
    pub expected: String,
}

impl ScoreVersion {
    /// Every version: v1, v2, v3.
    pub const ALL: [ScoreVersion; 3] = [ScoreVersion::V1, ScoreVersion::V2, ScoreVersion::V3];

    /// Its entry.
    pub const fn def(self) -> &'static VersionDef {
        &DEFS[self as usize]
    }

    /// `"v1"` / `"v2"` / `"v3"`, as in scenario files and the `version` column.
    pub const fn name(self) -> &'static str {
        self.def().name
    }

    /// Parse a version name; the error says what was expected.
    pub fn parse(s: &str) -> Result<Self, UnknownVersion> {
        DEFS.iter().find(|d| d.name == s).map(|d| d.version).ok_or_else(|| {
            let quoted: Vec<String> = DEFS.iter().map(|d| format!("\"{}\"", d.name)).collect();
            UnknownVersion {
                given: s.to_string(),
                expected: super::one_of(&quoted.iter().map(String::as_str).collect::<Vec<_>>()),
            }
        })
    }
}

impl std::fmt::Display for ScoreVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_parse_and_are_indexed() {
        for (i, d) in DEFS.iter().enumerate() {
            assert_eq!(d.version as usize, i);
            assert_eq!(ScoreVersion::parse(d.name), Ok(d.version));
        }
        let e = ScoreVersion::parse("V2").unwrap_err().to_string();
        assert_eq!(e, "unknown score version `V2`; expected \"v1\", \"v2\" or \"v3\"");
    }

    #[test]
    fn robustness_weights_are_in_canonical_order() {
        for d in DEFS {
            let pos: Vec<usize> = d
                .robustness
                .iter()
                .map(|(c, _)| CriterionKind::ROBUSTNESS.iter().position(|k| k == c).unwrap())
                .collect();
            assert!(pos.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn every_score_key_of_a_version_is_known() {
        for d in DEFS {
            assert!(d.score_keys.iter().all(|k| super::super::SCORE_KEYS.contains(k)), "{}", d.name);
        }
        assert_eq!(&V12_SCORE_KEYS[..6], &CriterionKind::robustness_keys());
    }
}
