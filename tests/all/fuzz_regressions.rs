//! Regression tests of what the fuzzer (`tests/all/fuzz_inputs`) found and of the resource limits
//! (`docs/robustness-of-inputs.md`): each input, minimised, gets one error line naming the file and
//! exit 2 — or, for a submission's bad reply, a finished run recorded as failed — never a panic, a
//! hang or an unbounded allocation.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use crate::common;

use common::{dpbench_command, fixture, root, tempdir};
use dpbench::bench::cost::Limits;
use dpbench::bench::{expand, Scenario};

fn dpbench_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = dpbench_command();
    c.args(args).current_dir(dir);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// The single `error:` line of a command that must have failed with exit 2.
fn error_line(o: &Output) -> String {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    errors[0].to_string()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A one-robot scenario over the shipped pendubot model with `controllers` and `extra` lines.
fn scenario(dir: &Path, t_final: &str, controllers: &[&str], extra: &str) -> PathBuf {
    let model = root().join("scenarios/models/design_A.0_model_2.0_leaderboard.toml");
    let list: Vec<String> = controllers.iter().map(|c| format!("{c:?}")).collect();
    write(
        dir,
        "s.toml",
        &format!(
            "version = \"v1\"\nseed = 1\n[simulation]\nt_final = {t_final}\n{extra}\n[[robots]]\nrobot = \
             \"pendubot\"\nmodel = {model:?}\ncontrollers = [{}]\n",
            list.join(", ")
        ),
    )
}

fn lqr() -> String {
    root().join("controllers/pendubot/lqr.toml").display().to_string()
}

/// Fuzz seed 47 of `runs_parquet` (one byte of a page header changed): Polars asserted while decoding.
#[test]
fn a_corrupt_parquet_page_is_an_error_naming_the_file_not_a_panic() {
    let dir = tempdir();
    std::fs::copy(fixture("fuzz/corrupt_page.parquet"), dir.path().join("runs.parquet")).unwrap();
    let e = error_line(&dpbench_in(dir.path(), &["score", "runs.parquet", "--out", "out"], &[]));
    assert!(e.contains("runs.parquet: not a readable Parquet file"), "{e}");
}

/// Fuzz seed 17 of `shard_manifest` (`plan_len` made 9223372036854775807): building the shard's
/// index list overflowed the allocator.
#[test]
fn a_shard_manifest_claiming_a_huge_plan_is_refused_without_allocating() {
    let dir = tempdir();
    let scenario = root().join("tests/fixtures/scenarios/shard_small.toml").display().to_string();
    for k in ["1/2", "2/2"] {
        common::ok(&dpbench_in(dir.path(), &["run", &scenario, "--shard", k, "--out", &format!("s{}", &k[..1])], &[]));
    }
    let manifest = dir.path().join("s2/shard.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let line = text.lines().find(|l| l.starts_with("plan_len")).unwrap().to_string();
    std::fs::write(&manifest, text.replace(&line, "plan_len = 9223372036854775807")).unwrap();
    let e = error_line(&dpbench_in(dir.path(), &["merge", "s1", "s2", "--out", "m"], &[]));
    assert!(e.contains("shard s2") && e.contains("do not fit shard 2/2 of a 9223372036854775807-run plan"), "{e}");
}

/// Fuzz `protocol*_replies` (e.g. protocol-1 seed 1, a mutated first reply): a submission failing on
/// its first step left a one-row nominal trace, and drawing it failed the whole report
/// (`plot: the trace has fewer than 2 rows`, exit 2, naming no file).
#[test]
fn a_submission_failing_on_its_first_step_still_gets_its_report() {
    if !common::python::python3_or_skip("a_submission_failing_on_its_first_step_still_gets_its_report") {
        return;
    }
    let dir = tempdir();
    let script = fixture("external/misbehave.py").display().to_string();
    write(
        dir.path(),
        "probe.toml",
        &format!("type = \"external\"\ncommand = \"python3\"\nargs = [{script:?}, \"garbage\", \"1\"]\n"),
    );
    let s = scenario(dir.path(), "0.1", &["probe.toml", &lqr()], "");
    let o = dpbench_in(dir.path(), &["run", &s.display().to_string(), "--out", "out"], &[]);
    common::ok(&o);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(log.contains("probe on the pendubot: 1 × controller failed"), "{log}");
    assert!(!dir.path().join("out/timeseries_pendubot_probe.svg").exists(), "nothing to draw");
    assert!(dir.path().join("out/timeseries_pendubot_lqr.svg").is_file());
    assert!(std::fs::read_to_string(dir.path().join("out/leaderboard.md")).unwrap().contains("probe"));
}

/// The issue's example: `t_final = 1e12` made `dpbench run` spin at full CPU (the step count itself
/// is a loop of 5·10¹⁴ additions) before allocating traces larger than any memory.
#[test]
fn t_final_1e12_is_refused_at_once_with_the_numbers() {
    let dir = tempdir();
    let s = scenario(dir.path(), "1e12", &[&lqr()], "");
    let start = Instant::now();
    let e = error_line(&dpbench_in(dir.path(), &["run", &s.display().to_string(), "--out", "out"], &[]));
    assert!(start.elapsed() < Duration::from_secs(10));
    assert!(e.contains("key `simulation.t_final`") && e.contains("5.000e14 steps per run"), "{e}");
}

#[test]
fn plan_limits_state_the_numbers_and_their_flag_and_the_flags_raise_them() {
    let dir = tempdir();
    let only_load = [("DPBENCH_TEST_LOAD_ONLY", "1")];
    // 10⁶ s at 2 ms: 5·10⁸ steps per run, 31 runs
    let s = scenario(dir.path(), "1e6", &[&lqr()], "[criteria.u_noise]\nvalues = [0.5]\nrepetitions = 30\n")
        .display()
        .to_string();
    let e = error_line(&dpbench_in(dir.path(), &["run", &s, "--out", "o"], &only_load));
    assert!(e.contains("31 runs × 500000000 steps = 1.550e10 steps") && e.contains("--max-steps"), "{e}");
    // raising it meets the trace memory of the nominal run (5·10⁸ steps × 210 bytes)
    let e = error_line(&dpbench_in(dir.path(), &["run", &s, "--out", "o", "--max-steps", "20000000000"], &[]));
    assert!(e.contains("keeps 1 traces of 500000000 steps, 100136 MiB") && e.contains("--max-trace-mb"), "{e}");
    let o = dpbench_in(
        dir.path(),
        &["run", &s, "--out", "o", "--max-steps", "20000000000", "--max-trace-mb", "200000"],
        &only_load,
    );
    common::ok(&o);
    let e = error_line(&dpbench_in(dir.path(), &["run", &s, "--out", "o", "--max-runs", "5"], &only_load));
    assert!(e.contains("the plan has 31 runs, more than the limit of 5 (raise it with --max-runs)"), "{e}");
    // simulate: one run, its trace whole
    let model = root().join("scenarios/models/design_A.0_model_2.0_leaderboard.toml").display().to_string();
    let args = ["simulate", "--model", &model, "--robot", "pendubot", "--controller", &lqr(), "--out", "t.csv"];
    let e = error_line(&dpbench_in(dir.path(), &[&args[..], &["--t-final", "1e6"]].concat(), &[]));
    assert!(e.contains("5.000e8 steps, more than the limit of 10000000") && e.contains("--max-steps"), "{e}");
}

/// The shipped scenarios pass limits a hundred times below the defaults: the defaults leave them
/// (and scenarios up to ~100× larger) room.
#[test]
fn shipped_scenarios_pass_the_default_limits_a_hundred_times_over() {
    let d = Limits::default();
    let tight = Limits { max_runs: d.max_runs / 100, max_steps: d.max_steps / 100, max_trace_mb: d.max_trace_mb / 100 };
    for entry in std::fs::read_dir(root().join("scenarios")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let s = Scenario::load(&path).unwrap();
        tight.check_plan_len(&s).unwrap();
        let plan = expand(&s);
        assert_eq!(plan.len() as u128, dpbench::bench::cost::plan_len(&s), "{}", path.display());
        let all: Vec<usize> = (0..plan.len()).collect();
        tight.check_runs(&s, &plan, &all).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// A reset count near `u64::MAX` sized the draw's table (`10·count + 1` rows) before any check.
#[test]
fn a_huge_reset_count_is_refused() {
    let dir = tempdir();
    let model = root().join("scenarios/models/design_C.1_model_1.1_v3.toml").display().to_string();
    let zero = root().join("controllers/common/zero.toml").display().to_string();
    let args = ["simulate", "--model", &model, "--robot", "acrobot", "--controller", &zero, "--out", "t.csv"];
    let e = error_line(&dpbench_in(
        dir.path(),
        &[&args[..], &["--resets", "numpy-seed:7", "--reset-count", "18446744073709551615"]].concat(),
        &[],
    ));
    assert!(e.contains("more than the 100000 a schedule may hold"), "{e}");
    let s = scenario(dir.path(), "60", &[&zero], "");
    let text = std::fs::read_to_string(&s).unwrap().replace("version = \"v1\"", "version = \"v3\"")
        + "[resets]\ncount = 9223372036854775807\n";
    std::fs::write(&s, text).unwrap();
    let e = error_line(&dpbench_in(dir.path(), &["run", "s.toml", "--out", "o"], &[]));
    assert!(e.contains("s.toml") && e.contains("resets.count") && e.contains("100000"), "{e}");
}

/// `/dev/zero` given for a file was read without end (the CSV and TOML readers grow their buffer).
#[test]
fn devices_and_folders_given_for_files_are_refused_before_reading() {
    let dir = tempdir();
    std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero.toml")).unwrap();
    let e = error_line(&dpbench_in(dir.path(), &["run", "zero.toml", "--out", "o"], &[]));
    assert!(e.contains("zero.toml") && e.contains("not a regular file"), "{e}");
    let scores = dir.path().join("scores.parquet");
    std::os::unix::fs::symlink("/dev/zero", &scores).unwrap();
    std::os::unix::fs::symlink("/dev/zero", dir.path().join("b.csv")).unwrap();
    let e = error_line(&dpbench_in(dir.path(), &["check", "--baseline", "b.csv", "scores.parquet"], &[]));
    assert!(e.contains("scores.parquet") && e.contains("not a regular file"), "{e}");
    std::fs::create_dir(dir.path().join("trace.csv")).unwrap();
    let e = error_line(&dpbench_in(dir.path(), &["plot", "trace.csv", "--out", "p.svg"], &[]));
    assert!(e.contains("trace.csv") && e.contains("is a directory"), "{e}");
}

#[test]
fn a_grid_of_a_billion_values_is_refused() {
    let dir = tempdir();
    let s = scenario(dir.path(), "1", &[&lqr()], "[criteria.delay]\nvalues = { linspace = [0, 0.1, 1e9] }\n");
    let e = error_line(&dpbench_in(dir.path(), &["run", &s.display().to_string(), "--out", "o"], &[]));
    assert!(e.contains("criteria.delay.values") && e.contains("more than the 100000 a grid may hold"), "{e}");
}

/// The text of the shipped pendubot `train.toml` with its relative paths made absolute, to be written anywhere.
fn shipped_pendubot_train_toml() -> String {
    std::fs::read_to_string(root().join("controllers/pendubot/sac_lqr/train.toml"))
        .unwrap()
        .replace("\"../../../scenarios/", &format!("\"{}/scenarios/", root().display()))
        .replace("\"../sac_lqr.toml\"", &format!("{:?}", root().join("controllers/pendubot/sac_lqr.toml")))
}

#[test]
fn train_sac_refuses_a_huge_replay_buffer_before_allocating() {
    let dir = tempdir();
    let text = shipped_pendubot_train_toml().replace("buffer_size = 1000000", "buffer_size = 1000000000000");
    write(dir.path(), "train.toml", &text);
    let start = Instant::now();
    let e = error_line(&dpbench_in(dir.path(), &["train-sac", "--config", "train.toml", "--out", "o"], &[]));
    assert!(start.elapsed() < Duration::from_secs(10));
    assert!(
        e.contains("train.toml") && e.contains("buffer_size 1000000000000") && e.contains("--max-memory-mb"),
        "{e}"
    );
}

/// A safetensors header whose tensor claims 4 TB (10⁶ × 10⁶ f32) in a file of a few bytes.
#[test]
fn a_safetensors_header_claiming_terabytes_is_refused_before_allocating() {
    let dir = tempdir();
    let header = r#"{"actor.mu.weight":{"dtype":"F32","shape":[1000000,1000000],"data_offsets":[0,4000000000000]}}"#;
    let mut bytes = (header.len() as u64).to_le_bytes().to_vec();
    bytes.extend_from_slice(header.as_bytes());
    std::fs::write(dir.path().join("policy.safetensors"), bytes).unwrap();
    write(dir.path(), "sac.toml", "type = \"sac\"\npolicy = \"policy.safetensors\"\n");
    let s = scenario(dir.path(), "1", &["sac.toml"], "");
    let e = error_line(&dpbench_in(dir.path(), &["run", &s.display().to_string(), "--out", "o"], &[]));
    assert!(e.contains("sac.toml") && e.contains("policy.safetensors"), "{e}");
}

/// Fuzz seed 100887 of `controller` (`run_timeout = 1e308` in examples/python_lqr/controller.toml):
/// converting the timeout to a `Duration` panicked while the file was loaded.
#[test]
fn a_timeout_beyond_any_duration_is_refused_naming_the_key() {
    let dir = tempdir();
    write(dir.path(), "c.toml", "type = \"external\"\ncommand = \"sh\"\nrun_timeout = 1e308\n");
    let s = scenario(dir.path(), "1", &["c.toml"], "");
    let e = error_line(&dpbench_in(
        dir.path(),
        &["run", &s.display().to_string(), "--out", "o"],
        &[("DPBENCH_TEST_LOAD_ONLY", "1")],
    ));
    assert!(e.contains("c.toml") && e.contains("run_timeout") && e.contains("<= 1e6"), "{e}");
}

/// `[eval] episodes` sized the list of evaluation starts, `[eval] t_final` each episode's steps.
#[test]
fn train_sac_refuses_absurd_evaluations_naming_the_key() {
    let dir = tempdir();
    let base = shipped_pendubot_train_toml();
    for (from, to, key) in [
        ("episodes = 4", "episodes = 1000000000000000000", "eval.episodes"),
        ("t_final = 10.0", "t_final = 1e12", "eval.t_final"),
    ] {
        write(dir.path(), "train.toml", &base.replace(from, to));
        let e = error_line(&dpbench_in(dir.path(), &["train-sac", "--config", "train.toml", "--out", "o"], &[]));
        assert!(e.contains("train.toml") && e.contains(key), "{e}");
    }
}

/// Fuzz seed 300255 of `scores_parquet` (one byte flipped at offset 655: the score key `combined`
/// became `comrined`): `dpbench check` said "scores table: unknown score …" without naming the file.
#[test]
fn a_scores_file_with_an_unknown_score_is_an_error_naming_the_file() {
    let dir = tempdir();
    std::fs::copy(fixture("fuzz/unknown_score.parquet"), dir.path().join("scores.parquet")).unwrap();
    std::fs::write(dir.path().join("baseline.csv"), "robot,controller,score,value\n").unwrap();
    for args in [
        &["check", "--baseline", "baseline.csv", "scores.parquet"][..],
        &["check", "--baseline", "new.csv", "scores.parquet", "--update"][..],
    ] {
        let e = error_line(&dpbench_in(dir.path(), args, &[]));
        assert!(e.contains("scores.parquet: scores table: unknown score `comrined`"), "{e}");
    }
    assert!(!dir.path().join("new.csv").exists(), "nothing written");
}

/// Fuzz `margins_scenario` seeds 100021 (`delay` value 10¹² s) and 100354 (10³⁰⁸ s): the delay buffer
/// of `trunc(delay/dt)` steps was allocated whole (1.6·10¹⁴ bytes: an abort), or its length overflowed
/// to 0 (a division by zero). `dpbench run` did the same. A delay longer than the run now sees `x_0`
/// throughout, exactly as a delay just longer than the run does.
#[test]
fn a_delay_longer_than_any_run_is_simulated_not_allocated() {
    let dir = tempdir();
    // near the top, so the LQR torques depend on what it measures
    let delays = "x0 = [3.0, 0.1, 0.0, 0.0]\n[criteria.delay]\nvalues = [0.0, 0.25, 1e12, 1e308]\nmode = \"posvel\"\n";
    let s = scenario(dir.path(), "0.2", &[&lqr()], delays).display().to_string();
    common::ok(&dpbench_in(dir.path(), &["run", &s, "--out", "out", "--threads", "1"], &[]));
    let runs = dpbench::report::read_parquet(&dir.path().join("out/runs.parquet")).unwrap();
    let criterion = runs.column("criterion").unwrap().str().unwrap().clone();
    let delayed: Vec<usize> = (0..runs.height()).filter(|&i| criterion.get(i) == Some("delay")).collect();
    assert_eq!(delayed.len(), 4);
    // 0.25 s already exceeds the 0.2-s run: the three long delays give the same outcome columns
    let outcome = |i: usize| -> String {
        let columns = runs.columns();
        let from = columns.iter().position(|c| c.name().as_str() == "success").unwrap();
        columns[from..].iter().map(|c| c.get(i).unwrap().to_string()).collect::<Vec<_>>().join("|")
    };
    let long: Vec<String> = delayed[1..].iter().map(|&i| outcome(i)).collect();
    assert!(long.windows(2).all(|w| w[0] == w[1]), "{long:#?}");
    assert_ne!(outcome(delayed[0]), long[0], "a delay of 0 differs");
    let text = std::fs::read_to_string(fixture("fuzz/margins.toml")).unwrap().replace("[0.0, 0.05]", "[1e308, 0.05]");
    let m = write(dir.path(), "m.toml", &text.replace("../../../", &format!("{}/", root().display())));
    let args = ["margins", m.to_str().unwrap(), "--out", "m", "--threads", "1", "--max-steps", "20000000"];
    common::ok(&dpbench_in(dir.path(), &args, &[]));
}
