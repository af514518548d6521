//! Resumable sweeps (docs/scale.md): [`run_journaled`] runs a slice of the plan around
//! [`crate::bench::run_plan_with`], appending each finished run to a journal (`crate::io`) in the output
//! folder; with `resume` it first reads the journal of an interrupted run of the same fingerprint and shard, keeps
//! its records and runs only the rest. Rows come out in plan order, equal to an uninterrupted run's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

use super::fingerprint::Fingerprint;
use super::record::{encode_record, RecordError, RunRecord};
use super::runner::{run_plan_until, RunDone, SweepResult};
use super::shard::Shard;
use super::{RunSpec, Scenario};
use crate::io::{read_journal, JournalError, JournalWriter};

/// The journal's file name in the output folder.
pub const JOURNAL: &str = "run.journal";

/// The journal's first record: which sweep it belongs to.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JournalHeader {
    /// The scenario's name (its file stem).
    pub scenario: String,
    /// The shard's K (1 for an unsharded run).
    pub k: usize,
    /// The shard's N (1 for an unsharded run).
    pub n: usize,
    /// The plan fingerprint; a resume needs every component equal.
    pub fingerprint: Fingerprint,
}

/// How to journal.
pub struct JournalOptions<'a> {
    /// The journal file; `None` runs without one (not resumable).
    pub path: Option<PathBuf>,
    /// Continue the journal found at `path`.
    pub resume: bool,
    /// Called after each journaled record with the number journaled by this process (test hook).
    pub after_record: Option<&'a (dyn Fn(usize) + Sync)>,
    /// Once set (from another thread), no further run starts and the sweep ends with
    /// [`ResumeError::Cancelled`]; the runs finished so far stay in the journal.
    pub cancel: Option<&'a AtomicBool>,
}

/// What became of a journal found before the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JournalStart {
    /// No journal there (or journaling off).
    None,
    /// A leftover journal, discarded because `resume` was not asked for.
    Discarded,
    /// Resumed; `torn` when a torn last record was dropped.
    Resumed {
        /// Whether the journal's last record was cut short (a crash mid-write) and dropped.
        torn: bool,
    },
}

/// A journaled sweep's result.
#[derive(Debug)]
pub struct JournaledSweep {
    /// The slice's rows, wall times and traces, in plan order.
    pub sweep: SweepResult,
    /// Runs taken from the journal.
    pub recorded: usize,
    /// Runs this process ran.
    pub ran: usize,
    /// What became of a journal found at the start.
    pub start: JournalStart,
}

/// Why a journaled sweep could not run or resume.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    /// The journal could not be read, created, appended to or synced.
    #[error(transparent)]
    Journal(#[from] JournalError),
    /// A journaled record does not decode (a journal of another dpbench build).
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The journal is of another sweep: another scenario, shard or plan fingerprint, or a record of a
    /// plan index outside this shard.
    #[error("cannot resume from {}: {problem}", path.display())]
    Mismatch {
        /// The journal file.
        path: PathBuf,
        /// What differs.
        problem: String,
    },
    /// The worker thread pool could not be built.
    #[error(transparent)]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// [`JournalOptions::cancel`] was set before every run had started.
    #[error("interrupted after {finished} of {runs} runs (the finished runs are in the journal: rerun with --resume)")]
    Cancelled {
        /// Runs finished (journaled ones included) when the sweep stopped.
        finished: usize,
        /// Runs of the slice.
        runs: usize,
    },
}

