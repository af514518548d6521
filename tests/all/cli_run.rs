//! `dpbench run` end to end on small scenarios, and its handling of bad input.

use std::path::{Path, PathBuf};

use crate::common;

use common::models::{self, PENDUBOT_V1};
use common::{dpbench, root, tempdir};

/// A small scenario in `dir` whose paths point back into the repository; `extra` is appended.
fn scenario(dir: &Path, name: &str, body: &str) -> PathBuf {
    let zero = root().join("controllers/common/zero.toml");
    let text = format!(
        "version = \"v1\"\nseed = 1\n{body}\n[[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"{}\"]\n",
        models::path(PENDUBOT_V1).display(),
        zero.display()
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn run_expecting_error(body: &str, key: &str) -> String {
    let dir = tempdir();
    let path = scenario(dir.path(), "bad.toml", body);
    let out = dir.path().join("out");
    let o = dpbench(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{body}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one error line: {err}");
    assert!(err.contains("bad.toml") && err.contains(key), "`{key}` named in: {err}");
    assert!(!out.exists(), "nothing written for bad input");
    err
}

#[test]
fn bad_scenarios_are_one_error_line_naming_file_and_key() {
    run_expecting_error("[criteria.delay]\nvalues = []\n", "criteria.delay.values");
    run_expecting_error("[criteria.delay]\nvalues = [0.0, nan]\n", "criteria.delay.values");
    run_expecting_error("[criteria.delay]\nvalues = \"fast\"\n", "criteria.delay.values");
    run_expecting_error("[criteria.delay]\nvalues = { linspace = [0, 1, 2.5] }\n", "criteria.delay.values");
    run_expecting_error("[criteria.wind]\nvalues = [1]\n", "criteria.wind");
    run_expecting_error(
        "[criteria.model]\nparameters = [\"mass\"]\n[criteria.model.grids]\nmass = [1]\n",
        "criteria.model.parameters",
    );
    run_expecting_error(
        "[criteria.model]\nparameters = [\"b1\"]\n[criteria.model.grids]\nb1 = { relative = [0.5, 1.5, 3] }\n",
        "criteria.model.grids.b1",
    );
    run_expecting_error("[simulation]\ndt = -1\n", "simulation.dt");
    run_expecting_error("[simulation]\ncolour = 1\n", "simulation.colour");
    run_expecting_error("repetitions = 0\n", "repetitions");
    run_expecting_error("[success]\ncheck = \"sometimes\"\n", "success.check");
}

#[test]
fn missing_controller_file_and_unknown_type_are_errors() {
    let dir = tempdir();
    let path = dir.path().join("s.toml");
    std::fs::write(
        &path,
        format!(
            "version = \"v1\"\nseed = 1\n[[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"nope.toml\"]\n",
            models::path(PENDUBOT_V1).display()
        ),
    )
    .unwrap();
    let o = dpbench(&["run", path.to_str().unwrap(), "--out", dir.path().join("o").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("robots[0].controllers") && err.contains("nope.toml"), "{err}");
    std::fs::write(dir.path().join("nope.toml"), "type = \"magic\"\n").unwrap();
    let o = dpbench(&["run", path.to_str().unwrap(), "--out", dir.path().join("o").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nope.toml") && err.contains("key `type`: unknown controller type `magic`"), "{err}");
}

#[test]
fn a_small_scenario_writes_its_tables() {
    let dir = tempdir();
    let path = scenario(dir.path(), "small.toml", "[criteria.delay]\nvalues = { linspace = [0.0, 0.04, 3] }\n");
    let out = dir.path().join("out");
    let o = dpbench(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["runs.parquet", "traces.parquet", "timings.parquet"] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    let runs = dpbench::report::read_parquet(&out.join("runs.parquet")).unwrap();
    assert_eq!(runs.height(), 4, "nominal + 3 delays");
    let traces = dpbench::report::read_parquet(&out.join("traces.parquet")).unwrap();
    assert_eq!(traces.height(), 5001, "one nominal trace of 5000 steps + final row");
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "no temporary files left");
}

#[test]
fn a_diverging_run_is_a_recorded_failure_with_its_reason() {
    let dir = tempdir();
    // strongly negative damping injects energy until the state blows up (from a start off the rest)
    let path = scenario(dir.path(), "div.toml", "[simulation]\nx0 = [0.1, 0.0, 0.0, 0.0]\n[criteria.model]\nparameters = [\"b1\"]\n[criteria.model.grids]\nb1 = [-50.0, 0.0]\n");
    let out = dir.path().join("out");
    let o = dpbench(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("(1 failed)"));
    let runs = dpbench::report::read_parquet(&out.join("runs.parquet")).unwrap();
    let reasons = runs.column("failure_reason").unwrap().str().unwrap().clone();
    let values = runs.column("value").unwrap().f64().unwrap().clone();
    let success = runs.column("success").unwrap().bool().unwrap().clone();
    let i = (0..runs.height()).find(|&i| values.get(i) == Some(-50.0)).unwrap();
    assert!(reasons.get(i).is_some_and(|r| r.contains("diverged")), "{:?}", reasons.get(i));
    assert_eq!(success.get(i), Some(false));
    assert_eq!(reasons.null_count(), runs.height() - 1);
}

/// `--only criterion=…` leaves out the nominal runs: the sweep still writes its tables and report
/// (no performance table, no time series), and `dpbench score` redoes them from the run table.
#[test]
fn a_sweep_without_nominal_runs_writes_its_report() {
    let dir = tempdir();
    let path = scenario(dir.path(), "d.toml", "[criteria.delay]\nvalues = [0.0, 0.01]\n");
    let out = dir.path().join("out");
    let o = dpbench(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--only", "criterion=delay"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(md.contains("### Robustness") && !md.contains("### Performance"), "{md}");
    let again = dir.path().join("again");
    let o = dpbench(&["score", out.join("runs.parquet").to_str().unwrap(), "--out", again.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(again.join("leaderboard.md").is_file());
}
