//! `dpbench roa`: estimate the region of attraction ρ of an LQR controller by closed-loop simulation.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;

use dpbench::control::roa::{estimate_rho, RoaSettings, CONVERGED};
use dpbench::control::{load_lqr, DesignContext};
use dpbench::model::{ModelParams, Robot};
use dpbench::report::write_atomic;
use dpbench::sim::System;

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// LQR controller file (`type = "lqr"`).
    #[arg(long)]
    controller: PathBuf,
    /// Model the LQR designs on and the simulation runs on (default: the robot's v1 leaderboard
    /// model, scenarios/models/design_{C.0_model_3.0,A.0_model_2.0}_leaderboard.toml).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Robot (default: the single robot the controller file lists in `robots`).
    #[arg(long)]
    robot: Option<Robot>,
    /// Sampled closed-loop runs (after the pilot search of the sampled range).
    #[arg(long, default_value_t = 2000)]
    samples: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Torque limit of the actuated joint in the simulation (default: the model's). The
    /// reference's SOS estimates used 5 N·m.
    #[arg(long)]
    torque_limit: Option<f64>,
    /// Length of each closed-loop run (s).
    #[arg(long, default_value_t = 5.0)]
    t_final: f64,
    /// Output file (TOML: ρ, volume and provenance).
    #[arg(long)]
    out: PathBuf,
    /// Refuse more simulated steps than this in all (samples × t-final / 2 ms).
    #[arg(long, default_value_t = 10_000_000_000)]
    max_steps: u64,
}

const V1_ACROBOT: &str = include_str!("../../scenarios/models/design_C.0_model_3.0_leaderboard.toml");
const V1_PENDUBOT: &str = include_str!("../../scenarios/models/design_A.0_model_2.0_leaderboard.toml");

/// The robot a controller file is restricted to, if exactly one.
fn listed_robot(path: &std::path::Path) -> Option<Robot> {
    let table = dpbench::toml_reader::read_table(path).ok()?;
    let list = table.get("robots")?.as_array()?;
    match list.as_slice() {
        [one] => one.as_str()?.parse().ok(),
        _ => None,
    }
}

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(a.samples >= 1, "--samples: expected at least 1");
    anyhow::ensure!(a.t_final.is_finite() && a.t_final > 0.0, "--t-final: expected a number > 0");
    let steps = a.samples as f64 * (a.t_final / dpbench::sim::SimConfig::leaderboard().dt).ceil();
    anyhow::ensure!(
        steps <= a.max_steps as f64,
        "--samples {} × --t-final {} s is {steps:.3e} steps, more than the limit of {:.3e} (raise it with --max-steps)",
        a.samples,
        a.t_final,
        a.max_steps as f64
    );
    let robot = match a.robot.or_else(|| listed_robot(&a.controller)) {
        Some(r) => r,
        None => anyhow::bail!("{}: give --robot (the file does not list exactly one robot)", a.controller.display()),
    };
    let (params, model_name) = match &a.model {
        Some(m) => (ModelParams::load(m)?, m.display().to_string()),
        None => {
            let (text, name) = match robot {
                Robot::Acrobot => (V1_ACROBOT, "scenarios/models/design_C.0_model_3.0_leaderboard.toml"),
                Robot::Pendubot => (V1_PENDUBOT, "scenarios/models/design_A.0_model_2.0_leaderboard.toml"),
            };
            (ModelParams::from_toml_str(text, name)?, name.to_string())
        }
    };
    let ctx = DesignContext::new(params, robot);
    let (_, lqr) = load_lqr(&a.controller, &ctx)?;
    let mut system = System::for_robot(params, robot);
    if let Some(tl) = a.torque_limit {
        anyhow::ensure!(tl.is_finite() && tl > 0.0, "--torque-limit: expected a number > 0");
        system.torque_limit[robot.actuated_joint()] = tl;
    }
    let settings = RoaSettings { samples: a.samples, t_final: a.t_final, seed: a.seed, ..RoaSettings::default() };
    let start = Instant::now();
    let est = estimate_rho(&lqr, &system, &settings).context("S is not positive definite")?;
    let wall = start.elapsed().as_secs_f64();

    let mut t = toml::Table::new();
    t.insert("rho".into(), est.rho.into());
    t.insert("volume".into(), est.volume.into());
    t.insert("rho_hi".into(), est.rho_hi.into());
    t.insert("samples".into(), toml::Value::Integer(est.samples as i64));
    t.insert("failures".into(), toml::Value::Integer(est.failures as i64));
    t.insert("torque_limit".into(), system.torque_limit[robot.actuated_joint()].into());
    t.insert("t_final".into(), a.t_final.into());
    t.insert("converged_below".into(), CONVERGED.into());
    t.insert(
        "method".into(),
        "simulation: levels uniform in (0, rho_hi], directions uniform; rho = smallest failing level".into(),
    );
    t.insert("command".into(), super::trajopt::command_line().into());
    t.insert("controller".into(), a.controller.display().to_string().into());
    t.insert("model".into(), model_name.into());
    t.insert("robot".into(), robot.name().into());
    t.insert("seed".into(), toml::Value::Integer(a.seed as i64));
    t.insert("dpbench_version".into(), env!("CARGO_PKG_VERSION").into());
    t.insert("wall_time_s".into(), wall.into());
    let s_rows: Vec<toml::Value> =
        (0..4).map(|i| toml::Value::Array((0..4).map(|j| lqr.s[(i, j)].into()).collect())).collect();
    t.insert("S".into(), toml::Value::Array(s_rows));
    super::stale::clear_files(&[&a.out]);
    write_atomic(&a.out, toml::to_string(&t)?.as_bytes())?;
    println!("rho: {:.6}", est.rho);
    println!("volume: {:.6}", est.volume);
    println!("runs: {} sampled up to rho_hi = {} ({} failed)", est.samples, est.rho_hi, est.failures);
    println!("wall time: {wall:.1} s");
    println!("written: {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}
