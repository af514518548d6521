//! Logged real-robot experiments (`docs/hardware.md`): the four sample logs of the reference
//! (tests/fixtures/hardware, BSD-3, DFKI RIC) reproduce the reference's own per-experiment numbers,
//! `score-logs` writes a scenario's outputs (runs, scores, board, reference CSV, site pages) with
//! the hardware columns, bad logs get one line naming file and line without stopping the others,
//! a hardware scenario file scores through `run`, `score` and `check`, `site` takes hardware and
//! simulation reports together, and `--simulate` writes the gap table and overlay plots.

use std::path::Path;

use crate::common;

use common::{dpbench, fixture, ok, root, tempdir};
use dpbench::hardware::score_folder;
use dpbench::model::Robot;
use dpbench::report::read_parquet;
use dpbench::schema::HardwareStage;
use dpbench::score::RunRow;

/// The reference's per-experiment values of the four sample logs (its `scores_v2.csv`, written by
/// `leaderboard/<robot>/<stage>/create_leaderboard.py` at 1e8544e, full precision; copied in
/// /work/shared/reference-data/hardware/README.md): success, swing-up time, energy, torque cost,
/// smoothness, velocity cost, RealAI.
const REFERENCE: [(&str, &str, HardwareStage, &str, [f64; 7]); 4] = [
    (
        "acrobot/real_hardware_v2",
        "acrobot",
        HardwareStage::V2,
        "ilqr_tvlqr_lqr",
        [
            1.0,
            4.029878854751587,
            13.715187302964896,
            3.766054295517793,
            0.08859365664815709,
            109.6956954801785,
            0.5879683591379496,
        ],
    ),
    (
        "acrobot/real_hardware_v2",
        "acrobot",
        HardwareStage::V2,
        "MC-PILCO",
        [
            1.0,
            1.5255897045135498,
            18.55457783434688,
            12.714985990052758,
            0.6729487057627638,
            121.58189418959353,
            0.4819483865983839,
        ],
    ),
    (
        "pendubot/real_hardware_v2",
        "pendubot",
        HardwareStage::V2,
        "sac_lqr",
        [0.0, f64::INFINITY, 19.743063343286533, 15.111872951091474, 2.130652067361425, 117.1711014064866, 0.0],
    ),
    (
        "pendubot/real_hardware_perturbed_v2",
        "pendubot",
        HardwareStage::PerturbedV2,
        "ilqr_tvlqr_lqr",
        [0.0, f64::INFINITY, 40.457220278594036, 17.01672239168458, 0.40673883936593924, 326.7365971796975, 0.0],
    ),
];

/// Relative agreement `1e-9`: the reference sums with NumPy's pairwise summation and a two-pass
/// standard deviation, dpbench sequentially and with Welford's update; over ≤ 5000 rows the rounding
/// differences are ~1e-13 relative, far inside the bound the issue sets.
fn close(a: f64, b: f64) -> bool {
    if a.is_infinite() || b.is_infinite() {
        return a == b;
    }
    (a - b).abs() <= 1e-9 * b.abs().max(f64::MIN_POSITIVE)
}

#[test]
fn the_sample_logs_reproduce_the_references_numbers_to_1e_9() {
    for (dir, robot, stage, controller, want) in REFERENCE {
        let robot: Robot = robot.parse().unwrap();
        let s = score_folder(&fixture("hardware").join(dir), robot, stage, u64::MAX).unwrap();
        let row: &RunRow = s.rows.iter().find(|r| r.controller == controller).unwrap_or_else(|| panic!("{controller}"));
        let m = &row.metrics;
        let got = [
            f64::from(u8::from(m.swingup_success)),
            if m.swingup_success { m.swingup_time_s } else { f64::INFINITY },
            m.energy_j,
            m.torque_cost,
            m.torque_smoothness_nm,
            m.velocity_cost,
            row.hardware.as_ref().unwrap().realai,
        ];
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(close(*g, w), "{dir}/{controller} value {i}: {g} vs reference {w}");
        }
        // the failed pendubot logs end early: swing-up time +∞ as the reference's
        if want[0] == 0.0 {
            assert!(m.swingup_time_s.is_infinite(), "{}", m.swingup_time_s);
        }
    }
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn score_logs(dir: &Path, robot: &str, stage: &str, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args =
        vec!["score-logs", dir.to_str().unwrap(), "--robot", robot, "--stage", stage, "--out", out.to_str().unwrap()];
    args.extend(extra);
    dpbench(&args)
}

