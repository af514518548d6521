//! `dpbench run`: a scenario's sweep (or one shard of it, `--shard K/N`), journaled so `--resume`
//! continues a killed run, then the Parquet tables, scores and report (a shard writes its tables and
//! `shard.toml` only; `dpbench merge` does the rest). `--seeds N` reruns the seed-dependent runs
//! under N scenario seeds and adds `seeds.parquet` and the seed spread (not journaled; not with
//! `--shard` or `--resume`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use polars::prelude::DataFrame;

use dpbench::bench::cost::Limits;
use dpbench::bench::fingerprint::Fingerprint;
use dpbench::bench::resume::{run_journaled, JournalHeader, JournalOptions, JournalStart, JOURNAL};
use dpbench::bench::seeds::{run_seeds as run_seeds_sweep, seed_list, seed_plan};
use dpbench::bench::shard::{Shard, ShardManifest, MANIFEST, RULE};
use dpbench::bench::{expand, filter, Only, Scenario, SweepResult};
use dpbench::io::write_atomic;
use dpbench::report::leaderboard::SEED_SPREAD;
use dpbench::report::{timings_dataframe, traces_dataframe, write_parquet};
use dpbench::score::{runs_dataframe, score_runs, seed_spread, seeds_dataframe, RunRow};

/// Test-only hook: exit (code 86) right after this many runs were journaled by this process.
const STOP_AFTER: &str = "DPBENCH_TEST_STOP_AFTER";
/// Test-only: run at most this many runs of the plan (the first ones of the shard), so the fuzzer's
/// valid cases take milliseconds (`docs/robustness-of-inputs.md`).
const TEST_MAX_RUNS: &str = "DPBENCH_TEST_MAX_RUNS";
/// Test-only: load the scenario and check its plan, then exit 0 without starting any run (the
/// fuzzer loads mutated external-controller files this way, never starting their programs).
const TEST_LOAD_ONLY: &str = "DPBENCH_TEST_LOAD_ONLY";

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML); one with a `[hardware]` table scores logs (`docs/hardware.md`).
    pub scenario: PathBuf,
    /// Write results and report into this folder instead of results/<scenario>/ and report/<scenario>/
    /// (with --shard: the shard folder, default results/<scenario>/shard-K-of-N).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Only runs with robot=…, controller=… or criterion=… (repeatable; the same key twice means either).
    #[arg(long, value_parser = clap::value_parser!(Only))]
    only: Vec<Only>,
    /// Run shard K of N (plan indices i with i mod N = K-1) into a shard folder; `dpbench merge` joins them.
    #[arg(long, value_parser = clap::value_parser!(Shard))]
    shard: Option<Shard>,
    /// Continue an interrupted run from the journal in its output folder (same scenario and files).
    #[arg(long)]
    resume: bool,
    /// Do not journal finished runs (the run cannot be resumed).
    #[arg(long)]
    no_journal: bool,
    /// Refuse a scenario whose plan has more runs than this (before --only and --shard).
    #[arg(long, default_value_t = Limits::default().max_runs)]
    max_runs: u64,
    /// Refuse a plan whose runs simulate more steps than this in all.
    #[arg(long, default_value_t = Limits::default().max_steps)]
    max_steps: u64,
    /// Refuse a plan whose kept traces (nominal runs, v3's first schedule) need more memory than this (MiB).
    #[arg(long, default_value_t = Limits::default().max_trace_mb)]
    max_trace_mb: u64,
    /// Rerun the runs a seed can change under N scenario seeds (the scenario's and N − 1 derived
    /// from it); writes seeds.parquet and the seed spread of every score into the report.
    #[arg(long, value_name = "N")]
    seeds: Option<String>,
}

impl Args {
    /// The first option given that a hardware scenario (logs, nothing simulated) does not take.
    pub fn simulation_only_option(&self) -> Option<&'static str> {
        [
            (self.shard.is_some(), "--shard"),
            (self.resume, "--resume"),
            (self.seeds.is_some(), "--seeds"),
            (!self.only.is_empty(), "--only"),
        ]
        .into_iter()
        .find_map(|(given, name)| given.then_some(name))
    }
}

