//! SAC training of swing-up policies (`docs/training.md`): the training
//! environment and its reward, a batched MLP with hand-written backpropagation, Adam, a replay
//! buffer, the SAC agent, vectorised environments, periodic evaluations, checkpoints and the
//! export of the actor as an SB3 policy (run-time inference lives in `control`).

pub mod adam;
pub mod checkpoint;
pub mod config;
pub mod env;
pub mod evaluate;
pub mod export;
pub mod mlp;
pub mod policy;
pub mod replay;
pub mod reward;
pub mod sac;
pub mod state;
pub mod train;
pub mod vec_env;

pub use config::TrainConfig;
pub use state::TrainState;
pub use train::{train, OutPaths};
