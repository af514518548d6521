//! One environment: episodes drawn from the settings ([`GymConfig`]) and stepped on the simulator's
//! [`Episode`], in its order (measure, reset torque, apply); the observation is the measurement.

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::GymConfig;
use crate::rl::randomise::EpisodeSetup;
use crate::rl::{near_rest_start, normalise, unnormalise};
use crate::sim::{Episode, SimConfig, System};
use crate::{seed, State, Torque};

self_cell::self_cell!(
    /// A running episode and the system and settings it borrows.
    struct Live {
        owner: EpisodeSetup,
        #[not_covariant]
        dependent: Episode,
    }
);

/// What one step gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOut {
    /// The next observation: the measured state `[q1, q2, q̇1, q̇2]` (rad, rad/s; the true state when
    /// neither noise nor delay is on); after a divergence, the last measurement before it.
    pub obs: State,
    /// The shipped recipe's reward of the true state reached and the action, plus its action-rate term,
    /// times `reward_scale`; 0 on the step that diverged.
    pub reward: f64,
    /// The episode ended by divergence (non-finite or blown-up state): [`GymEnv::failure`] says why.
    pub terminated: bool,
    /// The episode reached its length.
    pub truncated: bool,
}

/// An action the environment cannot take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The action is NaN or infinite (a finite torque outside the limit is clipped instead).
    #[error("action {value}: expected a finite torque (N·m)")]
    NotFinite {
        /// The action given (N·m).
        value: f64,
    },
    /// A step after the episode was terminated or truncated, before a reset.
    #[error("the episode has ended (terminated or truncated): call reset() first")]
    Ended,
}

/// One environment.
pub struct GymEnv {
    cfg: Arc<GymConfig>,
    /// Every draw of the episodes: randomisation, starts, reset schedules, noise seeds.
    rng: ChaCha8Rng,
    live: Live,
    obs: State,
    /// The previous action (N·m), 0 at an episode's start, for the reward's action-rate term.
    prev_u: f64,
    steps: usize,
    ended: bool,
}

impl GymEnv {
    /// An environment seeded with `seed` (as [`GymEnv::seed`]), at the start of its first episode.
    pub fn new(cfg: Arc<GymConfig>, seed: u64) -> Self {
        let mut rng = Self::rng(seed);
        let live = Self::draw(&cfg, &mut rng, None);
        let mut env = GymEnv { cfg, rng, live, obs: State::zeros(), prev_u: 0.0, steps: 0, ended: false };
        env.obs = env.live.with_dependent_mut(|_, ep| ep.measure());
        env
    }

    fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed::stream(seed, "gym_episodes"))
    }

    /// Restart the stream of episode draws from `seed` (the next [`GymEnv::reset`] draws the first).
    pub fn seed(&mut self, seed: u64) {
        self.rng = Self::rng(seed);
    }

    /// The settings.
    pub fn config(&self) -> &GymConfig {
        &self.cfg
    }

    /// One episode's system and settings: randomisation drawn about the nominal model, the start
    /// (`x0`, else the training start if asked for, else the configured `x0`), the reset schedule.
    fn draw(cfg: &GymConfig, rng: &mut ChaCha8Rng, x0: Option<State>) -> Live {
        let draw = cfg.randomise.draw(&cfg.params, cfg.robot, cfg.dt, 1.0, rng);
        let x0 = match (x0, cfg.start_noise) {
            (Some(x0), _) => x0,
            (None, Some([noise, offset])) => unnormalise(&near_rest_start(noise, offset, rng), cfg.reward.v_max),
            (None, None) => cfg.x0,
        };
        let mut imperfections = draw.imperfections;
        imperfections.resets = cfg.resets.as_ref().map(|r| r.for_run(rng.random(), cfg.params, None));
        let mut system = System::for_robot(draw.params, cfg.robot);
        system.torque_limit[cfg.robot.actuated_joint()] = cfg.torque_limit;
        let sim = SimConfig {
            integrator: cfg.integrator,
            dt: cfg.dt,
            t0: 0.0,
            // one step beyond the episode, so accumulated rounding never ends it early
            t_final: (cfg.episode_steps + 1) as f64 * cfg.dt,
            x0,
            imperfections,
        };
        let setup = EpisodeSetup { system, sim, noise_seed: draw.noise_seed };
        Live::new(setup, |s| Episode::new(&s.system, &s.sim, s.noise_seed))
    }

    /// Start a new episode (from `x0` if given); returns its first observation.
    pub fn reset(&mut self, x0: Option<State>) -> State {
        self.live = Self::draw(&self.cfg, &mut self.rng, x0);
        self.obs = self.live.with_dependent_mut(|_, ep| ep.measure());
        self.prev_u = 0.0;
        self.steps = 0;
        self.ended = false;
        self.obs
    }

    /// The current observation.
    pub fn obs(&self) -> State {
        self.obs
    }

    /// Whether the episode has ended (the next step needs a reset).
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Why the episode diverged, if it did.
    pub fn failure(&self) -> Option<String> {
        self.live.with_dependent(|_, ep| ep.divergence().map(|d| d.describe()))
    }

    /// Apply the torque `u` (N·m) on the actuated joint for one step (the reset controller's instead
    /// while a v3 reset drives the robot). The reward is the shipped recipe's of the true state
    /// reached and the action (as a fraction of the recipe's `torque_max`), times `reward_scale`.
    #[inline]
    pub fn step(&mut self, u: f64) -> Result<StepOut, StepError> {
        if !u.is_finite() {
            return Err(StepError::NotFinite { value: u });
        }
        if self.ended {
            return Err(StepError::Ended);
        }
        let cfg = &*self.cfg;
        let x_meas = self.obs;
        let mut cmd = Torque::zeros();
        cmd[cfg.robot.actuated_joint()] = u;
        let (x, meas, diverged) = self.live.with_dependent_mut(|_, ep| {
            let torque = ep.reset_torque(&x_meas).unwrap_or(cmd);
            ep.apply(torque, &mut (), || None);
            if ep.is_done() {
                (*ep.x(), x_meas, true)
            } else {
                (*ep.x(), ep.measure(), false)
            }
        });
        self.steps += 1;
        let w = &cfg.reward;
        let (a, prev) = (u / w.torque_max, self.prev_u / w.torque_max);
        let reward = if diverged {
            0.0
        } else {
            cfg.reward_scale * (w.evaluate(&normalise(&x, w.v_max), a).reward + w.action_rate_term(a, prev))
        };
        self.prev_u = u;
        self.obs = meas;
        let truncated = !diverged && self.steps >= cfg.episode_steps;
        self.ended = diverged || truncated;
        Ok(StepOut { obs: meas, reward, terminated: diverged, truncated })
    }
}
