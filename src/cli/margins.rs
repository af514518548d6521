//! `dpbench margins SCENARIO --out DIR`: the safety margins of a scenario's controllers
//! (`margins.parquet`, `margins_<robot>.svg`; docs/scores.md "Safety margins"), and their table on
//! stdout.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use dpbench::bench::cost::Limits;
use dpbench::bench::margins::{margins, max_runs, quantities};
use dpbench::bench::{Only, Scenario};
use dpbench::report::{margins_dataframe, margins_markdown, write_margins_charts, write_parquet, MarginRow};

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// Scenario file (TOML): its criteria's ranges, repetitions and seed.
    scenario: PathBuf,
    /// Output folder (e.g. the scenario's report folder, whose leaderboard then links the charts).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Only robot=…, controller=… or criterion=… (repeatable; the same key twice means either).
    #[arg(long, value_parser = clap::value_parser!(Only))]
    only: Vec<Only>,
    /// Refuse a scenario whose plan has more runs than this (before --only).
    #[arg(long, default_value_t = Limits::default().max_runs)]
    max_runs: u64,
    /// Refuse a search whose runs could simulate more steps than this in all (its bound: every level
    /// of every search walked out, before any run).
    #[arg(long, default_value_t = Limits::default().max_steps)]
    max_steps: u64,
}

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    super::stale::clear_dirs(&[&a.out]);
    let scenario = Scenario::load_with_logs(&a.scenario, Some(&a.out.join("logs")))?;
    anyhow::ensure!(
        (0..scenario.robots.len()).any(|r| !quantities(&scenario, r).is_empty()),
        "{}: key `criteria`: no quantity to search (expected a model, measurement_noise, u_noise, u_responsiveness or delay criterion)",
        a.scenario.display()
    );
    let limits = Limits { max_runs: a.max_runs, max_steps: a.max_steps, ..Limits::default() };
    limits.check_plan_len(&scenario)?;
    limits.check_steps(&scenario, max_runs(&scenario, &a.only))?;
    let found = margins(&scenario, &a.only, a.threads)?;
    anyhow::ensure!(!found.margins.is_empty(), "{}: no margin matches the --only filters", a.scenario.display());
    let rows: Vec<MarginRow> = found
        .margins
        .iter()
        .map(|m| {
            let entry = &scenario.robots[m.robot];
            MarginRow {
                scenario: scenario.name.clone(),
                robot: entry.robot.name().to_string(),
                controller: entry.controllers[m.controller].name.clone(),
                criterion: m.quantity.criterion.key().to_string(),
                parameter: m.quantity.parameter.clone(),
                direction: m.quantity.direction,
                nominal: m.quantity.nominal,
                range_end: m.quantity.end,
                margin: m.deviation(),
                at_least: m.at_least(),
                first_failure: m.first_failure().unwrap_or(f64::NAN),
                nominal_success: m.nominal_success,
                runs: m.runs as u32,
                run_time_s: m.run_time_s,
            }
        })
        .collect();
    let mut df = margins_dataframe(&rows)?;
    write_parquet(&mut df, &a.out.join("margins.parquet"))?;
    let charts = write_margins_charts(&a.out, &rows)?;
    print!("{}", margins_markdown(&rows));
    let runs: usize = rows.iter().map(|r| r.runs as usize).sum::<usize>() + found.nominal_runs;
    eprintln!(
        "{}: {} margins, {runs} runs in {} rounds, {:.2} s; margins.parquet and {} chart(s) in {}",
        scenario.name,
        rows.len(),
        found.rounds,
        start.elapsed().as_secs_f64(),
        charts.len(),
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
