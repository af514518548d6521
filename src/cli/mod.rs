//! Argument parsing and wiring only; all logic lives in the library.

mod check;
mod compare;
mod import_entries;
mod margins;
mod merge;
mod plot;
mod report_outputs;
mod roa;
mod run;
mod score;
mod score_logs;
mod simulate;
mod site;
mod stale;
mod train_sac;
mod trajopt;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// dpbench — robustness benchmark and leaderboard for the acrobot and the pendubot.
#[derive(Parser, Debug)]
#[command(version, about)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario: every run in parallel, then Parquet results, scores, tables and plots.
    Run(run::Args),
    /// Safety margins: per controller and varied quantity, how far from nominal every level still succeeds.
    Margins(margins::Args),
    /// Merge the shard folders of `run --shard K/N` into the outputs of one unsharded run.
    Merge(merge::Args),
    /// Compare scores with a baseline: exit 1 if any score dropped or is missing.
    Check(check::Args),
    /// Recompute scores, tables and plots from a runs.parquet, without simulating.
    Score(score::Args),
    /// Score logged real-robot experiments (a src_data folder) into a report; --simulate compares with simulation.
    ScoreLogs(score_logs::Args),
    /// Compare two controllers on a runs.parquet: paired differences, intervals, McNemar tests.
    Compare(compare::Args),
    /// Turn reference leaderboard entries (con_*.py with a leaderboard_config) into submission folders.
    ImportEntries(import_entries::Args),
    /// Run one simulation, write its trace, print the v1/v2 success and the swing-up time.
    Simulate(simulate::Args),
    /// Train a SAC swing-up policy (writes an SB3-format policy, checkpoints and provenance).
    TrainSac(train_sac::Args),
    /// Optimise a swing-up trajectory with iLQR; write it (reference CSV format) and its provenance.
    Trajopt(trajopt::Args),
    /// Estimate the region of attraction ρ of an LQR controller by closed-loop simulation.
    Roa(roa::Args),
    /// Draw a trace's time series (positions, velocities, torques) as SVG.
    Plot(plot::Args),
    /// Build the leaderboard website from report directories (static files, no external requests).
    Site(site::Args),
}

pub(crate) fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run(args) if dpbench::hardware::HardwareScenario::is_hardware(&args.scenario) => {
            if let Some(option) = args.simulation_only_option() {
                anyhow::bail!("{}: a hardware scenario scores logs; {option} does not apply", args.scenario.display());
            }
            score_logs::run_scenario(&args.scenario, &args.out, &score_logs::Options::default())
        }
        Command::Run(args) => run::run(args),
        Command::Margins(args) => margins::run(args),
        Command::Merge(args) => merge::run(args),
        Command::Check(args) => check::run(args),
        Command::Score(args) => score::run(args),
        Command::ScoreLogs(args) => score_logs::run(args),
        Command::Compare(args) => compare::run(args),
        Command::ImportEntries(args) => import_entries::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::TrainSac(args) => train_sac::run(args),
        Command::Trajopt(args) => trajopt::run(args),
        Command::Roa(args) => roa::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Site(args) => site::run(args),
    }
}

/// Parse `a,b,c,...` into exactly `N` numbers.
pub(crate) fn parse_list<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let values: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|_| format!("`{p}` is not a number")))
        .collect::<Result<_, _>>()?;
    let n = values.len();
    let arr: [f64; N] = values.try_into().map_err(|_| format!("expected {N} comma-separated numbers, found {n}"))?;
    if arr.iter().any(|v| !v.is_finite()) {
        return Err("values must be finite".into());
    }
    Ok(arr)
}
