//! Resets of simulation v3 in the simulator: when they start and end, the reset controller's PID (its
//! D kick and its integral carried across resets), gravity compensation, actuation of both joints during
//! resets and of the robot's joint only outside them. Hand-built cases; `docs/simulator.md`, "Resets (v3)".

use crate::common;

use dpbench::control::Controller;
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{simulate, Imperfections, Reset, ResetParams, ResetSchedule, Resets, SimConfig, System, Trace};
use dpbench::{State, Torque};

fn v3() -> ModelParams {
    common::models::load(common::models::V3)
}

/// Commands a constant torque on both joints and counts the `after_reset` notices.
struct Constant {
    u: Torque,
    after_resets: usize,
    calls: usize,
}
impl Controller for Constant {
    fn control(&mut self, _: f64, _: &State) -> Torque {
        self.calls += 1;
        self.u
    }
    fn after_reset(&mut self) {
        self.after_resets += 1;
    }
}

fn constant(u1: f64, u2: f64) -> Constant {
    Constant { u: Torque::new(u1, u2), after_resets: 0, calls: 0 }
}

fn cfg(resets: &[(f64, [f64; 2])], params: ResetParams, gravity_model: ModelParams, t_final: f64) -> SimConfig {
    let schedule =
        ResetSchedule::new(resets.iter().map(|&(t_start, target)| Reset { t_start, target }).collect()).unwrap();
    SimConfig {
        t_final,
        imperfections: Imperfections { resets: Some(Resets { schedule, params, gravity_model }), ..Default::default() },
        ..SimConfig::leaderboard()
    }
}

fn run(system: &System, cfg: &SimConfig, c: &mut Constant) -> Trace {
    let mut trace = Trace::default();
    let out = simulate(system, cfg, c, 0, &mut trace);
    assert!(out.divergence.is_none(), "{out:?}");
    trace
}

/// (first row, row count) of each stretch of reset rows.
fn stretches(flags: &[bool]) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for (k, &f) in flags.iter().enumerate() {
        if f {
            match out.last_mut() {
                Some((s, n)) if *s + *n == k => *n += 1,
                _ => out.push((k, 1)),
            }
        }
    }
    out
}

#[test]
fn a_reset_starts_at_the_first_step_at_its_time_and_lasts_until_its_float_timer_exceeds_the_length() {
    let system = System::for_robot(v3(), Robot::Acrobot);
    let mut lengths = std::collections::BTreeSet::new();
    for i in 0..40 {
        // over a 60-s run: the accumulated time's rounding grows with t
        let t_start = 1.0 + 1.437 * i as f64;
        let c = cfg(&[(t_start, [1.0, 0.5])], ResetParams::default(), v3(), t_start + 0.3);
        let tr = run(&system, &c, &mut constant(0.0, 1.0));
        assert_eq!(tr.reset.len(), tr.steps(), "one flag per row with a torque");
        let s = stretches(&tr.reset);
        assert_eq!(s.len(), 1, "{s:?}");
        let (start, n) = s[0];
        let first = tr.t.iter().position(|&t| t >= t_start).unwrap();
        assert_eq!(start, first, "starts at the first step with t ≥ t_start");
        // the reference's timer: Σ of (t_k − t_{k−1}) over the reset's steps, checked before adding
        let mut timer = 0.0;
        let mut k = start;
        while timer <= 0.2 {
            timer += tr.t[k] - tr.t[k - 1];
            k += 1;
        }
        assert_eq!(n, k - start, "t_start {t_start}");
        lengths.insert(n);
    }
    assert_eq!(lengths.into_iter().collect::<Vec<_>>(), vec![100, 101], "rounding makes 100 or 101 steps");
}

