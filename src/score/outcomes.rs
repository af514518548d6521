//! The successes of the robustness runs, grouped by robot, controller, criterion and level
//! (`parameter`, `value_index`): what the intervals and the paired comparisons resample
//! (`docs/scores.md`, "Intervals").

use std::collections::BTreeMap;

use polars::prelude::*;

use super::runs_table::{bools, check_runs, require_run_columns, strings, unknown_criterion};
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
    /// `repetition` and `seed`, optional in a run table, are required when it has robustness runs:
    /// they identify the runs the intervals resample and the comparisons pair (every run table
    /// dpbench writes has them).
    pub fn from_runs(runs: &DataFrame) -> Result<Self, ScoreError> {
        check_runs(runs)?;
        let [scenario, robot, controller, criterion, parameter] =
            [run::SCENARIO, run::ROBOT, run::CONTROLLER, run::CRITERION, run::PARAMETER].map(|c| strings(runs, c));
        let (scenario, robot, controller, criterion, parameter) =
            (scenario?, robot?, controller?, criterion?, parameter?);
        let value_index: Vec<u32> = runs.column(run::VALUE_INDEX)?.u32()?.iter().map(|v| v.unwrap_or(0)).collect();
        let (mut repetition, mut seed) = (Vec::new(), Vec::new());
        if criterion.iter().any(|c| CriterionKind::robustness(c).is_some()) {
            require_run_columns(runs, &[run::REPETITION, run::SEED])?;
            repetition = runs.column(run::REPETITION)?.u32()?.into_no_null_iter().collect();
            seed = runs.column(run::SEED)?.u64()?.into_no_null_iter().collect();
        }
        let success = bools(runs, run::SUCCESS)?;
        type Levels = BTreeMap<(String, u32), Vec<RunOutcome>>;
        let mut grouped: BTreeMap<(String, String, String), BTreeMap<CriterionKind, Levels>> = BTreeMap::new();
        for i in 0..runs.height() {
            let Some(kind) = CriterionKind::from_key(&criterion[i]) else {
                return Err(unknown_criterion(&criterion[i]));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{run, runs};

    #[test]
    fn robustness_runs_need_repetition_and_seed() {
        let table = runs(vec![run("a", "delay", "delay", 0, 1, true), run("a", "nominal", "nominal", 0, 0, true)]);
        let levels = &RunOutcomes::from_runs(&table).unwrap().runs[&("test".into(), "acrobot".into(), "a".into())];
        assert_eq!(levels[&CriterionKind::Delay][0].runs, [RunOutcome { repetition: 1, seed: 17, success: true }]);
        for column in [run::REPETITION, run::SEED] {
            let e = RunOutcomes::from_runs(&table.drop(column).unwrap()).unwrap_err().to_string();
            assert!(e.starts_with(&format!("runs table: column `{column}` is missing (expected u")), "{e}");
        }
        // a table without robustness runs does not need them
        let nominal = runs(vec![run("a", "nominal", "nominal", 0, 0, true)]).drop(run::SEED).unwrap();
        assert!(RunOutcomes::from_runs(&nominal.drop(run::REPETITION).unwrap()).unwrap().runs.is_empty());
    }
}
