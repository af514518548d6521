//! External controllers under simulation v3: a submission is not asked for torques during a reset, and
//! the first `step` after each reset carries `"after_reset":true` (`docs/controller-protocol.md`), while
//! every other message is byte for byte what protocol 1 always sent. The controller is
//! `tests/fixtures/external/record.py`, which records every line it receives. Without `python3` each
//! test skips visibly, or fails under CI (`common::python`).

use std::path::Path;

use crate::common;

use common::models::{self, V3};
use common::python::python3_or_skip;
use common::{fixture, tempdir};
use dpbench::control::{load_controller, DesignContext, LoadedController};
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{simulate, Imperfections, Reset, ResetParams, ResetSchedule, Resets, SimConfig, System, Trace};

fn model() -> ModelParams {
    models::load(V3)
}

/// 1 s (500 steps) with resets at 0.2 s and 0.6 s, or none.
fn sim(with_resets: bool) -> SimConfig {
    let resets = with_resets.then(|| {
        let schedule = ResetSchedule::new(vec![
            Reset { t_start: 0.2, target: [1.0, -0.5] },
            Reset { t_start: 0.6, target: [-2.0, 2.0] },
        ])
        .unwrap();
        Resets { schedule, params: ResetParams::default(), gravity_model: model() }
    });
    SimConfig {
        t_final: 1.0,
        imperfections: Imperfections { resets, ..Default::default() },
        ..SimConfig::leaderboard()
    }
}

/// `record.py FILE` as a controller in `dir`.
fn recorder(dir: &Path, record: &Path, cfg: &SimConfig) -> LoadedController {
    let file = dir.join("record.toml");
    let script = fixture("external/record.py");
    let text = format!("type = \"external\"\ncommand = \"python3\"\nargs = [{:?}, {:?}]\n", script, record);
    std::fs::write(&file, text).unwrap();
    let ctx = DesignContext { model: model(), robot: Robot::Pendubot, sim: cfg.clone(), log_dir: Some(dir.into()) };
    load_controller(&file, &ctx).unwrap()
}

/// Run one simulation with the recorder; its trace and the lines the process received.
fn run(with_resets: bool) -> (Trace, Vec<String>) {
    let dir = tempdir();
    let record = dir.path().join("received.jsonl");
    let cfg = sim(with_resets);
    let c = recorder(dir.path(), &record, &cfg);
    let mut trace = Trace::default();
    let out = simulate(&System::for_robot(model(), Robot::Pendubot), &cfg, c.spec.build(7).as_mut(), 7, &mut trace);
    assert_eq!((out.steps, out.divergence), (500, None));
    drop(c); // closes the process's stdin; it has written every line it read
    let lines = std::fs::read_to_string(&record).unwrap().lines().map(String::from).collect();
    (trace, lines)
}

/// The line protocol 1 sends for row `k` of `trace`.
fn step_line(trace: &Trace, k: usize) -> String {
    let (t, x) = (trace.t[k], trace.x_meas[k]);
    format!("{{\"type\":\"step\",\"t\":{t:?},\"x\":[{:?},{:?},{:?},{:?}]}}", x[0], x[1], x[2], x[3])
}

#[test]
fn the_first_step_after_each_reset_says_so_and_no_step_is_sent_during_one() {
    if !python3_or_skip("the_first_step_after_each_reset_says_so_and_no_step_is_sent_during_one") {
        return;
    }
    let (trace, lines) = run(true);
    assert!(lines[0].starts_with("{\"type\":\"reset\",\"protocol\":1,"), "{}", lines[0]);
    let steps = &lines[1..];
    // one step per row the reset controller did not drive, in order
    let asked: Vec<usize> = (0..trace.steps()).filter(|&k| !trace.reset[k]).collect();
    assert_eq!(trace.reset.iter().filter(|r| **r).count(), 500 - asked.len());
    assert!((200..=202).contains(&(500 - asked.len())), "two resets of 100 or 101 steps");
    assert_eq!(steps.len(), asked.len());
    let mut flagged = Vec::new();
    for (line, &k) in steps.iter().zip(&asked) {
        let after_reset = k > 0 && trace.reset[k - 1];
        if after_reset {
            flagged.push(k);
            assert_eq!(*line, format!("{},\"after_reset\":true}}", step_line(&trace, k).trim_end_matches('}')));
        } else {
            assert_eq!(*line, step_line(&trace, k), "row {k}: protocol 1's line, unchanged");
        }
    }
    assert_eq!(flagged.len(), 2, "one flagged step per reset: rows {flagged:?}");
    assert!(trace.t[flagged[0]] > 0.4 && trace.t[flagged[1]] > 0.8, "{flagged:?}");
}

#[test]
fn without_resets_the_messages_are_protocol_1_as_before() {
    if !python3_or_skip("without_resets_the_messages_are_protocol_1_as_before") {
        return;
    }
    let (trace, lines) = run(false);
    assert!(trace.reset.is_empty());
    assert_eq!(lines.len(), 1 + 500);
    for (k, line) in lines[1..].iter().enumerate() {
        assert_eq!(*line, step_line(&trace, k));
    }
    assert!(lines.iter().all(|l| !l.contains("after_reset")));
}
