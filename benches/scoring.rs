//! Scoring and reporting a full robustness-v1 run table: 2 robots × 4 controllers × (672 + 1)
//! runs. These run once per `dpbench run`/`score`, so the budget is "negligible next to the
//! simulations" (≪ 1 s for the whole 10-s benchmark target).

use criterion::{criterion_group, criterion_main, Criterion};

use dpbench::report::{
    leaderboard_markdown, read_parquet, robustness_bar_chart_svg, write_criterion_plots, ControllerInfos, Figures,
    Leaderboard,
};
use dpbench::score::{nominal_runs, runs_dataframe, score_runs, Metrics, RunOutcomes, RunRow, ScoreTable, Weights};

fn table() -> polars::prelude::DataFrame {
    let metrics = Metrics {
        swingup_success: true,
        swingup_time_s: 3.0,
        energy_j: 10.0,
        max_torque_nm: 5.0,
        integrated_torque_nms: 7.0,
        torque_cost: 2.0,
        torque_smoothness_nm: 0.02,
        velocity_cost: 100.0,
        cost: 1.0,
    };
    let mut rows = Vec::new();
    for robot in ["acrobot", "pendubot"] {
        for (c, controller) in ["lqr", "tvlqr", "ilqr_mpc", "sac_lqr"].iter().enumerate() {
            let row = |criterion: &str, parameter: &str, i: u32, rep: u32| RunRow {
                scenario: "bench".into(),
                version: "v1".into(),
                robot: robot.into(),
                controller: controller.to_string(),
                criterion: criterion.into(),
                parameter: parameter.into(),
                value: i as f64 * 0.01,
                value_index: i,
                repetition: rep,
                seed: 0,
                success: (i as usize * 7 + rep as usize * 3 + c) % 5 < 3,
                metrics,
                failure_reason: None,
                uptime: None,
                realai_v3: None,
                passive_impulse_nms: 0.0,
                passive_joint: dpbench::schema::PassiveRule::Clip,
                hardware: None,
            };
            rows.push(row("nominal", "nominal", 0, 0));
            for p in ["Ir", "m1r1", "I1", "b1", "cf1", "m2r2", "m2", "I2", "b2", "cf2"] {
                rows.extend((0..21).map(|i| row("model", p, i, 0)));
            }
            for k in ["measurement_noise", "u_noise"] {
                rows.extend((0..21).flat_map(|i| (0..10).map(move |r| (i, r))).map(|(i, r)| row(k, k, i, r)));
            }
            for k in ["u_responsiveness", "delay"] {
                rows.extend((0..21).map(|i| row(k, k, i, 0)));
            }
        }
    }
    runs_dataframe(&rows).unwrap()
}

fn bench(c: &mut Criterion) {
    let runs = table();
    assert_eq!(runs.height(), 2 * 4 * 673);
    let weights = Weights::v1();
    c.bench_function("score_runs_v1_2x4x673", |b| b.iter(|| score_runs(&runs, &weights).unwrap()));
    let scores = score_runs(&runs, &weights).unwrap();
    let table = ScoreTable::from_frame(&scores).unwrap();
    let nominal = nominal_runs(&runs).unwrap();
    c.bench_function("leaderboard_md_v1_2x4", |b| {
        b.iter(|| leaderboard_markdown(&table, &nominal, &weights, &ControllerInfos::new()))
    });
    c.bench_function("bar_chart_svg_4_controllers", |b| {
        b.iter(|| robustness_bar_chart_svg(&table, "acrobot").unwrap())
    });
    let outcomes = RunOutcomes::from_runs(&runs).unwrap();
    c.bench_function("leaderboard_rank_tests_v1_2x4", |b| {
        b.iter(|| {
            let infos = ControllerInfos::new();
            Leaderboard::build_tested(&table, &nominal, &weights, &infos, &Figures::new(), Some(&outcomes))
        })
    });
    // a real run table, e.g. `DPBENCH_RUNS=results/robustness/runs.parquet` of the full robustness
    // scenario: the scores with their intervals (default resamples) and the tested board
    if let Ok(path) = std::env::var("DPBENCH_RUNS") {
        let runs = read_parquet(std::path::Path::new(&path)).unwrap();
        let weights = Weights::v1();
        c.bench_function("score_runs_with_intervals_DPBENCH_RUNS", |b| b.iter(|| score_runs(&runs, &weights).unwrap()));
        let table = ScoreTable::from_frame(&score_runs(&runs, &weights).unwrap()).unwrap();
        let nominal = nominal_runs(&runs).unwrap();
        let outcomes = RunOutcomes::from_runs(&runs).unwrap();
        c.bench_function("leaderboard_rank_tests_DPBENCH_RUNS", |b| {
            b.iter(|| {
                let infos = ControllerInfos::new();
                Leaderboard::build_tested(&table, &nominal, &weights, &infos, &Figures::new(), Some(&outcomes))
            })
        });
    }
    let dir = tempfile::tempdir().unwrap();
    c.bench_function("criterion_plots_2x5_svg_files", |b| b.iter(|| write_criterion_plots(dir.path(), &runs).unwrap()));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
