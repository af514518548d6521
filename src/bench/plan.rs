//! Expansion of a scenario into runs (`docs/formats.md`, scenarios and criteria).

use std::sync::Arc;

use super::{variation, Criterion, CriterionKind, Scenario};
use crate::schema::ScoreVersion;
use crate::seed::{derive, hash_str};

/// One run of the plan. Indices point into the scenario's robots and their controllers.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Index into `Scenario::robots`.
    pub robot: usize,
    /// Index into that robot's `controllers`.
    pub controller: usize,
    /// The criterion the run belongs to (`nominal` and v3's `resets` included).
    pub criterion: CriterionKind,
    /// Index into `Scenario::criteria` (`None` for the nominal run and v3's `resets` runs).
    pub criterion_index: Option<usize>,
    /// Model parameter for `model`; otherwise the criterion key.
    pub parameter: Arc<str>,
    /// The varied value; NaN for `nominal`, `perturbation` and `resets`.
    pub value: f64,
    /// Index of `value` in its grid (0 for the runs without a grid; a lattice level for margin runs).
    pub value_index: usize,
    /// Repetition index; for `resets` the reset schedule's index.
    pub repetition: usize,
    /// The run seed ([`run_seed`]), from which every random stream of the run is derived.
    pub seed: u64,
}

impl RunSpec {
    /// Whether the run's trace is kept: the nominal run's, and v3's first schedule's (there is no
    /// nominal run in v3).
    pub fn keeps_trace(&self) -> bool {
        match self.criterion {
            CriterionKind::Nominal => true,
            CriterionKind::Resets => self.repetition == 0,
            _ => false,
        }
    }
}

/// The run seed: SplitMix64 chained over (scenario seed, robot, criterion, parameter, value index,
/// repetition) — deliberately not the controller, so every controller meets the same draws.
pub fn run_seed(
    scenario_seed: u64,
    robot: &str,
    criterion: &str,
    parameter: &str,
    value_index: usize,
    repetition: usize,
) -> u64 {
    derive(
        scenario_seed,
        &[hash_str(robot), hash_str(criterion), hash_str(parameter), value_index as u64, repetition as u64],
    )
}

/// A run of every controller of a robot: criterion, its index in the scenario, parameter, value,
/// value index, repetition.
type Case = (CriterionKind, Option<usize>, Arc<str>, f64, usize, usize);

/// All runs of a scenario, in the reference's order: per robot and controller the nominal run,
/// then model (parameters in the listed order) → measurement noise → torque noise →
/// responsiveness → delay → perturbation, each value × repetitions. A v3 scenario has instead one
/// `resets` run per reset schedule (`repetitions` of them), seeded like every other run.
pub fn expand(s: &Scenario) -> Vec<RunSpec> {
    let mut plan = Vec::new();
    for (ri, entry) in s.robots.iter().enumerate() {
        let robot = entry.robot.name();
        // the per-robot cases, shared by every controller of the robot
        let mut cases: Vec<Case> = Vec::new();
        if s.version == ScoreVersion::V3 {
            // v3: one run per reset schedule, no nominal run and no criteria
            let key: Arc<str> = CriterionKind::Resets.key().into();
            cases.extend((0..s.repetitions).map(|rep| (CriterionKind::Resets, None, key.clone(), f64::NAN, 0, rep)));
        } else {
            cases.push((CriterionKind::Nominal, None, CriterionKind::Nominal.key().into(), f64::NAN, 0, 0));
        }
        for (ci, c) in s.criteria.iter().enumerate() {
            let kind = c.kind();
            let key: Arc<str> = kind.key().into();
            let mut grid = |values: Vec<f64>, parameter: Arc<str>, reps: usize| {
                for (vi, v) in values.into_iter().enumerate() {
                    for rep in 0..reps {
                        cases.push((kind, Some(ci), parameter.clone(), v, vi, rep));
                    }
                }
            };
            match c {
                Criterion::Model { parameters } => {
                    for (name, g) in parameters {
                        let values = g.values(variation::nominal(&entry.model, name)).unwrap_or_default();
                        grid(values, name.as_str().into(), 1);
                    }
                }
                Criterion::MeasurementNoise { values, repetitions, .. } | Criterion::UNoise { values, repetitions } => {
                    grid(values.values(None).unwrap_or_default(), key, *repetitions)
                }
                Criterion::UResponsiveness { values } | Criterion::Delay { values, .. } => {
                    grid(values.values(None).unwrap_or_default(), key, 1)
                }
                Criterion::Perturbation { repetitions, .. } => {
                    for rep in 0..*repetitions {
                        cases.push((kind, Some(ci), key.clone(), f64::NAN, 0, rep));
                    }
                }
            }
        }
        for ki in 0..entry.controllers.len() {
            for (kind, ci, parameter, value, vi, rep) in &cases {
                plan.push(RunSpec {
                    robot: ri,
                    controller: ki,
                    criterion: *kind,
                    criterion_index: *ci,
                    parameter: parameter.clone(),
                    value: *value,
                    value_index: *vi,
                    repetition: *rep,
                    seed: run_seed(s.seed, robot, kind.key(), parameter, *vi, *rep),
                });
            }
        }
    }
    plan
}

/// A `--only key=value` filter: `robot`, `controller` or `criterion`.
#[derive(Debug, Clone, PartialEq)]
pub struct Only {
    /// `robot`, `controller` or `criterion`.
    pub key: String,
    /// The robot name, controller name or criterion key kept.
    pub value: String,
}

impl std::str::FromStr for Only {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (key, value) = s.split_once('=').ok_or_else(|| format!("`{s}`: expected key=value"))?;
        if !["robot", "controller", "criterion"].contains(&key) {
            return Err(format!("`{key}`: expected robot, controller or criterion"));
        }
        Ok(Only { key: key.into(), value: value.into() })
    }
}

/// Keep the runs matching every filter (filters on the same key are alternatives).
pub fn filter(plan: Vec<RunSpec>, s: &Scenario, only: &[Only]) -> Vec<RunSpec> {
    let matches = |r: &RunSpec, key: &str| {
        let values: Vec<&str> = only.iter().filter(|o| o.key == key).map(|o| o.value.as_str()).collect();
        values.is_empty()
            || values.contains(&match key {
                "robot" => s.robots[r.robot].robot.name(),
                "controller" => s.robots[r.robot].controllers[r.controller].name.as_str(),
                _ => r.criterion.key(),
            })
    };
    plan.into_iter().filter(|r| matches(r, "robot") && matches(r, "controller") && matches(r, "criterion")).collect()
}
