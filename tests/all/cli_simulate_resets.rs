//! `dpbench simulate --resets` end to end: simulation v3 runs of the `energy_lqr` controller on the v3
//! model with a CSV schedule and with the reference's NumPy draws, the uptime line they print, and one
//! clear error line (exit 2) for a missing or garbled `--resets`.

use std::process::Output;

use crate::common;

use common::{dpbench, ok, tempdir};
use dpbench::sim::{DrawParams, ResetSource};

const V3_MODEL: &str = "scenarios/models/design_C.1_model_1.1_v3.toml";

/// `dpbench simulate` of `controllers/<robot>/<controller>.toml` on the v3 model with `extra` arguments,
/// writing the trace into a temporary folder.
fn simulate(robot: &str, controller: &str, extra: &[&str]) -> Output {
    let dir = tempdir();
    let out = dir.path().join("trace.csv");
    let ctl = format!("controllers/{robot}/{controller}.toml");
    let mut args = vec!["simulate", "--model", V3_MODEL, "--robot", robot, "--controller", &ctl];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    dpbench(&args)
}

/// The line `uptime … s, … swing-ups, RealAI v3 …` of a run's output.
fn uptime_line(stdout: &str) -> &str {
    stdout.lines().find(|l| l.starts_with("uptime ")).unwrap_or_else(|| panic!("no uptime line in:\n{stdout}"))
}

/// (uptime s, swing-ups, RealAI v3) read back from the uptime line.
fn uptime_numbers(line: &str) -> (f64, u32, f64) {
    let w: Vec<&str> = line.split_whitespace().collect();
    assert_eq!((w[0], w[2], w[4], w[5], w[6]), ("uptime", "s,", "swing-ups,", "RealAI", "v3"), "{line}");
    (w[1].parse().unwrap(), w[3].parse().unwrap(), w[7].parse().unwrap())
}

#[test]
fn a_numpy_seed_schedule_runs_60_s_and_prints_uptime_swingups_and_score() {
    let stdout = ok(&simulate("pendubot", "energy_lqr", &["--resets", "numpy-seed-icra2025:777"]));
    assert!(stdout.contains("steps: 30000"), "60 s by default with --resets: {stdout}");
    assert!(stdout.contains("resets: 15 run, "), "{stdout}");
    // dpbench's own figure for this schedule (docs/controllers.md, energy_lqr): a regression pin
    assert_eq!(uptime_line(&stdout), "uptime 29.304 s, 21 swing-ups, RealAI v3 0.488");
    // the current draw is another schedule
    let current = ok(&simulate("pendubot", "energy_lqr", &["--resets", "numpy-seed:777"]));
    assert_ne!(uptime_line(&current), uptime_line(&stdout));
    // without --resets: no uptime line, the 10-s default
    let plain = ok(&simulate("pendubot", "energy_lqr", &[]));
    assert!(plain.contains("steps: 5000") && !plain.contains("uptime"), "{plain}");
}

#[test]
fn a_csv_schedule_is_replayed_exactly() {
    let dir = tempdir();
    // the draw above written as a CSV file gives the same run
    let schedule = ResetSource::NumpySeedIcra2025(333).resolve(&DrawParams::default()).unwrap();
    let csv = dir.path().join("resets.csv");
    std::fs::write(&csv, schedule.to_csv()).unwrap();
    let from_csv = ok(&simulate("acrobot", "energy_lqr", &["--resets", csv.to_str().unwrap()]));
    let drawn = ok(&simulate("acrobot", "energy_lqr", &["--resets", "numpy-seed-icra2025:333"]));
    assert_eq!(uptime_line(&from_csv), uptime_line(&drawn));
    // a hand-made schedule: two resets in 8 s, each 100 or 101 steps of the reset controller
    let two = dir.path().join("two.csv");
    std::fs::write(&two, "t,q1,q2\n2.0,0.5,-1.0\n5.5,-2.0,3.0\n").unwrap();
    let stdout = ok(&simulate("acrobot", "energy_lqr", &["--resets", two.to_str().unwrap(), "--t-final", "8"]));
    let line = stdout.lines().find(|l| l.starts_with("resets: ")).unwrap();
    let steps: usize = line.split_whitespace().nth(3).unwrap().parse().unwrap();
    assert!(line.starts_with("resets: 2 run, ") && (200..=202).contains(&steps), "{line}");
    let (uptime, swingups, score) = uptime_numbers(uptime_line(&stdout));
    assert!(swingups >= 1 && uptime > 0.0 && uptime < 8.0, "{stdout}");
    assert!((score - uptime / 8.0).abs() < 1e-3, "RealAI v3 = uptime / t_final: {stdout}");
}

#[test]
fn a_missing_or_garbled_resets_source_is_one_error_line_with_exit_code_2() {
    let dir = tempdir();
    let missing = dir.path().join("nowhere.csv");
    let no_columns = dir.path().join("columns.csv");
    std::fs::write(&no_columns, "time,a,b\n1,2,3\n").unwrap();
    let cases: [(&str, &str); 5] = [
        (missing.to_str().unwrap(), "nowhere.csv: cannot read"),
        ("numpy-seed:seven", "the seed `seven` is not an integer"),
        ("numpy-seed-icra2025:4294967296", "is outside 0 ..= 4294967295"),
        ("", "empty reset source"),
        (no_columns.to_str().unwrap(), "no `t` column (expected the header `t,q1,q2`)"),
    ];
    for (source, what) in cases {
        let o = simulate("acrobot", "lqr", &["--resets", source]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{source}: {err}");
        assert_eq!(err.lines().count(), 1, "{source}: {err}");
        assert!(err.starts_with("error: --resets: ") && err.contains(what), "{source}: {err}");
        assert!(o.stdout.is_empty(), "{source}: nothing simulated");
    }
    let err = String::from_utf8_lossy(&simulate("acrobot", "lqr", &["--resets", "nowhere"]).stderr).to_string();
    assert!(err.contains("expected `numpy-seed:S`, `numpy-seed-icra2025:S` or a CSV file"), "{err}");
    // a CSV schedule has no count to choose
    let o = simulate("acrobot", "lqr", &["--resets", no_columns.to_str().unwrap(), "--reset-count", "3"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!((o.status.code(), err.lines().count()), (Some(2), 1), "{err}");
    assert!(err.starts_with("error: --reset-count: only for drawn schedules"), "{err}");
}
