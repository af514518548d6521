//! `dpbench simulate`: one run with the imperfections and (simulation v3) resets the options ask for; writes
//! its trace and prints the v1/v2 success, the swing-up time and, with `--resets`, uptime, swing-ups and RealAI v3.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use rand::SeedableRng;

use dpbench::control::{load_controller, DesignContext};
use dpbench::model::{ModelParams, Robot};
use dpbench::report::write_trace;
use dpbench::score::UptimeTracker;
use dpbench::seed;
use dpbench::sim::success::{swingup_success, swingup_time, SuccessTest};
use dpbench::sim::{
    simulate, step_count, DelayMode, DrawParams, Integrator, Perturbation, ResetCsvError, ResetParams,
    ResetScheduleError, ResetSource, ResetSourceError, Resets, SimConfig, System, Trace,
};
use dpbench::State;

/// `--t-final` when it is not given: 10 s, or the 60 s of simulation v3 with `--resets`.
const T_FINAL_S: f64 = 10.0;
const T_FINAL_V3_S: f64 = 60.0;

/// What `--resets` accepts, for its error messages.
const RESETS_EXPECTED: &str =
    "expected `numpy-seed:S`, `numpy-seed-icra2025:S` or a CSV file with the columns `t,q1,q2`";

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// Model parameter file (TOML with the reference's keys).
    #[arg(long)]
    model: PathBuf,
    /// Which joint is actuated.
    #[arg(long)]
    robot: Robot,
    /// Controller file (TOML with a `type` key).
    #[arg(long)]
    controller: PathBuf,
    /// Initial state q1,q2,dq1,dq2.
    #[arg(long, value_parser = super::parse_list::<4>, default_value = "0,0,0,0")]
    x0: [f64; 4],
    /// Final time (s); the loop runs while the accumulated time is below it [default: 10, or 60 with
    /// --resets].
    #[arg(long)]
    t_final: Option<f64>,
    /// Time step (s).
    #[arg(long, default_value_t = 0.002)]
    dt: f64,
    #[arg(long, default_value = "rk4")]
    integrator: Integrator,
    /// Seed of every random draw of the run (noise, perturbations, stochastic controllers).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Standard deviations of the measurement noise on q1,q2,dq1,dq2.
    #[arg(long, value_parser = super::parse_list::<4>)]
    meas_noise: Option<[f64; 4]>,
    /// Measurement delay (s), rounded down to whole steps.
    #[arg(long, default_value_t = 0.0)]
    delay: f64,
    #[arg(long, default_value = "posvel")]
    delay_mode: DelayMode,
    /// Standard deviation of the torque noise on the actuated joint (N·m).
    #[arg(long, default_value_t = 0.0)]
    torque_noise: f64,
    /// Torque responsiveness k in u = u_last + k (u_cmd − u_last).
    #[arg(long, default_value_t = 1.0)]
    response: f64,
    /// Add random Gaussian torque pulses (the robustness v2 generator).
    #[arg(long)]
    perturbations: bool,
    /// Random resets of simulation v3: `numpy-seed:S` (the reference's current draw after
    /// `np.random.seed(S)`), `numpy-seed-icra2025:S` (the draw behind the published ICRA 2025 board) or a
    /// CSV file with the columns `t,q1,q2` (start time and target positions, one row per reset). Also
    /// prints uptime, swing-ups and the RealAI v3 score.
    #[arg(long, value_name = "SOURCE")]
    resets: Option<String>,
    /// Number of drawn resets (numpy-seed sources), spread over --t-final [default: 15].
    #[arg(long, requires = "resets")]
    reset_count: Option<usize>,
    /// Gains KP,KI,KD of the reset PID.
    #[arg(long, requires = "resets", value_parser = super::parse_list::<3>, default_value = "10,0.1,1")]
    reset_pid: [f64; 3],
    /// The reset PID's own step (s) for its integral and derivative (the reference's 0.001).
    #[arg(long, requires = "resets", default_value_t = 0.001)]
    reset_pid_dt: f64,
    /// A reset ends at the first step on which its timer exceeds this (s).
    #[arg(long, requires = "resets", default_value_t = 0.2)]
    reset_length: f64,
    /// Limit (N·m) on both joints during a reset.
    #[arg(long, requires = "resets", default_value_t = 6.0)]
    reset_torque_limit: f64,
    /// Trace file (.csv or .parquet).
    #[arg(long)]
    out: PathBuf,
    /// Refuse a run of more steps than this (its trace is kept whole: about 210 bytes a step).
    #[arg(long, default_value_t = 10_000_000)]
    max_steps: u64,
}

