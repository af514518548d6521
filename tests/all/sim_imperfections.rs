//! Each simulator imperfection in isolation (docs/simulator.md, "One step, in the reference's order").

use crate::common;

use common::models::{self, PENDUBOT_V1};
use dpbench::control::{Controller, ControllerSpec};
use dpbench::model::Robot;
use dpbench::sim::{simulate, DelayMode, Perturbation, SimConfig, System, Trace};
use dpbench::{State, Torque};

fn pendubot() -> System {
    let p = models::load(PENDUBOT_V1);
    System::for_robot(p, Robot::Pendubot)
}

/// Commands a constant torque, or a sine on joint 1 when `sine` is set.
#[derive(Debug, Clone, Copy)]
struct Const {
    u: [f64; 2],
    sine: bool,
}
impl Controller for Const {
    fn control(&mut self, t: f64, _: &State) -> Torque {
        let s = if self.sine { (5.0 * t).sin() } else { 1.0 };
        Torque::new(self.u[0] * s, self.u[1])
    }
}
impl ControllerSpec for Const {
    fn build(&self, _: u64) -> Box<dyn Controller> {
        Box::new(*self)
    }
}

fn run(system: &System, cfg: &SimConfig, c: &Const, seed: u64) -> (Trace, dpbench::sim::SimOutcome) {
    let mut trace = Trace::default();
    let out = simulate(system, cfg, c.build(0).as_mut(), seed, &mut trace);
    (trace, out)
}

fn cfg_with(f: impl FnOnce(&mut SimConfig)) -> SimConfig {
    let mut cfg = SimConfig { t_final: 3.0, ..SimConfig::leaderboard() };
    f(&mut cfg);
    cfg
}

const SINE: Const = Const { u: [3.0, 0.0], sine: true };

#[test]
fn delay_of_k_steps_shows_the_state_k_steps_back() {
    let sys = pendubot();
    for (delay, lag) in [(0.006, 3usize), (0.002, 1), (0.001, 0), (0.04, 20)] {
        let cfg = cfg_with(|c| {
            c.imperfections.delay_s = delay;
            c.imperfections.delay_mode = DelayMode::Posvel;
        });
        assert_eq!(cfg.delay_steps(), lag);
        let (tr, _) = run(&sys, &cfg, &SINE, 0);
        for k in 0..tr.steps() {
            assert_eq!(tr.x_meas[k], tr.x[k.saturating_sub(lag)], "delay {delay} step {k}");
        }
    }
    let cfg = cfg_with(|c| {
        c.imperfections.delay_s = 0.006;
        c.imperfections.delay_mode = DelayMode::Vel;
    });
    let (tr, _) = run(&sys, &cfg, &SINE, 0);
    for k in 0..tr.steps() {
        let past = tr.x[k.saturating_sub(3)];
        assert_eq!(tr.x_meas[k], State::new(tr.x[k][0], tr.x[k][1], past[2], past[3]));
    }
    assert_ne!(tr.x_meas[100], tr.x[100], "the delay acts");
}

#[test]
fn torque_response_sequences_of_spec_case_26() {
    let sys = pendubot();
    let cases: [(f64, f64, &[f64]); 3] = [
        (0.5, 2.0, &[1.0, 1.5, 1.75, 1.875]),
        (1.5, 2.0, &[3.0, 1.5, 2.25, 1.875]),
        (1.5, 5.0, &[6.0, 4.5, 5.25, 4.875]),
    ];
    for (k, cmd, expect) in cases {
        let cfg = cfg_with(|c| c.imperfections.response = k);
        let (tr, _) = run(&sys, &cfg, &Const { u: [cmd, 0.0], sine: false }, 0);
        let got: Vec<f64> = tr.u[..expect.len()].iter().map(|u| u[0]).collect();
        assert_eq!(got, expect, "k = {k}, command {cmd}");
    }
    // k = 1 is applied literally and gives the command
    let (tr, _) = run(&sys, &cfg_with(|_| {}), &Const { u: [2.0, 0.0], sine: false }, 0);
    assert!(tr.u.iter().all(|u| u[0] == 2.0));
}

#[test]
fn passive_joint_gets_no_torque_and_limits_clip() {
    let sys = pendubot();
    let cfg = cfg_with(|c| c.imperfections.torque_noise_sigma = [0.0, 1.0]);
    let (tr, _) = run(&sys, &cfg, &Const { u: [9.0, 4.0], sine: false }, 0);
    assert!(tr.u.iter().all(|u| u[1] == 0.0 && u[0] == 6.0));
    assert!(tr.u_cmd.iter().all(|u| u[0] == 9.0 && u[1] == 4.0), "the commanded torque is recorded unclipped");
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt())
}

