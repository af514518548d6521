//! The tanh-squashed Gaussian actor of SB3's `SACPolicy` for a one-dimensional action.
//!
//! An MLP `o ↦ [μ, ℓ]` (ReLU hidden layers; its last layer holds SB3's two heads `mu` and
//! `log_std` as rows 0 and 1), `σ = exp(clamp(ℓ, −20, 2))`, `u = μ + σ ξ` with `ξ ~ N(0, 1)`,
//! `a = tanh u`, and
//!
//! `log π(a|o) = −ξ²/2 − log σ − ½ log 2π − log(1 − a² + 10⁻⁶)`.
//!
//! The deterministic action is `tanh μ`.

use super::mlp::{Mlp, MlpCache};

pub(super) const LOG_STD_MIN: f32 = -20.0;
pub(super) const LOG_STD_MAX: f32 = 2.0;
const HALF_LOG_2PI: f32 = 0.918_938_5;

/// Per-row quantities of one actor sample, kept for the backward pass.
#[derive(Debug, Clone)]
pub(super) struct ActorSample {
    pub mu: Vec<f32>,
    /// `log σ` after clamping.
    pub log_std: Vec<f32>,
    /// Whether `ℓ` was inside the clamp range (the clamp passes the gradient there).
    pub unclamped: Vec<bool>,
    pub xi: Vec<f32>,
    pub action: Vec<f32>,
    pub log_prob: Vec<f32>,
}

impl ActorSample {
    pub(super) fn new(rows: usize) -> Self {
        ActorSample {
            mu: vec![0.0; rows],
            log_std: vec![0.0; rows],
            unclamped: vec![true; rows],
            xi: vec![0.0; rows],
            action: vec![0.0; rows],
            log_prob: vec![0.0; rows],
        }
    }
}

/// Forward the actor on `rows` observations with the standard-normal draws `xi` (all zeros and
/// `tanh μ` for the deterministic action), filling `out`.
pub(super) fn sample(actor: &Mlp, obs: &[f32], rows: usize, xi: &[f32], cache: &mut MlpCache, out: &mut ActorSample) {
    let y = actor.forward(obs, rows, cache);
    for i in 0..rows {
        let (mu, raw) = (y[2 * i], y[2 * i + 1]);
        let ls = raw.clamp(LOG_STD_MIN, LOG_STD_MAX);
        let u = mu + ls.exp() * xi[i];
        let a = u.tanh();
        out.mu[i] = mu;
        out.log_std[i] = ls;
        out.unclamped[i] = (LOG_STD_MIN..=LOG_STD_MAX).contains(&raw);
        out.xi[i] = xi[i];
        out.action[i] = a;
        out.log_prob[i] = -0.5 * xi[i] * xi[i] - ls - HALF_LOG_2PI - (1.0 - a * a + 1e-6).ln();
    }
}

/// `∂L/∂[μ, ℓ]` per row for a loss with `∂L/∂a_i = d_action[i]` and `∂L/∂log π_i = d_logp[i]`
/// (reparameterised: `∂u/∂μ = 1`, `∂u/∂ℓ = σξ`, `∂ log π/∂ℓ|_u-path-free = −1`,
/// `∂ log π/∂u = 2a(1 − a²)/(1 − a² + 10⁻⁶)`), written into `d_out` (`rows × 2`).
pub(super) fn head_gradient(s: &ActorSample, d_action: &[f32], d_logp: &[f32], d_out: &mut [f32]) {
    for i in 0..s.mu.len().min(d_action.len()) {
        let a = s.action[i];
        let one_m = 1.0 - a * a;
        let du = d_action[i] * one_m + d_logp[i] * 2.0 * a * one_m / (one_m + 1e-6);
        d_out[2 * i] = du;
        d_out[2 * i + 1] = if s.unclamped[i] { du * s.log_std[i].exp() * s.xi[i] - d_logp[i] } else { 0.0 };
    }
}
