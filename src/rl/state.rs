//! The complete state of a training run — agent, environments, replay buffer, random streams,
//! counters and the evaluation history — which a checkpoint saves and restores.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::TrainConfig;
use super::replay::ReplayBuffer;
use super::sac::{Anchor, Sac, ACT_DIM};
use super::vec_env::VecEnv;
use crate::seed;

/// The random streams of a training run.
#[derive(Debug, Clone)]
pub struct Rngs {
    pub reset: ChaCha8Rng,
    pub explore: ChaCha8Rng,
    pub sample: ChaCha8Rng,
    pub update: ChaCha8Rng,
    /// Domain randomisation's draws (unused without `[randomise]`).
    pub randomise: ChaCha8Rng,
}

impl Rngs {
    /// The streams by their checkpoint names.
    pub fn named(&self) -> [(&'static str, &ChaCha8Rng); 5] {
        [
            ("reset", &self.reset),
            ("explore", &self.explore),
            ("sample", &self.sample),
            ("update", &self.update),
            ("randomise", &self.randomise),
        ]
    }

    pub fn named_mut(&mut self) -> [(&'static str, &mut ChaCha8Rng); 5] {
        [
            ("reset", &mut self.reset),
            ("explore", &mut self.explore),
            ("sample", &mut self.sample),
            ("update", &mut self.update),
            ("randomise", &mut self.randomise),
        ]
    }
}

/// One periodic evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalRecord {
    pub steps: u64,
    pub updates: u64,
    pub wall_s: f64,
    pub mean_return: f64,
    pub success_rate: f64,
}

/// Everything a checkpoint holds.
pub struct TrainState {
    pub sac: Sac,
    pub envs: VecEnv,
    pub buffer: ReplayBuffer,
    pub rngs: Rngs,
    /// Environment steps so far (all environments).
    pub steps: u64,
    pub vector_steps: u64,
    /// Training wall time so far (s), summed over resumed runs.
    pub wall_s: f64,
    /// User CPU time of the training process so far (s, evaluations included), summed over resumed runs.
    pub cpu_s: f64,
    pub history: Vec<EvalRecord>,
    /// Index into `history` of the best evaluation (highest success rate, then return).
    pub best: Option<usize>,
}

impl TrainState {
    /// A fresh state for `cfg` with `seed`.
    pub fn new(cfg: &TrainConfig, seed_value: u64) -> Self {
        let mut init = ChaCha8Rng::seed_from_u64(seed::stream(seed_value, "init"));
        let mut sac = Sac::with_obs_dim(cfg.sac.clone(), cfg.env.obs_dim(), &mut init);
        // a warm start replaces the random actor (drawn all the same, so the critics' initial
        // weights do not depend on whether the run is warm-started)
        if let Some(init) = &cfg.init {
            sac.actor = init.actor.clone();
            if init.anchor > 0.0 {
                sac.anchor = Some(Anchor::new(init.actor.clone(), init.anchor as f32, cfg.sac.batch_size));
            }
        }
        let mut reset = ChaCha8Rng::seed_from_u64(seed::stream(seed_value, "reset"));
        let envs = VecEnv::new(&cfg.env, cfg.n_envs, &sac.actor, &mut reset);
        TrainState {
            sac,
            envs,
            buffer: ReplayBuffer::new(cfg.buffer_size, cfg.env.obs_dim(), ACT_DIM),
            rngs: Rngs {
                reset,
                explore: ChaCha8Rng::seed_from_u64(seed::stream(seed_value, "explore")),
                sample: ChaCha8Rng::seed_from_u64(seed::stream(seed_value, "sample")),
                update: ChaCha8Rng::seed_from_u64(seed::stream(seed_value, "update")),
                randomise: ChaCha8Rng::seed_from_u64(seed::stream(seed_value, "randomise")),
            },
            steps: 0,
            vector_steps: 0,
            wall_s: 0.0,
            cpu_s: 0.0,
            history: Vec::new(),
            best: None,
        }
    }
}
