//! `type = "sac"`: an SB3 SAC actor as a controller (`docs/controllers.md`; the policy half
//! of SAC+LQR): `u = τ_max·a` on the actuated joint with
//!
//! * deterministic (default): `a = tanh(μ(o))`;
//! * sampled (the reference's run-time behaviour): `a = tanh(μ(o) + σ(o)·ξ)`, `ξ ~ N(0, 1)`,
//!   `σ = exp(clamp(log σ(o), −20, 2))`, one draw per call from the instance's seeded stream;
//!
//! where `o` is the normalised observation (`super::observation`). No clipping beyond the `tanh`; time is
//! ignored. A call allocates nothing (buffers live in the instance).

use std::path::Path;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::actor::{clamp_log_std, ActorWorkspace, SacActor};
use super::observation::Scaling;
use super::sb3::load_sb3_actor;
use crate::control::{Controller, ControllerSpec};
use crate::model::Robot;
use crate::toml_reader::{KeyError, TableReader};
use crate::{seed, State, Torque};

/// How the action is taken from the actor's Gaussian.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ActionMode {
    /// `tanh(μ)`.
    #[default]
    Deterministic,
    /// `tanh(μ + σξ)`, seeded.
    Sampled,
}

/// A loaded policy: the actor (shared), the robot it drives, the action mode and the scales.
#[derive(Debug, Clone)]
pub struct SacPolicySpec {
    pub actor: Arc<SacActor>,
    pub robot: Robot,
    pub mode: ActionMode,
    pub scaling: Scaling,
}

/// An actor whose input and output sizes do not fit the double pendulum.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the actor maps {obs} observations to {act} actions; the double pendulum needs 4 → 1")]
pub struct ActorShapeError {
    pub obs: usize,
    pub act: usize,
}

impl SacPolicySpec {
    /// Check that `actor` fits the double pendulum: 4 observations, 1 action.
    pub fn new(actor: SacActor, robot: Robot, mode: ActionMode, scaling: Scaling) -> Result<Self, ActorShapeError> {
        if actor.obs_dim() != 4 || actor.act_dim() != 1 {
            return Err(ActorShapeError { obs: actor.obs_dim(), act: actor.act_dim() });
        }
        Ok(SacPolicySpec { actor: Arc::new(actor), robot, mode, scaling })
    }

    /// The policy keys of a controller table: `policy` (safetensors path, relative to `dir`),
    /// `actions` (`"deterministic"` or `"sampled"`, default deterministic), `torque_scale`
    /// (N·m, default 5) and `velocity_scale` (rad/s, default 20).
    #[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
    pub fn from_toml(r: &mut TableReader<'_>, dir: &Path, robot: Robot) -> Result<Self, KeyError> {
        let path = dir.join(r.str("policy")?);
        let mode = match r.opt_str("actions")? {
            None | Some("deterministic") => ActionMode::Deterministic,
            Some("sampled") => ActionMode::Sampled,
            Some(other) => {
                return Err(r.error("actions", format!("expected \"deterministic\" or \"sampled\", found \"{other}\"")))
            }
        };
        let mut scaling = Scaling::default();
        for (key, slot) in [("torque_scale", &mut scaling.torque), ("velocity_scale", &mut scaling.velocity)] {
            if let Some(v) = r.opt_f64(key)? {
                if !(v > 0.0) {
                    return Err(r.error(key, format!("expected a positive number, found {v}")));
                }
                *slot = v;
            }
        }
        let actor = load_sb3_actor(&path).map_err(|e| r.error("policy", e))?;
        SacPolicySpec::new(actor, robot, mode, scaling)
            .map_err(|e| r.error("policy", format!("{}: {e}", path.display())))
    }

    /// A fresh instance; its action noise (sampled mode) comes from `seed`.
    pub fn instance(&self, seed: u64) -> SacPolicy {
        SacPolicy {
            spec: self.clone(),
            ws: self.actor.workspace(),
            rng: ChaCha8Rng::seed_from_u64(seed::stream(seed, "sac_action_noise")),
        }
    }
}

impl ControllerSpec for SacPolicySpec {
    fn build(&self, seed: u64) -> Box<dyn Controller> {
        Box::new(self.instance(seed))
    }
    /// Only sampled actions draw (deterministic: `tanh(μ)`).
    fn draws_from_seed(&self) -> bool {
        self.mode == ActionMode::Sampled
    }
}

/// A per-run policy instance.
pub struct SacPolicy {
    spec: SacPolicySpec,
    ws: ActorWorkspace,
    rng: ChaCha8Rng,
}

impl SacPolicy {
    /// The action `a ∈ [−1, 1]` for state `x`.
    #[inline]
    pub fn action(&mut self, x: &State) -> f64 {
        let obs = self.spec.scaling.observe(x);
        let out = self.spec.actor.forward(&obs, &mut self.ws);
        match self.spec.mode {
            ActionMode::Deterministic => out.mu[0].tanh(),
            ActionMode::Sampled => {
                let sigma = clamp_log_std(out.log_std[0]).exp();
                let xi: f64 = StandardNormal.sample(&mut self.rng);
                (out.mu[0] + sigma * xi).tanh()
            }
        }
    }
}

impl Controller for SacPolicy {
    #[inline]
    fn control(&mut self, _: f64, x: &State) -> Torque {
        let a = self.action(x);
        self.spec.scaling.torque(self.spec.robot, a)
    }
}
