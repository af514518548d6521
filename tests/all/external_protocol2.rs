//! Protocol 2 (lockstep batches) against the misbehaving Python controller
//! (`tests/fixtures/external/misbehave.py` with `v2` or `v2bin`): a reply's faults fail the runs they
//! can be put on, or else the batch, with the reasons of `docs/controller-protocol.md`; a fresh process
//! serves the next batch after a batch failure, the same one after a single run's. Without `python3`
//! each test skips visibly, or fails under CI (`common::python`).

use std::path::Path;
use std::time::{Duration, Instant};

use crate::common;

use common::models::{self, PENDUBOT_V1};
use common::python::python3_or_skip;
use common::{fixture, tempdir};
use dpbench::control::{load_controller, Ask, DesignContext, LoadedController};
use dpbench::model::Robot;
use dpbench::sim::{simulate, SimConfig, System};
use dpbench::{State, Torque};

fn sim() -> SimConfig {
    SimConfig { t_final: 0.1, ..SimConfig::leaderboard() }
}

/// `misbehave.py MODE 3 FRAMING` as a protocol-2 controller.
fn probe(dir: &Path, mode: &str, framing: &str, extra: &str) -> LoadedController {
    let script = fixture("external/misbehave.py").display().to_string();
    let file = dir.join("probe.toml");
    let text = format!(
        "type = \"external\"\ncommand = \"python3\"\nargs = [{script:?}, {mode:?}, \"3\", {framing:?}]\nprotocol = 2\nbatch = 8\n{extra}\n"
    );
    std::fs::write(&file, text).unwrap();
    let ctx = DesignContext {
        model: models::load(PENDUBOT_V1),
        robot: Robot::Pendubot,
        sim: sim(),
        log_dir: Some(dir.into()),
    };
    load_controller(&file, &ctx).unwrap()
}

type Answers = Vec<Result<Torque, String>>;

/// A batch of three runs (seeds 1000, 1001, 1002), asked at steps 1..=4 for the runs in `asked(step)`.
fn drive(c: &LoadedController, asked: impl Fn(usize) -> Vec<usize>) -> Vec<Answers> {
    let lockstep = c.spec.lockstep().expect("protocol 2 is lockstep");
    let runs: Vec<(u64, State)> = (0..3).map(|i| (1000 + i, State::zeros())).collect();
    let mut batch = lockstep.start(&runs);
    let mut all = Vec::new();
    for step in 1..=4 {
        let asks: Vec<Ask> =
            asked(step).into_iter().map(|run| Ask { run, x: State::zeros(), after_reset: false }).collect();
        let mut out = Vec::new();
        batch.control(step as f64 * 0.002, &asks, &mut out);
        all.push(out);
    }
    all
}

fn ok(batches: f64, seeds: &[u64]) -> Answers {
    seeds.iter().map(|s| Ok(Torque::new(batches, (s % 1000) as f64))).collect()
}

fn err(reasons: &[&str]) -> Answers {
    reasons.iter().map(|r| Err(r.to_string())).collect()
}

#[test]
fn a_good_batch_answers_every_run_and_the_process_serves_the_next_batch() {
    if !python3_or_skip("a_good_batch_answers_every_run_and_the_process_serves_the_next_batch") {
        return;
    }
    for framing in ["v2", "v2bin"] {
        let dir = tempdir();
        let c = probe(dir.path(), "good", framing, "");
        assert_eq!(c.spec.lockstep().unwrap().batch(), 8);
        let a = drive(&c, |step| if step == 2 { vec![2, 0] } else { vec![0, 1, 2] });
        assert_eq!(a[0], ok(1.0, &[1000, 1001, 1002]), "{framing}");
        assert_eq!(a[1], ok(1.0, &[1002, 1000]), "{framing}: answers follow the asked order");
        assert_eq!(drive(&c, |_| vec![1])[3], ok(2.0, &[1001]), "{framing}: the same process");
        // a run built on its own is a batch of one
        let out = simulate(
            &System::for_robot(models::load(PENDUBOT_V1), Robot::Pendubot),
            &sim(),
            c.spec.build(7).as_mut(),
            7,
            &mut (),
        );
        assert_eq!((out.steps, out.divergence), (50, None), "{framing}");
        drop(c);
        let log = std::fs::read_to_string(dir.path().join("probe.pendubot.stderr.log")).unwrap();
        assert_eq!(log.matches("started (protocol 2)").count(), 1, "{framing}: {log}");
    }
}