/// With N = 1501 draws the standard error of a sample std is σ/√(2N) ≈ 1.8 % of σ, of the mean
/// σ/√N ≈ 2.6 % of σ: 8 % and 12 % bounds are more than 4 standard errors.
#[test]
#[allow(
    clippy::needless_range_loop,
    reason = "index loops follow the metric formulas (several arrays share the index)"
)]
fn noise_has_the_requested_sigma() {
    let sys = pendubot();
    let sigma = [0.1, 0.2, 0.3, 0.4];
    let cfg = cfg_with(|c| c.imperfections.meas_noise_sigma = sigma);
    let (tr, _) = run(&sys, &cfg, &SINE, 7);
    for i in 0..4 {
        let d: Vec<f64> = (0..tr.steps()).map(|k| tr.x_meas[k][i] - tr.x[k][i]).collect();
        let (m, s) = mean_std(&d);
        assert!((s / sigma[i] - 1.0).abs() < 0.08, "component {i}: std {s}");
        assert!(m.abs() < 0.12 * sigma[i], "component {i}: mean {m}");
    }
    let cfg = cfg_with(|c| c.imperfections.torque_noise_sigma = [0.5, 0.0]);
    let (tr, _) = run(&sys, &cfg, &Const { u: [0.0, 0.0], sine: false }, 7);
    let (m, s) = mean_std(&tr.u.iter().map(|u| u[0]).collect::<Vec<_>>());
    assert!((s / 0.5 - 1.0).abs() < 0.08 && m.abs() < 0.06, "torque noise mean {m} std {s}");
    assert!(tr.x_meas.iter().zip(&tr.x).all(|(a, b)| a == b), "no measurement noise when only torque noise is set");
}

#[test]
fn same_seed_same_trace_other_seed_other_trace() {
    let sys = pendubot();
    let cfg = cfg_with(|c| {
        c.imperfections.meas_noise_sigma = [0.0, 0.0, 0.2, 0.2];
        c.imperfections.torque_noise_sigma = [0.3, 0.0];
    });
    let (a, _) = run(&sys, &cfg, &SINE, 42);
    let (b, _) = run(&sys, &cfg, &SINE, 42);
    let (c, _) = run(&sys, &cfg, &SINE, 43);
    assert_eq!(a, b);
    assert_ne!(a.x_meas, c.x_meas);
    assert_ne!(a.u, c.u);
}

#[test]
fn perturbation_uses_the_accumulated_time_index_after_clipping() {
    let sys = pendubot();
    let n = 5000;
    let rows = [(0..n).map(|i| i as f64 * 1e-6).collect::<Vec<_>>(), vec![1.0; n]];
    let cfg = SimConfig {
        imperfections: dpbench::sim::Imperfections {
            perturbation: Some(Perturbation { pulses: vec![], rows }),
            ..Default::default()
        },
        ..SimConfig::leaderboard()
    };
    let (tr, _) = run(&sys, &cfg, &Const { u: [7.0, 0.0], sine: false }, 0);
    assert_eq!(tr.u[1006][0], 6.0 + 1006e-6);
    assert_eq!(tr.u[1007][0], 6.0 + 1006e-6, "trunc(2.014 accumulated / dt) = 1006 at step 1007");
    assert_eq!(tr.u[5][1], 1.0, "pulses on the passive joint are recorded (and inert under the reduced B)");
}

#[test]
fn divergence_ends_the_run_with_a_reason() {
    let sys = pendubot();
    let (tr, out) = run(&sys, &cfg_with(|_| {}), &Const { u: [f64::NAN, 0.0], sine: false }, 0);
    let d = out.divergence.expect("NaN torque is a divergence");
    assert!(d.reason.contains("non-finite torque"));
    assert_eq!(tr.steps(), 0);
    let mut p = sys.plant.params;
    p.b1 = -50.0;
    let sys = System::for_robot(p, Robot::Pendubot);
    let (_, out) = run(&sys, &cfg_with(|c| c.t_final = 10.0), &SINE, 0);
    let d = out.divergence.expect("negative damping blows up");
    assert!(d.t < 10.0, "{d:?}");
}
