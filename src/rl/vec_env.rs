//! Several training environments stepped together (SB3's `DummyVecEnv`): one batched actor
//! pass for all of them, then each environment steps, stores its transition and resets itself
//! at its time limit (the stored `o′` is the last observation of the episode, not the reset).
//!
//! With domain randomisation the environments run in rounds: every environment's episode is drawn
//! ([`VecEnv::draw_round`]) and started on the simulator's [`Episode`] together, stepped together,
//! and ends together at the time limit (episodes only end there, so the two ways agree on when).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::env::{normalise, unnormalise, EnvConfig, TrainEnv};
use super::mlp::{Mlp, MlpCache};
use super::policy::{self, ActorSample};
use super::randomise::{EpisodeSetup, Randomisation};
use super::replay::ReplayBuffer;
use super::reward::RewardConfig;
use super::sac::OBS_DIM;
use crate::sim::Episode;

/// The environments and their running episode statistics.
#[derive(Debug, Clone)]
pub struct VecEnv {
    pub envs: Vec<TrainEnv>,
    /// Return of the running episode per environment.
    pub episode_return: Vec<f64>,
    /// Returns of finished episodes since the last [`VecEnv::take_finished`].
    pub finished: Vec<f64>,
    /// Finished episodes in total.
    pub episodes: u64,
    obs: Vec<f32>,
    xi: Vec<f32>,
    cache: MlpCache,
    sample: ActorSample,
}

impl VecEnv {
    pub fn new(cfg: &EnvConfig, n: usize, actor: &Mlp, reset_rng: &mut ChaCha8Rng) -> Self {
        let envs = (0..n)
            .map(|_| {
                let mut e = TrainEnv::new(cfg.clone());
                e.reset(reset_rng);
                e
            })
            .collect();
        VecEnv {
            envs,
            episode_return: vec![0.0; n],
            finished: Vec::new(),
            episodes: 0,
            obs: vec![0.0; n * OBS_DIM],
            xi: vec![0.0; n],
            cache: MlpCache::new(actor, n),
            sample: ActorSample::new(n),
        }
    }

    /// This step's actions for the current observations: uniform in `[−1, 1]` when `random`, else
    /// sampled from the actor.
    fn act(&mut self, actor: &Mlp, random: bool, explore_rng: &mut ChaCha8Rng) {
        let n = self.envs.len();
        for (i, e) in self.envs.iter().enumerate() {
            for k in 0..OBS_DIM {
                self.obs[i * OBS_DIM + k] = e.obs[k] as f32;
            }
        }
        if random {
            for i in 0..n {
                self.sample.action[i] = explore_rng.random_range(-1.0f32..1.0);
            }
        } else {
            for x in self.xi.iter_mut() {
                *x = explore_rng.sample(StandardNormal);
            }
            policy::sample(actor, &self.obs, n, &self.xi, &mut self.cache, &mut self.sample);
        }
    }

