//! `type = "sac"`: an SB3 SAC actor as a controller (`docs/controllers.md`; the policy half
//! of SAC+LQR): `u = τ_max·a` on the actuated joint with
//!
//! * deterministic (default): `a = tanh(μ(o))`;
//! * sampled (the reference's run-time behaviour): `a = tanh(μ(o) + σ(o)·ξ)`, `ξ ~ N(0, 1)`,
//!   `σ = exp(clamp(log σ(o), −20, 2))`, one draw per call from the instance's seeded stream;
//!
//! where `o` is the normalised observation (`super::observation`). No clipping beyond the `tanh`. A call
//! allocates nothing (buffers live in the instance).
//!
//! A policy trained with `[env] history = k` (`docs/training.md`, "History") reads
//! `[o, o(t − h), …, o(t − k·h), a(t − h), …, a(t − k·h)]`, `h` = `history_dt`: the instance keeps a ring
//! of its last `k·h/dt` observations and actions (one per control step `dt`) and reads every `h/dt`-th. At
//! its first call, and after any call it did not get (the time is not the last call's plus `dt`: the other
//! stage of SAC+LQR was active, or a reset), the past observations are the current one and the past
//! actions 0, as at a training episode's start. Time is read only for that.

use std::path::Path;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::actor::{clamp_log_std, ActorWorkspace, SacActor};
use super::observation::Scaling;
use super::sb3::{load_sb3_actor, recorded_history};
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

/// A loaded policy: the actor (shared), the robot it drives, the action mode, the scales and the
/// history it reads.
#[derive(Debug, Clone)]
pub struct SacPolicySpec {
    /// The network, shared by all instances (each has its own workspace).
    pub actor: Arc<SacActor>,
    /// The robot whose actuated joint receives the torque `τ_max·a`.
    pub robot: Robot,
    /// Deterministic `tanh(μ)` or seeded sampling.
    pub mode: ActionMode,
    /// Observation normalisation and the torque of `a = 1`.
    pub scaling: Scaling,
    /// The past observations and actions the actor reads (none by default).
    pub history: History,
}

/// The past observations and actions in the observation: `k` of each, `stride` control steps apart
/// (`k = 0`: none).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct History {
    /// Number of past observations (and of past actions) in the input; 0 for none.
    pub k: usize,
    /// Control steps between two past entries (≥ 1 when `k > 0`).
    pub stride: usize,
    /// The controller's step `dt` (s), which tells a missed call from the next one.
    dt_bits: u64,
    /// The spacing `stride·dt` (s), as the controller file gives it.
    pub dt_s: f64,
}

impl History {
    /// `k` past observations and actions, `stride` calls of `dt` seconds apart.
    pub fn new(k: usize, stride: usize, dt: f64) -> Self {
        History { k, stride: stride.max(1), dt_bits: dt.to_bits(), dt_s: stride.max(1) as f64 * dt }
    }

    /// Width of the observation: `4 + 5k`.
    pub fn obs_dim(&self) -> usize {
        4 + 5 * self.k
    }

    fn dt(&self) -> f64 {
        f64::from_bits(self.dt_bits)
    }
}

/// An actor whose input and output sizes do not fit the double pendulum.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the actor maps {obs} observations to {act} actions; the double pendulum needs {want} → 1{}", shape_hint(*.obs, *.history))]
pub struct ActorShapeError {
    /// The actor's observation width.
    pub obs: usize,
    /// The actor's number of actions (must be 1).
    pub act: usize,
    /// The observation width the history needs, `4 + 5k`.
    pub want: usize,
    /// The history length `k` asked for.
    pub history: usize,
}

/// What an observation width that does not fit says about the history.
fn shape_hint(obs: usize, history: usize) -> String {
    if history > 0 {
        format!(" with history = {history} (4 + 5·{history})")
    } else if obs >= 9 && (obs - 4).is_multiple_of(5) {
        format!(
            " (the actor's width is that of history = {}: give the controller `history` and `history_dt`)",
            (obs - 4) / 5
        )
    } else {
        String::new()
    }
}

impl SacPolicySpec {
    /// Check that `actor` fits the double pendulum: 4 observations, 1 action.
    pub fn new(actor: SacActor, robot: Robot, mode: ActionMode, scaling: Scaling) -> Result<Self, ActorShapeError> {
        Self::with_history(actor, robot, mode, scaling, History::default())
    }

