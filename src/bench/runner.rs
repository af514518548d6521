//! The parallel runner: rayon across runs, results in plan order, independent of thread count.

use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rayon::prelude::*;

use super::{variation, Criterion, CriterionKind, RunSpec, Scenario};
use crate::score::{MetricsTracker, RunRow};
use crate::sim::{simulate, step_count, Perturbation, SimConfig, System, Trace};
use crate::{seed, State};

/// Everything a sweep produces.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// The rows of `runs.parquet`, in plan order.
    pub rows: Vec<RunRow>,
    /// Wall time of each run (s), for `timings.parquet` only.
    pub wall_times_s: Vec<f64>,
    /// Traces of the nominal runs: (robot index, controller index, trace).
    pub traces: Vec<(usize, usize, Trace)>,
}

/// Run one planned run. The controller designs on the nominal model; only the simulated plant
/// or simulator carries the imperfection.
/// Returns the row, the wall time (s) and, if asked for, the trace.
pub fn run_one(s: &Scenario, spec: &RunSpec, keep_trace: bool) -> (RunRow, f64, Option<Trace>) {
    let start = Instant::now();
    let entry = &s.robots[spec.robot];
    let controller = &entry.controllers[spec.controller];
    let mut cfg = SimConfig { imperfections: Default::default(), ..s.sim.clone() };
    let mut params = entry.model;
    if let Some(ci) = spec.criterion_index {
        let criterion = &s.criteria[ci];
        cfg.imperfections = criterion.imperfections(spec.value, entry.robot.actuated_joint());
        match criterion {
            Criterion::Model { .. } => {
                params = variation::vary(&entry.model, &spec.parameter, spec.value)
                    .expect("parameter names are validated when the scenario is loaded");
            }
            Criterion::Perturbation { pulses, .. } => {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed::stream(spec.seed, "perturbation"));
                cfg.imperfections.perturbation = Some(Perturbation::random_gauss(
                    &mut rng,
                    cfg.t_final,
                    cfg.dt,
                    pulses.per_joint,
                    pulses.min_t_dist,
                    pulses.sigma,
                    pulses.amplitude,
                ));
            }
            _ => {}
        }
    }
    let system = System::for_robot(params, entry.robot);
    let mut instance = controller.spec.build(seed::stream(spec.seed, "controller"));
    let goal = State::from(s.success.goal);
    let tracker = s.success.tracker();
    let metrics = MetricsTracker::new(params.l1, params.l2, cfg.t_final, goal);
    let trace = keep_trace.then(|| Trace::with_capacity(step_count(cfg.t0, cfg.t_final, cfg.dt)));
    let mut obs = ((tracker, metrics), trace);
    let outcome = simulate(&system, &cfg, instance.as_mut(), spec.seed, &mut obs);
    let ((tracker, metrics), trace) = obs;
    let failure_reason = outcome.divergence.map(|d| d.describe());
    let row = RunRow {
        scenario: s.name.clone(),
        version: s.version.name().to_string(),
        robot: entry.robot.name().to_string(),
        controller: controller.name.clone(),
        criterion: spec.criterion.key().to_string(),
        parameter: spec.parameter.to_string(),
        value: spec.value,
        value_index: spec.value_index as u32,
        repetition: spec.repetition as u32,
        seed: spec.seed,
        success: failure_reason.is_none() && tracker.success(),
        metrics: metrics.metrics(),
        failure_reason,
    };
    (row, start.elapsed().as_secs_f64(), trace)
}

/// What [`run_plan_with`] tells as each run finishes (from any worker thread): the run's position
/// in the plan given, its row, wall time (s) and trace.
pub type RunDone<'a> = &'a (dyn Fn(usize, &RunRow, f64, Option<&Trace>) + Sync);

/// Run the plan on `threads` threads (0: all cores) with a progress bar on stderr (hidden when
/// stderr is not a terminal). Rows come out in plan order whatever the thread count.
pub fn run_plan(s: &Scenario, plan: &[RunSpec], threads: usize) -> Result<SweepResult, rayon::ThreadPoolBuildError> {
    run_plan_with(s, plan, threads, &|_, _, _, _| {})
}

/// [`run_plan`], calling `done` as each run finishes (the journal of resumable runs).
pub fn run_plan_with(
    s: &Scenario,
    plan: &[RunSpec],
    threads: usize,
    done: RunDone<'_>,
) -> Result<SweepResult, rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let bar = ProgressBar::new(plan.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {pos}/{len} runs, {per_sec}, ETA {eta}")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(s.name.clone());
    let results: Vec<(RunRow, f64, Option<Trace>)> = pool.install(|| {
        plan.par_iter()
            .enumerate()
            .map(|(i, spec)| {
                let out = run_one(s, spec, spec.criterion == CriterionKind::Nominal);
                done(i, &out.0, out.1, out.2.as_ref());
                bar.inc(1);
                out
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut sweep = SweepResult {
        rows: Vec::with_capacity(plan.len()),
        wall_times_s: Vec::with_capacity(plan.len()),
        traces: Vec::new(),
    };
    for ((row, wall, trace), spec) in results.into_iter().zip(plan) {
        if let Some(t) = trace {
            sweep.traces.push((spec.robot, spec.controller, t));
        }
        sweep.rows.push(row);
        sweep.wall_times_s.push(wall);
    }
    Ok(sweep)
}
