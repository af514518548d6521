//! One run's simulation state, advanced a step at a time: the reference's order of operations without the
//! controller call, so a loop, a lockstep batch or a reset schedule can drive it.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::resets::ResetState;
use super::simulator::{Divergence, Observer, SimOutcome, System, BLOW_UP};
use super::{DelayMode, SimConfig};
use crate::{seed, State, Torque};

/// The state of one run between steps. A step `k` is split in two around the controller:
///
/// 1. [`Episode::measure`]: the true state, delayed by `trunc(delay/dt)` whole steps (clamped to `x_0`,
///    mode `posvel` or `vel`), plus Gaussian noise per component;
/// 2. (the caller asks its controller for `u_cmd` at `t_k` and the measurement);
///    With resets (simulation v3), [`Episode::reset_torque`] first says whether the reset controller
///    drives this step instead; then both joints are actuated (`B = I`) and clipped to the reset limit;
/// 3. [`Episode::apply`]: `ν = u_last + k·(u_cmd − u_last)` (applied literally, also for `k = 1`), plus
///    torque noise, clipped to `±torque_limit`, plus the perturbation sample `trunc(t_k/dt)`;
///    then `x_{k+1} = integrator(x_k, ν)`, `t_{k+1} = t_k + dt` (accumulated).
///
/// The noise streams are seeded from `noise_seed` (independent streams, so enabling one does not change
/// the other's draws). The delay buffer is allocated once in [`Episode::new`]; nothing is allocated per step.
pub struct Episode<'a> {
    system: &'a System,
    cfg: &'a SimConfig,
    lag: usize,
    delay_vel_only: bool,
    history: Vec<State>,
    meas_sigma: State,
    has_meas_noise: bool,
    u_sigma: Torque,
    has_u_noise: bool,
    meas_rng: ChaCha8Rng,
    u_rng: ChaCha8Rng,
    t: f64,
    x: State,
    x_meas: State,
    u_last: Torque,
    k: usize,
    divergence: Option<Divergence>,
    resets: Option<ResetState<'a>>,
    /// This step's torque comes from the reset controller.
    reset_step: bool,
    /// `Σ |u_cmd,passive| · dt` so far, outside resets.
    passive_impulse: f64,
}

/// About the run's step count, capped at 10⁹: a capacity hint from [`SimConfig::steps_estimate`], not
/// [`super::step_count`]'s loop over every step (an environment's episode may be 10⁹ steps long).
fn capacity_hint(cfg: &SimConfig) -> usize {
    cfg.steps_estimate().min(1e9) as usize + 1
}

impl<'a> Episode<'a> {
    /// A run at `cfg.t0`, `cfg.x0`, with zero previous torque.
    pub fn new(system: &'a System, cfg: &'a SimConfig, noise_seed: u64) -> Self {
        let imp = &cfg.imperfections;
        let lag = cfg.delay_steps();
        let meas_sigma = State::from(imp.meas_noise_sigma);
        let u_sigma = Torque::from(imp.torque_noise_sigma);
        Episode {
            system,
            cfg,
            lag,
            delay_vel_only: imp.delay_mode == DelayMode::Vel,
            history: vec![cfg.x0; lag + 1],
            meas_sigma,
            has_meas_noise: meas_sigma.iter().any(|&s| s != 0.0),
            u_sigma,
            has_u_noise: u_sigma.iter().any(|&s| s != 0.0),
            meas_rng: ChaCha8Rng::seed_from_u64(seed::stream(noise_seed, "measurement_noise")),
            u_rng: ChaCha8Rng::seed_from_u64(seed::stream(noise_seed, "u_noise")),
            t: cfg.t0,
            x: cfg.x0,
            x_meas: cfg.x0,
            u_last: Torque::zeros(),
            k: 0,
            divergence: None,
            resets: imp.resets.as_ref().map(|r| ResetState::new(r, &system.plant.params, capacity_hint(cfg))),
            reset_step: false,
            passive_impulse: 0.0,
        }
    }

    /// True once the accumulated time has reached `t_final` or the run diverged.
    #[inline]
    #[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
    pub fn is_done(&self) -> bool {
        self.divergence.is_some() || !(self.t < self.cfg.t_final)
    }

    /// Current time `t_k` (s), summed step by step.
    #[inline]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current true state `x_k`.
    #[inline]
    pub fn x(&self) -> &State {
        &self.x
    }

    /// Why the run ended early, once it diverged (or its controller failed).
    #[inline]
    pub fn divergence(&self) -> Option<&Divergence> {
        self.divergence.as_ref()
    }

    /// Steps taken so far.
    #[inline]
    pub fn steps(&self) -> usize {
        self.k
    }