    /// Check that `actor` fits the double pendulum with `history`: `4 + 5k` observations, 1 action.
    pub fn with_history(
        actor: SacActor,
        robot: Robot,
        mode: ActionMode,
        scaling: Scaling,
        history: History,
    ) -> Result<Self, ActorShapeError> {
        if actor.obs_dim() != history.obs_dim() || actor.act_dim() != 1 {
            return Err(ActorShapeError {
                obs: actor.obs_dim(),
                act: actor.act_dim(),
                want: history.obs_dim(),
                history: history.k,
            });
        }
        Ok(SacPolicySpec { actor: Arc::new(actor), robot, mode, scaling, history })
    }

    /// The policy keys of a controller table: `policy` (safetensors path, relative to `dir`),
    /// `actions` (`"deterministic"` or `"sampled"`, default deterministic), `torque_scale`
    /// (N·m, default 5), `velocity_scale` (rad/s, default 20), and for a policy trained with history
    /// `history` (k, default 0) with `history_dt` (s, a whole multiple of the control step `dt`).
    #[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
    pub fn from_toml(r: &mut TableReader<'_>, dir: &Path, robot: Robot, dt: f64) -> Result<Self, KeyError> {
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
        let history = read_history(r, dt)?;
        let actor = load_sb3_actor(&path).map_err(|e| r.error("policy", e))?;
        if let Some((k, h)) = recorded_history(&path) {
            let file = path.display();
            if k != history.k as u64 {
                return Err(r.error(
                    "history",
                    format!(
                        "{file} was trained with history = {k} (its dpbench metadata), this file gives {}",
                        history.k
                    ),
                ));
            }
            if (h - history.dt_s).abs() > 1e-9 * h {
                return Err(r.error(
                    "history_dt",
                    format!(
                        "{file} was trained with history_dt = {h} s (its dpbench metadata), this file gives {} s",
                        history.dt_s
                    ),
                ));
            }
        }
        let key = if history.k > 0 || actor.obs_dim() != 4 { "history" } else { "policy" };
        SacPolicySpec::with_history(actor, robot, mode, scaling, history)
            .map_err(|e| r.error(key, format!("{}: {e}", path.display())))
    }

    /// A fresh instance; its action noise (sampled mode) comes from `seed`.
    pub fn instance(&self, seed: u64) -> SacPolicy {
        let h = self.history;
        SacPolicy {
            spec: self.clone(),
            ws: self.actor.workspace(),
            rng: ChaCha8Rng::seed_from_u64(seed::stream(seed, "sac_action_noise")),
            ring: vec![[0.0; 5]; h.k * h.stride],
            pos: 0,
            last_t: f64::NAN,
            input: vec![0.0; h.obs_dim()],
        }
    }
}

