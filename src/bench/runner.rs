//! The parallel runner: rayon across runs, results in plan order, independent of thread count.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use super::one_run::{run_observer, run_row, run_setup};
use super::{batch, RunSpec, Scenario};
use crate::score::RunRow;
use crate::seed;
use crate::sim::{simulate, Trace};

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