#[test]
fn bad_replies_fail_the_runs_they_concern_or_the_batch() {
    if !python3_or_skip("bad_replies_fail_the_runs_they_concern_or_the_batch") {
        return;
    }
    let all = [0, 1, 2];
    let batch = |why: &str| err(&[why, why, why]);
    // (mode, extra keys, answers at step 3, whether the process survives)
    let cases: Vec<(&str, &str, Answers, bool)> = vec![
        ("crash", "", batch("the process exited (exit status 3) before answering step"), false),
        ("garbage", "", batch("unparseable reply to step: `hello`"), false),
        ("hang", "step_timeout = 0.3", batch("no reply to step within 0.3 s"), false),
        ("error", "", batch("controller reported: gave up"), false),
        ("count", "", batch("reply to step has 2 torques for 3 runs"), false),
        ("unknown", "", batch("reply to step names unknown run 999"), false),
        (
            "nan",
            "",
            vec![Err("non-finite torque [NaN, 0]".into()), Ok(Torque::new(1.0, 1.0)), Ok(Torque::new(1.0, 2.0))],
            true,
        ),
        (
            "runerror",
            "",
            vec![Err("controller reported: gave up".into()), Ok(Torque::new(1.0, 1.0)), Ok(Torque::new(1.0, 2.0))],
            true,
        ),
        (
            "dup",
            "",
            vec![
                Err("reply to step names run 0 twice".into()),
                Err("reply to step has no torque for run 1".into()),
                Ok(Torque::new(1.0, 2.0)),
            ],
            true,
        ),
    ];
    for framing in ["v2", "v2bin"] {
        for (mode, extra, expect, survives) in &cases {
            let dir = tempdir();
            let c = probe(dir.path(), mode, framing, extra);
            let start = Instant::now();
            // runs that failed alone drop out of the next step
            let a = drive(&c, |step| if step < 4 || !survives { all.to_vec() } else { vec![2] });
            assert!(start.elapsed() < Duration::from_secs(10), "{mode}: took {:?}", start.elapsed());
            assert_eq!(a[1], ok(1.0, &[1000, 1001, 1002]), "{framing} {mode}: step 2 is good");
            assert_eq!(&a[2], expect, "{framing} {mode}");
            let next = if *survives { ok(1.0, &[1002]) } else { expect.clone() };
            assert_eq!(a[3], next, "{framing} {mode}: step 4");
            // the next batch: the same process after a run's failure, a fresh one after the batch's
            let b = drive(&c, |_| vec![0]);
            assert_eq!(b[0], ok(if *survives { 2.0 } else { 1.0 }, &[1000]), "{framing} {mode}: next batch");
        }
    }
}

#[test]
fn a_reply_for_a_run_that_ended_fails_the_batch() {
    if !python3_or_skip("a_reply_for_a_run_that_ended_fails_the_batch") {
        return;
    }
    for framing in ["v2", "v2bin"] {
        let dir = tempdir();
        let c = probe(dir.path(), "ended", framing, "");
        let a = drive(&c, |step| if step < 4 { vec![0, 1, 2] } else { vec![1, 2] });
        assert_eq!(a[2][0], Err("controller reported: gave up".into()), "{framing}");
        let why = "reply to step answers run 0, which was not asked";
        assert_eq!(a[3], err(&[why, why]), "{framing}");
    }
}

#[test]
fn a_wrong_ready_fails_every_run_and_the_submission_is_given_up() {
    if !python3_or_skip("a_wrong_ready_fails_every_run_and_the_submission_is_given_up") {
        return;
    }
    let dir = tempdir();
    let c = probe(dir.path(), "protocol1", "v2", "");
    let why = "speaks protocol 1, its controller file says 2";
    for _ in 0..4 {
        assert_eq!(drive(&c, |_| vec![0, 1, 2])[0], err(&[why, why, why]));
    }
    drop(c);
    let log = std::fs::read_to_string(dir.path().join("probe.pendubot.stderr.log")).unwrap();
    assert_eq!(log.matches("started (protocol 2)").count(), 3, "{log}");
}

