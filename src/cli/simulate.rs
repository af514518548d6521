use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use rand::SeedableRng;

use dpbench::control::{load_controller, DesignContext};
use dpbench::model::{ModelParams, Robot};
use dpbench::report::write_trace;
use dpbench::seed;
use dpbench::sim::success::{swingup_success, swingup_time, SuccessTest};
use dpbench::sim::{simulate, step_count, DelayMode, Integrator, Perturbation, SimConfig, System, Trace};
use dpbench::State;

#[derive(clap::Args, Debug)]
pub struct Args {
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
    /// Final time (s); the loop runs while the accumulated time is below it.
    #[arg(long, default_value_t = 10.0)]
    t_final: f64,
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
    /// Trace file (.csv or .parquet).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    for (name, v, ok) in [
        ("--t-final", a.t_final, a.t_final.is_finite()),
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
    let params = ModelParams::load(&a.model)?;
    let mut cfg = SimConfig {
        integrator: a.integrator,
        dt: a.dt,
        t_final: a.t_final,
        x0: State::from(a.x0),
        ..SimConfig::leaderboard()
    };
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
        imp.perturbation = Some(Perturbation::robustness_v2(&mut rng, a.t_final, a.dt));
    }

    let mut trace = Trace::with_capacity(step_count(cfg.t0, cfg.t_final, cfg.dt));
    let mut instance = controller.spec.build(seed::stream(a.seed, "controller"));
    let outcome = simulate(&system, &cfg, instance.as_mut(), a.seed, &mut trace);
    write_trace(&trace, &a.out).with_context(|| format!("writing the trace {}", a.out.display()))?;

    let diverged = outcome.divergence.is_some();
    let v1 = !diverged && SuccessTest::v1().evaluate(&trace);
    let v2 = !diverged && SuccessTest::v2().evaluate(&trace);
    let n = trace.steps();
    let t_up = swingup_time(&trace.t[..n], &trace.x[..n], params.l1, params.l2, cfg.t_final);
    println!("steps: {}", outcome.steps);
    println!("success v1 (any state in the goal box): {v1}");
    println!("success v2 (final state in the goal box): {v2}");
    if swingup_success(&trace.t[..n], t_up) {
        println!("swing-up time: {t_up:.4} s");
    } else {
        println!("swing-up time: none (not up at the end)");
    }
    if let Some(d) = &outcome.divergence {
        println!("{}", d.describe());
    }
    println!("trace: {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}