#[test]
fn score_logs_writes_a_scenarios_outputs_with_the_hardware_columns() {
    let tmp = tempdir();
    let out = tmp.path().join("acrobot");
    ok(&score_logs(&fixture("hardware/acrobot/real_hardware_v2"), "acrobot", "real_hardware_v2", &out, &[]));
    let runs = read_parquet(&out.join("runs.parquet")).unwrap();
    assert_eq!(runs.height(), 2);
    let s = |c: &str| runs.column(c).unwrap().str().unwrap().iter().map(|v| v.unwrap().to_string()).collect::<Vec<_>>();
    assert_eq!(s("scenario"), ["real_hardware_v2"; 2]);
    assert_eq!(s("version"), ["v2"; 2]);
    assert_eq!(s("criterion"), ["hardware"; 2]);
    assert_eq!(s("controller"), ["ilqr_tvlqr_lqr", "MC-PILCO"]);
    assert_eq!(s("experiment"), ["experiment01"; 2]);
    assert_eq!(s("source"), ["ilqr_tvlqr_lqr/experiment01/trajectory.csv", "mcpilco/experiment01/trajectory.csv"]);
    let realai: Vec<f64> = runs.column("realai").unwrap().f64().unwrap().into_no_null_iter().collect();
    assert!(close(realai[1], 0.4819483865983839), "{realai:?}");
    // scores: best, average, successes and experiments per controller
    let scores = dpbench::score::ScoreTable::from_frame(&read_parquet(&out.join("scores.parquet")).unwrap()).unwrap();
    assert_eq!(scores.get("acrobot", "MC-PILCO", "experiments"), Some(1.0));
    assert_eq!(scores.get("acrobot", "MC-PILCO", "swingup_successes"), Some(1.0));
    assert_eq!(scores.get("acrobot", "MC-PILCO", "realai_best"), scores.get("acrobot", "MC-PILCO", "realai_average"));
    // the board in the reference's hardware columns
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(md.contains("### Real-robot experiments"), "{md}");
    assert!(md.contains("| Rank | Controller | Short Controller Description | Swingup Success | Swingup Time [s] | Energy [J] | Torque Cost [N²m²] | Torque Smoothness [Nm] | Velocity Cost [m²/s²] | Best RealAI Score | Average RealAI Score | Username |"), "{md}");
    assert!(md.contains("| 1 | ilqr_tvlqr_lqr | Stabilization of iLQR trajectory with time-varying LQR. | 1/1 | 4.03 | 13.72 | 3.77 | 0.089 | 109.70 | 0.588 | 0.588 | fwiebe |"), "{md}");
    let csv = std::fs::read_to_string(out.join("leaderboard_acrobot.csv")).unwrap();
    assert!(csv.starts_with("Controller,Short Controller Description,Swingup Success,Swingup Time [s],Energy [J],Torque Cost[N²m²],Torque Smoothness [Nm],Velocity Cost [m²/s²],Best RealAI Score,Average RealAI Score,Username,Data\n"), "{csv}");
    // a page per controller with its best experiment animated from the log
    let page = std::fs::read_to_string(out.join("controller_acrobot_MC-PILCO.html")).unwrap();
    assert!(page.contains("id=\"trace-data\"") && page.contains("Best experiment (experiment01"), "{page}");
    // its download says what the file is: the logged experiment, not a simulated nominal run
    assert!(page.contains("best experiment&#39;s log (experiment01, CSV, reference trajectory columns)"), "{page}");
    assert!(!page.contains("nominal trace"), "{page}");
    // the time series names the logged experiment and marks its swing-up (4.03 s on the board)
    let svg = std::fs::read_to_string(out.join("timeseries_acrobot_ilqr_tvlqr_lqr.svg")).unwrap();
    assert!(svg.contains("best experiment (experiment01, as logged)") && !svg.contains("nominal run"), "{svg}");
    assert!(svg.contains("swing-up"), "{svg}");
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("real_hardware_v2") && index.contains("(weight 1, norm 100)"), "{index}");
}

#[test]
fn missing_description_files_fall_back_to_the_folder_name_with_a_note() {
    let tmp = tempdir();
    let out = tmp.path().join("p");
    let o = score_logs(&fixture("hardware/pendubot/real_hardware_v2"), "pendubot", "real_hardware_v2", &out, &[]);
    ok(&o);
    assert!(
        stderr(&o)
            .contains("sac_lqr: no name.txt, username.txt, short_description.txt; using the folder name `sac_lqr`"),
        "{}",
        stderr(&o)
    );
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(md.contains("`sac_lqr`: no name.txt, username.txt, short_description.txt in its folder"), "{md}");
    assert!(md.contains("| 1 | sac_lqr |  | 0/1 | — |"), "{md}");
}

/// A log header and rows `t, q1, q2, 0, 0, u1, u2` (extra columns in between, as real logs have).
fn write_log(path: &Path, rows: &[[f64; 5]]) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let mut s = String::from("time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,pos_des1,tau_con1,tau_con2,tau_pert1\n");
    for r in rows {
        s.push_str(&format!("{},{},{},0.5,0,9,{},{},0\n", r[0], r[1], r[2], r[3], r[4]));
    }
    std::fs::write(path, s).unwrap();
}

