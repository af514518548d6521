//! Safety margins (`dpbench margins`, docs/scores.md "Safety margins"): per robot, controller and
//! varied quantity — each model parameter of the `model` criterion in each direction, the delay,
//! the torque response both ways, each noise σ — the largest deviation from nominal such that
//! every level up to it succeeds, searched out to the end of the scenario's own range for the
//! quantity ([`Search`]). The runs are ordinary [`RunSpec`]s through the runner ([`run_plan`]),
//! all unfinished searches' levels of a round in one parallel sweep.
//!
//! A level of a noise criterion succeeds by the majority rule over the criterion's repetitions,
//! seeded as the scenario seeds the criterion's first grid value (so every level sees the same
//! draws, scaled by σ); a level of the other criteria is one run.

mod search;

use std::sync::Arc;

pub use search::{run_searches, Evaluate, Found, Search, COARSE, LATTICE};

pub use crate::schema::Direction;

use super::{expand, filter, run_plan, run_seed, variation, Criterion, CriterionKind, Only, RunSpec, Scenario};

/// Coarse levels a search walks out per round (1 % steps): larger rounds mean fewer rounds but
/// more runs past the first failure.
pub const WALK_CHUNK: u32 = 20;

/// One varied quantity of a robot in one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    /// The criterion varied.
    pub criterion: CriterionKind,
    /// Index into `Scenario::criteria`.
    pub criterion_index: usize,
    /// The model parameter for `model`, else the criterion key.
    pub parameter: String,
    /// Below nominal (`Down`) or above it (`Up`).
    pub direction: Direction,
    /// The nominal value: the model's parameter, σ = 0, delay 0, torque response factor 1.
    pub nominal: f64,
    /// The end of the scenario's range for the quantity in this direction (its grid's extreme).
    pub end: f64,
    /// Runs per level: the criterion's repetitions for the noise criteria, else 1.
    pub repetitions: usize,
}

impl Quantity {
    /// The value at lattice level `j` (`0`: nominal, [`LATTICE`]: the range end).
    pub fn level(&self, j: u32) -> f64 {
        if j >= LATTICE {
            self.end
        } else {
            self.nominal + (self.end - self.nominal) * (j as f64 / LATTICE as f64)
        }
    }

    /// The absolute deviation from nominal at level `j`.
    pub fn deviation(&self, j: u32) -> f64 {
        (self.level(j) - self.nominal).abs()
    }
}

/// The quantities of robot `robot` of a scenario, in criterion order (model parameters as listed),
/// down before up. A direction is left out when the scenario's range does not extend past nominal
/// that way; the noise σ and the delay are searched upwards only (their nominal, 0, is their
/// least value). The perturbation criterion has no level to vary and no quantity.
pub fn quantities(s: &Scenario, robot: usize) -> Vec<Quantity> {
    let entry = &s.robots[robot];
    let mut out = Vec::new();
    let mut push = |kind: CriterionKind, ci: usize, parameter: &str, nominal: f64, values: Vec<f64>, reps: usize| {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let upward_only =
            matches!(kind, CriterionKind::MeasurementNoise | CriterionKind::UNoise | CriterionKind::Delay);
        for (direction, end) in [(Direction::Down, lo), (Direction::Up, hi)] {
            let beyond = match direction {
                Direction::Down => end < nominal && !upward_only,
                Direction::Up => end > nominal,
            };
            if beyond && end.is_finite() {
                out.push(Quantity {
                    criterion: kind,
                    criterion_index: ci,
                    parameter: parameter.to_string(),
                    direction,
                    nominal,
                    end,
                    repetitions: reps,
                });
            }
        }
    };
    for (ci, c) in s.criteria.iter().enumerate() {
        let kind = c.kind();
        match c {
            Criterion::Model { parameters } => {
                for (name, grid) in parameters {
                    let nominal = variation::nominal(&entry.model, name);
                    if let (Some(x0), Ok(values)) = (nominal, grid.values(nominal)) {
                        push(kind, ci, name, x0, values, 1);
                    }
                }
            }
            Criterion::MeasurementNoise { values, repetitions, .. } | Criterion::UNoise { values, repetitions } => {
                push(kind, ci, kind.key(), 0.0, values.values(None).unwrap_or_default(), *repetitions)
            }
            Criterion::UResponsiveness { values } => {
                push(kind, ci, kind.key(), 1.0, values.values(None).unwrap_or_default(), 1)
            }
            Criterion::Delay { values, .. } => {
                push(kind, ci, kind.key(), 0.0, values.values(None).unwrap_or_default(), 1)
            }
            Criterion::Perturbation { .. } => {}
        }
    }
    out
}