/// The resets `--resets` and the `--reset-*` options ask for, the gravity compensation on `model`
/// (errors name the option and what it expects).
fn resets_from_args(a: &Args, text: &str, t_final: f64, model: dpbench::model::ModelParams) -> anyhow::Result<Resets> {
    let source: ResetSource = text.parse().map_err(|e| match e {
        ResetSourceError::SeedNotInteger { .. } => anyhow::anyhow!("--resets: {e} ({RESETS_EXPECTED})"),
        e => anyhow::anyhow!("--resets: {e}"),
    })?;
    let [kp, ki, kd] = a.reset_pid;
    for (name, v, ok) in [
        ("--reset-pid-dt", a.reset_pid_dt, a.reset_pid_dt.is_finite() && a.reset_pid_dt > 0.0),
        ("--reset-length", a.reset_length, a.reset_length.is_finite() && a.reset_length >= 0.0),
        ("--reset-torque-limit", a.reset_torque_limit, a.reset_torque_limit.is_finite() && a.reset_torque_limit >= 0.0),
    ] {
        anyhow::ensure!(
            ok,
            "{name}: invalid value {v} (expected a finite number{})",
            if name == "--reset-pid-dt" { " > 0" } else { " >= 0" }
        );
    }
    if let (ResetSource::Csv(_), Some(_)) = (&source, a.reset_count) {
        anyhow::bail!(
            "--reset-count: only for drawn schedules (`numpy-seed:S`, `numpy-seed-icra2025:S`); a CSV file gives one row per reset"
        );
    }
    let count = a.reset_count.unwrap_or(DrawParams::default().count);
    anyhow::ensure!(count >= 1, "--reset-count: invalid value 0 (expected at least 1)");
    let draw = DrawParams { count, t_final, jitter: 1.0 };
    let drawn = !matches!(source, ResetSource::Csv(_));
    let schedule = source.resolve(&draw).map_err(|e| match e {
        ResetScheduleError::Csv(ResetCsvError::Open(why)) => anyhow::anyhow!("--resets: {why} ({RESETS_EXPECTED})"),
        e @ ResetScheduleError::Unsorted { .. } if drawn => anyhow::anyhow!(
            "--resets: {e} ({count} resets drawn over {t_final} s, each moved by up to ±1 s: give a longer --t-final or a \
             smaller --reset-count)"
        ),
        e => anyhow::anyhow!("--resets: {e}"),
    })?;
    let params = ResetParams {
        kp,
        ki,
        kd,
        pid_dt: a.reset_pid_dt,
        reset_length: a.reset_length,
        torque_limit: a.reset_torque_limit,
    };
    Ok(Resets { schedule, params, gravity_model: model })
}

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let t_final = a.t_final.unwrap_or(if a.resets.is_some() { T_FINAL_V3_S } else { T_FINAL_S });
    for (name, v, ok) in [
        ("--t-final", t_final, t_final.is_finite()),
        ("--dt", a.dt, a.dt.is_finite() && a.dt > 0.0),
        ("--delay", a.delay, a.delay.is_finite() && a.delay >= 0.0),
        ("--torque-noise", a.torque_noise, a.torque_noise.is_finite() && a.torque_noise >= 0.0),
        ("--response", a.response, a.response.is_finite()),
    ] {
        anyhow::ensure!(ok, "{name}: invalid value {v}");
    }
    if let Some(s) = a.meas_noise {
        anyhow::ensure!(s.iter().all(|v| *v >= 0.0), "--meas-noise: standard deviations must be >= 0");
    }
    let steps = ((t_final - 0.0) / a.dt).ceil().max(0.0);
    anyhow::ensure!(
        steps <= a.max_steps as f64,
        "--t-final {t_final} s at --dt {} s is {steps:.3e} steps, more than the limit of {} (a trace of {:.0} MiB; \
         raise it with --max-steps)",
        a.dt,
        a.max_steps,
        steps * dpbench::bench::cost::TRACE_BYTES_PER_STEP as f64 / (1024.0 * 1024.0)
    );
    let params = ModelParams::load(&a.model)?;
    let resets = a.resets.as_deref().map(|text| resets_from_args(&a, text, t_final, params)).transpose()?;
    let mut cfg =
        SimConfig { integrator: a.integrator, dt: a.dt, t_final, x0: State::from(a.x0), ..SimConfig::leaderboard() };
    // an external controller's stderr log goes beside the trace
    let log_dir = Some(a.out.parent().unwrap_or(Path::new("")).to_path_buf());
    let ctx = DesignContext { model: params, robot: a.robot, sim: cfg.clone(), log_dir };
    let controller = load_controller(&a.controller, &ctx)?;
    let system = System::for_robot(params, a.robot);
    let imp = &mut cfg.imperfections;
    imp.meas_noise_sigma = a.meas_noise.unwrap_or([0.0; 4]);
    imp.delay_s = a.delay;
    imp.delay_mode = if a.delay > 0.0 { a.delay_mode } else { DelayMode::None };
    imp.torque_noise_sigma[a.robot.actuated_joint()] = a.torque_noise;
    imp.response = a.response;
    if a.perturbations {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed::stream(a.seed, "perturbation"));
        imp.perturbation = Some(Perturbation::robustness_v2(&mut rng, t_final, a.dt));
    }
    imp.resets = resets;

    let steps = step_count(cfg.t0, cfg.t_final, cfg.dt);
    // v3's score: the height line of the model's own links
    let uptime = imp.resets.as_ref().map(|_| UptimeTracker::new(params.l1, params.l2, steps));
    let mut observers = (Trace::with_capacity(steps, imp.resets.is_some()), uptime);
    let mut instance = controller.spec.build(seed::stream(a.seed, "controller"));
    let outcome = simulate(&system, &cfg, instance.as_mut(), a.seed, &mut observers);
    let (trace, uptime) = observers;
    super::stale::clear_files(&[&a.out]);
    write_trace(&trace, &a.out).with_context(|| format!("writing the trace {}", a.out.display()))?;

    let diverged = outcome.divergence.is_some();
    let v1 = !diverged && SuccessTest::v1().evaluate(&trace);
    let v2 = !diverged && SuccessTest::v2().evaluate(&trace);
    let n = trace.steps();
    let t_up = swingup_time(&trace.t[..n], &trace.x[..n], params.l1, params.l2, t_final);
    println!("steps: {}", outcome.steps);
    println!("success v1 (any state in the goal box): {v1}");
    println!("success v2 (final state in the goal box): {v2}");
    if swingup_success(&trace.t[..n], t_up) {
        println!("swing-up time: {t_up:.4} s");
    } else {
        println!("swing-up time: none (not up at the end)");
    }
    if let Some(u) = uptime.map(|u| u.uptime()) {
        let reset_steps = trace.reset.iter().filter(|r| **r).count();
        let started = trace
            .reset
            .iter()
            .zip(std::iter::once(&false).chain(&trace.reset))
            .filter(|(r, prev)| **r && !**prev)
            .count();
        println!(
            "resets: {started} run, {reset_steps} steps driven by the reset controller ({})",
            a.resets.as_deref().unwrap_or("")
        );
        println!("uptime {:.3} s, {} swing-ups, RealAI v3 {:.3}", u.uptime_s, u.swingups, u.realai_v3(cfg.t_final));
    }
    if let Some(d) = &outcome.divergence {
        println!("{}", d.describe());
    }
    println!("trace: {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}
