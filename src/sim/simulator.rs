use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::SimConfig;
use crate::control::Controller;
use crate::model::{ModelParams, Plant, Robot};
use crate::{seed, State, Torque};

/// The simulated system: the plant and the torque limits the simulator clips to.
#[derive(Debug, Clone)]
pub struct System {
    pub plant: Plant,
    /// Symmetric limits `|u_i| ≤ torque_limit_i`; the passive joint's is 0.
    pub torque_limit: Torque,
}

impl System {
    /// The robustness benchmark's system: reduced `B` of the robot, the file's limit on the
    /// actuated joint and 0 on the passive one, whatever the file says.
    pub fn for_robot(params: ModelParams, robot: Robot) -> Self {
        let mut torque_limit = Torque::zeros();
        let a = robot.actuated_joint();
        torque_limit[a] = [params.tl1, params.tl2][a];
        System { plant: Plant::for_robot(params, robot), torque_limit }
    }
}

/// Receives every recorded sample of a run. Row `k` is `(t_k, measured state given to the
/// controller, true state x_k, commanded torque, applied torque ν_k)`; `finish` gets the last
/// time and true state, which have no torque.
pub trait Observer {
    fn step(&mut self, t: f64, x_meas: &State, x: &State, u_cmd: &Torque, u: &Torque);
    fn finish(&mut self, t: f64, x: &State);
}

/// Observer that records nothing.
impl Observer for () {
    fn step(&mut self, _: f64, _: &State, _: &State, _: &Torque, _: &Torque) {}
    fn finish(&mut self, _: f64, _: &State) {}
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    pub t: f64,
    pub reason: String,
    /// The controller failed (e.g. an external process died), rather than the simulation
    /// diverging.
    pub controller_failed: bool,
}

impl Divergence {
    /// `diverged at t = … s: …` or `controller failed at t = … s: …` (the `failure_reason` of
    /// `runs.parquet`).
    pub fn describe(&self) -> String {
        let what = if self.controller_failed { "controller failed" } else { "diverged" };
        format!("{what} at t = {:.4} s: {}", self.t, self.reason)
    }
}

/// Result of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOutcome {
    /// Integration steps taken.
    pub steps: usize,
    pub t_end: f64,
    pub x_end: State,
    /// `Some` if the run ended early on a non-finite torque or state, or a blow-up.
    pub divergence: Option<Divergence>,
}

/// States beyond this magnitude (rad or rad/s) count as a blow-up and end the run.
pub const BLOW_UP: f64 = 1e8;

/// One simulation in the reference's order of operations (spec §4.3), per step `k`:
///
/// 1. measurement: the true state, delayed by `trunc(delay/dt)` whole steps (clamped to `x_0`,
///    mode `posvel` or `vel`), plus Gaussian noise per component;
/// 2. `u_cmd = controller.control(t_k, x_meas)` (the controller owns its filter);
/// 3. `ν = u_last + k·(u_cmd − u_last)` (applied literally, also for `k = 1`), plus torque
///    noise, clipped to `±torque_limit`, plus the perturbation sample `trunc(t_k/dt)`;
/// 4. `x_{k+1} = integrator(x_k, ν)`, `t_{k+1} = t_k + dt` (accumulated).
///
/// `noise_seed` seeds the measurement- and torque-noise streams (independent streams, so
/// enabling one does not change the other's draws). Nothing is allocated per step.
pub fn simulate<O: Observer + ?Sized>(
    system: &System,
    cfg: &SimConfig,
    controller: &mut dyn Controller,
    noise_seed: u64,
    observer: &mut O,
) -> SimOutcome {
    let imp = &cfg.imperfections;
    let dt = cfg.dt;
    let lag = cfg.delay_steps();
    let delay_vel_only = imp.delay_mode == super::DelayMode::Vel;
    let mut history = vec![cfg.x0; lag + 1];
    let meas_sigma = State::from(imp.meas_noise_sigma);
    let has_meas_noise = meas_sigma.iter().any(|&s| s != 0.0);
    let u_sigma = Torque::from(imp.torque_noise_sigma);
    let has_u_noise = u_sigma.iter().any(|&s| s != 0.0);
    let mut meas_rng = ChaCha8Rng::seed_from_u64(seed::stream(noise_seed, "measurement_noise"));
    let mut u_rng = ChaCha8Rng::seed_from_u64(seed::stream(noise_seed, "u_noise"));
    let tl = system.torque_limit;

    let mut t = cfg.t0;
    let mut x = cfg.x0;
    let mut u_last = Torque::zeros();
    let mut k = 0usize;
    let mut divergence = None;
    while t < cfg.t_final {
        // 1. measurement
        history[k % (lag + 1)] = x;
        let mut x_meas = x;
        if lag > 0 {
            let past = if k >= lag { history[(k - lag) % (lag + 1)] } else { cfg.x0 };
            if delay_vel_only {
                x_meas[2] = past[2];
                x_meas[3] = past[3];
            } else {
                x_meas = past;
            }
        }
        if has_meas_noise {
            for i in 0..4 {
                let z: f64 = StandardNormal.sample(&mut meas_rng);
                x_meas[i] += meas_sigma[i] * z;
            }
        }
        // 2. controller
        let u_cmd = controller.control(t, &x_meas);
        // 3. applied torque
        let mut u = u_last + (u_cmd - u_last) * imp.response;
        if has_u_noise {
            for i in 0..2 {
                let z: f64 = StandardNormal.sample(&mut u_rng);
                u[i] += u_sigma[i] * z;
            }
        }
        for i in 0..2 {
            u[i] = u[i].clamp(-tl[i], tl[i]);
        }
        if let Some(p) = &imp.perturbation {
            let idx = (t / dt).trunc() as usize;
            u[0] += p.at(0, idx);
            u[1] += p.at(1, idx);
        }
        if !u.iter().all(|v| v.is_finite()) {
            divergence = Some(match controller.failure() {
                Some(reason) => Divergence { t, reason, controller_failed: true },
                None => Divergence {
                    t,
                    reason: format!("non-finite torque [{}, {}] (commanded [{}, {}])", u[0], u[1], u_cmd[0], u_cmd[1]),
                    controller_failed: false,
                },
            });
            break;
        }
        observer.step(t, &x_meas, &x, &u_cmd, &u);
        // 4. integration
        x = cfg.integrator.step(&system.plant, &x, &u, dt);
        t += dt;
        k += 1;
        u_last = u;
        if !x.iter().all(|v| v.is_finite()) {
            divergence = Some(Divergence { t, reason: "non-finite state".into(), controller_failed: false });
            break;
        }
        if x.amax() > BLOW_UP {
            divergence =
                Some(Divergence { t, reason: format!("state blow-up (|x| > {BLOW_UP:e})"), controller_failed: false });
            break;
        }
    }
    observer.finish(t, &x);
    SimOutcome { steps: k, t_end: t, x_end: x, divergence }
}
