//! The numpy SAC+LQR example submission (`examples/python_sac_lqr/`, protocol 2, batches of 64) against
//! the built-in `sac_lqr` on a part of the robustness scenario: nominal metrics within 1e-6 relative, and
//! the runs whose success differs counted (the example sums the hidden layers in the built-in's order, so
//! it should be none). Without python3 and numpy it skips visibly, or fails under CI (`common::python`).

mod common;

use common::python::python3_or_skip;
use common::{fixture, tempdir};
use dpbench::bench::{expand, run_plan, Scenario};
use dpbench::score::RunRow;

fn numpy() -> bool {
    std::process::Command::new("python3").args(["-c", "import numpy"]).status().is_ok_and(|s| s.success())
}

#[test]
fn the_numpy_sac_lqr_submission_runs_like_the_built_in_sac_lqr() {
    if !python3_or_skip("the_numpy_sac_lqr_submission_runs_like_the_built_in_sac_lqr") {
        return;
    }
    if !numpy() {
        assert!(std::env::var_os("CI").is_none(), "numpy is missing under CI (.ci/run installs it)");
        eprintln!("SKIPPED the_numpy_sac_lqr_submission_runs_like_the_built_in_sac_lqr: numpy not installed");
        return;
    }
    let logs = tempdir();
    let scenario = Scenario::load_with_logs(&fixture("scenarios/python_sac_lqr.toml"), Some(logs.path())).unwrap();
    let sweep = run_plan(&scenario, &expand(&scenario), 2).unwrap();
    let rows = |c: &str| -> Vec<&RunRow> { sweep.rows.iter().filter(|r| r.controller == c).collect() };
    let (builtin, numpy) = (rows("sac_lqr"), rows("python_sac_lqr"));
    assert_eq!(numpy.len(), builtin.len());
    let mut flips = 0;
    let mut identical = 0;
    for (b, p) in builtin.iter().zip(&numpy) {
        let run = format!("{} {} {} #{}", b.robot, b.criterion, b.value, b.value_index);
        assert_eq!(p.failure_reason, None, "{run}");
        flips += usize::from(p.success != b.success);
        identical += usize::from(p.metrics == b.metrics);
        if b.criterion == "nominal" {
            assert_eq!(p.success, b.success, "{run}");
            let (mb, mp) = (&b.metrics, &p.metrics);
            for (name, x, y) in [("energy", mb.energy_j, mp.energy_j), ("torque cost", mb.torque_cost, mp.torque_cost)]
            {
                assert!((x - y).abs() <= 1e-6 * x.abs(), "{run} {name}: {x} vs {y}");
            }
        }
    }
    eprintln!("{flips} of {} runs flip success; {identical} have bit-identical metrics", builtin.len());
    assert_eq!(flips, 0, "the example sums in the built-in's order");
}
