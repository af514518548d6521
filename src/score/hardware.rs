//! The scores of logged real-robot experiments (`docs/hardware.md`), computed from the run table's
//! `hardware` rows like every other score: per experiment the RealAI of its metrics under the stage's
//! weights ([`super::RealAiWeights::score`], the simulation leaderboards' formula); per controller
//! the best experiment (the first with the highest score, as the reference's `np.argmax`), the mean
//! over all experiments (failures count 0), the swing-up count and the experiment count.

use std::collections::BTreeMap;

use polars::prelude::*;

use super::realai::Performance;
use super::runs_table::{bools, check_runs, floats, rows_where, strings, NominalRun};
use super::{ScoreError, Weights};
use crate::schema::{run, CriterionKind, PerformanceMetric, KEY_COLUMNS};

type Result<T> = std::result::Result<T, ScoreError>;

/// One experiment of a controller.
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareExperiment {
    /// Index in sorted folder order (the `repetition` column).
    pub repetition: u32,
    /// The folder name (`experiment` column; `experimentNN` from the index when null).
    pub experiment: String,
    /// Swing-up success and metrics of the log, from its own rows and time stamps.
    pub performance: Performance,
    /// A log that could not be read: why (it scores 0).
    pub failure_reason: Option<String>,
    /// RealAI under the stage's weights for the robot.
    pub realai: f64,
}

/// The experiments of one (scenario, robot, controller), sorted by `repetition`.
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareController {
    /// The hardware stage's name (`real_hardware_v2`).
    pub scenario: String,
    /// Score version of the stage's formula (`v1` or `v2`).
    pub version: String,
    /// `acrobot` or `pendubot`.
    pub robot: String,
    /// Controller name (`name.txt`'s text, or the controller's folder name).
    pub controller: String,
    /// Its experiments, sorted by `repetition`.
    pub experiments: Vec<HardwareExperiment>,
}

impl HardwareController {
    /// Index of the best experiment: the first with the highest RealAI.
    pub fn best(&self) -> usize {
        let mut best = 0;
        for (i, e) in self.experiments.iter().enumerate() {
            if e.realai > self.experiments[best].realai {
                best = i;
            }
        }
        best
    }

    /// The RealAI of every experiment, in order.
    pub fn scores(&self) -> Vec<f64> {
        self.experiments.iter().map(|e| e.realai).collect()
    }

    /// How many experiments swung up.
    pub fn successes(&self) -> usize {
        self.experiments.iter().filter(|e| e.performance.swingup_success && e.failure_reason.is_none()).count()
    }
}

/// The `hardware` rows of a run table grouped per (scenario, robot, controller), sorted by those,
/// each experiment scored with `weights.realai_for(robot)`.
pub fn hardware_controllers(runs: &DataFrame, weights: &Weights) -> Result<Vec<HardwareController>> {
    check_runs(runs)?;
    let rows = rows_where(runs, &[(run::CRITERION, CriterionKind::Hardware.key())])?;
    let [scenario, version, robot, controller] = KEY_COLUMNS.map(|c| strings(&rows, c));
    let (scenario, version, robot, controller) = (scenario?, version?, robot?, controller?);
    let success = bools(&rows, run::SWINGUP_SUCCESS)?;
    let metrics: Vec<Vec<f64>> =
        PerformanceMetric::ALL.iter().map(|m| floats(&rows, m.column())).collect::<Result<_>>()?;
    let repetition: Vec<u32> = match rows.column(run::REPETITION) {
        Ok(c) => c.u32()?.iter().map(|v| v.unwrap_or(0)).collect(),
        Err(_) => (0..rows.height() as u32).collect(),
    };
    let optional_str = |name: &str| -> Result<Vec<Option<String>>> {
        match rows.column(name) {
            Ok(c) => Ok(c.str()?.iter().map(|v| v.map(str::to_string)).collect()),
            Err(_) => Ok(vec![None; rows.height()]),
        }
    };
    let (experiment, reason) = (optional_str(run::EXPERIMENT)?, optional_str(run::FAILURE_REASON)?);
    let mut groups: BTreeMap<(String, String, String), HardwareController> = BTreeMap::new();
    for i in 0..rows.height() {
        let performance = Performance { swingup_success: success[i], values: std::array::from_fn(|m| metrics[m][i]) };
        let realai = if reason[i].is_some() { 0.0 } else { weights.realai_for(&robot[i]).score(&performance) };
        let key = (scenario[i].clone(), robot[i].clone(), controller[i].clone());
        let entry = groups.entry(key).or_insert_with(|| HardwareController {
            scenario: scenario[i].clone(),
            version: version[i].clone(),
            robot: robot[i].clone(),
            controller: controller[i].clone(),
            experiments: Vec::new(),
        });
        entry.experiments.push(HardwareExperiment {
            repetition: repetition[i],
            experiment: experiment[i].clone().unwrap_or_else(|| format!("experiment{:02}", repetition[i] + 1)),
            performance,
            failure_reason: reason[i].clone(),
            realai,
        });
    }
    let mut out: Vec<HardwareController> = groups.into_values().collect();
    for c in &mut out {
        c.experiments.sort_by_key(|e| e.repetition);
    }
    Ok(out)
}

