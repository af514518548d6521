//! The `passive_joint` column of `runs.parquet` (`docs/formats.md`): what happened to torque asked of
//! the passive joint in a run.

/// A run's passive-joint rule, as the `passive_joint` column names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PassiveRule {
    /// Simulated, the passive joint's torque clipped to 0 (`clip`).
    Clip,
    /// Simulated, both joints driven (`reference-v3`, the ICRA 2025 simulation stage).
    ReferenceV3,
    /// A logged real-robot experiment: the log records the commanded torque as it was (`hardware`).
    Hardware,
}

/// A `passive_joint` value other than the three names.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown passive-joint rule `{0}`: expected `clip`, `reference-v3` or `hardware`")]
pub struct UnknownPassiveRule(pub String);

impl PassiveRule {
    /// Every rule, in column order.
    pub const ALL: [PassiveRule; 3] = [PassiveRule::Clip, PassiveRule::ReferenceV3, PassiveRule::Hardware];

    /// The name in the column: `clip`, `reference-v3` or `hardware`.
    pub fn name(self) -> &'static str {
        match self {
            PassiveRule::Clip => "clip",
            PassiveRule::ReferenceV3 => "reference-v3",
            PassiveRule::Hardware => "hardware",
        }
    }
}

impl std::str::FromStr for PassiveRule {
    type Err = UnknownPassiveRule;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PassiveRule::ALL.into_iter().find(|r| r.name() == s).ok_or_else(|| UnknownPassiveRule(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_others_are_refused() {
        for r in PassiveRule::ALL {
            assert_eq!(r.name().parse::<PassiveRule>(), Ok(r));
        }
        assert_eq!(["clip", "reference-v3", "hardware"], PassiveRule::ALL.map(PassiveRule::name));
        let e = "Clip".parse::<PassiveRule>().unwrap_err();
        assert_eq!(e.to_string(), "unknown passive-joint rule `Clip`: expected `clip`, `reference-v3` or `hardware`");
    }
}