#[test]
fn timeouts_scale_with_the_runs_a_message_carries() {
    if !python3_or_skip("timeouts_scale_with_the_runs_a_message_carries") {
        return;
    }
    let dir = tempdir();
    let c = probe(dir.path(), "hang", "v2", "step_timeout = 0.05");
    let lockstep = c.spec.lockstep().unwrap();
    let runs: Vec<(u64, State)> = (0..32).map(|i| (i, State::zeros())).collect();
    let mut batch = lockstep.start(&runs);
    let asks: Vec<Ask> = (0..32).map(|run| Ask { run, x: State::zeros(), after_reset: false }).collect();
    let mut out = Vec::new();
    for step in 1..=3 {
        batch.control(step as f64 * 0.002, &asks, &mut out);
    }
    assert_eq!(out[31], Err("no reply to step within 0.1 s".into()), "32 runs: twice the step_timeout");
}

#[test]
fn protocol_and_batch_keys_are_checked() {
    let dir = tempdir();
    let ctx = DesignContext::new(models::load(PENDUBOT_V1), Robot::Pendubot);
    for (body, key) in [
        ("protocol = 3", "protocol"),
        ("batch = 4", "batch"),
        ("protocol = 2\nbatch = 0", "batch"),
        ("protocol = 2\nbatch = \"all\"", "batch"),
    ] {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, format!("type = \"external\"\ncommand = \"sh\"\n{body}\n")).unwrap();
        let err = load_controller(&file, &ctx).unwrap_err().to_string();
        assert!(err.contains("bad.toml") && err.contains(key), "{body}: {err}");
    }
    let file = dir.path().join("ok.toml");
    std::fs::write(&file, "type = \"external\"\ncommand = \"sh\"\nprotocol = 2\n").unwrap();
    assert_eq!(load_controller(&file, &ctx).unwrap().spec.lockstep().unwrap().batch(), 64);
    std::fs::write(&file, "type = \"external\"\ncommand = \"sh\"\nprotocol = 1\n").unwrap();
    assert!(load_controller(&file, &ctx).unwrap().spec.lockstep().is_none());
}

/// `dpbench run` with a protocol-2 submission whose replies fail the first run of each step 3 alone:
/// the sweep completes, those runs are recorded failures with their reason, the others are not.
#[test]
fn a_sweep_records_single_run_failures_of_a_batch() {
    if !python3_or_skip("a_sweep_records_single_run_failures_of_a_batch") {
        return;
    }
    let dir = tempdir();
    let sub = dir.path().join("submissions/picky");
    std::fs::create_dir_all(&sub).unwrap();
    let script = fixture("external/misbehave.py");
    std::fs::write(
        sub.join("controller.toml"),
        format!(
            "type = \"external\"\ncommand = \"python3\"\nargs = [{:?}, \"runerror\", \"3\", \"v2bin\"]\nprotocol = 2\nbatch = 2\n",
            script.display().to_string()
        ),
    )
    .unwrap();
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "version = \"v1\"\nseed = 1\n[simulation]\nt_final = 0.05\n[criteria.delay]\nvalues = [0.0, 0.01, 0.02, 0.03]\n\
             [[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"submissions/*/controller.toml\"]\n",
            models::path(PENDUBOT_V1).display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_dpbench"))
        .args(["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = dpbench::report::read_parquet(&out.join("runs.parquet")).unwrap();
    let column = runs.column("failure_reason").unwrap().str().unwrap().clone();
    let reasons: Vec<Option<String>> = (0..runs.height()).map(|i| column.get(i).map(String::from)).collect();
    // 5 runs (nominal + 4 delays) in batches of 2: the first run of each batch fails
    let failed = Some("controller failed at t = 0.0040 s: controller reported: gave up".to_string());
    assert_eq!(reasons, vec![failed.clone(), None, failed.clone(), None, failed], "{reasons:?}");
    let log = std::fs::read_to_string(out.join("logs/picky.pendubot.stderr.log")).unwrap();
    assert_eq!(log.matches("started (protocol 2)").count(), 1, "one process serves every batch: {log}");
}
