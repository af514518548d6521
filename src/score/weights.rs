//! Score weights of a leaderboard version: the robustness weights of the overall robustness score
//! and the RealAI weights and normalisations (`docs/scores.md`; the numbers are in
//! [`crate::schema::VersionDef`]), with the bootstrap settings of the intervals.

use super::bootstrap::Bootstrap;
use super::realai::RealAiWeights;
use super::robustness::CRITERIA;
use super::WeightError;
use crate::schema::{HardwareStage, ScoreVersion};

/// All weights a scores table is computed with, and how its intervals are computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// Score version: the formulas and the default weights.
    pub version: ScoreVersion,
    /// `(criterion key, weight)` in the canonical order of [`CRITERIA`]; criteria without a
    /// weight are absent (weight 0).
    robustness: Vec<(&'static str, f64)>,
    /// RealAI weights and normalisations (of the pendubot for a hardware stage; see [`Weights::realai_for`]).
    pub realai: RealAiWeights,
    /// Resamples and seed of the bootstrap intervals (a scenario's `[statistics]` and seed; the
    /// default: [`super::bootstrap::DEFAULT_RESAMPLES`], seed 0).
    pub bootstrap: Bootstrap,
    /// A real-robot stage: its runs are logged experiments, scored with the stage's RealAI weights
    /// ([`Weights::realai_for`]); no robustness criteria.
    pub hardware: Option<HardwareStage>,
}

impl Weights {
    /// Robustness v1 (IJCAI 2023); RealAI v1.
    pub fn v1() -> Self {
        Self::for_version(ScoreVersion::V1)
    }

    /// Robustness v2 (with perturbation); RealAI v2.
    pub fn v2() -> Self {
        Self::for_version(ScoreVersion::V2)
    }

    /// The leaderboard weights of a version.
    pub fn for_version(version: ScoreVersion) -> Self {
        Weights {
            version,
            robustness: version.def().robustness.iter().map(|(c, w)| (c.key(), *w)).collect(),
            realai: RealAiWeights::for_version(version),
            bootstrap: Bootstrap::default(),
            hardware: None,
        }
    }

    /// The weights of a real-robot stage: its version, no robustness weights, its RealAI weights
    /// (the pendubot's in `realai`; [`Weights::realai_for`] gives each robot's).
    pub fn hardware(stage: HardwareStage) -> Self {
        let (weights, norms) = stage.realai("pendubot");
        Weights {
            version: stage.version(),
            robustness: Vec::new(),
            realai: RealAiWeights { version: stage.version(), weights, norms },
            bootstrap: Bootstrap::default(),
            hardware: Some(stage),
        }
    }

    /// The RealAI weights of `robot`: a stage's for that robot, else [`Weights::realai`].
    pub fn realai_for(&self, robot: &str) -> RealAiWeights {
        match self.hardware {
            Some(stage) => {
                let (weights, norms) = stage.realai(robot);
                RealAiWeights { version: stage.version(), weights, norms }
            }
            None => self.realai,
        }
    }

    /// Replace the robustness weights (e.g. by a scenario's `[scores] weights`). Keys must be
    /// criterion keys, each at most once; weights finite and ≥ 0. The error names the key.
    pub fn with_robustness<'a>(
        mut self,
        weights: impl IntoIterator<Item = (&'a str, f64)>,
    ) -> Result<Self, WeightError> {
        let mut given: Vec<(&'static str, f64)> = Vec::new();
        for (key, w) in weights {
            let Some(c) = CRITERIA.iter().find(|c| **c == key) else {
                return Err(WeightError::UnknownCriterion { key: key.to_string(), expected: CRITERIA.join(", ") });
            };
            if !(w.is_finite() && w >= 0.0) {
                return Err(WeightError::BadWeight { key: key.to_string(), weight: w });
            }
            if given.iter().any(|(g, _)| g == c) {
                return Err(WeightError::Twice { key: key.to_string() });
            }
            given.push((c, w));
        }
        given.sort_by_key(|(c, _)| CRITERIA.iter().position(|k| k == c));
        self.robustness = given;
        Ok(self)
    }

    /// Weight of a criterion in the overall robustness score (0 when it has none).
    pub fn robustness_weight(&self, criterion: &str) -> f64 {
        self.robustness.iter().find(|(c, _)| *c == criterion).map_or(0.0, |(_, w)| *w)
    }

    /// `(criterion, weight)` pairs in canonical order.
    pub fn robustness_weights(&self) -> &[(&'static str, f64)] {
        &self.robustness
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_weights() {
        let v1 = Weights::v1();
        assert_eq!(v1.robustness_weight("delay"), 0.2);
        assert_eq!(v1.robustness_weight("perturbation"), 0.0);
        assert_eq!(v1.realai, RealAiWeights::v1());
        let v2 = Weights::for_version(ScoreVersion::V2);
        assert_eq!(v2.robustness_weights().len(), 6);
        assert_eq!(v2.robustness_weight("perturbation"), 1.0 / 6.0);
        let hw = Weights::hardware(HardwareStage::PerturbedV2);
        assert!(hw.robustness_weights().is_empty());
        assert_eq!(hw.realai_for("acrobot").norms[4], 20.0);
        assert_eq!(hw.realai_for("pendubot").norms[4], 100.0);
        assert_eq!(v2.realai_for("acrobot"), v2.realai);
    }

    #[test]
    fn custom_weights_are_validated_and_ordered() {
        let w = Weights::v1().with_robustness([("delay", 0.5), ("model", 0.5)]).unwrap();
        assert_eq!(w.robustness_weights(), &[("model", 0.5), ("delay", 0.5)]);
        assert_eq!(w.robustness_weight("u_noise"), 0.0);
        assert!(Weights::v1()
            .with_robustness([("modle", 1.0)])
            .unwrap_err()
            .to_string()
            .contains("unknown criterion `modle`"));
        assert!(Weights::v1().with_robustness([("delay", -1.0)]).unwrap_err().to_string().contains("`delay`"));
        assert!(Weights::v1().with_robustness([("delay", f64::NAN)]).is_err());
        assert!(Weights::v1()
            .with_robustness([("delay", 1.0), ("delay", 1.0)])
            .unwrap_err()
            .to_string()
            .contains("twice"));
    }
}