/// A pendubot log of 11 s at 0.01 s: hanging until 2 s, then upright; 1 N·m on the shoulder.
fn swing_up_log(path: &Path) -> Vec<[f64; 5]> {
    let rows: Vec<[f64; 5]> = (0..1101)
        .map(|k| {
            let t = k as f64 * 0.01;
            let q1 = if t < 2.0 { 0.0 } else { std::f64::consts::PI };
            [t, q1, 0.0, 1.0, 0.0]
        })
        .collect();
    write_log(path, &rows);
    rows
}

#[test]
fn real_hardware_v1_scores_made_logs_with_the_v1_formula_and_failures_zero() {
    let tmp = tempdir();
    let logs = tmp.path().join("logs");
    let rows = swing_up_log(&logs.join("made/experiment01/trajectory.csv"));
    // an aborted run: 3 s of log, no swing-up (+∞), which the reference's v1 turns into NaN
    write_log(&logs.join("made/experiment02/trajectory.csv"), &rows[..301]);
    let s = score_folder(&logs, Robot::Pendubot, HardwareStage::V1, u64::MAX).unwrap();
    let (a, b) = (&s.rows[0], &s.rows[1]);
    assert!(a.metrics.swingup_success && (a.metrics.swingup_time_s - 2.0).abs() < 1e-12);
    assert!(b.metrics.swingup_time_s.is_infinite() && !b.success);
    // v1 by hand: 1 − (0.2·2/10 + 0.1·E/100 + 0.1·1/6 + 0.1·I/60 + 0.1·C/360 + 0.2·0/12 + 0.2·V/1000)
    let m = &a.metrics;
    let energy = std::f64::consts::PI; // one jump of π rad under 1 N·m
    let duration = 11.0;
    assert!((m.energy_j - energy).abs() < 1e-9 && (m.integrated_torque_nms - duration).abs() < 1e-9);
    assert!((m.velocity_cost - 0.25 * duration).abs() < 1e-9 && m.torque_smoothness_nm == 0.0);
    let want = 1.0
        - (0.2 * 2.0 / 10.0
            + 0.1 * energy / 100.0
            + 0.1 / 6.0
            + 0.1 * duration / 60.0
            + 0.1 * duration / 360.0
            + 0.2 * 0.25 * duration / 1000.0);
    let got = a.hardware.as_ref().unwrap().realai;
    assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    assert_eq!(b.hardware.as_ref().unwrap().realai, 0.0);
    // the board: 1/2, best = the first, average = half of it
    let out = tmp.path().join("out");
    ok(&score_logs(&logs, "pendubot", "real_hardware_v1", &out, &[]));
    let scores = dpbench::score::ScoreTable::from_frame(&read_parquet(&out.join("scores.parquet")).unwrap()).unwrap();
    assert!((scores.get("pendubot", "made", "realai_average").unwrap() - want / 2.0).abs() < 1e-12);
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    // v1 shows all seven metrics, as the reference's v1 hardware board
    assert!(
        md.contains("| Swingup Success | Swingup Time [s] | Energy [J] | Max. Torque [Nm] | Integrated Torque [Nms] |"),
        "{md}"
    );
    assert!(md.contains("| made |  | 1/2 | 2.00 |"), "{md}");
}

