//! The steppable `Episode`: driving episodes by hand, interleaved, gives exactly what `simulate` gives.

use dpbench::control::Controller;
use dpbench::model::{ModelParams, Robot};
use dpbench::sim::{simulate, DelayMode, Episode, Imperfections, Perturbation, SimConfig, SimOutcome, System, Trace};
use dpbench::{State, Torque};

fn system(robot: Robot) -> System {
    let p = ModelParams::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/models/design_A.0_model_2.0_leaderboard.toml"
    )))
    .unwrap();
    System::for_robot(p, robot)
}

/// A state-dependent law, so any difference in the measurement changes the trajectory.
struct Feedback {
    gain: f64,
}
impl Controller for Feedback {
    fn control(&mut self, t: f64, x: &State) -> Torque {
        let u = self.gain * (3.0 * (4.0 * t).sin() - 0.3 * x[2] - 0.1 * x[3] + 0.05 * x[0]);
        Torque::new(u, u)
    }
}

fn noisy_delayed() -> SimConfig {
    SimConfig {
        t_final: 2.0,
        imperfections: Imperfections {
            meas_noise_sigma: [0.0, 0.0, 0.05, 0.05],
            delay_s: 0.01,
            delay_mode: DelayMode::Posvel,
            torque_noise_sigma: [0.2, 0.2],
            response: 0.7,
            perturbation: Some(Perturbation { pulses: vec![], rows: [vec![0.01; 1000], vec![-0.02; 1000]] }),
            resets: None,
        },
        ..SimConfig::leaderboard()
    }
}

fn vel_delay() -> SimConfig {
    SimConfig {
        t_final: 3.0,
        imperfections: Imperfections { delay_s: 0.03, delay_mode: DelayMode::Vel, ..Default::default() },
        ..SimConfig::leaderboard()
    }
}

fn alone(system: &System, cfg: &SimConfig, gain: f64, seed: u64) -> (Trace, SimOutcome) {
    let mut trace = Trace::default();
    let out = simulate(system, cfg, &mut Feedback { gain }, seed, &mut trace);
    (trace, out)
}

#[test]
fn two_interleaved_episodes_match_two_simulate_calls_bit_for_bit() {
    let (sa, sb) = (system(Robot::Pendubot), system(Robot::Acrobot));
    let (ca, cb) = (noisy_delayed(), vel_delay());
    let (mut ka, mut kb) = (Feedback { gain: 1.0 }, Feedback { gain: -0.8 });
    let (mut ta, mut tb) = (Trace::default(), Trace::default());
    let mut a = Episode::new(&sa, &ca, 11);
    let mut b = Episode::new(&sb, &cb, 12);
    // lockstep: both measure, then both apply, as a batch of runs would
    while !a.is_done() || !b.is_done() {
        let ma = (!a.is_done()).then(|| a.measure());
        let mb = (!b.is_done()).then(|| b.measure());
        if let Some(m) = ma {
            let u = ka.control(a.t(), &m);
            a.apply(u, &mut ta, || None);
        }
        if let Some(m) = mb {
            let u = kb.control(b.t(), &m);
            b.apply(u, &mut tb, || None);
        }
    }
    let (oa, ob) = (a.finish(&mut ta), b.finish(&mut tb));
    let (ra, rao) = alone(&sa, &ca, 1.0, 11);
    let (rb, rbo) = alone(&sb, &cb, -0.8, 12);
    assert_eq!(oa.steps, 1000);
    assert_eq!(ob.steps, 1501, "3 s of accumulated 2-ms steps");
    // PartialEq on f64 vectors: bit-for-bit equal values (no NaN occurs in these runs)
    assert_eq!((ta, oa), (ra, rao));
    assert_eq!((tb, ob), (rb, rbo));
}

#[test]
fn an_episode_that_diverges_stops_and_reports_like_simulate() {
    let s = system(Robot::Pendubot);
    let cfg = vel_delay();
    struct NanAt(f64);
    impl Controller for NanAt {
        fn control(&mut self, t: f64, _: &State) -> Torque {
            Torque::new(if t > self.0 { f64::NAN } else { 1.0 }, 0.0)
        }
        fn failure(&self) -> Option<String> {
            Some("process died".into())
        }
    }
    let mut e = Episode::new(&s, &cfg, 0);
    let mut c = NanAt(0.5);
    let mut asked = 0;
    while !e.is_done() {
        let m = e.measure();
        let u = c.control(e.t(), &m);
        e.apply(u, &mut (), || {
            asked += 1;
            c.failure()
        });
    }
    let out = e.finish(&mut ());
    assert_eq!(asked, 1, "the failure reason is asked once, on the non-finite torque");
    let d = out.divergence.clone().expect("a NaN torque ends the run");
    assert!(d.controller_failed && d.reason == "process died", "{d:?}");
    assert_eq!(out, simulate(&s, &cfg, &mut NanAt(0.5), 0, &mut ()));
    assert!(out.t_end > 0.5 && out.t_end < 0.51, "{}", out.t_end);
}
