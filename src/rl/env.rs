//! The SAC training environment (`docs/training.md`, "What is trained").
//!
//! The environment's state *is* the normalised observation
//! `o = [((q1 mod 2π) − π)/π, ((q2 mod 2π) − π)/π, clip(q̇1, ±v_max)/v_max, clip(q̇2, ±v_max)/v_max]`.
//! A step unnormalises (`q = π o + π`, `q̇ = v_max o`), applies the torque `τ_max·a` on the
//! actuated joint, integrates one RK4 step of `dt` (100 Hz) on the frictionless plant, and
//! normalises again — so angles are re-wrapped and velocities clipped every step, as in the
//! reference.
//!
//! With `history = k > 0` the policy's observation is longer: the current one, then the `k` previous
//! observations (newest first), then the `k` previous actions (newest first), one training step
//! (`dt`) apart — `4 + 5k` values ([`TrainEnv::observation`]). At an episode's start the past
//! observations are the first observation repeated and the past actions 0 (the system at rest).

use std::f64::consts::PI;

use rand::Rng;

use crate::model::wrap::wrap_0_2pi;
use crate::model::{ModelParams, Plant, Robot};
use crate::sim::Integrator;
use crate::{State, Torque};

/// Settings of the training environment.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfig {
    pub robot: Robot,
    /// Plant parameters (the loader applies `Ir = b = cf = 0`).
    pub params: ModelParams,
    /// Integration step (s); 0.01 in the reference.
    pub dt: f64,
    /// Torque per unit action (N·m); 5 in the reference.
    pub torque_max: f64,
    /// Velocity normalisation and clip (rad/s); 20 in the reference.
    pub v_max: f64,
    /// Episode length (steps) before truncation.
    pub episode_steps: usize,
    /// Training reset: `o = [−1, −1, 0, 0] + n`, `n = reset_noise·U[0,1)⁴` with
    /// `reset_velocity_offset` subtracted from both velocity entries (reference: 0.01, 0.05).
    pub reset_noise: f64,
    pub reset_velocity_offset: f64,
    /// Fraction of training episodes that start anywhere instead ("exploring starts"; not in
    /// the reference, whose value is 0): angles uniform over the circle, velocities uniform in
    /// `±reset_uniform_velocity` rad/s.
    pub reset_uniform_fraction: f64,
    pub reset_uniform_velocity: f64,
    /// Two-stage training: the exploring starts stop once training has taken this many environment
    /// steps, and every later reset is the near-rest start (`None`: they never stop).
    pub reset_uniform_until: Option<u64>,
    /// Past observations and actions in the policy's observation (`[env] history`, 0: none).
    pub history: usize,
}

/// Width of the policy's observation with `history` past observations and actions: `4 + 5·history`.
#[inline]
pub(super) fn obs_dim(history: usize) -> usize {
    4 + 5 * history
}

impl EnvConfig {
    /// Width of the policy's observation ([`obs_dim`] of `history`).
    pub fn obs_dim(&self) -> usize {
        obs_dim(self.history)
    }
}

/// Normalised observation of a physical state.
#[inline]
pub fn normalise(x: &State, v_max: f64) -> [f64; 4] {
    [
        (wrap_0_2pi(x[0]) - PI) / PI,
        (wrap_0_2pi(x[1]) - PI) / PI,
        x[2].clamp(-v_max, v_max) / v_max,
        x[3].clamp(-v_max, v_max) / v_max,
    ]
}

/// Physical state of an observation: `q = π o + π`, `q̇ = v_max o`.
#[inline]
pub fn unnormalise(o: &[f64; 4], v_max: f64) -> State {
    State::new(PI * o[0] + PI, PI * o[1] + PI, v_max * o[2], v_max * o[3])
}

/// The reference's training start, an observation near hanging down at rest:
/// `o = [−1, −1, 0, 0] + noise·U[0,1)⁴`, with `velocity_offset` subtracted from both velocity entries.
pub fn near_rest_start<R: Rng>(noise: f64, velocity_offset: f64, rng: &mut R) -> [f64; 4] {
    let mut o = [-1.0, -1.0, 0.0, 0.0];
    for (i, v) in o.iter_mut().enumerate() {
        *v += noise * rng.random::<f64>();
        if i >= 2 {
            *v -= velocity_offset;
        }
    }
    o
}

