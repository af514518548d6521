//! Fabricate a robustness-v1-sized run table (both robots, three controllers, the reference's value
//! grids) and write every report output into a folder, to look at them without simulating.
//!
//! `cargo run --release --example report_demo [-- DIR]` (default: a fresh temporary folder).
//! The successes come from a made-up smooth tolerance model with seeded draws — they are not
//! simulation results.

use std::path::PathBuf;

use dpbench::report::{
    compare_with_baseline, read_baseline, render_differences, write_baseline, write_criterion_plots,
    write_leaderboard_md, write_robustness_bar_charts, ControllerInfo, ControllerInfos,
};
use dpbench::score::{runs_dataframe, score_runs, Metrics, RunRow, Weights};
use dpbench::seed;
use polars::prelude::*;

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| if i + 1 == n { b } else { a + i as f64 * (b - a) / (n - 1) as f64 }).collect()
}

/// Uniform draw in [0, 1) from a seed.
fn uniform(s: u64) -> f64 {
    (seed::splitmix64(s) >> 11) as f64 / (1u64 << 53) as f64
}

/// A controller's made-up tolerance: success probability `1 / (1 + exp((d − tol)/width))` for a
/// normalised deviation `d`.
struct Fake {
    name: &'static str,
    tolerance: f64,
    swingup_time_s: f64,
}

fn p_success(d: f64, tol: f64) -> f64 {
    1.0 / (1.0 + ((d - tol) / 0.04).exp())
}

fn metrics(c: &Fake, robot: &str) -> Metrics {
    let k = if robot == "acrobot" { 1.0 } else { 1.3 };
    Metrics {
        swingup_success: c.swingup_time_s.is_finite(),
        swingup_time_s: if c.swingup_time_s.is_finite() { c.swingup_time_s * k } else { 9.998 },
        energy_j: 9.8 * k + c.tolerance * 3.0,
        max_torque_nm: 4.1 + c.tolerance,
        integrated_torque_nms: 6.2 * k,
        torque_cost: 2.7 * k,
        torque_smoothness_nm: 0.018 + 0.01 * c.tolerance,
        velocity_cost: 98.4 * k,
        cost: 12.0,
    }
}