    /// Step 1: the measurement the controller sees at `t_k`. Draws this step's measurement noise, so call
    /// it exactly once per step, before [`Episode::apply`].
    #[inline]
    pub fn measure(&mut self) -> State {
        let lag = self.lag;
        let k = self.k;
        self.history[k % (lag + 1)] = self.x;
        let mut x_meas = self.x;
        if lag > 0 {
            let past = if k >= lag { self.history[(k - lag) % (lag + 1)] } else { self.cfg.x0 };
            if self.delay_vel_only {
                x_meas[2] = past[2];
                x_meas[3] = past[3];
            } else {
                x_meas = past;
            }
        }
        if self.has_meas_noise {
            for i in 0..4 {
                let z: f64 = StandardNormal.sample(&mut self.meas_rng);
                x_meas[i] += self.meas_sigma[i] * z;
            }
        }
        self.x_meas = x_meas;
        x_meas
    }

    /// Step 2 of a run with resets (simulation v3), after [`Episode::measure`]: the reset controller's
    /// torque when a reset drives this step (the wrapped controller is then not asked), else `None`.
    /// Always `None` without resets. Call it once per step, before [`Episode::apply`].
    #[inline]
    pub fn reset_torque(&mut self, x_meas: &State) -> Option<Torque> {
        let u = self.resets.as_mut()?.torque(self.t, x_meas);
        self.reset_step = u.is_some();
        u
    }

    /// True once, on the first step after a reset ended (before the wrapped controller is asked again).
    #[inline]
    pub fn take_after_reset(&mut self) -> bool {
        self.resets.as_mut().is_some_and(|r| std::mem::take(&mut r.after_reset))
    }

    /// `Σ |u_cmd,passive| · dt` (N·m·s) over the steps applied so far outside resets.
    #[inline]
    pub fn passive_impulse_nms(&self) -> f64 {
        self.passive_impulse
    }

    /// `(start, end)` times (s) of the resets finished so far.
    pub fn reset_intervals(&self) -> &[(f64, f64)] {
        self.resets.as_ref().map_or(&[], |r| &r.intervals)
    }

    /// Step 3: apply the controller's torque `u_cmd` for the last measurement and integrate one step.
    /// On a non-finite applied torque the run ends; `failure` is then asked whether the controller failed
    /// (its reason) rather than computed a non-finite torque. A non-finite state or a blow-up also ends it.
    #[inline]
    pub fn apply<O: Observer + ?Sized>(
        &mut self,
        u_cmd: Torque,
        observer: &mut O,
        failure: impl FnOnce() -> Option<String>,
    ) {
        let imp = &self.cfg.imperfections;
        let reset_step = std::mem::take(&mut self.reset_step);
        let (tl, plant) = match &self.resets {
            Some(r) if reset_step => {
                debug_assert!(r.active());
                let l = self.cfg.imperfections.resets.as_ref().map_or(0.0, |r| r.params.torque_limit);
                (Torque::new(l, l), &r.full_plant)
            }
            _ => (self.system.torque_limit, &self.system.plant),
        };
        let t = self.t;
        let mut u = self.u_last + (u_cmd - self.u_last) * imp.response;
        if self.has_u_noise {
            for i in 0..2 {
                let z: f64 = StandardNormal.sample(&mut self.u_rng);
                u[i] += self.u_sigma[i] * z;
            }
        }
        for i in 0..2 {
            u[i] = u[i].clamp(-tl[i], tl[i]);
        }
        if let Some(p) = &imp.perturbation {
            let idx = (t / self.cfg.dt).trunc() as usize;
            u[0] += p.at(0, idx);
            u[1] += p.at(1, idx);
        }
        if !u.iter().all(|v| v.is_finite()) {
            self.divergence = Some(match failure() {
                Some(reason) => Divergence { t, reason, controller_failed: true },
                None => Divergence {
                    t,
                    reason: format!("non-finite torque [{}, {}] (commanded [{}, {}])", u[0], u[1], u_cmd[0], u_cmd[1]),
                    controller_failed: false,
                },
            });
            return;
        }
        if self.resets.is_some() {
            observer.reset_row(reset_step);
        }
        if let (false, Some(p)) = (reset_step, self.system.passive_joint) {
            self.passive_impulse += u_cmd[p].abs() * self.cfg.dt;
        }
        observer.step(t, &self.x_meas, &self.x, &u_cmd, &u);
        self.x = self.cfg.integrator.step(plant, &self.x, &u, self.cfg.dt);
        self.t += self.cfg.dt;
        self.k += 1;
        self.u_last = u;
        if !self.x.iter().all(|v| v.is_finite()) {
            self.divergence =
                Some(Divergence { t: self.t, reason: "non-finite state".into(), controller_failed: false });
        } else if self.x.amax() > BLOW_UP {
            self.divergence = Some(Divergence {
                t: self.t,
                reason: format!("state blow-up (|x| > {BLOW_UP:e})"),
                controller_failed: false,
            });
        }
    }

    /// End the run: the observer gets the last time and true state, and the outcome is returned.
    pub fn finish<O: Observer + ?Sized>(self, observer: &mut O) -> SimOutcome {
        observer.finish(self.t, &self.x);
        SimOutcome {
            steps: self.k,
            t_end: self.t,
            x_end: self.x,
            divergence: self.divergence,
            passive_impulse_nms: self.passive_impulse,
        }
    }
}
