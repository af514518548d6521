//! Several training environments stepped together (SB3's `DummyVecEnv`): one batched actor
//! pass for all of them, then each environment steps, stores its transition and resets itself
//! at its time limit (the stored `o′` is the last observation of the episode, not the reset).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::env::{EnvConfig, TrainEnv};
use super::mlp::{Mlp, MlpCache};
use super::policy::{self, ActorSample};
use super::replay::ReplayBuffer;
use super::reward::RewardConfig;
use super::sac::OBS_DIM;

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
        for (i, e) in self.envs.iter_mut().enumerate() {
            let a = self.sample.action[i];
            let truncated = e.step(a as f64);
            let r = reward.evaluate(&e.obs, a as f64).reward;
            let next: [f32; 4] = e.obs.map(|v| v as f32);
            buffer.push(
                &self.obs[i * OBS_DIM..(i + 1) * OBS_DIM],
                &[a],
                r as f32,
                &next,
                truncated && time_limit_terminal,
            );
            self.episode_return[i] += r;
            if truncated {
                self.finished.push(self.episode_return[i]);
                self.episode_return[i] = 0.0;
                self.episodes += 1;
                e.reset(reset_rng);
            }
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