/// The best experiment of every controller as the run its leaderboard row shows the metrics of.
pub fn hardware_best_runs(runs: &DataFrame, weights: &Weights) -> Result<Vec<NominalRun>> {
    Ok(hardware_controllers(runs, weights)?
        .into_iter()
        .filter(|c| !c.experiments.is_empty())
        .map(|c| {
            let best = &c.experiments[c.best()];
            NominalRun {
                scenario: c.scenario.clone(),
                version: c.version.clone(),
                robot: c.robot.clone(),
                controller: c.controller.clone(),
                performance: best.performance,
                failure_reason: best.failure_reason.clone(),
                experiment: Some(best.experiment.clone()),
            }
        })
        .collect())
}

/// The runs a leaderboard row shows the metrics of: the nominal runs, or under a hardware stage's
/// weights each controller's best experiment.
pub fn board_runs(runs: &DataFrame, weights: &Weights) -> Result<Vec<NominalRun>> {
    match weights.hardware {
        Some(_) => hardware_best_runs(runs, weights),
        None => super::nominal_runs(runs),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::HardwareStage;
    use crate::score::testing::{metrics, run, runs};
    use crate::score::{HardwareRun, RunRow};

    fn experiment(controller: &str, rep: u32, swingup: f64) -> RunRow {
        RunRow {
            scenario: "real_hardware_v2".into(),
            version: "v2".into(),
            criterion: "hardware".into(),
            parameter: "hardware".into(),
            repetition: rep,
            metrics: metrics(swingup),
            hardware: Some(HardwareRun {
                experiment: format!("experiment{:02}", rep + 1),
                source: format!("{controller}/experiment{:02}/trajectory.csv", rep + 1),
                realai: f64::NAN,
            }),
            ..run(controller, "nominal", "nominal", 0, rep, swingup.is_finite())
        }
    }

    #[test]
    fn the_best_is_the_first_maximum_and_failures_score_zero() {
        let w = Weights::hardware(HardwareStage::V2);
        let df = runs(vec![
            experiment("a", 2, 3.0),
            experiment("a", 0, f64::INFINITY),
            experiment("a", 1, 3.0),
            experiment("b", 0, 2.0),
        ]);
        let c = hardware_controllers(&df, &w).unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].experiments.iter().map(|e| e.repetition).collect::<Vec<_>>(), [0, 1, 2]);
        assert_eq!(c[0].experiments[0].realai, 0.0);
        assert!(c[0].experiments[1].realai > 0.0);
        assert_eq!(c[0].best(), 1, "a tie keeps the first");
        assert_eq!(c[0].successes(), 2);
        let best = hardware_best_runs(&df, &w).unwrap();
        assert_eq!(best[0].controller, "a");
        assert!(best[1].performance.swingup_success);
    }
}
