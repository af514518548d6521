//! The successes of the robustness runs, grouped by robot, controller, criterion and level
//! (`parameter`, `value_index`): what the intervals and the paired comparisons resample
//! (`docs/scores.md`, "Intervals").

use std::collections::BTreeMap;

use polars::prelude::*;

use super::runs_table::{bools, check_runs, strings};
use super::ScoreError;
use crate::schema::{run, CriterionKind};

/// One run's identity within its level, and its success.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct RunOutcome {
    /// Repetition index within the level.
    pub repetition: u32,
    /// The run's seed (pairs runs of two controllers in a comparison).
    pub seed: u64,
    /// The scenario's success test.
    pub success: bool,
}

/// The runs of one level of a criterion, sorted by repetition and seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Level {
    /// Varied model parameter for `model`, else the criterion key.
    pub parameter: String,
    /// Index of the level's value in the criterion's grid.
    pub value_index: u32,
    /// Its runs, sorted by repetition and seed.
    pub runs: Vec<RunOutcome>,
}

impl Level {
    /// `[successes, failures]`.
    pub fn counts(&self) -> [u32; 2] {
        let s = self.runs.iter().filter(|r| r.success).count() as u32;
        [s, self.runs.len() as u32 - s]
    }
}

/// The levels of each robustness criterion of each (scenario, robot, controller), levels sorted
/// by parameter and value index. `nominal` and `resets` runs are not included.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOutcomes {
    pub(crate) runs: BTreeMap<(String, String, String), BTreeMap<CriterionKind, Vec<Level>>>,
}

impl RunOutcomes {
    /// Group a run table (checked as by [`super::check_runs`]; unknown criteria are an error).
    pub fn from_runs(runs: &DataFrame) -> Result<Self, ScoreError> {
        check_runs(runs)?;
        let [scenario, robot, controller, criterion, parameter] =
            [run::SCENARIO, run::ROBOT, run::CONTROLLER, run::CRITERION, run::PARAMETER].map(|c| strings(runs, c));
        let (scenario, robot, controller, criterion, parameter) =
            (scenario?, robot?, controller?, criterion?, parameter?);
        let value_index: Vec<u32> = runs.column(run::VALUE_INDEX)?.u32()?.iter().map(|v| v.unwrap_or(0)).collect();
        let repetition: Vec<u32> = runs.column(run::REPETITION)?.u32()?.iter().map(|v| v.unwrap_or(0)).collect();
        let seed: Vec<u64> = runs.column(run::SEED)?.u64()?.iter().map(|v| v.unwrap_or(0)).collect();
        let success = bools(runs, run::SUCCESS)?;
        type Levels = BTreeMap<(String, u32), Vec<RunOutcome>>;
        let mut grouped: BTreeMap<(String, String, String), BTreeMap<CriterionKind, Levels>> = BTreeMap::new();
        for i in 0..runs.height() {
            let Some(kind) = CriterionKind::from_key(&criterion[i]) else {
                return Err(ScoreError::UnknownCriterion {
                    criterion: criterion[i].clone(),
                    expected: format!("`nominal`, `resets` or one of {}", super::CRITERIA.join(", ")),
                });
            };
            if !CriterionKind::ROBUSTNESS.contains(&kind) {
                continue;
            }
            let key = (scenario[i].clone(), robot[i].clone(), controller[i].clone());
            grouped
                .entry(key)
                .or_default()
                .entry(kind)
                .or_default()
                .entry((parameter[i].clone(), value_index[i]))
                .or_default()
                .push(RunOutcome { repetition: repetition[i], seed: seed[i], success: success[i] });
        }
        let runs = grouped
            .into_iter()
            .map(|(key, criteria)| {
                let criteria = criteria
                    .into_iter()
                    .map(|(kind, levels)| {
                        let levels = levels
                            .into_iter()
                            .map(|((parameter, value_index), mut runs)| {
                                runs.sort();
                                Level { parameter, value_index, runs }
                            })
                            .collect();
                        (kind, levels)
                    })
                    .collect();
                (key, criteria)
            })
            .collect();
        Ok(RunOutcomes { runs })
    }

    /// The criteria of one scenario, robot and controller, in canonical order.
    pub fn criteria(
        &self,
        scenario: &str,
        robot: &str,
        controller: &str,
    ) -> Option<&BTreeMap<CriterionKind, Vec<Level>>> {
        self.runs.get(&(scenario.to_string(), robot.to_string(), controller.to_string()))
    }

    /// `(scenario, robot, controller)` of every controller with robustness runs, sorted.
    pub fn keys(&self) -> impl Iterator<Item = &(String, String, String)> {
        self.runs.keys()
    }
}
