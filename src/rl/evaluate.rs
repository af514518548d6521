//! Periodic deterministic evaluations of the policy during training.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::TrainConfig;
use super::env::TrainEnv;
use super::mlp::{Mlp, MlpCache};
use super::reward::{RewardConfig, RoaError};

/// Result of one evaluation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EvalResult {
    /// Mean training-reward return of the deterministic episodes in the training environment.
    pub mean_return: f64,
    /// Fraction of successful episodes (see the evaluator).
    pub success_rate: f64,
    pub episodes: usize,
}

/// Evaluates an actor.
pub trait Evaluator {
    /// What counts as success, for logs and provenance.
    fn description(&self) -> String;
    fn evaluate(&mut self, actor: &Mlp) -> anyhow::Result<EvalResult>;
}

/// Deterministic actor (`tanh μ`) in the training environment. The first episode starts at
/// rest, hanging down; the others from the training reset distribution with a fixed seed (the
/// same starts at every evaluation). Success: the state enters the LQR region of attraction
/// (two-sided test) — the moment SAC+LQR hands over to LQR.
pub struct TrainEnvEvaluator {
    env: TrainEnv,
    reward: RewardConfig,
    roa: RewardConfig,
    episodes: usize,
    steps: usize,
    seed: u64,
    cache: MlpCache,
}

impl TrainEnvEvaluator {
    pub fn new(cfg: &TrainConfig, actor: &Mlp) -> Self {
        let steps = (cfg.eval.t_final / cfg.env.dt).round() as usize;
        let mut env_cfg = cfg.env.clone();
        env_cfg.episode_steps = usize::MAX;
        TrainEnvEvaluator {
            env: TrainEnv::new(env_cfg),
            reward: cfg.reward.clone(),
            roa: RewardConfig { roa_error: RoaError::TwoSided, ..cfg.reward.clone() },
            episodes: cfg.eval.episodes,
            steps,
            seed: crate::seed::stream(cfg.seed, "eval_starts"),
            cache: MlpCache::new(actor, 1),
        }
    }
}

impl Evaluator for TrainEnvEvaluator {
    fn description(&self) -> String {
        format!("deterministic actor in the training environment for {} steps; success = enters the LQR RoA", self.steps)
    }

    fn evaluate(&mut self, actor: &Mlp) -> anyhow::Result<EvalResult> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let (mut total, mut ok) = (0.0, 0usize);
        for ep in 0..self.episodes {
            if ep == 0 {
                self.env.reset_exact();
            } else {
                self.env.reset(&mut rng);
            }
            let mut entered = false;
            for _ in 0..self.steps {
                let o = self.env.obs.map(|v| v as f32);
                let a = actor.forward(&o, 1, &mut self.cache)[0].tanh() as f64;
                self.env.step(a);
                let terms = self.reward.evaluate(&self.env.obs, a);
                total += terms.reward;
                let s = super::env::unnormalise(&self.env.obs, self.env.cfg.v_max);
                entered |= self.roa.in_roa(&s);
            }
            ok += entered as usize;
        }
        let n = self.episodes.max(1) as f64;
        Ok(EvalResult { mean_return: total / n, success_rate: ok as f64 / n, episodes: self.episodes })
    }
}