/// One training environment.
#[derive(Debug, Clone)]
pub struct TrainEnv {
    pub cfg: EnvConfig,
    plant: Plant,
    /// Current observation.
    pub obs: [f64; 4],
    /// Steps taken in the current episode.
    pub t: usize,
    /// The previous action of this episode (0 at a reset), for the action-rate term of the reward.
    pub prev_action: f64,
    /// Whether resets may be exploring starts (false in the second stage, `reset_uniform_until`).
    pub exploring: bool,
    /// The past `history` observations then the past `history` actions, newest first (`5·history`
    /// values, the tail of [`TrainEnv::observation`]).
    pub past: Vec<f64>,
}

impl TrainEnv {
    pub fn new(cfg: EnvConfig) -> Self {
        let plant = Plant::for_robot(cfg.params.frictionless(), cfg.robot);
        let past = vec![0.0; 5 * cfg.history];
        let mut env =
            TrainEnv { cfg, plant, obs: [-1.0, -1.0, 0.0, 0.0], t: 0, prev_action: 0.0, exploring: true, past };
        env.start_history();
        env
    }

    /// An episode's start: the past observations are the current one, the past actions 0.
    pub fn start_history(&mut self) {
        let k = self.cfg.history;
        for j in 0..k {
            self.past[4 * j..4 * j + 4].copy_from_slice(&self.obs);
        }
        self.past[4 * k..].fill(0.0);
    }

    /// Shift the history by one step: the current observation and the action `a` taken from it
    /// become the newest past entries (call before the observation changes).
    #[inline]
    pub fn remember(&mut self, a: f64) {
        let k = self.cfg.history;
        if k == 0 {
            return;
        }
        self.past.copy_within(0..4 * (k - 1), 4);
        self.past[..4].copy_from_slice(&self.obs);
        self.past.copy_within(4 * k..5 * k - 1, 4 * k + 1);
        self.past[4 * k] = a;
    }

    /// The policy's observation `[o, o₋₁, …, o₋ₖ, a₋₁, …, a₋ₖ]` (as `f32`) into `out`
    /// ([`EnvConfig::obs_dim`] values).
    #[inline]
    pub fn observation(&self, out: &mut [f32]) {
        for (o, v) in out.iter_mut().zip(self.obs.iter().chain(&self.past)) {
            *o = *v as f32;
        }
    }

    /// The evaluation start, exactly `[−1, −1, 0, 0]` (hanging down at rest).
    pub fn reset_exact(&mut self) {
        self.obs = [-1.0, -1.0, 0.0, 0.0];
        self.t = 0;
        self.prev_action = 0.0;
        self.start_history();
    }

