//! `dpbench run`: a scenario's sweep (or one shard of it, `--shard K/N`), journaled so `--resume`
//! continues a killed run, then the Parquet tables, scores and report (a shard writes its tables and
//! `shard.toml` only; `dpbench merge` does the rest). `--seeds N` reruns the seed-dependent runs
//! under N scenario seeds and adds `seeds.parquet` and the seed spread (not journaled; not with
//! `--shard` or `--resume`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use dpbench::bench::cost::Limits;
use dpbench::bench::seeds::{run_seeds as run_seeds_sweep, seed_list, seed_plan};
use dpbench::bench::shard::Shard;
use dpbench::bench::{expand, filter, Only, Scenario};
use dpbench::job::{
    failure_summary, output_dirs, run_scenario, sweep_tables, write_scores_and_report, write_tables, RunJob,
};
use dpbench::report::leaderboard::SEED_SPREAD;
use dpbench::report::write_parquet;
use dpbench::score::{runs_dataframe, score_runs, seed_spread, seeds_dataframe};
use dpbench::test_hooks::{self, LOAD_ONLY, STOP_AFTER};

#[derive(clap::Args, Debug)]
pub(super) struct Args {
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
    pub(super) fn simulation_only_option(&self) -> Option<&'static str> {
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

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    if let Some(v) = &a.seeds {
        let n = parse_seeds(v)?;
        anyhow::ensure!(a.shard.is_none(), "--seeds cannot be combined with --shard (run the seed spread unsharded)");
        anyhow::ensure!(!a.resume, "--seeds cannot be combined with --resume (a seed-spread run is not journaled)");
        return run_seeds(a, n, start);
    }
    let stop_after = test_hooks::stop_after();
    let hook = move |count: usize| {
        if Some(count) == stop_after {
            eprintln!("{STOP_AFTER}: stopping after {count} journaled runs");
            std::process::exit(86);
        }
    };
    let load_only = test_hooks::load_only();
    let job = RunJob {
        scenario: a.scenario,
        out: a.out,
        threads: a.threads,
        only: a.only,
        shard: a.shard,
        resume: a.resume,
        journal: !a.no_journal,
        limits: Limits { max_runs: a.max_runs, max_steps: a.max_steps, max_trace_mb: a.max_trace_mb },
        max_runs: test_hooks::max_runs(),
        load_only,
        after_record: stop_after.is_some().then_some(&hook as &(dyn Fn(usize) + Sync)),
        cancel: None,
    };
    let outcome = run_scenario(&job)?;
    for line in outcome.messages {
        if load_only {
            eprintln!("{LOAD_ONLY}: {line}");
        } else {
            eprintln!("{line}");
        }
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