#[test]
fn bad_logs_get_one_line_each_and_do_not_stop_the_others() {
    let tmp = tempdir();
    let logs = tmp.path().join("logs");
    swing_up_log(&logs.join("c/experiment01/trajectory.csv"));
    let bad = logs.join("c/experiment02/trajectory.csv");
    write_log(&bad, &[[0.0, 0.0, 0.0, 1.0, 0.0], [0.1, f64::NAN, 0.0, 1.0, 0.0]]);
    let empty = logs.join("c/experiment03/trajectory.csv");
    std::fs::create_dir_all(empty.parent().unwrap()).unwrap();
    std::fs::write(&empty, "").unwrap();
    let out = tmp.path().join("out");
    let o = score_logs(&logs, "pendubot", "real_hardware_v2", &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let errors: Vec<String> = stderr(&o).lines().filter(|l| l.starts_with("error:")).map(String::from).collect();
    assert_eq!(errors.len(), 2, "{errors:?}");
    assert!(
        errors[0].contains(&format!("{}: line 3: column `pos_meas1`: NaN (expected a finite number)", bad.display())),
        "{errors:?}"
    );
    assert!(errors[1].contains(&format!("{}: empty file", empty.display())), "{errors:?}");
    let runs = read_parquet(&out.join("runs.parquet")).unwrap();
    assert_eq!(runs.height(), 3);
    let reasons = runs.column("failure_reason").unwrap().str().unwrap().clone();
    assert_eq!(reasons.null_count(), 1);
    assert!(reasons.get(1).unwrap().starts_with("bad log: "));
    let scores = dpbench::score::ScoreTable::from_frame(&read_parquet(&out.join("scores.parquet")).unwrap()).unwrap();
    assert_eq!(scores.get("pendubot", "c", "experiments"), Some(3.0));
    assert_eq!(scores.get("pendubot", "c", "swingup_successes"), Some(1.0));
    // a size bound below the log's size: refused before reading, the error says how to raise it
    let o = score_logs(&logs, "pendubot", "real_hardware_v2", &tmp.path().join("o2"), &["--max-log-mb", "0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("more than the bound of 0 bytes (raise it with --max-log-mb)"), "{}", stderr(&o));
    // not a logs folder: exit 2, one line
    let o = score_logs(&tmp.path().join("nope"), "pendubot", "real_hardware_v2", &tmp.path().join("o3"), &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope: cannot list"), "{}", stderr(&o));
}

#[test]
fn a_hardware_scenario_runs_scores_checks_and_joins_a_site() {
    let tmp = tempdir();
    let scenario = fixture("scenarios/hardware_v2.toml");
    let out = tmp.path().join("hw");
    ok(&dpbench(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()]));
    let first = read_parquet(&out.join("scores.parquet")).unwrap();
    let t = dpbench::score::ScoreTable::from_frame(&first).unwrap();
    assert_eq!(t.controllers("acrobot"), ["MC-PILCO", "ilqr_tvlqr_lqr"]);
    assert_eq!(t.controllers("pendubot"), ["sac_lqr"]);
    // `score` recomputes the same scores from runs.parquet alone
    let again = tmp.path().join("again");
    ok(&dpbench(&["score", out.join("runs.parquet").to_str().unwrap(), "--out", again.to_str().unwrap()]));
    let second = read_parquet(&again.join("scores.parquet")).unwrap();
    let values = |df: &polars::prelude::DataFrame| {
        df.column("value").unwrap().f64().unwrap().into_no_null_iter().collect::<Vec<_>>()
    };
    assert_eq!(values(&first), values(&second));
    // `check` against a baseline of itself passes
    let baseline = tmp.path().join("baseline.csv");
    let scores = out.join("scores.parquet");
    ok(&dpbench(&["check", "--update", "--baseline", baseline.to_str().unwrap(), scores.to_str().unwrap()]));
    ok(&dpbench(&["check", "--baseline", baseline.to_str().unwrap(), scores.to_str().unwrap()]));
    // a site of the hardware report and a simulation report together
    let smoke = tmp.path().join("smoke");
    ok(&dpbench(&["run", "scenarios/smoke.toml", "--out", smoke.to_str().unwrap()]));
    let site = tmp.path().join("site");
    ok(&dpbench(&["site", out.to_str().unwrap(), smoke.to_str().unwrap(), "--out", site.to_str().unwrap()]));
    let index = std::fs::read_to_string(site.join("index.html")).unwrap();
    assert!(index.contains("real_hardware_v2") && index.contains("smoke"), "{index}");
}

#[test]
fn simulate_writes_the_gap_table_and_an_overlay() {
    let tmp = tempdir();
    let out = tmp.path().join("a");
    let tvlqr = root().join("controllers/acrobot/tvlqr_v2.toml");
    let spec = format!("ilqr_tvlqr_lqr={}", tvlqr.display());
    ok(&score_logs(
        &fixture("hardware/acrobot/real_hardware_v2"),
        "acrobot",
        "real_hardware_v2",
        &out,
        &["--simulate", &spec],
    ));
    let gap = std::fs::read_to_string(out.join("gap.md")).unwrap();
    assert!(gap.contains("## acrobot: logs of `ilqr_tvlqr_lqr`, simulated `tvlqr_v2` (1 experiments)"), "{gap}");
    for q in ["| Swingup Successes | 1.000 |", "| Energy [J] | 13.715 |", "| RMS q1 [rad] |"] {
        assert!(gap.contains(q), "{q}: {gap}");
    }
    assert!(!gap.contains("MC-PILCO"), "only the named folder: {gap}");
    let csv = std::fs::read_to_string(out.join("gap.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 12, "{csv}");
    let svg = std::fs::read_to_string(out.join("overlay_acrobot_ilqr_tvlqr_lqr_tvlqr_v2.svg")).unwrap();
    let texts: Vec<&str> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| t.split_once('>')?.1.split_once("</text>"))
        .map(|t| t.0.trim())
        .collect();
    assert_eq!(texts.iter().filter(|t| **t == "simulated").count(), 3, "{texts:?}");
    assert_eq!(texts.iter().filter(|t| **t == "measured").count(), 3, "{texts:?}");
}
