//! Lockstep batches in a sweep: the runs of a protocol-2 controller (a [`Lockstep`] spec) for one robot
//! are grouped, in plan order, into batches of up to its `batch` runs, and each batch is simulated on one
//! worker by driving one [`Episode`] per run, step by step, asking the controller once per step for every
//! run that needs a torque. Every other run is a task of its own. Each run's episode, seeds and
//! observers are those it would have alone (`one_run::run_setup`, `run_observer`, `run_row`), so it
//! gets the same row.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::one_run::{run_observer, run_row, run_setup};
use super::{RunSpec, Scenario};
use crate::control::{Ask, Lockstep};
use crate::score::RunRow;
use crate::sim::{Episode, Trace};
use crate::{seed, Torque};

/// What a sweep produces per run: its row, wall time (s) and trace (nominal runs).
pub(super) type RunResult = (RunRow, f64, Option<Trace>);

/// Runs one run alone.
pub(super) type RunAlone<'a> = &'a (dyn Fn(&RunSpec) -> RunResult + Sync);
/// Told the (plan index, result) of a finished task's runs.
pub(super) type TaskDone<'a> = &'a (dyn Fn(&[(usize, RunResult)]) + Sync);

/// A unit of parallel work: one run, or a lockstep batch (plan indices).
enum Task<'a> {
    One(usize),
    Batch(&'a dyn Lockstep, Vec<usize>),
}

/// The tasks of `plan`, in plan order of their first run.
fn tasks<'a>(s: &'a Scenario, plan: &[RunSpec]) -> Vec<Task<'a>> {
    let mut tasks = Vec::new();
    // open batch per (robot, controller): its task index
    let mut open: std::collections::HashMap<(usize, usize), usize> = Default::default();
    for (i, spec) in plan.iter().enumerate() {
        let loaded = &s.robots[spec.robot].controllers[spec.controller];
        let Some(lockstep) = loaded.spec.lockstep() else {
            tasks.push(Task::One(i));
            continue;
        };
        let key = (spec.robot, spec.controller);
        if let Some(&t) = open.get(&key) {
            if let Task::Batch(_, runs) = &mut tasks[t] {
                runs.push(i);
                if runs.len() >= lockstep.batch() {
                    open.remove(&key);
                }
                continue;
            }
        }
        if lockstep.batch() > 1 {
            open.insert(key, tasks.len());
        }
        tasks.push(Task::Batch(lockstep, vec![i]));
    }
    tasks
}

/// Run every run of `plan` on the current rayon pool: `one` runs a run alone; `done` is told the
/// (plan index, result) of each task's runs as the task finishes. The results come in plan order;
/// `None` when `cancel` was set before every task had started (the tasks not started are skipped).
pub(super) fn run_tasks(
    s: &Scenario,
    plan: &[RunSpec],
    one: RunAlone<'_>,
    done: TaskDone<'_>,
    cancel: &AtomicBool,
) -> Option<Vec<RunResult>> {
    let tasks = tasks(s, plan);
    let finished: Vec<Vec<(usize, RunResult)>> = tasks
        .par_iter()
        .map(|task| {
            if cancel.load(Ordering::Relaxed) {
                return Vec::new();
            }
            let out = match task {
                Task::One(i) => vec![(*i, one(&plan[*i]))],
                Task::Batch(lockstep, runs) => {
                    let specs: Vec<&RunSpec> = runs.iter().map(|&i| &plan[i]).collect();
                    runs.iter().copied().zip(run_batch(s, &specs, *lockstep)).collect()
                }
            };
            done(&out);
            out
        })
        .collect();
    let mut results: Vec<Option<RunResult>> = (0..plan.len()).map(|_| None).collect();
    for (i, r) in finished.into_iter().flatten() {
        results[i] = Some(r);
    }
    results.into_iter().collect()
}

/// Simulate `specs` in lockstep with one batch of `lockstep`; each run's wall time is an equal share
/// of the batch's.
pub(super) fn run_batch(s: &Scenario, specs: &[&RunSpec], lockstep: &dyn Lockstep) -> Vec<RunResult> {
    let start = Instant::now();
    let n = specs.len();
    let setups: Vec<_> = specs.iter().map(|spec| run_setup(s, spec)).collect();
    let mut obs: Vec<_> = specs
        .iter()
        .zip(&setups)
        .map(|(spec, (cfg, system))| run_observer(s, spec, system, cfg, spec.keeps_trace()))
        .collect();
    let mut episodes: Vec<Episode> =
        specs.iter().zip(&setups).map(|(spec, (cfg, system))| Episode::new(system, cfg, spec.seed)).collect();
    let runs: Vec<_> =
        specs.iter().zip(&setups).map(|(spec, (cfg, _))| (seed::stream(spec.seed, "controller"), cfg.x0)).collect();
    let mut batch = lockstep.start(&runs);
    let mut failures: Vec<Option<String>> = vec![None; n];
    let mut torque = vec![Torque::zeros(); n];
    let mut active: Vec<usize> = (0..n).filter(|&i| !episodes[i].is_done()).collect();
    let (mut asked, mut answers) = (Vec::with_capacity(n), Vec::with_capacity(n));
    while let Some(&first) = active.first() {
        let t = episodes[first].t();
        asked.clear();
        for &i in &active {
            let ep = &mut episodes[i];
            debug_assert_eq!(ep.t().to_bits(), t.to_bits(), "the runs of a batch step together");
            let x = ep.measure();
            match ep.reset_torque(&x) {
                Some(u) => torque[i] = u,
                None => asked.push(Ask { run: i, x, after_reset: ep.take_after_reset() }),
            }
        }
        if !asked.is_empty() {
            batch.control(t, &asked, &mut answers);
            for (a, answer) in asked.iter().zip(answers.drain(..)) {
                torque[a.run] = answer.unwrap_or_else(|why| {
                    failures[a.run] = Some(why);
                    Torque::new(f64::NAN, f64::NAN)
                });
            }
        }
        for &i in &active {
            episodes[i].apply(torque[i], &mut obs[i], || failures[i].clone());
        }
        active.retain(|&i| !episodes[i].is_done());
    }
    drop(batch);
    let share = start.elapsed().as_secs_f64() / n as f64;
    episodes
        .into_iter()
        .zip(obs)
        .zip(specs)
        .map(|((ep, mut o), spec)| {
            let outcome = ep.finish(&mut o);
            let (row, trace) = run_row(s, spec, outcome, o);
            (row, share, trace)
        })
        .collect()
}