/// Run the runs of `plan` (the whole filtered plan) at `indices` (the shard's slice, ascending), journaled
/// as `opts` says.
pub fn run_journaled(
    s: &Scenario,
    plan: &[RunSpec],
    indices: &[usize],
    threads: usize,
    header: &JournalHeader,
    opts: &JournalOptions<'_>,
) -> Result<JournaledSweep, ResumeError> {
    let mut recorded: BTreeMap<usize, RunRecord> = BTreeMap::new();
    let mut start = JournalStart::None;
    let mut writer = None;
    if let Some(path) = &opts.path {
        if path.exists() && opts.resume {
            let contents = read_journal(path)?;
            check_header(path, &contents.header, header)?;
            let wanted: std::collections::BTreeSet<usize> = indices.iter().copied().collect();
            for (n, payload) in contents.records.iter().enumerate() {
                let r = RunRecord::decode(payload, n + 1)?;
                let needs_trace = plan.get(r.index).is_some_and(RunSpec::keeps_trace);
                if !wanted.contains(&r.index) {
                    return Err(ResumeError::Mismatch {
                        path: path.clone(),
                        problem: format!("record {} is plan index {}, not one of this shard's", n + 1, r.index),
                    });
                }
                // a run that keeps its trace (nominal; v3: schedule 0) but has none is simply run again
                if needs_trace && r.trace.is_none() {
                    continue;
                }
                recorded.entry(r.index).or_insert(r);
            }
            start = JournalStart::Resumed { torn: contents.torn };
            writer = Some(JournalWriter::append_to(path, contents.valid_len)?);
        } else {
            if path.exists() {
                start = JournalStart::Discarded;
            }
            let text = toml::to_string(header).unwrap_or_default();
            writer = Some(JournalWriter::create(path, text.as_bytes())?);
        }
    }
    let todo: Vec<usize> = indices.iter().copied().filter(|i| !recorded.contains_key(i)).collect();
    let specs: Vec<RunSpec> = todo.iter().map(|&i| plan[i].clone()).collect();
    let never = AtomicBool::new(false);
    let cancel = opts.cancel.unwrap_or(&never);
    let finished = AtomicUsize::new(recorded.len());
    let count = |_: usize, _: &crate::score::RunRow, _: f64, _: Option<&crate::sim::Trace>| {
        finished.fetch_add(1, Ordering::Relaxed);
    };
    let fresh = match writer {
        None => run_plan_until(s, &specs, threads, &count, cancel)?,
        Some(journal) => journaled_plan(s, &specs, threads, &todo, journal, opts.after_record, cancel, &count)?,
    };
    let Some(fresh) = fresh else {
        return Err(ResumeError::Cancelled { finished: finished.load(Ordering::Relaxed), runs: indices.len() });
    };
    let ran = todo.len();
    let n_recorded = recorded.len();
    let mut fresh_rows = fresh.rows.into_iter().zip(fresh.wall_times_s);
    let mut fresh_traces = fresh.traces.into_iter();
    let mut sweep = SweepResult {
        rows: Vec::with_capacity(indices.len()),
        wall_times_s: Vec::with_capacity(indices.len()),
        traces: Vec::new(),
    };
    for &i in indices {
        let spec = &plan[i];
        let (row, wall, trace) = match recorded.remove(&i) {
            Some(r) => (r.row, r.wall_time_s, r.trace),
            None => {
                let (row, wall) = fresh_rows.next().expect("one fresh row per run not recorded");
                let trace = spec.keeps_trace().then(|| fresh_traces.next().map(|(_, _, t)| t)).flatten();
                (row, wall, trace)
            }
        };
        if spec.keeps_trace() {
            if let Some(t) = trace {
                sweep.traces.push((spec.robot, spec.controller, t));
            }
        }
        sweep.rows.push(row);
        sweep.wall_times_s.push(wall);
    }
    Ok(JournaledSweep { sweep, recorded: n_recorded, ran, start })
}

fn check_header(path: &Path, bytes: &[u8], want: &JournalHeader) -> Result<(), ResumeError> {
    let mismatch = |problem: String| ResumeError::Mismatch { path: path.to_path_buf(), problem };
    let text = std::str::from_utf8(bytes).map_err(|_| mismatch("unreadable header".into()))?;
    let found: JournalHeader =
        toml::from_str(text).map_err(|e| mismatch(format!("unreadable header: {}", e.message())))?;
    if found.scenario != want.scenario {
        return Err(mismatch(format!("the journal is of scenario {}, not {}", found.scenario, want.scenario)));
    }
    if (found.k, found.n) != (want.k, want.n) {
        return Err(mismatch(format!(
            "the journal is of shard {}, not {}",
            Shard { k: found.k, n: found.n },
            Shard { k: want.k, n: want.n }
        )));
    }
    let changed = found.fingerprint.differences(&want.fingerprint);
    if !changed.is_empty() {
        return Err(mismatch(format!("the plan fingerprint changed: {}", changed.join("; "))));
    }
    Ok(())
}

/// Records waiting for the journal's writer thread at most (workers wait beyond that).
const RECORD_QUEUE: usize = 256;

/// Run `specs` (plan indices `todo`) with each finished run appended to `journal`. Workers only encode
/// and queue their records; one writer thread appends and syncs them, so a slow sync (a busy disk)
/// never stalls the simulation. A failed write stops journaling and is returned after the sweep.
#[allow(clippy::too_many_arguments)] // one private call site; each argument is a different part of the job
fn journaled_plan(
    s: &Scenario,
    specs: &[RunSpec],
    threads: usize,
    todo: &[usize],
    mut journal: JournalWriter,
    after_record: Option<&(dyn Fn(usize) + Sync)>,
    cancel: &AtomicBool,
    also: RunDone<'_>,
) -> Result<Option<SweepResult>, ResumeError> {
    let (send, receive) = mpsc::sync_channel::<Vec<u8>>(RECORD_QUEUE);
    std::thread::scope(|scope| {
        let writer = scope.spawn(move || -> Result<(), JournalError> {
            let mut count = 0usize;
            for payload in receive {
                journal.append(&payload)?;
                count += 1;
                if let Some(hook) = after_record {
                    journal.sync()?;
                    hook(count);
                }
            }
            journal.sync()
        });
        let done = |i: usize, row: &crate::score::RunRow, wall: f64, trace: Option<&crate::sim::Trace>| {
            // after a failed write the writer is gone and records are dropped; its error is returned below
            let _ = send.send(encode_record(todo[i], row, wall, trace));
            also(i, row, wall, trace);
        };
        let sweep = run_plan_until(s, specs, threads, &done, cancel);
        drop(send);
        let written = writer.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        let sweep = sweep?;
        written?;
        Ok(sweep)
    })
}
