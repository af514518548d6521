//! `dpbench trajopt`: optimise a swing-up trajectory with iLQR; write it (reference CSV format) and its provenance.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use dpbench::report::write_atomic;
use dpbench::trajopt::config::to_trajectory;
use dpbench::trajopt::{solve, TrajoptConfig};

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// Trajectory-optimisation config (TOML: robot, model, N, dt, costs, solver limits).
    #[arg(long)]
    config: PathBuf,
    /// Seed of the random initial controls.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output trajectory CSV (reference format, with the iLQR gains); the provenance goes to
    /// `<out stem>.provenance.toml` next to it.
    #[arg(long)]
    out: PathBuf,
}

/// `<dir>/<stem>.provenance.toml` for an output file.
pub(super) fn provenance_path(out: &Path) -> PathBuf {
    let stem = out.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    out.with_file_name(format!("{stem}.provenance.toml"))
}

/// The command line as typed (arguments quoted when needed), for provenance files.
pub(super) fn command_line() -> String {
    let args: Vec<String> = std::env::args().collect();
    let mut parts = vec!["dpbench".to_string()];
    for a in args.iter().skip(1) {
        if a.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=,:".contains(c)) {
            parts.push(a.clone());
        } else {
            parts.push(format!("'{a}'"));
        }
    }
    parts.join(" ")
}

pub(super) fn run(a: Args) -> anyhow::Result<ExitCode> {
    let cfg = TrajoptConfig::load(&a.config)?;
    let config_text = std::fs::read_to_string(&a.config).with_context(|| format!("reading {}", a.config.display()))?;
    let p = &cfg.problem;
    let bar = ProgressBar::new(cfg.options.max_iter as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} iLQR {pos}/{len} iterations [{elapsed_precise}] {msg}")
            .expect("valid template"),
    );
    let start = Instant::now();
    let u0 = cfg.initial_controls(a.seed);
    let sol = solve(p, &u0, &cfg.options, &mut |info| {
        bar.set_position(info.iteration as u64);
        bar.set_message(format!(
            "cost {:.6e}  mu {:.2e}  expected reduction {:.2e}",
            info.cost, info.mu, info.expected_reduction
        ));
    });
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let traj = to_trajectory(p, &sol);
    super::stale::clear_files(&[&a.out, &provenance_path(&a.out)]);
    traj.write(&a.out)?;

    let err = p.final_error(&sol.x);
    let max_u = sol.u.iter().fold(0.0f64, |m, u| m.max(u.abs()));
    let mut prov = toml::Table::new();
    prov.insert("command".into(), command_line().into());
    prov.insert("config".into(), a.config.display().to_string().into());
    prov.insert("seed".into(), toml::Value::Integer(a.seed as i64));
    prov.insert("dpbench_version".into(), env!("CARGO_PKG_VERSION").into());
    prov.insert("robot".into(), cfg.robot.name().into());
    prov.insert("iterations".into(), toml::Value::Integer(sol.iterations as i64));
    prov.insert("stop_reason".into(), format!("{:?}", sol.stop).into());
    prov.insert("final_cost".into(), sol.cost.into());
    prov.insert("final_state".into(), toml::Value::Array(sol.x[sol.x.len() - 1].iter().map(|v| (*v).into()).collect()));
    prov.insert("final_state_error".into(), toml::Value::Array(err.iter().map(|v| (*v).into()).collect()));
    prov.insert("final_state_error_norm".into(), err.norm().into());
    prov.insert("max_abs_torque".into(), max_u.into());
    prov.insert("wall_time_s".into(), wall.into());
    prov.insert("config_text".into(), config_text.into());
    let prov_path = provenance_path(&a.out);
    write_atomic(&prov_path, toml::to_string(&prov)?.as_bytes())?;

    println!("iterations: {} ({:?})", sol.iterations, sol.stop);
    println!("final cost: {:.9e}", sol.cost);
    println!(
        "final state error: [{:.3e}, {:.3e}, {:.3e}, {:.3e}] (norm {:.3e})",
        err[0],
        err[1],
        err[2],
        err[3],
        err.norm()
    );
    println!("max |torque|: {max_u:.4} N·m (limit {})", p.u_max);
    println!("wall time: {wall:.1} s");
    println!("trajectory: {}", a.out.display());
    println!("provenance: {}", prov_path.display());
    Ok(ExitCode::SUCCESS)
}
