//! [`run_scenario`]: load a scenario, expand and filter its plan, check its cost, run it journaled
//! (resumable, cancellable), write the tables and — unless it is a shard — the scores and report.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use polars::prelude::DataFrame;

use super::tables::{output_dirs, sweep_tables, write_scores_and_report, write_tables, Tables, TablesError};
use crate::bench::cost::{Limits, PlanLimitError};
use crate::bench::fingerprint::{Fingerprint, FingerprintError};
use crate::bench::resume::{run_journaled, JournalHeader, JournalOptions, JournalStart, ResumeError, JOURNAL};
use crate::bench::shard::{Shard, ShardManifest, MANIFEST, RULE};
use crate::bench::{expand, filter, Only, Scenario, ScenarioError};
use crate::io::{write_atomic, AtomicWriteError};
use crate::report::leaderboard::SEED_SPREAD;
use crate::score::RunRow;

/// What to run and how (`dpbench run`'s options).
pub struct RunJob<'a> {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// One folder for results and report instead of `results/<scenario>/` and `report/<scenario>/`
    /// (with `shard`: the shard folder).
    pub out: Option<PathBuf>,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// `--only` filters; runs matching every key are kept (filters on one key are alternatives).
    pub only: Vec<Only>,
    /// `--shard K/N`: run only this shard of the filtered plan and write its folder and manifest,
    /// without scores or report.
    pub shard: Option<Shard>,
    /// `--resume`: continue the journal of an interrupted run of the same plan instead of discarding it.
    pub resume: bool,
    /// Journal finished runs (so an interrupted run can be resumed).
    pub journal: bool,
    /// Limits on the plan's runs, steps and kept-trace memory, checked before any run.
    pub limits: Limits,
    /// Run at most this many runs of the plan, after the limits were checked on all of it (a test
    /// hook, `crate::test_hooks::MAX_RUNS`).
    pub max_runs: Option<usize>,
    /// Load and check the plan, then stop before any run (a test hook, `crate::test_hooks::LOAD_ONLY`).
    pub load_only: bool,
    /// Called after each journaled record with the count journaled by this process (a test hook).
    pub after_record: Option<&'a (dyn Fn(usize) + Sync)>,
    /// Once set, no further run starts and the job ends with [`JobError::Run`] (cancelled); no
    /// table is written, the journal keeps the finished runs.
    pub cancel: Option<&'a AtomicBool>,
}