/// One margin: robot and controller indices, the quantity, and what the search found.
#[derive(Debug, Clone, PartialEq)]
pub struct Margin {
    /// Index into `Scenario::robots`.
    pub robot: usize,
    /// Index into that robot's controllers.
    pub controller: usize,
    /// What was varied, and in which direction.
    pub quantity: Quantity,
    /// Whether the nominal run succeeded (if not, every margin of the controller is 0).
    pub nominal_success: bool,
    /// The search's result, in lattice levels (see [`Quantity::level`]).
    pub found: Found,
    /// Runs of this search (levels × repetitions; the shared nominal run not counted).
    pub runs: usize,
    /// Their summed wall time (s).
    pub run_time_s: f64,
}

impl Margin {
    /// The margin as an absolute deviation from nominal.
    pub fn deviation(&self) -> f64 {
        self.quantity.deviation(self.found.margin)
    }

    /// Whether nothing failed out to the range end (the margin is "at least" the range).
    pub fn at_least(&self) -> bool {
        self.found.first_failure.is_none()
    }

    /// The absolute deviation of the failing level that bounds the margin.
    pub fn first_failure(&self) -> Option<f64> {
        self.found.first_failure.map(|j| self.quantity.deviation(j))
    }
}

/// Every margin of a scenario with its costs.
#[derive(Debug, Clone)]
pub struct Margins {
    /// Per robot, controller (scenario order) and quantity ([`quantities`] order).
    pub margins: Vec<Margin>,
    /// The nominal runs (one per robot and controller).
    pub nominal_runs: usize,
    /// Rounds of parallel runs the searches took.
    pub rounds: usize,
}

/// The runs of level `j` of quantity `q` for a robot and controller (its repetitions).
pub fn level_runs(
    s: &Scenario,
    robot: usize,
    controller: usize,
    q: &Quantity,
    j: u32,
) -> impl Iterator<Item = RunSpec> {
    let name = s.robots[robot].robot.name();
    let parameter: Arc<str> = q.parameter.as_str().into();
    let value = q.level(j);
    let (criterion, ci, reps) = (q.criterion, q.criterion_index, q.repetitions);
    let seeds: Vec<u64> = (0..reps).map(|rep| run_seed(s.seed, name, criterion.key(), &q.parameter, 0, rep)).collect();
    // the seeds the scenario gives the criterion's first grid value
    seeds.into_iter().enumerate().map(move |(rep, seed)| RunSpec {
        robot,
        controller,
        criterion,
        criterion_index: Some(ci),
        parameter: parameter.clone(),
        value,
        value_index: j as usize,
        repetition: rep,
        seed,
    })
}

/// Levels one search evaluates at most: every coarse level of the walk, then the bisection of one
/// coarse step down to one lattice step.
pub const MAX_LEVELS_PER_SEARCH: usize = (LATTICE / COARSE + (u32::BITS - (COARSE - 1).leading_zeros())) as usize;

/// The `only` filters of [`margins`]: robot and controller pairs, and the criteria keys.
fn split_only(only: &[Only]) -> (Vec<Only>, Vec<&str>) {
    let pairs = only.iter().filter(|o| o.key != "criterion").cloned().collect();
    let criteria = only.iter().filter(|o| o.key == "criterion").map(|o| o.value.as_str()).collect();
    (pairs, criteria)
}

