//! The parallel runner: rayon across runs, results in plan order, independent of thread count.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;

use super::{batch, variation, Criterion, RunSpec, Scenario};
use crate::score::{realai_v3, MetricsTracker, RunRow, ScoreVersion, UptimeTracker};
use crate::sim::success::GoalTracker;
use crate::sim::{simulate, step_count, Perturbation, SimConfig, SimOutcome, System, Trace};
use crate::{seed, State};

/// Everything a sweep produces.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// The rows of `runs.parquet`, in plan order.
    pub rows: Vec<RunRow>,
    /// Wall time of each run (s), for `timings.parquet` only.
    pub wall_times_s: Vec<f64>,
    /// Traces of the nominal runs (v3: of the first reset schedule): (robot index, controller
    /// index, trace).
    pub traces: Vec<(usize, usize, Trace)>,
}

/// Run one planned run. The controller designs on the nominal model; only the simulated plant
/// or simulator carries the imperfection.
/// Returns the row, the wall time (s) and, if asked for, the trace.
pub fn run_one(s: &Scenario, spec: &RunSpec, keep_trace: bool) -> (RunRow, f64, Option<Trace>) {
    let start = Instant::now();
    let controller = &s.robots[spec.robot].controllers[spec.controller];
    let (cfg, system) = run_setup(s, spec);
    let mut instance = controller.spec.build(seed::stream(spec.seed, "controller"));
    let mut obs = run_observer(s, spec, &system, &cfg, keep_trace);
    let outcome = simulate(&system, &cfg, instance.as_mut(), spec.seed, &mut obs);
    let (row, trace) = run_row(s, spec, outcome, obs);
    (row, start.elapsed().as_secs_f64(), trace)
}

/// The observers of one run: success test, metrics, uptime (runs with resets), and the trace if asked for.
pub(super) type RunObserver = (((GoalTracker, MetricsTracker), Option<UptimeTracker>), Option<Trace>);

/// A planned run's simulator settings and simulated system (the imperfection of its criterion applied).
pub(super) fn run_setup(s: &Scenario, spec: &RunSpec) -> (SimConfig, System) {
    let entry = &s.robots[spec.robot];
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
    // resets (every run of a scenario with [resets]): the reset controller compensates the nominal gravity
    cfg.imperfections.resets =
        s.resets.as_ref().map(|r| r.for_run(spec.seed, entry.model, entry.reset_source.as_ref()));
    (cfg, System::with_rule(params, entry.robot, s.passive_joint))
}

/// A run's observers, fresh.
pub(super) fn run_observer(
    s: &Scenario,
    _spec: &RunSpec,
    system: &System,
    cfg: &SimConfig,
    keep_trace: bool,
) -> RunObserver {
    let params = &system.plant.params;
    let goal = State::from(s.success.goal);
    let tracker = s.success.tracker();
    let metrics = MetricsTracker::new(params.l1, params.l2, cfg.t_final, goal);
    let steps = step_count(cfg.t0, cfg.t_final, cfg.dt);
    let with_resets = cfg.imperfections.resets.is_some();
    let trace = keep_trace.then(|| Trace::with_capacity(steps, with_resets));
    let uptime = with_resets.then(|| UptimeTracker::new(params.l1, params.l2, steps));
    (((tracker, metrics), uptime), trace)
}

/// A finished run's row of `runs.parquet`, and its trace if one was kept.
pub(super) fn run_row(s: &Scenario, spec: &RunSpec, outcome: SimOutcome, obs: RunObserver) -> (RunRow, Option<Trace>) {
    let entry = &s.robots[spec.robot];
    let controller = &entry.controllers[spec.controller];
    let (((tracker, metrics), uptime), trace) = obs;
    let passive_impulse_nms = outcome.passive_impulse_nms;
    let failure_reason = outcome.divergence.map(|d| d.describe());
    let uptime = uptime.map(|u| u.uptime());
    // v3: success = at least one counted swing-up; otherwise the scenario's test
    let passed = match (s.version, uptime) {
        (ScoreVersion::V3, Some(u)) => u.swingups >= 1,
        _ => tracker.success(),
    };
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
        success: failure_reason.is_none() && passed,
        metrics: metrics.metrics(),
        failure_reason,
        realai_v3: uptime.map(|u| realai_v3(u.uptime_s)),
        uptime,
        passive_impulse_nms,
        passive_joint: s.passive_joint.name().to_string(),
        hardware: None,
    };
    (row, trace)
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
    let never = AtomicBool::new(false);
    Ok(run_plan_until(s, plan, threads, done, &never)?.expect("never cancelled"))
}

/// [`run_plan_with`] that stops starting runs once `cancel` is set (from another thread, e.g. on
/// Ctrl-C): `None` when it was set before the last run started; the runs under way finish first.
pub fn run_plan_until(
    s: &Scenario,
    plan: &[RunSpec],
    threads: usize,
    done: RunDone<'_>,
    cancel: &AtomicBool,
) -> Result<Option<SweepResult>, rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let bar = ProgressBar::new(plan.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {pos}/{len} runs, {per_sec}, ETA {eta}")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(s.name.clone());
    let results: Option<Vec<(RunRow, f64, Option<Trace>)>> = pool.install(|| {
        // protocol-2 controllers' runs go in lockstep batches, every other run alone (`batch`)
        batch::run_tasks(
            s,
            plan,
            &|spec| run_one(s, spec, spec.keeps_trace()),
            &|finished| {
                for (i, (row, wall, trace)) in finished {
                    done(*i, row, *wall, trace.as_ref());
                }
                bar.inc(finished.len() as u64)
            },
            cancel,
        )
    });
    bar.finish_and_clear();
    let Some(results) = results else { return Ok(None) };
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
    Ok(Some(sweep))
}