/// The `history` and `history_dt` keys (none: no history).
#[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
fn read_history(r: &mut TableReader<'_>, dt: f64) -> Result<History, KeyError> {
    let k = r.opt_u64("history")?.unwrap_or(0) as usize;
    let h = r.opt_f64("history_dt")?;
    match (k, h) {
        (0, None) => Ok(History::default()),
        (0, Some(_)) => Err(r.error("history_dt", "given without `history` (expected history = k ≥ 1 with it)")),
        (_, None) => Err(r.error(
            "history_dt",
            "missing: `history` needs the spacing of the past observations in seconds (the training's env.dt)",
        )),
        (k, Some(h)) => {
            let stride = (h / dt).round();
            if !(h > 0.0) || !(stride >= 1.0) || (stride * dt - h).abs() > 1e-9 * h {
                return Err(r.error(
                    "history_dt",
                    format!("expected a positive whole multiple of the control step {dt} s, found {h}"),
                ));
            }
            if k > 64 {
                return Err(r.error("history", format!("expected an integer in 0..=64, found {k}")));
            }
            Ok(History { dt_s: h, ..History::new(k, stride as usize, dt) })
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
    /// With history: the last `k·stride` calls' observations and actions (`[o, a]`), slot `pos` next.
    ring: Vec<[f64; 5]>,
    pos: usize,
    /// Time of the last call (NaN before the first).
    last_t: f64,
    /// The actor's input (with history).
    input: Vec<f64>,
}

impl SacPolicy {
    /// The action `a ∈ [−1, 1]` for state `x` at time `t`.
    #[inline]
    #[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN (the first call) fails the test too")]
    pub fn action(&mut self, t: f64, x: &State) -> f64 {
        let obs = self.spec.scaling.observe(x);
        if self.ring.is_empty() {
            return self.act(&obs);
        }
        let History { k, stride, .. } = self.spec.history;
        let dt = self.spec.history.dt();
        if !((t - self.last_t - dt).abs() <= 0.5 * dt) {
            // the first call, or one after a gap: a history at rest, as at a training episode's start
            self.ring.fill([obs[0], obs[1], obs[2], obs[3], 0.0]);
        }
        self.last_t = t;
        let n = self.ring.len();
        let mut input = std::mem::take(&mut self.input);
        input[..4].copy_from_slice(&obs);
        for j in 1..=k {
            let e = &self.ring[(self.pos + n - j * stride) % n];
            input[4 * j..4 * j + 4].copy_from_slice(&e[..4]);
            input[4 + 4 * k + j - 1] = e[4];
        }
        let a = self.act(&input);
        self.input = input;
        self.ring[self.pos] = [obs[0], obs[1], obs[2], obs[3], a];
        self.pos = (self.pos + 1) % n;
        a
    }

    /// The action for the actor's input `obs`.
    #[inline]
    fn act(&mut self, obs: &[f64]) -> f64 {
        let out = self.spec.actor.forward(obs, &mut self.ws);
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
    fn control(&mut self, t: f64, x: &State) -> Torque {
        let a = self.action(t, x);
        self.spec.scaling.torque(self.spec.robot, a)
    }
}

#[cfg(test)]
mod tests {
    use super::super::actor::Dense;
    use super::*;

    /// A policy with history `k = 2`, 5 calls of 2 ms apart, and no hidden layer: `μ = Σ w_j x_j`.
    fn linear(weights: &[(usize, f64)]) -> SacPolicy {
        let mut w = vec![0.0; 14];
        for &(j, v) in weights {
            w[j] = v;
        }
        let mu = Dense::from_row_major(1, 14, &w, &[0.0]).unwrap();
        let log_std = Dense::from_row_major(1, 14, &[0.0; 14], &[0.0]).unwrap();
        let actor = SacActor::new(vec![], mu, log_std).unwrap();
        let h = History::new(2, 5, 0.002);
        let spec =
            SacPolicySpec::with_history(actor, Robot::Pendubot, ActionMode::Deterministic, Scaling::default(), h)
                .unwrap();
        spec.instance(0)
    }

    fn state(n: usize) -> State {
        State::new(0.1 * n as f64, 0.0, 0.0, 0.0)
    }

    #[test]
    fn the_history_reads_the_ring_every_stride_calls_and_restarts_after_a_gap() {
        let o = |n: usize| Scaling::default().observe(&state(n))[0];
        // μ = o(t − 2h)[0]: the first observation until 10 calls have passed, then the one 10 calls back
        let mut p = linear(&[(8, 1.0)]);
        // μ = o[0] + a(t − h): the action of 5 calls back (0 for the first 5)
        let mut q = linear(&[(0, 1.0), (12, 1.0)]);
        let mut a_q = Vec::new();
        let mut t = 0.0;
        for n in 0..30usize {
            let want_p = o(n.saturating_sub(10)).tanh();
            assert_eq!(p.action(t, &state(n)), want_p, "call {n}");
            let back = if n >= 5 { a_q[n - 5] } else { 0.0 };
            let a = q.action(t, &state(n));
            assert_eq!(a, (o(n) + back).tanh(), "call {n}");
            a_q.push(a);
            t += 0.002;
        }
        // a call after a gap (another stage was active): the past is the present again, actions 0
        t += 0.01;
        assert_eq!(p.action(t, &state(3)), o(3).tanh());
        assert_eq!(q.action(t, &state(3)), o(3).tanh());
        t += 0.002;
        assert_eq!(p.action(t, &state(4)), o(3).tanh(), "the refilled ring");
    }

    #[test]
    fn the_actor_width_must_be_that_of_the_history() {
        let mu = Dense::from_row_major(1, 14, &[0.0; 14], &[0.0]).unwrap();
        let actor = SacActor::new(vec![], mu.clone(), mu).unwrap();
        let s = Scaling::default();
        let e = SacPolicySpec::new(actor.clone(), Robot::Pendubot, ActionMode::Deterministic, s).unwrap_err();
        assert!(e.to_string().contains("that of history = 2"), "{e}");
        let h = History::new(3, 5, 0.002);
        let e =
            SacPolicySpec::with_history(actor.clone(), Robot::Pendubot, ActionMode::Deterministic, s, h).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the actor maps 14 observations to 1 actions; the double pendulum needs 19 → 1 with history = 3 (4 + 5·3)"
        );
        let h = History::new(2, 5, 0.002);
        assert!(SacPolicySpec::with_history(actor, Robot::Pendubot, ActionMode::Deterministic, s, h).is_ok());
    }
}
