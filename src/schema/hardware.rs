//! The real-robot stages (`docs/hardware.md`): name, score version, and the RealAI weights and
//! normalisations of each, per robot, as the reference's `leaderboard/<robot>/<stage>/create_leaderboard.py`
//! sets them. Every stage checks the height with design C.1 / model 1.0 (`exp_parameters.py`; only
//! `l1`, `l2` matter) and `t_final` 10 s.

use super::{PerformanceMetric, ScoreVersion};

/// A real-robot leaderboard stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum HardwareStage {
    /// `real_hardware_v1`: the v1 formula with the simulation-v1 weights and normalisations.
    V1,
    /// `real_hardware_v2`: v2 formula, normalisations 20, 60, 100, 4, 400.
    V2,
    /// `real_hardware_perturbed_v2`: v2 formula; acrobot 20, 60, 20, 1, 400, pendubot as `real_hardware_v2`.
    PerturbedV2,
}

/// Weights `w_i` (indexed by [`PerformanceMetric::index`]) of the v2 hardware stages: time, energy,
/// torque cost, smoothness and velocity cost 1, max torque and integrated torque 0.
const V2_WEIGHTS: [f64; PerformanceMetric::COUNT] = [1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0];
/// Normalisations of `real_hardware_v2` (max torque and integrated torque unused: 1).
const V2_NORMS: [f64; PerformanceMetric::COUNT] = [20.0, 60.0, 1.0, 1.0, 100.0, 4.0, 400.0];
/// Normalisations of the acrobot's `real_hardware_perturbed_v2`.
const PERTURBED_ACROBOT_NORMS: [f64; PerformanceMetric::COUNT] = [20.0, 60.0, 1.0, 1.0, 20.0, 1.0, 400.0];

/// `l1`, `l2` (m) of design C.1 / model 1.0, the height test's model of every stage.
pub const HARDWARE_LINKS_M: [f64; 2] = [0.2, 0.3];
/// The swing-up-time rule's `t_final` (s): a log ending before 0.99 of it has no swing-up.
pub const HARDWARE_T_FINAL_S: f64 = 10.0;

/// A stage name that is not one of [`HardwareStage::ALL`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown hardware stage `{0}`; expected \"real_hardware_v1\", \"real_hardware_v2\" or \"real_hardware_perturbed_v2\"")]
pub struct UnknownStage(pub String);

impl HardwareStage {
    /// Every stage: `real_hardware_v1`, `real_hardware_v2`, `real_hardware_perturbed_v2`.
    pub const ALL: [HardwareStage; 3] = [HardwareStage::V1, HardwareStage::V2, HardwareStage::PerturbedV2];

    /// The reference's folder name, also the `scenario` of the stage's runs.
    pub const fn name(self) -> &'static str {
        match self {
            HardwareStage::V1 => "real_hardware_v1",
            HardwareStage::V2 => "real_hardware_v2",
            HardwareStage::PerturbedV2 => "real_hardware_perturbed_v2",
        }
    }

    /// The score version (formula) of the stage.
    pub const fn version(self) -> ScoreVersion {
        match self {
            HardwareStage::V1 => ScoreVersion::V1,
            HardwareStage::V2 | HardwareStage::PerturbedV2 => ScoreVersion::V2,
        }
    }

    /// `(weights, normalisations)` of the RealAI score of `robot` (`"acrobot"` or `"pendubot"`).
    pub fn realai(self, robot: &str) -> ([f64; PerformanceMetric::COUNT], [f64; PerformanceMetric::COUNT]) {
        match self {
            HardwareStage::V1 => {
                let d = ScoreVersion::V1.def();
                (d.realai_weights, d.realai_norms)
            }
            HardwareStage::PerturbedV2 if robot == "acrobot" => (V2_WEIGHTS, PERTURBED_ACROBOT_NORMS),
            HardwareStage::V2 | HardwareStage::PerturbedV2 => (V2_WEIGHTS, V2_NORMS),
        }
    }

    /// The stage of a folder name (`real_hardware_v2`); the error lists the three names.
    pub fn parse(s: &str) -> Result<Self, UnknownStage> {
        Self::ALL.into_iter().find(|h| h.name() == s).ok_or_else(|| UnknownStage(s.to_string()))
    }
}

impl std::str::FromStr for HardwareStage {
    type Err = UnknownStage;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

impl std::fmt::Display for HardwareStage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_parse_and_carry_the_reference_norms() {
        for s in HardwareStage::ALL {
            assert_eq!(HardwareStage::parse(s.name()), Ok(s));
        }
        assert!(HardwareStage::parse("real_hardware_v3")
            .unwrap_err()
            .to_string()
            .contains("expected \"real_hardware_v1\""));
        // torque cost and smoothness: the only normalisations that differ between stages and robots
        let tc = PerformanceMetric::TorqueCost.index();
        let sm = PerformanceMetric::TorqueSmoothness.index();
        let norms = |s: HardwareStage, r: &str| (s.realai(r).1[tc], s.realai(r).1[sm]);
        assert_eq!(norms(HardwareStage::V2, "acrobot"), (100.0, 4.0));
        assert_eq!(norms(HardwareStage::PerturbedV2, "acrobot"), (20.0, 1.0));
        assert_eq!(norms(HardwareStage::PerturbedV2, "pendubot"), (100.0, 4.0));
        assert_eq!(norms(HardwareStage::V1, "pendubot"), (360.0, 12.0));
        assert_eq!(HardwareStage::V1.version(), ScoreVersion::V1);
    }
}
