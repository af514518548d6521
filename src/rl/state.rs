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

/// The benchmark's scores of one actor as `[eval.benchmark]` estimates them (means over its noise seeds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Overall robustness.
    pub robustness: f64,
    /// RealAI of the nominal run.
    pub realai: f64,
    /// `½ (RealAI + robustness)`.
    pub combined: f64,
    /// The score that keeps a policy (`select`): `combined` or `robustness`.
    pub selection: f64,
    /// Per-criterion robustness in [`crate::score::CRITERIA`] order, NaN for a criterion not run.
    pub criteria: [f64; crate::score::CRITERIA.len()],
    /// Runs simulated for the estimate.
    pub runs: usize,
}

/// One periodic evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalRecord {
    /// Environment steps when it ran.
    pub steps: u64,
    /// SAC updates when it ran.
    pub updates: u64,
    /// Training wall time (s) when it ran, evaluations and writing excluded, summed over resumed runs.
    pub wall_s: f64,
    /// Mean training-reward return of its deterministic episodes in the training environment.
    pub mean_return: f64,
    /// Fraction of its episodes that succeeded (by the evaluator's test).
    pub success_rate: f64,
    /// User CPU time of the evaluation (s); NaN in checkpoints from before it was recorded.
    pub cpu_s: f64,
    /// The benchmark estimate (`[eval.benchmark]`).
    pub estimate: Option<Estimate>,
}

impl EvalRecord {
    /// Whether this evaluation keeps its policy over `best`: by the estimate's selection score (then the
    /// success rate, then the return) when both have one, else by the success rate, then the return.
    pub fn better_than(&self, best: &EvalRecord) -> bool {
        match (self.estimate, best.estimate) {
            (Some(a), Some(b)) => {
                (a.selection, self.success_rate, self.mean_return) > (b.selection, best.success_rate, best.mean_return)
            }
            _ => (self.success_rate, self.mean_return) > (best.success_rate, best.mean_return),
        }
    }
}

/// Everything a checkpoint holds.
pub struct TrainState {
    /// The agent: networks, optimisers and α.
    pub sac: Sac,
    /// The training environments and their episode statistics.
    pub envs: VecEnv,
    /// The transitions collected so far.
    pub buffer: ReplayBuffer,
    /// The run's random streams, at their current positions.
    pub rngs: Rngs,
    /// Environment steps so far (all environments).
    pub steps: u64,
    /// Vector steps so far (each steps every environment once).
    pub vector_steps: u64,
    /// Training wall time so far (s), summed over resumed runs.
    pub wall_s: f64,
    /// User CPU time of the training process so far (s, evaluations included), summed over resumed runs.
    pub cpu_s: f64,
    /// Every evaluation so far, in order.
    pub history: Vec<EvalRecord>,
    /// Index into `history` of the best evaluation ([`EvalRecord::better_than`]).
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

#[cfg(test)]
mod tests {
    use super::*;

    fn record(success_rate: f64, mean_return: f64, selection: Option<f64>) -> EvalRecord {
        EvalRecord {
            steps: 0,
            updates: 0,
            wall_s: 0.0,
            mean_return,
            success_rate,
            cpu_s: 0.0,
            estimate: selection.map(|s| Estimate {
                robustness: s,
                realai: 0.0,
                combined: s,
                selection: s,
                criteria: [f64::NAN; crate::score::CRITERIA.len()],
                runs: 1,
            }),
        }
    }

    #[test]
    fn the_estimate_decides_before_success_rate_and_return() {
        // a higher estimate wins over a higher success rate and return
        assert!(record(0.1, -5.0, Some(0.8)).better_than(&record(0.9, 9.0, Some(0.7))));
        assert!(!record(0.9, 9.0, Some(0.7)).better_than(&record(0.1, -5.0, Some(0.8))));
        // equal estimates: the success rate, then the return; an equal record is not better
        assert!(record(0.5, 0.0, Some(0.8)).better_than(&record(0.4, 9.0, Some(0.8))));
        assert!(record(0.5, 1.0, Some(0.8)).better_than(&record(0.5, 0.0, Some(0.8))));
        assert!(!record(0.5, 1.0, Some(0.8)).better_than(&record(0.5, 1.0, Some(0.8))));
        // without estimates (or only one side with one): success rate, then return, as before
        assert!(record(0.5, 0.0, None).better_than(&record(0.4, 9.0, Some(0.9))));
        assert!(!record(0.4, 9.0, None).better_than(&record(0.5, 0.0, None)));
    }
}
