//! The Python LQR example submission (`examples/python_lqr/`) over the external protocol scores
//! like the built-in LQR, on the part of the stabilisation scenario where the built-in LQR
//! scores strictly between 0 and 1. Without `python3` it skips visibly, or fails under CI
//! (`common::python`).

use std::path::{Path, PathBuf};

use crate::common;

use common::python::python3_or_skip;
use common::{fixture, tempdir};
use dpbench::bench::{expand, filter, run_plan, Only, Scenario};
use dpbench::score::{runs_dataframe, score_runs, RunRow, ScoreTable};

#[test]
fn the_python_lqr_submission_scores_like_the_built_in_lqr() {
    if !python3_or_skip("the_python_lqr_submission_scores_like_the_built_in_lqr") {
        return;
    }
    let logs = tempdir();
    let path = fixture("scenarios/stabilization_python_lqr.toml");
    let scenario = Scenario::load_with_logs(&path, Some(logs.path())).unwrap();
    let sweep = run_plan(&scenario, &expand(&scenario), 2).unwrap();
    let rows = |c: &str| -> Vec<&RunRow> { sweep.rows.iter().filter(|r| r.controller == c).collect() };
    let (builtin, python) = (rows("lqr"), rows("python_lqr"));
    assert_eq!(builtin.len(), 2 * (1 + 21 + 21));
    assert_eq!(python.len(), builtin.len());
    for (b, p) in builtin.iter().zip(&python) {
        let run = format!("{} {} {} #{}", b.robot, b.criterion, b.value, b.value_index);
        assert_eq!((&p.robot, &p.criterion, p.value_index), (&b.robot, &b.criterion, b.value_index));
        assert_eq!(p.failure_reason, None, "{run}");
        // Same design up to the rounding of two Riccati solvers (≈1e-12 relative in K), and the
        // torques cross the pipe bit for bit: the runs agree in their outcome and, far from the
        // edge of success, in their metrics to 1e-6 relative.
        assert_eq!(p.success, b.success, "{run}");
        if b.criterion == "nominal" {
            let (mb, mp) = (&b.metrics, &p.metrics);
            for (name, x, y) in [("energy", mb.energy_j, mp.energy_j), ("torque cost", mb.torque_cost, mp.torque_cost)]
            {
                assert!((x - y).abs() <= 1e-6 * x.abs(), "{run} {name}: {x} vs {y}");
            }
        }
    }
    let scores =
        ScoreTable::from_frame(&score_runs(&runs_dataframe(&sweep.rows).unwrap(), &scenario.weights).unwrap()).unwrap();
    for robot in ["acrobot", "pendubot"] {
        for key in ["u_responsiveness", "delay", "robustness"] {
            let b = scores.get(robot, "lqr", key).unwrap();
            let p = scores.get(robot, "python_lqr", key).unwrap();
            assert_eq!(p, b, "{robot} {key}");
        }
    }
    // where the comparison has teeth: the built-in LQR neither always fails nor always succeeds
    // (the pendubot's torque response is 100 %)
    for (robot, key) in [("acrobot", "u_responsiveness"), ("acrobot", "delay"), ("pendubot", "delay")] {
        let b = scores.get(robot, "lqr", key).unwrap();
        assert!(0.0 < b && b < 1.0, "{robot} {key}: the built-in LQR scores {b}, not strictly inside (0, 1)");
    }
    let identical = builtin.iter().zip(&python).filter(|(b, p)| b.metrics == p.metrics).count();
    eprintln!("{identical} of {} runs have bit-identical metrics", builtin.len());
    // The submission honours reset, so one thread (one process serving every run in order) gives
    // the rows of two (two processes, runs shared out by scheduling).
    let only: [Only; 2] = ["controller=python_lqr".parse().unwrap(), "robot=acrobot".parse().unwrap()];
    let one = run_plan(&scenario, &filter(expand(&scenario), &scenario, &only), 1).unwrap();
    let key = |rows: Vec<&RunRow>| rows.iter().map(|r| format!("{r:?}")).collect::<Vec<_>>();
    let two = python.iter().copied().filter(|r| r.robot == "acrobot").collect();
    let (one, two) = (key(one.rows.iter().collect()), key(two));
    let first_difference = one.iter().zip(&two).find(|(a, b)| a != b);
    assert!(one == two, "1 and 2 threads give different rows; first difference: {first_difference:#?}");
    let log: PathBuf = logs.path().join("python_lqr.acrobot.stderr.log");
    assert!(Path::new(&log).is_file(), "the submission's stderr is logged beside the results");
}

/// The example served run by run (protocol 1) and in lockstep batches (protocol 2, batches of 8 in
/// binary framing with numpy if installed, of 5 in JSON framing with the standard library only) gives the
/// same rows of `runs.parquet`, bit for bit, on every criterion that draws from a run's seed.
#[test]
fn the_python_lqr_submission_gives_the_same_rows_under_protocols_1_and_2() {
    if !python3_or_skip("the_python_lqr_submission_gives_the_same_rows_under_protocols_1_and_2") {
        return;
    }
    let logs = tempdir();
    let path = fixture("scenarios/python_lqr_protocols.toml");
    let scenario = Scenario::load_with_logs(&path, Some(logs.path())).unwrap();
    let sweep = run_plan(&scenario, &expand(&scenario), 2).unwrap();
    let rows = |c: &str| -> Vec<RunRow> { sweep.rows.iter().filter(|r| r.controller == c).cloned().collect() };
    let v1 = rows("python_lqr");
    assert!(v1.len() > 20 && v1.iter().any(|r| r.success) && v1.iter().any(|r| !r.success), "{}", v1.len());
    for name in ["python_lqr_v2", "python_lqr_v2json"] {
        let v2 = rows(name);
        assert_eq!(v2.len(), v1.len(), "{name}");
        for (a, b) in v1.iter().zip(v2) {
            let b = RunRow { controller: a.controller.clone(), ..b };
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "{name}");
        }
    }
    for (name, how) in
        [("python_lqr_v2", "protocol 2, binary framing"), ("python_lqr_v2json", "protocol 2, JSON framing, no numpy")]
    {
        let log = std::fs::read_to_string(logs.path().join(format!("{name}.acrobot.stderr.log"))).unwrap();
        assert!(log.contains(how), "{name}: {log}");
    }
}
