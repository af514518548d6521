//! Score keys of `scores.parquet`: the per-criterion robustness scores (one per robustness
//! criterion, keyed like it), the three aggregate scores and v3's uptime and swing-ups, with their
//! leaderboard labels and rounding.

use super::CriterionKind;

/// How one score is shown in the leaderboards: `scale × value` with `decimals` decimals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoreDef {
    /// Key in the `score` column of `scores.parquet` (empty in [`CRITERION_SCORE`]: the criterion's).
    pub key: &'static str,
    /// Column label of the published leaderboards (per-criterion scores: the criterion's label).
    pub label: &'static str,
    /// Short legend name.
    pub short: &'static str,
    /// Unit of the shown value (`%` for the per-criterion scores, none for the aggregates).
    pub unit: &'static str,
    /// Factor the value is multiplied by for display (100 for the per-criterion scores in %).
    pub scale: f64,
    /// Decimals of the displayed value.
    pub decimals: usize,
    /// Bar colour of the aggregate (per-criterion scores use the criterion's colour).
    pub color: [u8; 3],
}

/// How a per-criterion robustness score is shown: `100 × score` with one decimal, in %.
/// (`key`, `label` and `short` are the criterion's.)
pub const CRITERION_SCORE: ScoreDef =
    ScoreDef { key: "", label: "", short: "", unit: "%", scale: 100.0, decimals: 1, color: [64, 64, 64] };

/// Overall robustness: the weighted mean of the per-criterion scores.
pub const ROBUSTNESS: ScoreDef = ScoreDef {
    key: "robustness",
    label: "Overall Robustness Score",
    short: "overall",
    unit: "",
    scale: 1.0,
    decimals: 3,
    color: [64, 64, 64],
};

/// The RealAI performance score of the nominal run.
pub const REALAI: ScoreDef = ScoreDef {
    key: "realai",
    label: "RealAI Score",
    short: "RealAI",
    unit: "",
    scale: 1.0,
    decimals: 3,
    color: [64, 64, 64],
};

/// ½ (RealAI + overall robustness).
pub const COMBINED: ScoreDef = ScoreDef {
    key: "combined",
    label: "Combined Score",
    short: "combined",
    unit: "",
    scale: 1.0,
    decimals: 3,
    color: [64, 64, 64],
};

/// v3: mean uptime over the reset schedules (s; not in [0, 1]).
pub const UPTIME_S: ScoreDef = ScoreDef {
    key: "uptime_s",
    label: "Uptime",
    short: "uptime",
    unit: "s",
    scale: 1.0,
    decimals: 3,
    color: [31, 119, 180],
};

/// v3: mean number of counted swing-ups over the reset schedules (not in [0, 1]).
pub const SWINGUPS: ScoreDef = ScoreDef {
    key: "swingups",
    label: "#swingups",
    short: "swing-ups",
    unit: "",
    scale: 1.0,
    decimals: 2,
    color: [44, 160, 44],
};

/// Hardware stages: the best experiment's RealAI.
pub const REALAI_BEST: ScoreDef = ScoreDef {
    key: "realai_best",
    label: "Best RealAI Score",
    short: "best RealAI",
    unit: "",
    scale: 1.0,
    decimals: 3,
    color: [64, 64, 64],
};

/// Hardware stages: the mean RealAI over the experiments (failures count 0).
pub const REALAI_AVERAGE: ScoreDef = ScoreDef {
    key: "realai_average",
    label: "Average RealAI Score",
    short: "average RealAI",
    unit: "",
    scale: 1.0,
    decimals: 3,
    color: [64, 64, 64],
};

/// Hardware stages: how many experiments swung up (a count).
pub const SWINGUP_SUCCESSES: ScoreDef = ScoreDef {
    key: "swingup_successes",
    label: "Swingup Successes",
    short: "swing-ups",
    unit: "",
    scale: 1.0,
    decimals: 0,
    color: [44, 160, 44],
};

/// Hardware stages: how many experiments were logged (a count).
pub const EXPERIMENTS: ScoreDef = ScoreDef {
    key: "experiments",
    label: "Experiments",
    short: "experiments",
    unit: "",
    scale: 1.0,
    decimals: 0,
    color: [64, 64, 64],
};

const AGGREGATES: [ScoreDef; 9] =
    [ROBUSTNESS, REALAI, COMBINED, UPTIME_S, SWINGUPS, REALAI_BEST, REALAI_AVERAGE, SWINGUP_SUCCESSES, EXPERIMENTS];

/// Score keys in their canonical row order: the robustness criteria, then the aggregates (v1/v2),
/// then v3's uptime and swing-ups, then the hardware stages' scores.
pub const SCORE_KEYS: [&str; CriterionKind::ROBUSTNESS.len() + AGGREGATES.len()] = {
    let criteria = CriterionKind::robustness_keys();
    let mut keys = [""; CriterionKind::ROBUSTNESS.len() + AGGREGATES.len()];
    let mut i = 0;
    while i < criteria.len() {
        keys[i] = criteria[i];
        i += 1;
    }
    while i < keys.len() {
        keys[i] = AGGREGATES[i - criteria.len()].key;
        i += 1;
    }
    keys
};

impl ScoreDef {
    /// The display of a score key: a criterion's (with its label) or an aggregate's.
    pub fn of(key: &str) -> Option<ScoreDef> {
        if let Some(c) = CriterionKind::robustness(key) {
            let d = c.def();
            return Some(ScoreDef { key: d.key, label: d.label, short: d.short, color: d.color, ..CRITERION_SCORE });
        }
        AGGREGATES.iter().find(|a| a.key == key).copied()
    }

    /// Column header: label and unit (`Model [%]`), or the label alone.
    pub fn header(&self) -> String {
        if self.unit.is_empty() {
            self.label.to_string()
        } else {
            format!("{} [{}]", self.label, self.unit)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_in_canonical_order() {
        assert_eq!(
            SCORE_KEYS,
            [
                "model",
                "measurement_noise",
                "u_noise",
                "u_responsiveness",
                "delay",
                "perturbation",
                "robustness",
                "realai",
                "combined",
                "uptime_s",
                "swingups",
                "realai_best",
                "realai_average",
                "swingup_successes",
                "experiments"
            ]
        );
        assert_eq!(ScoreDef::of("u_responsiveness").unwrap().header(), "Torque Step Response [%]");
        assert_eq!(ScoreDef::of("realai").unwrap().header(), "RealAI Score");
        assert_eq!(ScoreDef::of("nominal"), None);
        assert_eq!(ScoreDef::of("uptime_s").unwrap().header(), "Uptime [s]");
        assert_eq!(ScoreDef::of("swingups").unwrap().header(), "#swingups");
    }
}