    /// Store environment `i`'s transition to its (already set) next observation and count its return;
    /// at the time limit the episode ends and the environment resets.
    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        i: usize,
        r: f64,
        truncated: bool,
        buffer: &mut ReplayBuffer,
        done: bool,
        reset_rng: &mut ChaCha8Rng,
    ) {
        let a = self.sample.action[i];
        let e = &mut self.envs[i];
        e.prev_action = a as f64;
        let next: [f32; 4] = e.obs.map(|v| v as f32);
        buffer.push(&self.obs[i * OBS_DIM..(i + 1) * OBS_DIM], &[a], r as f32, &next, done);
        self.episode_return[i] += r;
        if truncated {
            self.end_episode(i, reset_rng);
        }
    }

    /// Count environment `i`'s episode as finished, then reset the environment.
    fn end_episode(&mut self, i: usize, reset_rng: &mut ChaCha8Rng) {
        self.close_episode(i);
        self.envs[i].reset(reset_rng);
    }

    fn close_episode(&mut self, i: usize) {
        self.finished.push(self.episode_return[i]);
        self.episode_return[i] = 0.0;
        self.episodes += 1;
    }

    /// One vector step. Actions are uniform in `[−1, 1]` when `random`, else sampled from the
    /// actor. Each transition `(o, a, r, o′, d)` goes to `buffer`; `d` is set at the time limit
    /// only when `time_limit_terminal`.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        actor: &Mlp,
        random: bool,
        reward: &RewardConfig,
        buffer: &mut ReplayBuffer,
        time_limit_terminal: bool,
        explore_rng: &mut ChaCha8Rng,
        reset_rng: &mut ChaCha8Rng,
    ) {
        self.act(actor, random, explore_rng);
        for i in 0..self.envs.len() {
            let a = self.sample.action[i] as f64;
            let e = &mut self.envs[i];
            let truncated = e.step(a);
            let r = reward.evaluate(&e.obs, a).reward + reward.action_rate_term(a, e.prev_action);
            self.record(i, r, truncated, buffer, truncated && time_limit_terminal, reset_rng);
        }
    }

    /// The system and simulator settings of the next round's episodes, one per environment, drawn in
    /// environment order, each starting from its environment's reset observation.
    pub fn draw_round(&self, rnd: &Randomisation, cfg: &EnvConfig, rng: &mut ChaCha8Rng) -> Vec<EpisodeSetup> {
        self.envs
            .iter()
            .map(|e| {
                let draw = rnd.draw(&cfg.params, cfg.robot, cfg.dt, rng);
                draw.setup(cfg.robot, cfg.dt, cfg.torque_max, cfg.episode_steps, unnormalise(&e.obs, cfg.v_max))
            })
            .collect()
    }

    /// Start a round's episodes: each environment now observes its episode's first measurement.
    pub fn start_round<'a>(&mut self, setups: &'a [EpisodeSetup]) -> Vec<Episode<'a>> {
        setups
            .iter()
            .zip(&mut self.envs)
            .map(|(s, e)| {
                let mut ep = Episode::new(&s.system, &s.sim, s.noise_seed);
                e.obs = normalise(&ep.measure(), e.cfg.v_max);
                ep
            })
            .collect()
    }

    /// One vector step of a round: each environment's torque goes through the simulator's torque path
    /// (responsiveness, noise, clipping), one integrator step, then the delayed, noisy measurement is the
    /// next observation; the reward is of the true state. An episode that diverges ends there (its
    /// transition is not stored); its environment waits for the round's end.
    #[allow(clippy::too_many_arguments)]
    pub fn step_round(
        &mut self,
        episodes: &mut [Episode<'_>],
        actor: &Mlp,
        random: bool,
        reward: &RewardConfig,
        buffer: &mut ReplayBuffer,
        time_limit_terminal: bool,
        explore_rng: &mut ChaCha8Rng,
        reset_rng: &mut ChaCha8Rng,
    ) {
        self.act(actor, random, explore_rng);
        for (i, ep) in episodes.iter_mut().enumerate() {
            let e = &mut self.envs[i];
            e.t += 1;
            let truncated = e.t >= e.cfg.episode_steps;
            if ep.is_done() {
                // diverged earlier in this round: wait for its end, then start afresh
                if truncated {
                    e.reset(reset_rng);
                }
                continue;
            }
            let a = self.sample.action[i] as f64;
            ep.apply(e.torque(a), &mut (), || None);
            if ep.is_done() {
                self.close_episode(i);
                if truncated {
                    self.envs[i].reset(reset_rng);
                }
                continue;
            }
            let v_max = e.cfg.v_max;
            let r = reward.evaluate(&normalise(ep.x(), v_max), a).reward + reward.action_rate_term(a, e.prev_action);
            e.obs = normalise(&ep.measure(), v_max);
            self.record(i, r, truncated, buffer, truncated && time_limit_terminal, reset_rng);
        }
    }

    /// Mean return of the episodes finished since the last call (`None` if none finished).
    pub fn take_finished(&mut self) -> Option<f64> {
        if self.finished.is_empty() {
            return None;
        }
        let m = self.finished.iter().sum::<f64>() / self.finished.len() as f64;
        self.finished.clear();
        Some(m)
    }
}
