//! `dpbench simulate` end to end: the real binary on the shipped models.

use std::path::Path;

use crate::common;

use common::{dpbench, root, tempdir};

fn read_rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path).unwrap().lines().map(|l| l.split(',').map(String::from).collect()).collect()
}

#[test]
fn simulate_writes_a_trace_and_prints_success() {
    let dir = tempdir();
    let out = dir.path().join("trace.csv");
    let o = dpbench(&[
        "simulate",
        "--model",
        "scenarios/models/design_A.0_model_2.0_leaderboard.toml",
        "--robot",
        "pendubot",
        "--controller",
        "controllers/common/zero.toml",
        "--t-final",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("success v1 (any state in the goal box): false"), "{stdout}");
    assert!(stdout.contains("swing-up time: none"), "{stdout}");
    let rows = read_rows(&out);
    assert_eq!(rows[0].join(","), "t,q1_meas,q2_meas,dq1_meas,dq2_meas,q1,q2,dq1,dq2,u1_cmd,u2_cmd,u1,u2");
    assert_eq!(rows.len(), 1 + 1502, "1501 steps + final row");
    let last = rows.last().unwrap();
    assert_eq!(&last[1..5], &["nan", "nan", "nan", "nan"]);
    assert_eq!(&last[9..], &["nan", "nan", "nan", "nan"]);
    assert_eq!(last[5], "0.0", "hanging at rest stays at rest");
}

#[test]
fn replaying_a_trace_reproduces_it_and_parquet_works() {
    let dir = tempdir();
    let first = dir.path().join("first.csv");
    let model = "scenarios/models/design_C.0_model_3.0_leaderboard.toml";
    // a noisy, delayed run of the zero controller: the torques come from noise alone
    let o = dpbench(&[
        "simulate",
        "--model",
        model,
        "--robot",
        "acrobot",
        "--controller",
        "controllers/common/zero.toml",
        "--t-final",
        "2",
        "--torque-noise",
        "0.8",
        "--seed",
        "5",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // replay the commanded torques (all zero) would be trivial; replay a recording of applied torques instead
    let applied = dir.path().join("applied.csv");
    let rows = read_rows(&first);
    let mut text = String::from("t,u1,u2\n");
    for r in &rows[1..] {
        text.push_str(&format!("{},{},{}\n", r[0], r[11], r[12]));
    }
    std::fs::write(&applied, text).unwrap();
    let ctl = dir.path().join("replay.toml");
    std::fs::write(&ctl, "type = \"replay\"\ntrace = \"applied.csv\"\n").unwrap();
    let second = dir.path().join("second.parquet");
    let o = dpbench(&[
        "simulate",
        "--model",
        model,
        "--robot",
        "acrobot",
        "--controller",
        ctl.to_str().unwrap(),
        "--t-final",
        "2",
        "--out",
        second.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::metadata(&second).unwrap().len() > 1000);
    let third = dir.path().join("third.csv");
    let o = dpbench(&[
        "simulate",
        "--model",
        model,
        "--robot",
        "acrobot",
        "--controller",
        ctl.to_str().unwrap(),
        "--t-final",
        "2",
        "--out",
        third.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let replayed = read_rows(&third);
    assert_eq!(replayed.len(), rows.len());
    // The response stage `u_last + 1·(u_cmd − u_last)` is applied literally (as the reference does),
    // which can differ from `u_cmd` in the last bit; over 2 s that stays far below 1e-12.
    for (a, b) in rows[1..].iter().zip(&replayed[1..]) {
        for i in 5..9 {
            let (x, y): (f64, f64) = (a[i].parse().unwrap(), b[i].parse().unwrap());
            assert!((x - y).abs() <= 1e-12, "true states reproduced: {x} vs {y}");
        }
    }
}

#[test]
fn bad_input_is_one_error_line_with_exit_code_2() {
    let dir = tempdir();
    let bad_model = dir.path().join("bad.toml");
    std::fs::write(
        &bad_model,
        std::fs::read_to_string(root().join("scenarios/models/design_C.0_model_3.0.toml"))
            .unwrap()
            .replace("m2 = ", "m2 = -"),
    )
    .unwrap();
    let out = dir.path().join("t.csv");
    let o = dpbench(&[
        "simulate",
        "--model",
        bad_model.to_str().unwrap(),
        "--robot",
        "acrobot",
        "--controller",
        "controllers/common/zero.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("bad.toml") && err.contains("key `m2`"), "{err}");
    assert!(!out.exists(), "nothing written");
    let ctl = dir.path().join("c.toml");
    std::fs::write(&ctl, "type = \"zero\"\ncolour = \"red\"\n").unwrap();
    let o = dpbench(&[
        "simulate",
        "--model",
        "scenarios/models/design_C.0_model_3.0.toml",
        "--robot",
        "acrobot",
        "--controller",
        ctl.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("c.toml") && err.contains("key `colour`: unknown key"), "{err}");
}