/// `--seeds N`: an integer N ≥ 1.
fn parse_seeds(v: &str) -> anyhow::Result<usize> {
    match v.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => anyhow::bail!("--seeds `{v}`: expected an integer N >= 1 (the number of scenario seeds)"),
    }
}

/// Output folders: `results/<scenario>/` and `report/<scenario>/`, or both `--out`.
pub fn output_dirs(name: &str, out: &Option<PathBuf>) -> (PathBuf, PathBuf) {
    match out {
        Some(dir) => (dir.clone(), dir.clone()),
        None => (PathBuf::from("results").join(name), PathBuf::from("report").join(name)),
    }
}

/// The run tables of a sweep: runs, traces and timings.
pub struct Tables {
    pub runs: DataFrame,
    pub traces: DataFrame,
    pub timings: DataFrame,
}

fn sweep_tables(scenario: &Scenario, sweep: &SweepResult) -> anyhow::Result<Tables> {
    let runs = runs_dataframe(&sweep.rows)?;
    let named: Vec<_> = sweep
        .traces
        .iter()
        .map(|(ri, ci, trace)| {
            let entry = &scenario.robots[*ri];
            (entry.robot.name(), entry.controllers[*ci].name.as_str(), trace)
        })
        .collect();
    let traces = traces_dataframe(&named)?;
    let timings = timings_dataframe(&sweep.rows, &sweep.wall_times_s)?;
    Ok(Tables { runs, traces, timings })
}

/// Write `runs.parquet`, `traces.parquet` and `timings.parquet` into `results`.
pub fn write_tables(t: &mut Tables, results: &Path) -> anyhow::Result<()> {
    write_parquet(&mut t.runs, &results.join("runs.parquet"))?;
    write_parquet(&mut t.traces, &results.join("traces.parquet"))?;
    write_parquet(&mut t.timings, &results.join("timings.parquet"))?;
    Ok(())
}