#[test]
fn the_pid_kicks_at_a_later_reset_start_and_carries_its_integral_across_resets() {
    let mut no_gravity = v3();
    no_gravity.g = 0.0;
    let system = System::for_robot(no_gravity, Robot::Pendubot);
    let params = ResetParams { torque_limit: 1e9, ..ResetParams::default() };
    let targets = [[2.0, -1.0], [-1.5, 0.7]];
    let c = cfg(&[(0.3, targets[0]), (1.0, targets[1])], params, no_gravity, 1.6);
    let tr = run(&system, &c, &mut constant(0.4, 0.0));
    let s = stretches(&tr.reset);
    assert_eq!(s.len(), 2);
    // the errors of every PID call, in order, never cleared
    let mut errors: Vec<[f64; 2]> = Vec::new();
    for (r, &(start, n)) in s.iter().enumerate() {
        for k in start..start + n {
            let e = [targets[r][0] - tr.x_meas[k][0], targets[r][1] - tr.x_meas[k][1]];
            errors.push(e);
            let m = errors.len();
            for j in 0..2 {
                let integral: f64 = errors.iter().map(|e| e[j]).sum();
                let d = if m > 2 { 1.0 * (errors[m - 1][j] - errors[m - 2][j]) / 0.001 } else { 0.0 };
                let expected = 10.0 * e[j] + 0.1 * integral * 0.001 + d;
                let got = tr.u_cmd[k][j];
                assert!(
                    (got - expected).abs() <= 1e-9 * expected.abs().max(1.0),
                    "row {k} joint {j}: {got} vs {expected}"
                );
            }
        }
    }
    // the second reset's first call: a D kick against the first reset's last error
    let k = s[1].0;
    let kick = (targets[1][0] - tr.x_meas[k][0]) - (targets[0][0] - tr.x_meas[k - 1 - (k - s[0].0 - s[0].1)][0]);
    assert!(kick.abs() > 1.0, "targets far apart: {kick}");
    assert!(tr.u_cmd[k][0].abs() > 1000.0, "kd·Δe/0.001 dominates the first output: {}", tr.u_cmd[k][0]);
    // and both joints are driven during the reset, the passive one too
    assert!(tr.u[k + 5][1] != 0.0);
}

#[test]
fn gravity_compensation_holds_a_configuration_at_rest() {
    let model = v3();
    let system = System::for_robot(model, Robot::Acrobot);
    let q = [0.8, -1.1];
    let params = ResetParams { kp: 0.0, ki: 0.0, kd: 0.0, ..ResetParams::default() };
    let mut c = cfg(&[(0.0, q)], params, model, 0.15);
    c.x0 = State::new(q[0], q[1], 0.0, 0.0);
    let tr = run(&system, &c, &mut constant(0.0, 0.0));
    assert!(tr.reset.iter().all(|&r| r), "the whole run is one reset");
    let end = tr.x.last().unwrap();
    for i in 0..4 {
        assert!((end[i] - c.x0[i]).abs() < 1e-9, "{end:?}");
    }
    assert!(tr.u[0][1].abs() > 0.1 && tr.u[0][0].abs() > 0.1, "holding takes torque on both joints: {:?}", tr.u[0]);
}

#[test]
fn outside_resets_only_the_robots_joint_is_actuated_and_the_controller_is_told_after_each_reset() {
    let system = System::for_robot(v3(), Robot::Acrobot);
    let c = cfg(&[(0.2, [3.0, 0.0]), (0.9, [-3.0, 0.0])], ResetParams::default(), v3(), 1.6);
    let mut ctl = constant(3.0, 2.0);
    let tr = run(&system, &c, &mut ctl);
    let s = stretches(&tr.reset);
    assert_eq!(s.len(), 2);
    for k in 0..tr.steps() {
        if tr.reset[k] {
            assert!(tr.u[k][0].abs() <= 6.0 && tr.u[k][1].abs() <= 6.0);
        } else {
            assert_eq!(tr.u[k][0], 0.0, "row {k}: the acrobot's shoulder is passive outside resets");
            assert_eq!(tr.u[k][1], 2.0);
        }
    }
    assert!(s.iter().all(|&(k, _)| tr.u[k][0] != 0.0), "resets drive the passive joint");
    assert_eq!(ctl.after_resets, 2);
    assert_eq!(ctl.calls, tr.steps() - s.iter().map(|x| x.1).sum::<usize>(), "not asked during resets");
}

#[test]
fn runs_without_resets_have_no_reset_column() {
    let system = System::for_robot(v3(), Robot::Acrobot);
    let c = SimConfig { t_final: 0.1, ..SimConfig::leaderboard() };
    let tr = run(&system, &c, &mut constant(0.0, 1.0));
    assert!(tr.reset.is_empty());
}
