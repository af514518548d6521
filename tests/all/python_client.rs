//! The Python client (`python/dpbench_client`): `python -m dpbench_client.wrap FILE.py:NAME` serves a
//! reference-style controller file (`tests/fixtures/python/con_counting.py`, a class derived from a local
//! stand-in of `AbstractController`) under protocols 1 and 2: a deep copy per run, `reset()` and `init()`
//! on it, `after_reset()` on a step protocol 2 marks, and an exception as the protocol's error with the traceback's
//! last line. Without `python3` each test skips visibly, or fails under CI (`common::python`).

use std::path::Path;

use crate::common;

use common::models::{self, PENDUBOT_V1};
use common::python::python3_or_skip;
use common::{fixture, root, tempdir};
use dpbench::control::{load_controller, Ask, DesignContext, LoadedController};
use dpbench::model::Robot;
use dpbench::sim::{simulate, SimConfig, System};
use dpbench::{State, Torque};

fn sim() -> SimConfig {
    SimConfig { t_final: 0.02, ..SimConfig::leaderboard() }
}

fn wrapped(dir: &Path, extra: &str) -> LoadedController {
    let file = dir.join("wrapped.toml");
    let text = format!(
        "type = \"external\"\ncommand = \"python3\"\nargs = [\"-m\", \"dpbench_client.wrap\", \"con_counting.py:controller\"]\n\
         workdir = {:?}\nenv = {{ PYTHONPATH = {:?} }}\n{extra}\n",
        fixture("python").display().to_string(),
        root().join("python").display().to_string()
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

#[test]
fn wrap_gives_every_run_a_fresh_reset_and_initialised_copy_under_protocol_1() {
    if !python3_or_skip("wrap_gives_every_run_a_fresh_reset_and_initialised_copy_under_protocol_1") {
        return;
    }
    let dir = tempdir();
    let c = wrapped(dir.path(), "");
    for _ in 0..2 {
        let mut run = c.spec.build(1);
        assert_eq!(run.control(0.0, &State::zeros()), Torque::new(1.0, 11.0), "one init, one reset, per copy");
        assert_eq!(run.control(0.002, &State::zeros()), Torque::new(2.0, 11.0));
    }
    let mut run = c.spec.build(1);
    let system = System::for_robot(models::load(PENDUBOT_V1), Robot::Pendubot);
    let out =
        simulate(&system, &SimConfig { x0: State::new(1000.0, 0.0, 0.0, 0.0), ..sim() }, run.as_mut(), 1, &mut ());
    let d = out.divergence.expect("the exception fails the run");
    assert_eq!(d.describe(), "controller failed at t = 0.0000 s: controller reported: ValueError: state out of range");
    drop(c);
    let log = std::fs::read_to_string(dir.path().join("wrapped.pendubot.stderr.log")).unwrap();
    assert!(log.contains("con_counting loaded") && log.contains("Traceback"), "{log}");
}

#[test]
fn wrap_serves_a_batch_with_one_copy_per_run_under_protocol_2() {
    if !python3_or_skip("wrap_serves_a_batch_with_one_copy_per_run_under_protocol_2") {
        return;
    }
    let dir = tempdir();
    let c = wrapped(dir.path(), "protocol = 2\nbatch = 4");
    let lockstep = c.spec.lockstep().unwrap();
    let runs: Vec<(u64, State)> = (0..3).map(|i| (i, State::zeros())).collect();
    for _ in 0..2 {
        let mut batch = lockstep.start(&runs);
        let ask = |run: usize, x0: f64, after_reset: bool| Ask { run, x: State::new(x0, 0.0, 0.0, 0.0), after_reset };
        let mut out = Vec::new();
        batch.control(0.0, &[ask(0, 0.0, false), ask(1, 0.0, false), ask(2, 0.0, false)], &mut out);
        assert_eq!(out, vec![Ok(Torque::new(1.0, 11.0)); 3]);
        batch.control(0.002, &[ask(2, 0.0, true), ask(0, 1000.0, false), ask(1, 0.0, false)], &mut out);
        assert_eq!(
            out,
            vec![
                Ok(Torque::new(102.0, 11.0)),
                Err("controller reported: ValueError: state out of range".into()),
                Ok(Torque::new(2.0, 11.0))
            ]
        );
        batch.control(0.004, &[ask(1, 0.0, false)], &mut out);
        assert_eq!(out, vec![Ok(Torque::new(3.0, 11.0))], "the other runs go on");
    }
    drop(c);
    let log = std::fs::read_to_string(dir.path().join("wrapped.pendubot.stderr.log")).unwrap();
    assert_eq!(log.matches("--- dpbench: started pid").count(), 1, "one process serves both batches: {log}");
}

#[test]
fn serve_batch_calls_the_policy_once_per_step_with_ids_and_after_reset_marks() {
    if !python3_or_skip("serve_batch_calls_the_policy_once_per_step_with_ids_and_after_reset_marks") {
        return;
    }
    for env in ["", ", DPBENCH_CLIENT_FRAMING = \"json\", DPBENCH_CLIENT_NUMPY = \"0\""] {
        let dir = tempdir();
        let file = dir.path().join("batched.toml");
        let text = format!(
            "type = \"external\"\ncommand = \"python3\"\nargs = [\"batch_policy.py\"]\nworkdir = {:?}\n\
             env = {{ PYTHONPATH = {:?}{env} }}\nprotocol = 2\n",
            fixture("python").display().to_string(),
            root().join("python").display().to_string()
        );
        std::fs::write(&file, text).unwrap();
        let ctx = DesignContext {
            model: models::load(PENDUBOT_V1),
            robot: Robot::Pendubot,
            sim: sim(),
            log_dir: Some(dir.path().into()),
        };
        let c = load_controller(&file, &ctx).unwrap();
        let runs: Vec<(u64, State)> = (0..3).map(|i| (i, State::zeros())).collect();
        let mut batch = c.spec.lockstep().unwrap().start(&runs);
        let ask = |run: usize, x0: f64, after_reset: bool| Ask { run, x: State::new(x0, 0.0, 0.0, 0.0), after_reset };
        let mut out = Vec::new();
        batch.control(0.5, &[ask(2, 0.0, false), ask(0, 0.0, true)], &mut out);
        assert_eq!(out, vec![Ok(Torque::new(2.0, 3.5)), Ok(Torque::new(100.0, 3.5))], "{env}");
        batch.control(0.5, &[ask(1, 1000.0, false)], &mut out);
        assert_eq!(out, vec![Err("controller reported: ValueError: too far".to_string())], "{env}");
    }
}