/// Score the runs and write `scores.parquet` into `results` and the report into `report`.
pub fn write_scores_and_report(scenario: &Scenario, t: &Tables, results: &Path, report: &Path) -> anyhow::Result<()> {
    let mut scores = score_runs(&t.runs, &scenario.weights)?;
    write_parquet(&mut scores, &results.join("scores.parquet"))?;
    dpbench::report::write_report_with_site(
        report,
        &scores,
        &t.runs,
        Some(&t.traces),
        &scenario.weights,
        &super::report_outputs::controller_infos(scenario),
        &super::report_outputs::report_meta(Some(scenario)),
    )?;
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    if let Some(v) = &a.seeds {
        let n = parse_seeds(v)?;
        anyhow::ensure!(a.shard.is_none(), "--seeds cannot be combined with --shard (run the seed spread unsharded)");
        anyhow::ensure!(!a.resume, "--seeds cannot be combined with --resume (a seed-spread run is not journaled)");
        return run_seeds(a, n, start);
    }
    let stem = a.scenario.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let (results, report) = match (a.shard, &a.out) {
        (Some(sh), None) => (sh.default_dir(&stem), sh.default_dir(&stem)),
        _ => output_dirs(&stem, &a.out),
    };
    super::stale::clear_dirs(&[&results, &report]);
    let scenario = Scenario::load_with_logs(&a.scenario, Some(&results.join("logs")))?;
    let limits = Limits { max_runs: a.max_runs, max_steps: a.max_steps, max_trace_mb: a.max_trace_mb };
    limits.check_plan_len(&scenario)?;
    let plan = filter(expand(&scenario), &scenario, &a.only);
    anyhow::ensure!(!plan.is_empty(), "{}: no run matches the --only filters", a.scenario.display());
    let shard = a.shard.unwrap_or(Shard::WHOLE);
    let mut indices = shard.indices(plan.len());
    anyhow::ensure!(
        !indices.is_empty(),
        "--shard {shard}: the plan of {} has only {} runs, so this shard is empty (use N <= {})",
        a.scenario.display(),
        plan.len(),
        plan.len()
    );
    if let Some(max) = std::env::var(TEST_MAX_RUNS).ok().and_then(|v| v.parse::<usize>().ok()) {
        indices.truncate(max.max(1));
    }
    limits.check_runs(&scenario, &plan, &indices)?;
    if std::env::var_os(TEST_LOAD_ONLY).is_some() {
        eprintln!(
            "{TEST_LOAD_ONLY}: {} loaded, {} of {} runs planned",
            a.scenario.display(),
            indices.len(),
            plan.len()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let fingerprint = Fingerprint::of(&scenario, &plan, &a.only)?;
    let only: Vec<String> = a.only.iter().map(|o| format!("{}={}", o.key, o.value)).collect();
    let manifest = ShardManifest {
        k: shard.k,
        n: shard.n,
        rule: RULE.into(),
        plan_len: plan.len(),
        runs: indices.len(),
        scenario: a.scenario.to_string_lossy().to_string(),
        only,
        fingerprint: fingerprint.clone(),
    };
    let journal = results.join(JOURNAL);
    if a.shard.is_some() && a.resume && !journal.exists() {
        if let Ok(done) = ShardManifest::read(&results) {
            if done == manifest
                && ["runs.parquet", "traces.parquet", "timings.parquet"].iter().all(|f| results.join(f).is_file())
            {
                eprintln!("{}: shard {shard} is already complete in {}", scenario.name, results.display());
                return Ok(ExitCode::SUCCESS);
            }
        }
    }
    let header = JournalHeader { scenario: scenario.name.clone(), k: shard.k, n: shard.n, fingerprint };
    let stop_after: Option<usize> = std::env::var(STOP_AFTER).ok().and_then(|v| v.parse().ok());
    let hook = move |count: usize| {
        if Some(count) == stop_after {
            eprintln!("{STOP_AFTER}: stopping after {count} journaled runs");
            std::process::exit(86);
        }
    };
    let opts = JournalOptions {
        path: (!a.no_journal).then(|| journal.clone()),
        resume: a.resume,
        after_record: stop_after.is_some().then_some(&hook as &(dyn Fn(usize) + Sync)),
    };
    if a.resume && a.no_journal {
        anyhow::bail!("--resume needs the journal: drop --no-journal");
    }
    let had_journal = journal.exists();
    // shards on one host each see every CPU: shard K's pinned workers start at CPU (K−1)·T (docs/scale.md)
    dpbench::control::external::set_first_cpu((shard.k - 1) * a.threads);
    let run = run_journaled(&scenario, &plan, &indices, a.threads, &header, &opts)?;
    match run.start {
        JournalStart::Discarded => eprintln!(
            "warning: discarded the journal of an earlier, unfinished run in {} (pass --resume to continue one)",
            results.display()
        ),
        JournalStart::Resumed { torn } => eprintln!(
            "resume: {} runs recorded in the journal{}, running {}",
            run.recorded,
            if torn { " (a torn last record dropped)" } else { "" },
            run.ran
        ),
        JournalStart::None if a.resume && !had_journal => {
            eprintln!("resume: no journal in {}, running all {} runs", results.display(), run.ran)
        }
        JournalStart::None => {}
    }
    let sweep = run.sweep;
    let mut tables = sweep_tables(&scenario, &sweep)?;
    write_tables(&mut tables, &results)?;
    if a.shard.is_some() {
        write_atomic(&results.join(MANIFEST), manifest.to_toml().as_bytes())?;
    } else {
        // a seed spread of an earlier `--seeds` run would describe other results
        let stale = report.join(SEED_SPREAD);
        if stale.is_file() {
            std::fs::remove_file(&stale).map_err(|e| anyhow::anyhow!("could not remove {}: {e}", stale.display()))?;
        }
        write_scores_and_report(&scenario, &tables, &results, &report)?;
    }
    if journal.exists() {
        std::fs::remove_file(&journal).map_err(|e| anyhow::anyhow!("could not remove {}: {e}", journal.display()))?;
    }
    let failed = sweep.rows.iter().filter(|r| r.failure_reason.is_some()).count();
    if a.shard.is_some() {
        eprintln!(
            "{}: shard {shard}: {} of {} runs in {:.2} s ({} failed); shard folder {}",
            scenario.name,
            indices.len(),
            plan.len(),
            start.elapsed().as_secs_f64(),
            failed,
            results.display()
        );
    } else {
        eprintln!(
            "{}: {} runs in {:.2} s ({} failed); results in {}, report in {}",
            scenario.name,
            plan.len(),
            start.elapsed().as_secs_f64(),
            failed,
            results.display(),
            report.display()
        );
    }
    for line in failure_summary(&sweep.rows, &results.join("logs")) {
        eprintln!("  {line}");
    }
    Ok(ExitCode::SUCCESS)
}

/// `dpbench run --seeds N`: the whole plan under the scenario seed (the ordinary outputs) and its
/// seed-dependent runs under the other seeds, in one parallel sweep; then `seeds.parquet`,
/// `seed_spread.parquet` (report folder) and the report, which shows the spread.
fn run_seeds(a: Args, n: usize, start: Instant) -> anyhow::Result<ExitCode> {
    let stem = a.scenario.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let (results, report) = output_dirs(&stem, &a.out);
    super::stale::clear_dirs(&[&results, &report]);
    let scenario = Scenario::load_with_logs(&a.scenario, Some(&results.join("logs")))?;
    let limits = Limits { max_runs: a.max_runs, max_steps: a.max_steps, max_trace_mb: a.max_trace_mb };
    limits.check_plan_len(&scenario)?;
    let plan = filter(expand(&scenario), &scenario, &a.only);
    anyhow::ensure!(!plan.is_empty(), "{}: no run matches the --only filters", a.scenario.display());
    let seeds = seed_list(scenario.seed, n);
    // the cost of every seed's reruns, before any is simulated
    let (all, _, _) = seed_plan(&scenario, &plan, &seeds);
    limits.check_runs(&scenario, &all, &(0..all.len()).collect::<Vec<_>>())?;
    let sweep = run_seeds_sweep(&scenario, &plan, &seeds, a.threads)?;
    let mut tables = sweep_tables(&scenario, &sweep.base)?;
    write_tables(&mut tables, &results)?;
    let mut per_seed = Vec::with_capacity(seeds.len());
    for (seed, rows) in sweep.seeds.iter().zip(&sweep.rows) {
        per_seed.push((*seed, score_runs(&runs_dataframe(rows)?, &scenario.weights)?));
    }
    let mut seeds_table = seeds_dataframe(&per_seed)?;
    write_parquet(&mut seeds_table, &results.join("seeds.parquet"))?;
    let mut spread = seed_spread(&seeds_table)?;
    write_parquet(&mut spread, &report.join(SEED_SPREAD))?;
    write_scores_and_report(&scenario, &tables, &results, &report)?;
    let failed = sweep.base.rows.iter().filter(|r| r.failure_reason.is_some()).count();
    eprintln!(
        "{}: {n} seeds: {} runs in {:.2} s (the plan's {} once, its {} seed-dependent runs for each of {} more seeds; {} of the plan failed); results in {}, report in {}",
        scenario.name,
        sweep.runs,
        start.elapsed().as_secs_f64(),
        plan.len(),
        sweep.dependent,
        n - 1,
        failed,
        results.display(),
        report.display()
    );
    for line in failure_summary(&sweep.base.rows, &results.join("logs")) {
        eprintln!("  {line}");
    }
    Ok(ExitCode::SUCCESS)
}

/// One line per robot, controller and reason of the failed runs, most frequent first, with the
/// time of failure left out (`controller failed: …`, `diverged: …`); a submitted controller's line
/// points to its stderr log.
pub fn failure_summary(rows: &[RunRow], logs: &Path) -> Vec<String> {
    let mut counts: BTreeMap<(&str, &str, String), usize> = BTreeMap::new();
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
