//! SAC training of swing-up policies (`docs/training.md`): the training
//! environment and its reward, a batched MLP with hand-written backpropagation, Adam, a replay
//! buffer, the SAC agent, vectorised environments, periodic evaluations (with the benchmark's own
//! estimate of the scores, `benchmark_eval`), checkpoints and the
//! export of the actor as an SB3 policy (run-time inference lives in `control`).

pub mod adam;
pub mod benchmark_eval;
pub mod checkpoint;
mod config;
mod env;
pub mod evaluate;
mod export;
pub mod mlp;
mod policy;
pub mod randomise;
pub mod replay;
mod reward;
pub mod sac;
mod state;
pub mod train;
mod vec_env;

pub use config::{read_randomisation, read_reward, BenchmarkEvalConfig, Select, TrainConfig};
pub use env::{near_rest_start, normalise, unnormalise};
pub use reward::RewardConfig;
pub use state::{Estimate, EvalRecord, TrainState};
pub use train::{train, OutPaths};