/// Why a job failed.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The scenario could not be loaded.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The plan is beyond one of [`RunJob::limits`].
    #[error(transparent)]
    Limits(#[from] PlanLimitError),
    /// The `--only` filters leave no run of the scenario file's plan.
    #[error("{}: no run matches the --only filters", .0.display())]
    NoMatch(PathBuf),
    /// The shard holds no run: K is larger than the filtered plan's length.
    #[error("--shard {shard}: the plan of {} has only {runs} runs, so this shard is empty (use N <= {runs})", .path.display())]
    EmptyShard {
        /// The shard asked for.
        shard: Shard,
        /// The scenario file.
        path: PathBuf,
        /// Runs of the filtered plan.
        runs: usize,
    },
    /// `resume` was asked for with journaling off.
    #[error("--resume needs the journal: drop --no-journal")]
    ResumeWithoutJournal,
    /// A file of the plan fingerprint (scenario, model, controller) could not be read.
    #[error(transparent)]
    Fingerprint(#[from] FingerprintError),
    /// The journaled sweep failed, could not resume, or was cancelled.
    #[error(transparent)]
    Run(#[from] ResumeError),
    /// The tables, scores or report could not be made or written.
    #[error(transparent)]
    Tables(#[from] TablesError),
    /// A shard's `shard.toml` could not be written.
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
    /// The finished run's journal, or an earlier `--seeds` run's seed-spread table, could not be removed.
    #[error("could not remove {}: {source}", .path.display())]
    Remove {
        /// The file.
        path: PathBuf,
        /// Why it could not be removed.
        source: std::io::Error,
    },
}

/// The tables a finished job produced (shards have no scores).
pub struct RunTables {
    /// The runs, traces and timings tables, as written.
    pub tables: Tables,
    /// The scores table, as written to `scores.parquet` (`None` for a shard).
    pub scores: Option<DataFrame>,
}

/// What a job did.
pub struct RunOutcome {
    /// The results folder (the tables, journal and logs; a shard's folder).
    pub results: PathBuf,
    /// The report folder (the same as `results` with `out` or a shard).
    pub report: PathBuf,
    /// `None` when nothing ran (`load_only`, or a resumed shard that was already complete).
    pub tables: Option<RunTables>,
    /// What the CLI prints on stderr, in order: the journal's fate, the summary, the failures.
    pub messages: Vec<String>,
}

/// Run `job` (`dpbench run` without `--seeds`).
pub fn run_scenario(job: &RunJob<'_>) -> Result<RunOutcome, JobError> {
    let start = std::time::Instant::now();
    let path = &job.scenario;
    let stem = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let (results, report) = match (job.shard, &job.out) {
        (Some(sh), None) => (sh.default_dir(&stem), sh.default_dir(&stem)),
        _ => output_dirs(&stem, &job.out),
    };
    let mut messages = crate::io::remove_stale_temps_in(&[&results, &report]);
    let scenario = Scenario::load_with_logs(path, Some(&results.join("logs")))?;
    job.limits.check_plan_len(&scenario)?;
    let plan = filter(expand(&scenario), &scenario, &job.only);
    if plan.is_empty() {
        return Err(JobError::NoMatch(path.clone()));
    }
    let shard = job.shard.unwrap_or(Shard::WHOLE);
    let mut indices = shard.indices(plan.len());
    if indices.is_empty() {
        return Err(JobError::EmptyShard { shard, path: path.clone(), runs: plan.len() });
    }
    // the limits see the whole plan (or shard); the test hook cuts it afterwards
    job.limits.check_runs(&scenario, &plan, &indices)?;
    if let Some(max) = job.max_runs {
        indices.truncate(max.max(1));
    }
    let nothing = |messages| RunOutcome { results: results.clone(), report: report.clone(), tables: None, messages };
    if job.load_only {
        messages.push(format!("{} loaded, {} of {} runs planned", path.display(), indices.len(), plan.len()));
        return Ok(nothing(messages));
    }
    let fingerprint = Fingerprint::of(&scenario, &plan, &job.only)?;
    let manifest = ShardManifest {
        k: shard.k,
        n: shard.n,
        rule: RULE.into(),
        plan_len: plan.len(),
        runs: indices.len(),
        scenario: path.to_string_lossy().to_string(),
        only: job.only.iter().map(|o| format!("{}={}", o.key, o.value)).collect(),
        fingerprint: fingerprint.clone(),
    };
    let journal = results.join(JOURNAL);
    if job.shard.is_some() && job.resume && !journal.exists() && shard_complete(&results, &manifest) {
        messages.push(format!("{}: shard {shard} is already complete in {}", scenario.name, results.display()));
        return Ok(nothing(messages));
    }
    if job.resume && !job.journal {
        return Err(JobError::ResumeWithoutJournal);
    }
    let header = JournalHeader { scenario: scenario.name.clone(), k: shard.k, n: shard.n, fingerprint };
    let opts = JournalOptions {
        path: job.journal.then(|| journal.clone()),
        resume: job.resume,
        after_record: job.after_record,
        cancel: job.cancel,
    };
    let had_journal = journal.exists();
    // shards on one host each see every CPU: shard K's pinned workers start at CPU (K−1)·T (docs/scale.md)
    crate::control::external::set_first_cpu((shard.k - 1) * job.threads);
    let run = run_journaled(&scenario, &plan, &indices, job.threads, &header, &opts)?;
    match run.start {
        JournalStart::Discarded => messages.push(format!(
            "warning: discarded the journal of an earlier, unfinished run in {} (pass --resume to continue one)",
            results.display()
        )),
        JournalStart::Resumed { torn } => messages.push(format!(
            "resume: {} runs recorded in the journal{}, running {}",
            run.recorded,
            if torn { " (a torn last record dropped)" } else { "" },
            run.ran
        )),
        JournalStart::None if job.resume && !had_journal => {
            messages.push(format!("resume: no journal in {}, running all {} runs", results.display(), run.ran))
        }
        JournalStart::None => {}
    }
    let sweep = run.sweep;
    let mut tables = sweep_tables(&scenario, &sweep)?;
    write_tables(&mut tables, &results)?;
    let scores = if job.shard.is_some() {
        write_atomic(&results.join(MANIFEST), manifest.to_toml().as_bytes())?;
        None
    } else {
        // a seed spread of an earlier `--seeds` run would describe other results
        remove_if_file(&report.join(SEED_SPREAD))?;
        Some(write_scores_and_report(&scenario, &tables, &results, &report)?)
    };
    remove_if_file(&journal)?;
    let failed = sweep.rows.iter().filter(|r| r.failure_reason.is_some()).count();
    let secs = start.elapsed().as_secs_f64();
    messages.push(if job.shard.is_some() {
        format!(
            "{}: shard {shard}: {} of {} runs in {secs:.2} s ({failed} failed); shard folder {}",
            scenario.name,
            indices.len(),
            plan.len(),
            results.display()
        )
    } else {
        format!(
            "{}: {} runs in {secs:.2} s ({failed} failed); results in {}, report in {}",
            scenario.name,
            plan.len(),
            results.display(),
            report.display()
        )
    });
    messages.extend(failure_summary(&sweep.rows, &results.join("logs")).into_iter().map(|l| format!("  {l}")));
    Ok(RunOutcome { results, report, tables: Some(RunTables { tables, scores }), messages })
}

/// A shard folder holds the finished tables of this very shard.
fn shard_complete(results: &Path, manifest: &ShardManifest) -> bool {
    ShardManifest::read(results).is_ok_and(|done| {
        done == *manifest
            && ["runs.parquet", "traces.parquet", "timings.parquet"].iter().all(|f| results.join(f).is_file())
    })
}

fn remove_if_file(path: &Path) -> Result<(), JobError> {
    if path.is_file() {
        std::fs::remove_file(path).map_err(|source| JobError::Remove { path: path.to_path_buf(), source })?;
    }
    Ok(())
}

/// One line per robot, controller and reason of the failed runs, most frequent first, with the
/// time of failure left out (`controller failed: …`, `diverged: …`); a submitted controller's line
/// points to its stderr log.
pub fn failure_summary(rows: &[RunRow], logs: &Path) -> Vec<String> {
    let mut counts: std::collections::BTreeMap<(&str, &str, String), usize> = Default::default();
    for r in rows {
        if let Some(reason) = &r.failure_reason {
            let without_time =
                match reason.split_once(" at t = ").and_then(|(what, rest)| Some((what, rest.split_once(": ")?.1))) {
                    Some((what, why)) => format!("{what}: {why}"),
                    None => reason.clone(),
                };
            *counts.entry((r.robot.as_str(), r.controller.as_str(), without_time)).or_default() += 1;
        }
    }
    let mut lines: Vec<(usize, String)> = counts
        .into_iter()
        .map(|((robot, controller, why), n)| {
            let log = logs.join(format!("{controller}.{robot}.stderr.log"));
            let see = if log.is_file() { format!(" (stderr: {})", log.display()) } else { String::new() };
            (n, format!("{controller} on the {robot}: {n} × {why}{see}"))
        })
        .collect();
    lines.sort_by_key(|(n, _)| std::cmp::Reverse(*n));
    lines.into_iter().map(|(_, line)| line).collect()
}