fn main() -> anyhow::Result<()> {
    let dir = match std::env::args().nth(1) {
        Some(d) => PathBuf::from(d),
        None => tempfile::Builder::new().prefix("report_demo").tempdir()?.keep(),
    };
    let controllers = [
        Fake { name: "tvlqr", tolerance: 0.35, swingup_time_s: 4.05 },
        Fake { name: "ilqr_mpc", tolerance: 0.22, swingup_time_s: 2.61 },
        Fake { name: "lqr", tolerance: -1.0, swingup_time_s: f64::INFINITY },
    ];
    // (parameter, nominal or 0 for absolute grids, grid)
    let model: Vec<(&str, f64, Vec<f64>)> = vec![
        ("Ir", 0.0, linspace(0.0, 1e-4, 21)),
        ("m1r1", 0.12833875598699598, linspace(0.75, 1.25, 21)),
        ("I1", 0.02671076499939512, linspace(0.75, 1.25, 21)),
        ("b1", 0.0, linspace(-0.1, 0.1, 21)),
        ("cf1", 0.0, linspace(-0.2, 0.2, 21)),
        ("m2r2", 0.18117400707197068, linspace(0.75, 1.25, 21)),
        ("m2", 0.563935954099688, linspace(0.75, 1.25, 21)),
        ("I2", 0.053878129629650884, linspace(0.75, 1.25, 21)),
        ("b2", 0.0, linspace(-0.1, 0.1, 21)),
        ("cf2", 0.0, linspace(-0.2, 0.2, 21)),
    ];
    let mut rows = Vec::new();
    for robot in ["acrobot", "pendubot"] {
        for c in &controllers {
            let base = RunRow {
                scenario: "report_demo".into(),
                version: "v1".into(),
                robot: robot.into(),
                controller: c.name.into(),
                criterion: "nominal".into(),
                parameter: "nominal".into(),
                value: f64::NAN,
                value_index: 0,
                repetition: 0,
                seed: 0,
                success: c.swingup_time_s.is_finite(),
                metrics: metrics(c, robot),
                failure_reason: None,
                uptime: None,
                realai_v3: None,
                passive_impulse_nms: 0.0,
                passive_joint: dpbench::schema::PassiveRule::Clip,
                hardware: None,
            };
            rows.push(base.clone());
            let mut push = |criterion: &str, parameter: &str, value: f64, index: usize, rep: u32, d: f64| {
                let s = seed::derive(
                    2023,
                    &[
                        seed::hash_str(robot),
                        seed::hash_str(criterion),
                        seed::hash_str(parameter),
                        index as u64,
                        rep as u64,
                    ],
                );
                let ok = uniform(s ^ seed::hash_str(c.name)) < p_success(d, c.tolerance);
                rows.push(RunRow {
                    criterion: criterion.into(),
                    parameter: parameter.into(),
                    value,
                    value_index: index as u32,
                    repetition: rep,
                    seed: s,
                    success: ok,
                    ..base.clone()
                });
            };
            for (p, nominal, grid) in &model {
                for (i, g) in grid.iter().enumerate() {
                    let (value, d) = if *nominal != 0.0 {
                        (g * nominal, (g - 1.0).abs())
                    } else {
                        (*g, g.abs() / grid[20].abs().max(1e-12) * 0.3)
                    };
                    push("model", p, value, i, 0, d);
                }
            }
            for (i, v) in linspace(0.0, 0.5, 21).into_iter().enumerate() {
                for rep in 0..10 {
                    push("measurement_noise", "measurement_noise", v, i, rep, v * 1.2);
                }
            }
            for (i, v) in linspace(0.0, 1.1, 21).into_iter().enumerate() {
                for rep in 0..10 {
                    push("u_noise", "u_noise", v, i, rep, v * 0.25);
                }
            }
            for (i, v) in linspace(0.1, 2.0, 21).into_iter().enumerate() {
                push("u_responsiveness", "u_responsiveness", v, i, 0, (v - 1.0).abs() * 0.3);
            }
            for (i, v) in linspace(0.0, 0.04, 21).into_iter().enumerate() {
                push("delay", "delay", v, i, 0, v * 12.0);
            }
        }
    }
    let mut runs = runs_dataframe(&rows)?;
    let weights = Weights::v1();
    let mut scores = score_runs(&runs, &weights)?;
    let mut infos = ControllerInfos::new();
    infos.insert(
        "tvlqr".into(),
        ControllerInfo {
            username: "fwiebe".into(),
            description: "TVLQR stabilising an iLQR swing-up trajectory".into(),
            ..Default::default()
        },
    );
    infos.insert(
        "ilqr_mpc".into(),
        ControllerInfo {
            username: "demo".into(),
            description: "iLQR model-predictive control".into(),
            ..Default::default()
        },
    );
    infos.insert(
        "lqr".into(),
        ControllerInfo {
            username: "demo".into(),
            description: "LQR around the upright (cannot swing up)".into(),
            ..Default::default()
        },
    );

    std::fs::create_dir_all(&dir)?;
    ParquetWriter::new(std::fs::File::create(dir.join("runs.parquet"))?).finish(&mut runs)?;
    ParquetWriter::new(std::fs::File::create(dir.join("scores.parquet"))?).finish(&mut scores)?;
    let mut written = vec![write_leaderboard_md(&dir, &scores, &runs, &weights, &infos)?];
    written.extend(write_robustness_bar_charts(&dir, &scores)?);
    written.extend(write_criterion_plots(&dir, &runs)?);
    let baseline = dir.join("baseline.csv");
    write_baseline(&baseline, &scores)?;
    written.push(baseline.clone());
    println!("{} runs scored; wrote:", runs.height());
    for p in &written {
        println!("  {}", p.display());
    }
    let diffs = compare_with_baseline(&read_baseline(&baseline)?, &scores, 1e-9)?;
    print!("{}", render_differences(&diffs, 1e-9));
    Ok(())
}