    /// The randomised training reset: the reference's near-rest start, or with probability
    /// `reset_uniform_fraction` (one extra draw, only when that fraction is positive) a uniform
    /// start.
    pub fn reset<R: Rng>(&mut self, rng: &mut R) {
        self.t = 0;
        self.prev_action = 0.0;
        let p = if self.exploring { self.cfg.reset_uniform_fraction } else { 0.0 };
        if p > 0.0 && rng.random::<f64>() < p {
            let v = self.cfg.reset_uniform_velocity / self.cfg.v_max;
            self.obs = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                v * rng.random_range(-1.0..1.0),
                v * rng.random_range(-1.0..1.0),
            ];
            self.start_history();
            return;
        }
        self.obs = near_rest_start(self.cfg.reset_noise, self.cfg.reset_velocity_offset, rng);
        self.start_history();
    }

    /// Torque of an action in `[−1, 1]` on the actuated joint.
    #[inline]
    pub fn torque(&self, a: f64) -> Torque {
        let mut u = Torque::zeros();
        u[self.cfg.robot.actuated_joint()] = self.cfg.torque_max * a;
        u
    }

    /// Advance one step with action `a`; returns whether the episode is truncated (time limit).
    #[inline]
    pub fn step(&mut self, a: f64) -> bool {
        let x = unnormalise(&self.obs, self.cfg.v_max);
        let x = Integrator::Rk4.step(&self.plant, &x, &self.torque(a), self.cfg.dt);
        self.remember(a);
        self.obs = normalise(&x, self.cfg.v_max);
        self.count_step()
    }

    /// Count one step of the episode; returns whether it reached the time limit (truncated).
    #[inline]
    pub fn count_step(&mut self) -> bool {
        self.t += 1;
        self.t >= self.cfg.episode_steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    pub(crate) fn pendubot_cfg() -> EnvConfig {
        let params =
            ModelParams::load(std::path::Path::new("scenarios/models/design_A.0_model_2.0_leaderboard.toml")).unwrap();
        EnvConfig {
            robot: Robot::Pendubot,
            params,
            dt: 0.01,
            torque_max: 5.0,
            v_max: 20.0,
            episode_steps: 3,
            reset_noise: 0.01,
            reset_velocity_offset: 0.05,
            reset_uniform_fraction: 0.0,
            reset_uniform_velocity: 0.0,
            reset_uniform_until: None,
            history: 0,
        }
    }

    #[test]
    fn normalisation_round_trip_and_goal() {
        let goal = normalise(&State::new(PI, 0.0, 0.0, 0.0), 20.0);
        assert_eq!(goal, [0.0, -1.0, 0.0, 0.0]);
        let o = [0.25, -0.5, 0.3, -0.7];
        let back = normalise(&unnormalise(&o, 20.0), 20.0);
        for i in 0..4 {
            assert!((back[i] - o[i]).abs() < 1e-15);
        }
        assert_eq!(normalise(&State::new(0.0, 0.0, 25.0, -30.0), 20.0)[2..], [1.0, -1.0]);
    }

    #[test]
    fn step_is_one_rk4_step_and_truncates() {
        let cfg = pendubot_cfg();
        let mut env = TrainEnv::new(cfg.clone());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        env.reset(&mut rng);
        assert!(env.obs[0] >= -1.0 && env.obs[0] < -0.99 && env.obs[2] >= -0.05 && env.obs[2] < -0.04);
        env.reset_exact();
        let plant = Plant::for_robot(cfg.params, Robot::Pendubot);
        let x1 = Integrator::Rk4.step(&plant, &State::new(-PI + PI, 0.0, 0.0, 0.0), &Torque::new(2.5, 0.0), 0.01);
        assert!(!env.step(0.5));
        let want = normalise(&x1, 20.0);
        assert_eq!(env.obs, want);
        assert!(x1[2] > 0.0, "positive shoulder torque accelerates q1");
        assert!(!env.step(0.0));
        assert!(env.step(0.0));
    }

    #[test]
    fn the_observation_with_history_is_now_then_past_observations_then_past_actions() {
        let mut env = TrainEnv::new(EnvConfig { history: 2, episode_steps: 100, ..pendubot_cfg() });
        let mut plain = TrainEnv::new(EnvConfig { episode_steps: 100, ..pendubot_cfg() });
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        env.reset(&mut rng);
        plain.obs = env.obs;
        let o0 = env.obs;
        let mut out = [0f32; 14];
        // at the start: the first observation repeated, the actions 0
        env.observation(&mut out);
        let f = |o: [f64; 4]| o.map(|v| v as f32);
        assert_eq!(out[..4], f(o0));
        assert_eq!(out[4..8], f(o0));
        assert_eq!(out[8..12], f(o0));
        assert_eq!(out[12..], [0.0, 0.0]);
        // the history does not change the dynamics: the same step as without it
        env.step(0.5);
        plain.step(0.5);
        assert_eq!(env.obs, plain.obs);
        let o1 = env.obs;
        env.step(-0.25);
        let o2 = env.obs;
        env.step(1.0);
        env.observation(&mut out);
        // [o3, o2, o1, a2, a1]: newest first, one step apart
        assert_eq!(out[..4], f(env.obs));
        assert_eq!(out[4..8], f(o2));
        assert_eq!(out[8..12], f(o1));
        assert_eq!(out[12..], [1.0, -0.25]);
        assert_ne!(o1, o0);
        // without history the observation is the 4 values of today
        let mut four = [0f32; 4];
        plain.observation(&mut four);
        assert_eq!(four, f(plain.obs));
        assert_eq!((obs_dim(0), obs_dim(2), env.cfg.obs_dim()), (4, 14, 14));
        // a reset starts the history afresh
        env.reset(&mut rng);
        env.observation(&mut out);
        assert_eq!((out[4..8].to_vec(), out[12..].to_vec()), (f(env.obs).to_vec(), vec![0.0, 0.0]));
    }

    #[test]
    fn the_second_stage_resets_near_rest_only() {
        let cfg = EnvConfig { reset_uniform_fraction: 1.0, reset_uniform_velocity: 2.0, ..pendubot_cfg() };
        let mut env = TrainEnv::new(cfg);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let near_rest = |o: &[f64; 4]| o[0] < -0.99 && o[1] < -0.99 && o[2] < -0.04;
        let starts: Vec<[f64; 4]> = (0..50)
            .map(|_| {
                env.reset(&mut rng);
                env.obs
            })
            .collect();
        assert!(starts.iter().all(|o| !near_rest(o)), "stage one: every start anywhere");
        env.exploring = false;
        for _ in 0..50 {
            env.reset(&mut rng);
            assert!(near_rest(&env.obs), "{:?}", env.obs);
        }
    }
}