/// The most runs [`margins`] can take on `s` under `only`, before any is run: the nominal runs and, per
/// search, [`MAX_LEVELS_PER_SEARCH`] levels × the quantity's repetitions.
pub fn max_runs(s: &Scenario, only: &[Only]) -> usize {
    let (pairs, criteria) = split_only(only);
    let nominal: Vec<RunSpec> =
        filter(expand(s), s, &pairs).into_iter().filter(|r| r.criterion == CriterionKind::Nominal).collect();
    let searched = |robot: usize| -> usize {
        quantities(s, robot)
            .iter()
            .filter(|q| criteria.is_empty() || criteria.contains(&q.criterion.key()))
            .map(|q| q.repetitions.saturating_mul(MAX_LEVELS_PER_SEARCH))
            .fold(0, usize::saturating_add)
    };
    nominal.iter().map(|spec| searched(spec.robot)).fold(nominal.len(), usize::saturating_add)
}

/// The margins of every robot and controller that `only` keeps (`robot=`, `controller=`;
/// `criterion=` selects the quantities' criteria), on `threads` threads (0: all cores).
pub fn margins(s: &Scenario, only: &[Only], threads: usize) -> Result<Margins, rayon::ThreadPoolBuildError> {
    let (pairs, criteria) = split_only(only);
    let nominal: Vec<RunSpec> =
        filter(expand(s), s, &pairs).into_iter().filter(|r| r.criterion == CriterionKind::Nominal).collect();
    let nominal_rows = run_plan(s, &nominal, threads)?.rows;
    let mut jobs: Vec<(usize, usize, Quantity, bool)> = Vec::new();
    for (spec, row) in nominal.iter().zip(&nominal_rows) {
        for q in quantities(s, spec.robot) {
            if criteria.is_empty() || criteria.contains(&q.criterion.key()) {
                jobs.push((spec.robot, spec.controller, q, row.success));
            }
        }
    }
    let searches = jobs.iter().map(|j| Search::new(j.3)).collect();
    let mut costs = vec![(0usize, 0f64); jobs.len()];
    let mut rounds = 0;
    let mut evaluate = Evaluator { s, jobs: &jobs, threads, costs: &mut costs, rounds: &mut rounds };
    let found = run_searches(searches, WALK_CHUNK, &mut evaluate)?;
    let margins = jobs
        .into_iter()
        .zip(found)
        .zip(costs)
        .map(|((j, found), (runs, run_time_s))| Margin {
            robot: j.0,
            controller: j.1,
            quantity: j.2,
            nominal_success: j.3,
            found,
            runs,
            run_time_s,
        })
        .collect();
    Ok(Margins { margins, nominal_runs: nominal.len(), rounds })
}

/// Runs a round of levels through the runner and applies the majority rule per level.
struct Evaluator<'a> {
    s: &'a Scenario,
    jobs: &'a [(usize, usize, Quantity, bool)],
    threads: usize,
    costs: &'a mut [(usize, f64)],
    rounds: &'a mut usize,
}

impl Evaluate for &mut Evaluator<'_> {
    type Error = rayon::ThreadPoolBuildError;
    fn evaluate(&mut self, asks: &[(usize, u32)]) -> Result<Vec<bool>, Self::Error> {
        let specs: Vec<RunSpec> = asks
            .iter()
            .flat_map(|&(i, level)| {
                let (robot, controller, q, _) = &self.jobs[i];
                level_runs(self.s, *robot, *controller, q, level)
            })
            .collect();
        let sweep = run_plan(self.s, &specs, self.threads)?;
        *self.rounds += 1;
        let mut at = 0;
        let mut out = Vec::with_capacity(asks.len());
        for &(i, _) in asks {
            let reps = self.jobs[i].2.repetitions;
            let wins = sweep.rows[at..at + reps].iter().filter(|r| r.success).count();
            self.costs[i].0 += reps;
            self.costs[i].1 += sweep.wall_times_s[at..at + reps].iter().sum::<f64>();
            // the majority rule: strictly more than half of the repetitions
            out.push(2 * wins > reps);
            at += reps;
        }
        Ok(out)
    }
}
