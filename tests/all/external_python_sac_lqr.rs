//! The numpy SAC+LQR example submission (`examples/python_sac_lqr/`, protocol 2) against the built-in
//! `sac_lqr` on a part of the robustness scenario. As shipped (`--exact`) it sums in the built-in's order
//! with libm's tanh: every run's metrics equal the built-in's bit for bit. Its fast mode
//! (`tests/fixtures/external/python_sac_lqr_fast`: one BLAS matrix product per layer, numpy's tanh) sums in
//! another order, so torques differ in the last bits: nominal metrics within 1e-6 relative, nominal
//! successes equal, and the runs whose success differs elsewhere counted (and bounded). Without python3
//! and numpy it skips visibly, or fails under CI (`common::python`).

use crate::common;

use common::python::python3_or_skip;
use common::{fixture, tempdir};
use dpbench::bench::{expand, run_plan, Scenario};
use dpbench::score::{Metrics, RunRow};

/// Whether python3 with numpy is here; without, `test` is skipped visibly (never under CI, which installs both).
fn numpy_or_skip(test: &str) -> bool {
    if !python3_or_skip(test) {
        return false;
    }
    let numpy = std::process::Command::new("python3").args(["-c", "import numpy"]).status().is_ok_and(|s| s.success());
    if !numpy {
        assert!(std::env::var_os("CI").is_none(), "numpy is missing under CI (.ci/run installs it)");
        eprintln!("SKIPPED {test}: numpy not installed");
    }
    numpy
}

/// The largest relative difference between two runs' metrics (0 where both are equal, infinities included).
fn max_relative_difference(a: &Metrics, b: &Metrics) -> f64 {
    let pairs = [
        (a.swingup_time_s, b.swingup_time_s),
        (a.energy_j, b.energy_j),
        (a.max_torque_nm, b.max_torque_nm),
        (a.integrated_torque_nms, b.integrated_torque_nms),
        (a.torque_cost, b.torque_cost),
        (a.torque_smoothness_nm, b.torque_smoothness_nm),
        (a.velocity_cost, b.velocity_cost),
        (a.cost, b.cost),
    ];
    pairs.iter().map(|&(x, y)| if x == y { 0.0 } else { (x - y).abs() / x.abs().max(y.abs()) }).fold(0.0, f64::max)
}

#[test]
fn the_numpy_sac_lqr_submission_runs_like_the_built_in_sac_lqr() {
    if !numpy_or_skip("the_numpy_sac_lqr_submission_runs_like_the_built_in_sac_lqr") {
        return;
    }
    let logs = tempdir();
    let scenario = Scenario::load_with_logs(&fixture("scenarios/python_sac_lqr.toml"), Some(logs.path())).unwrap();
    let sweep = run_plan(&scenario, &expand(&scenario), 2).unwrap();
    let rows = |c: &str| -> Vec<&RunRow> { sweep.rows.iter().filter(|r| r.controller == c).collect() };
    let builtin = rows("sac_lqr");
    assert!(builtin.len() >= 30, "the fixture scenario has {} runs per controller", builtin.len());
    for name in ["python_sac_lqr", "python_sac_lqr_fast"] {
        let numpy = rows(name);
        assert_eq!(numpy.len(), builtin.len(), "{name}");
        let (mut flips, mut identical, mut nominal_worst) = (0, 0, 0.0_f64);
        for (b, p) in builtin.iter().zip(&numpy) {
            let run = format!("{name}: {} {} {} #{}", b.robot, b.criterion, b.value, b.value_index);
            assert_eq!((&p.robot, &p.criterion, p.value_index), (&b.robot, &b.criterion, b.value_index), "{run}");
            assert_eq!(p.failure_reason, None, "{run}");
            flips += usize::from(p.success != b.success);
            identical += usize::from(p.metrics == b.metrics);
            if b.criterion == "nominal" {
                assert_eq!(p.success, b.success, "{run}");
                let d = max_relative_difference(&b.metrics, &p.metrics);
                assert!(d <= 1e-6, "{run}: metrics differ by {d:e} relative\n{:?}\n{:?}", b.metrics, p.metrics);
                nominal_worst = nominal_worst.max(d);
            }
        }
        eprintln!(
            "{name}: {flips} of {} runs flip success, {identical} have bit-identical metrics; nominal metrics \
             differ by at most {nominal_worst:e} relative",
            builtin.len()
        );
        if name == "python_sac_lqr" {
            assert_eq!(identical, builtin.len(), "--exact sums in the built-in's order");
        } else {
            // last-bit differences flip only runs on the edge of success: a handful, not a different policy
            assert!(flips * 10 <= builtin.len(), "{flips} of {} runs flip", builtin.len());
        }
    }
}

/// With a policy trained with history (`tests/fixtures/python_sac_lqr_history`: history = 2, 10 ms apart),
/// the numpy example (`--exact`, config.json's `history`) keeps the built-in's ring of past observations and
/// actions: every run's metrics equal the built-in's bit for bit, from rest (the SAC stage throughout) and
/// from near the top (LQR first; with delay the stages alternate, so the SAC stage resumes after gaps: a numpy
/// client that did not refill its history after a gap fails the `top` delay runs).
#[test]
fn with_a_history_policy_the_numpy_example_runs_like_the_built_in() {
    if !numpy_or_skip("with_a_history_policy_the_numpy_example_runs_like_the_built_in") {
        return;
    }
    for start in ["rest", "top"] {
        let logs = tempdir();
        let path = fixture(format!("scenarios/python_sac_lqr_history_{start}.toml"));
        let scenario = Scenario::load_with_logs(&path, Some(logs.path())).unwrap();
        let sweep = run_plan(&scenario, &expand(&scenario), 2).unwrap();
        let rows = |c: &str| -> Vec<&RunRow> { sweep.rows.iter().filter(|r| r.controller == c).collect() };
        let (builtin, numpy) = (rows("sac_lqr_history"), rows("numpy_sac_lqr_history"));
        assert!(builtin.len() >= 12 && numpy.len() == builtin.len(), "{start}: {} runs", builtin.len());
        for (b, p) in builtin.iter().zip(&numpy) {
            let run = format!("{start}: {} {} #{}", b.criterion, b.value, b.value_index);
            assert_eq!((&p.criterion, p.value_index), (&b.criterion, b.value_index), "{run}");
            assert_eq!(p.failure_reason, None, "{run}");
            assert_eq!(p.metrics, b.metrics, "{run}");
            assert_eq!(p.success, b.success, "{run}");
        }
        // the runs differ from each other (the history policy acts; not one constant torque everywhere)
        assert!(builtin.iter().any(|r| r.metrics != builtin[0].metrics), "{start}");
    }
}
