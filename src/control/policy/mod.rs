//! Learned policies: inference of Stable-Baselines3 SAC actors stored as safetensors files with
//! SB3's state-dict names (docs/controllers.md, `type = "sac"`).
//!
//! * [`actor`]: the network (hidden ReLU layers, `μ` and `log σ` heads), allocation-free;
//! * [`sb3`]: reading it from SB3's tensor names, shapes checked;
//! * [`observation`]: the reference's observation normalisation and action scaling;
//! * [`sac`]: the policy as a controller (`type = "sac"`), deterministic or seeded-sampled.

pub mod actor;
pub mod observation;
pub mod sac;
pub mod sb3;

pub use actor::{ActorOutput, ActorWorkspace, Dense, NetworkError, SacActor, LOG_STD_MAX, LOG_STD_MIN};
pub use observation::Scaling;
pub use sac::{ActionMode, ActorShapeError, History, SacPolicy, SacPolicySpec};
pub use sb3::{load_sb3_actor, sb3_actor_from_bytes, PolicyFileError};
