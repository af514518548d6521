//! Soft Actor-Critic (Haarnoja et al. 2018) as SB3 implements it (`docs/training.md`, "SAC"):
//! twin critics with Polyak-averaged targets, automatic entropy tuning, one update per call.
//!
//! One [`Sac::update_with_noise`] on a batch of `B` transitions, in SB3's order:
//! 1. `a_π, log π = actor(o)` (reparameterised with noise `ξ`);
//! 2. entropy loss `L_α = −mean(log α · (log π + H̄))`, `H̄ = −dim A`; Adam on `log α`; the
//!    rest of the step uses the pre-update `α = exp(log α)`;
//! 3. `y = r + γ (1 − d) (min_j Q̄_j(o′, a′) − α log π(a′|o′))`, `a′ ~ π(·|o′)` (noise `ξ′`);
//! 4. critic loss `L_Q = ½ Σ_j mean((Q_j(o, a) − y)²)`; Adam on both critics;
//! 5. actor loss `L_π = mean(α log π − min_j Q_j(o, a_π))` with the *updated* critics; Adam on
//!    the actor only;
//! 6. `θ̄_j ← (1 − τ) θ̄_j + τ θ_j`.

use rand::Rng;
use rand_distr::StandardNormal;

use super::adam::Adam;
use super::mlp::{Mlp, MlpCache};
use super::policy::{self, ActorSample};
use super::replay::Batch;

/// Width of the observation without history (`[env] history = 0`); with history the networks are
/// wider ([`Sac::with_obs_dim`], `super::env::obs_dim`).
pub const OBS_DIM: usize = 4;
/// Width of the action: the torque on the one actuated joint, as a fraction of `torque_max`.
pub const ACT_DIM: usize = 1;

/// Hyper-parameters of the algorithm.
#[derive(Debug, Clone, PartialEq)]
pub struct SacConfig {
    /// Hidden layer widths of actor and critics (SB3 default `[256, 256]`).
    pub hidden: Vec<usize>,
    /// Adam learning rate of the actor (`actor_learning_rate`, default `learning_rate`).
    pub lr_actor: f32,
    /// Adam learning rate of both critics (`learning_rate`).
    pub lr_critic: f32,
    /// Adam learning rate of `log α` (`alpha_learning_rate`, default `learning_rate`; 0 keeps α fixed).
    pub lr_alpha: f32,
    /// Discount `γ` per training step, in [0, 1).
    pub gamma: f32,
    /// Polyak coefficient `τ` of the target critics, in (0, 1].
    pub tau: f32,
    /// Transitions `B` per minibatch.
    pub batch_size: usize,
    /// Target entropy `H̄` of the α update (SB3's `−dim A` = −1).
    pub target_entropy: f32,
    /// Initial `log α` (SB3: 0, i.e. α = 1).
    pub init_log_alpha: f32,
}

/// Losses and α of one update (as SB3 logs them).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UpdateStats {
    /// `L_Q = ½ Σ_j mean((Q_j(o, a) − y)²)`, before the critics' step.
    pub critic_loss: f32,
    /// `L_π` (with the anchor term), 0 while the actor is frozen.
    pub actor_loss: f32,
    /// `L_α = −log α · mean(log π + H̄)`, with `log α` before its step.
    pub alpha_loss: f32,
    /// α used in this update (before its own Adam step).
    pub alpha: f32,
}

/// The learnable state.
#[derive(Debug, Clone)]
pub struct Sac {
    /// The hyper-parameters the networks and optimisers were built with.
    pub cfg: SacConfig,
    /// The policy network `o ↦ [μ, ℓ]` (SB3's `mu` and `log_std` heads as its two outputs).
    pub actor: Mlp,
    /// The twin Q networks `[o, a] ↦ Q`.
    pub critics: [Mlp; 2],
    /// Polyak-averaged copies of the critics, for the target `y`.
    pub targets: [Mlp; 2],
    /// `log α` of the entropy coefficient, the parameter its Adam updates.
    pub log_alpha: f32,
    /// Adam state of the actor.
    pub opt_actor: Adam,
    /// Adam state of each critic.
    pub opt_critics: [Adam; 2],
    /// Adam state of `log α`.
    pub opt_alpha: Adam,
    /// Updates performed so far.
    pub updates: u64,
    /// While set, an update trains the critics only: the actor and α keep their values and the
    /// actor's loss is not computed (a warm start's critic warm-up). Not part of the state: the
    /// trainer sets it from the step count.
    pub actor_frozen: bool,
    /// A warm start's anchor: a penalty keeping the actor's mean near the initial actor's (below).
    pub anchor: Option<Anchor>,
    /// Width of the observation (the actor's input).
    obs_dim: usize,
    ws: Workspace,
}

/// The anchor term of the actor loss, `w · mean|Q| · mean((μ(o) − μ₀(o))²)` with `μ₀` the initial
/// actor's mean and `mean|Q|` the batch's (not differentiated), so that `w` is relative to the
/// critic's scale (as TD3+BC normalises its Q term).
#[derive(Debug, Clone)]
pub struct Anchor {
    /// The initial actor, whose mean `μ₀(o)` the penalty keeps the actor near.
    pub actor: Mlp,
    /// Weight `w`, relative to the batch's `mean|Q|`.
    pub weight: f32,
    cache: MlpCache,
}

impl Anchor {
    /// The anchor on `actor` with weight `weight`, with buffers for batches of `batch_size` rows.
    pub fn new(actor: Mlp, weight: f32, batch_size: usize) -> Self {
        let cache = MlpCache::new(&actor, batch_size);
        Anchor { actor, weight, cache }
    }
}

/// Preallocated buffers of one update.
#[derive(Debug, Clone)]
struct Workspace {
    actor_cache: MlpCache,
    actor_cache_next: MlpCache,
    critic_cache: [MlpCache; 2],
    pi: ActorSample,
    pi_next: ActorSample,
    xi: Vec<f32>,
    xi_next: Vec<f32>,
    q_in: Vec<f32>,
    y: Vec<f32>,
    q_min: Vec<f32>,
    which: Vec<u8>,
    d_q: Vec<f32>,
    d_q_in: Vec<f32>,
    d_action: Vec<f32>,
    d_logp: Vec<f32>,
    d_head: Vec<f32>,
    grad_actor: Vec<f32>,
    grad_critic: [Vec<f32>; 2],
}

impl Sac {
    /// Fresh networks (PyTorch's initialisation, drawn from `rng`) for observations without history.
    pub fn new<R: Rng>(cfg: SacConfig, rng: &mut R) -> Self {
        Self::with_obs_dim(cfg, OBS_DIM, rng)
    }

    /// Fresh networks for observations of `obs_dim` values (the same draws as [`Sac::new`] for 4).
    pub fn with_obs_dim<R: Rng>(cfg: SacConfig, obs_dim: usize, rng: &mut R) -> Self {
        let mut actor_sizes = vec![obs_dim];
        actor_sizes.extend(&cfg.hidden);
        actor_sizes.push(2 * ACT_DIM);
        let mut critic_sizes = vec![obs_dim + ACT_DIM];
        critic_sizes.extend(&cfg.hidden);
        critic_sizes.push(1);
        let actor = Mlp::new(&actor_sizes, rng);
        let critics = [Mlp::new(&critic_sizes, rng), Mlp::new(&critic_sizes, rng)];
        Self::from_parts(cfg, actor, critics.clone(), critics, 0)
    }

    /// Assemble from networks (fresh optimisers, `log α` from the config).
    pub fn from_parts(cfg: SacConfig, actor: Mlp, critics: [Mlp; 2], targets: [Mlp; 2], updates: u64) -> Self {
        let b = cfg.batch_size;
        let obs_dim = actor.sizes()[0];
        let ws = Workspace {
            actor_cache: MlpCache::new(&actor, b),
            actor_cache_next: MlpCache::new(&actor, b),
            critic_cache: [MlpCache::new(&critics[0], b), MlpCache::new(&critics[1], b)],
            pi: ActorSample::new(b),
            pi_next: ActorSample::new(b),
            xi: vec![0.0; b],
            xi_next: vec![0.0; b],
            q_in: vec![0.0; b * (obs_dim + ACT_DIM)],
            y: vec![0.0; b],
            q_min: vec![0.0; b],
            which: vec![0; b],
            d_q: vec![0.0; b],
            d_q_in: vec![0.0; b * (obs_dim + ACT_DIM)],
            d_action: vec![0.0; b],
            d_logp: vec![0.0; b],
            d_head: vec![0.0; 2 * b],
            grad_actor: vec![0.0; actor.params.len()],
            grad_critic: [vec![0.0; critics[0].params.len()], vec![0.0; critics[1].params.len()]],
        };
        Sac {
            opt_actor: Adam::new(actor.params.len(), cfg.lr_actor),
            opt_critics: [
                Adam::new(critics[0].params.len(), cfg.lr_critic),
                Adam::new(critics[1].params.len(), cfg.lr_critic),
            ],
            opt_alpha: Adam::new(1, cfg.lr_alpha),
            log_alpha: cfg.init_log_alpha,
            cfg,
            actor,
            critics,
            targets,
            updates,
            actor_frozen: false,
            anchor: None,
            obs_dim,
            ws,
        }
    }

    /// The entropy coefficient `α = exp(log α)`.
    pub fn alpha(&self) -> f32 {
        self.log_alpha.exp()
    }

    /// One update with noise drawn from `rng` (`ξ` for `o`, then `ξ′` for `o′`).
    pub fn update<R: Rng>(&mut self, batch: &Batch, rng: &mut R) -> UpdateStats {
        let mut xi = std::mem::take(&mut self.ws.xi);
        let mut xi_next = std::mem::take(&mut self.ws.xi_next);
        for v in xi.iter_mut().chain(xi_next.iter_mut()) {
            *v = rng.sample(StandardNormal);
        }
        let stats = self.update_with_noise(batch, &xi, &xi_next);
        self.ws.xi = xi;
        self.ws.xi_next = xi_next;
        stats
    }

    /// One update with the given standard-normal draws (length `batch.size` each).
    #[allow(
        clippy::needless_range_loop,
        reason = "index loops follow the matrix formulas (several arrays share the index)"
    )]
    pub fn update_with_noise(&mut self, batch: &Batch, xi: &[f32], xi_next: &[f32]) -> UpdateStats {
        let b = batch.size;
        assert_eq!(b, self.cfg.batch_size);
        let inv_b = 1.0 / b as f32;
        let gamma = self.cfg.gamma;

        // 1. policy sample on o
        self.sample_policy(&batch.obs, xi);
        let ws = &mut self.ws;
        // 2. entropy coefficient
        let alpha = self.log_alpha.exp();
        let mean_term = ws.pi.log_prob[..b].iter().map(|&l| l + self.cfg.target_entropy).sum::<f32>() * inv_b;
        let alpha_loss = -self.log_alpha * mean_term;
        if !self.actor_frozen {
            let mut la = [self.log_alpha];
            self.opt_alpha.step(&mut la, &[-mean_term]);
            self.log_alpha = la[0];
        }

        // 3. target
        policy::sample(&self.actor, &batch.next_obs, b, xi_next, &mut ws.actor_cache_next, &mut ws.pi_next);
        fill_critic_input(&mut ws.q_in, &batch.next_obs, &ws.pi_next.action, b, self.obs_dim);
        for j in 0..2 {
            let q = self.targets[j].forward(&ws.q_in, b, &mut ws.critic_cache[j]);
            for i in 0..b {
                ws.q_min[i] = if j == 0 { q[i] } else { ws.q_min[i].min(q[i]) };
            }
        }
        for i in 0..b {
            ws.y[i] = batch.rew[i] + gamma * (1.0 - batch.done[i]) * (ws.q_min[i] - alpha * ws.pi_next.log_prob[i]);
        }

        // 4. critics
        fill_critic_input(&mut ws.q_in, &batch.obs, &batch.act, b, self.obs_dim);
        let mut critic_loss = 0.0;
        for j in 0..2 {
            let q = self.critics[j].forward(&ws.q_in, b, &mut ws.critic_cache[j]);
            for i in 0..b {
                let e = q[i] - ws.y[i];
                critic_loss += 0.5 * e * e * inv_b;
                ws.d_q[i] = e * inv_b;
            }
            ws.grad_critic[j].fill(0.0);
            self.critics[j].backward(&mut ws.critic_cache[j], &ws.d_q[..b], Some(&mut ws.grad_critic[j]), None);
            self.opt_critics[j].step(&mut self.critics[j].params, &ws.grad_critic[j]);
        }

        // 5. actor, through the updated critics (the actor is unchanged since step 1, so the
        //    sample and cache of step 1 are this step's); nothing while frozen (its loss reads 0)
        let mut actor_loss = 0.0;
        if !self.actor_frozen {
            actor_loss = self.actor_loss_grad(&batch.obs, alpha);
            self.opt_actor.step(&mut self.actor.params, &self.ws.grad_actor);
        }

        // 6. targets
        let tau = self.cfg.tau;
        for j in 0..2 {
            for (t, &p) in self.targets[j].params.iter_mut().zip(&self.critics[j].params) {
                *t = (1.0 - tau) * *t + tau * p;
            }
        }
        self.updates += 1;
        UpdateStats { critic_loss, actor_loss, alpha_loss, alpha }
    }
}

impl Sac {
    /// Actor sample `a_π, log π` for the batch `obs` with draws `xi` (kept for the backward pass).
    pub fn sample_policy(&mut self, obs: &[f32], xi: &[f32]) {
        let b = self.cfg.batch_size;
        policy::sample(&self.actor, obs, b, xi, &mut self.ws.actor_cache, &mut self.ws.pi);
    }

    /// Actor loss `L_π = mean(α log π − min_j Q_j(o, a_π))` (plus the [`Anchor`] term) of the last [`Sac::sample_policy`]
    /// on `obs`, with its gradient in [`Sac::actor_grad`] (the critics get no gradient).
    #[allow(
        clippy::needless_range_loop,
        reason = "index loops follow the matrix formulas (several arrays share the index)"
    )]
    pub fn actor_loss_grad(&mut self, obs: &[f32], alpha: f32) -> f32 {
        let b = self.cfg.batch_size;
        let inv_b = 1.0 / b as f32;
        let ws = &mut self.ws;
        fill_critic_input(&mut ws.q_in, obs, &ws.pi.action, b, self.obs_dim);
        for j in 0..2 {
            let q = self.critics[j].forward(&ws.q_in, b, &mut ws.critic_cache[j]);
            for i in 0..b {
                if j == 0 || q[i] < ws.q_min[i] {
                    ws.q_min[i] = q[i];
                    ws.which[i] = j as u8;
                }
            }
        }
        let mut actor_loss = 0.0;
        for i in 0..b {
            actor_loss += (alpha * ws.pi.log_prob[i] - ws.q_min[i]) * inv_b;
        }
        ws.d_action[..b].fill(0.0);
        for j in 0..2 {
            for i in 0..b {
                ws.d_q[i] = if ws.which[i] as usize == j { -inv_b } else { 0.0 };
            }
            self.critics[j].backward(&mut ws.critic_cache[j], &ws.d_q[..b], None, Some(&mut ws.d_q_in));
            for i in 0..b {
                ws.d_action[i] += ws.d_q_in[i * (self.obs_dim + ACT_DIM) + self.obs_dim];
            }
        }
        ws.d_logp[..b].fill(alpha * inv_b);
        policy::head_gradient(&ws.pi, &ws.d_action[..b], &ws.d_logp[..b], &mut ws.d_head);
        if let Some(anchor) = &mut self.anchor {
            let scale = anchor.weight * ws.q_min[..b].iter().map(|q| q.abs()).sum::<f32>() * inv_b;
            let y = anchor.actor.forward(obs, b, &mut anchor.cache);
            for i in 0..b {
                let e = ws.pi.mu[i] - y[2 * i];
                actor_loss += scale * e * e * inv_b;
                ws.d_head[2 * i] += 2.0 * scale * e * inv_b;
            }
        }
        ws.grad_actor.fill(0.0);
        self.actor.backward(&mut ws.actor_cache, &ws.d_head[..2 * b], Some(&mut ws.grad_actor), None);
        actor_loss
    }

    /// Gradient of the last [`Sac::actor_loss_grad`].
    pub fn actor_grad(&self) -> &[f32] {
        &self.ws.grad_actor
    }
}

/// Critic input rows `[o, a]` (observations of `od` values).
fn fill_critic_input(q_in: &mut [f32], obs: &[f32], act: &[f32], rows: usize, od: usize) {
    let w = od + ACT_DIM;
    for i in 0..rows {
        q_in[i * w..i * w + od].copy_from_slice(&obs[i * od..(i + 1) * od]);
        q_in[i * w + od] = act[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn cfg(batch: usize) -> SacConfig {
        SacConfig {
            hidden: vec![1],
            lr_actor: 0.1,
            lr_critic: 0.1,
            lr_alpha: 0.1,
            gamma: 0.9,
            tau: 0.05,
            batch_size: batch,
            target_entropy: -1.0,
            init_log_alpha: 0.2,
        }
    }

    /// A network whose weights are all zero and whose output bias is `out`: it outputs `out`
    /// for every input, and only the output bias has a gradient.
    fn constant(sizes: &[usize], out: &[f32]) -> Mlp {
        let mut net = Mlp::from_params(sizes, vec![0.0; sizes.windows(2).map(|w| w[0] * w[1] + w[1]).sum()]).unwrap();
        let (_, b) = net.layer_offsets(net.num_layers() - 1);
        net.params[b..b + out.len()].copy_from_slice(out);
        net
    }

    /// `log π` of the tanh-Gaussian for μ, log σ and draw ξ, in f64.
    fn log_prob(mu: f64, ls: f64, xi: f64) -> f64 {
        let a = (mu + ls.exp() * xi).tanh();
        -0.5 * xi * xi - ls - 0.5 * (2.0 * std::f64::consts::PI).ln() - (1.0 - a * a + 1e-6).ln()
    }

    #[test]
    fn losses_on_a_tiny_batch_match_hand_computation() {
        // actor ≡ (μ, log σ) = (0.3, −0.5); critics ≡ 1.0 and 2.0; targets ≡ 3.0 and 2.5.
        let (mu, ls) = (0.3, -0.5);
        let actor = constant(&[4, 1, 2], &[mu as f32, ls as f32]);
        let critics = [constant(&[5, 1, 1], &[1.0]), constant(&[5, 1, 1], &[2.0])];
        let targets = [constant(&[5, 1, 1], &[3.0]), constant(&[5, 1, 1], &[2.5])];
        let mut sac = Sac::from_parts(cfg(2), actor, critics, targets, 0);
        let mut batch = Batch::new(2, OBS_DIM, ACT_DIM);
        batch.obs = vec![0.1, 0.2, 0.3, 0.4, -0.1, -0.2, -0.3, -0.4];
        batch.next_obs = vec![0.5; 8];
        batch.act = vec![0.25, -0.75];
        batch.rew = vec![1.0, -1.0];
        batch.done = vec![0.0, 1.0];
        let (xi, xi_next) = ([0.5f32, -1.0], [1.0f32, 0.2]);
        let stats = sac.update_with_noise(&batch, &xi, &xi_next);

        let alpha = 0.2f64.exp();
        let lp: Vec<f64> = xi.iter().map(|&x| log_prob(mu, ls, x as f64)).collect();
        let lp_next: Vec<f64> = xi_next.iter().map(|&x| log_prob(mu, ls, x as f64)).collect();
        // entropy loss −log α · mean(log π + H̄), H̄ = −1
        let alpha_loss = -0.2 * ((lp[0] - 1.0) + (lp[1] - 1.0)) / 2.0;
        // target y = r + γ (1 − d)(min(3, 2.5) − α log π′): the second transition is terminal
        let y = [1.0 + 0.9 * (2.5 - alpha * lp_next[0]), -1.0];
        let critic_loss: f64 =
            [1.0, 2.0].iter().map(|c| y.iter().map(|yi| (c - yi).powi(2)).sum::<f64>() / 2.0).sum::<f64>() * 0.5;
        // first Adam step on each critic's output bias: Δ = −lr·g/(|g| + ε) = −0.1·sign(g),
        // g_j = mean(c_j − y); y ≈ [3.458, −1], so g = [−0.229, +0.771]
        assert!((y[0] - 3.458).abs() < 1e-3);
        let c_new = [1.1f64, 1.9];
        let actor_loss = (alpha * lp[0] - c_new[0].min(c_new[1]) + alpha * lp[1] - c_new[0].min(c_new[1])) / 2.0;

        let close =
            |a: f32, b: f64, what: &str| assert!((a as f64 - b).abs() <= 1e-5 * b.abs().max(1.0), "{what}: {a} vs {b}");
        close(stats.alpha, alpha, "alpha");
        close(stats.alpha_loss, alpha_loss, "entropy loss");
        close(stats.critic_loss, critic_loss, "critic loss");
        close(stats.actor_loss, actor_loss, "actor loss");
        // Polyak: θ̄ ← 0.95 θ̄ + 0.05 θ on the output biases
        let (_, bo) = sac.targets[0].layer_offsets(1);
        close(sac.targets[0].params[bo], 0.95 * 3.0 + 0.05 * 1.1, "target 0");
        close(sac.targets[1].params[bo], 0.95 * 2.5 + 0.05 * 1.9, "target 1");
        // log α moved against mean(log π + H̄)'s sign: ∂L_α/∂log α = −mean(log π − 1)
        let g = -((lp[0] - 1.0) + (lp[1] - 1.0)) / 2.0;
        close(sac.log_alpha, 0.2 - 0.1 * g.signum(), "log alpha");
    }

    #[allow(
        clippy::needless_range_loop,
        reason = "index loops follow the matrix formulas (several arrays share the index)"
    )]
    fn check_actor_gradient(setup: impl Fn(&mut Sac, &mut rand_chacha::ChaCha8Rng)) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut c = cfg(8);
        c.hidden = vec![6, 5];
        let mut sac = Sac::new(c, &mut rng);
        // make the critics depend on the action strongly enough to matter
        for net in sac.critics.iter_mut() {
            for p in net.params.iter_mut() {
                *p *= 3.0;
            }
        }
        setup(&mut sac, &mut rng);
        let obs: Vec<f32> = (0..8 * OBS_DIM).map(|_| rng.random_range(-1.0..1.0)).collect();
        let xi: Vec<f32> = (0..8).map(|_| rng.sample(StandardNormal)).collect();
        let alpha = 0.7;
        sac.sample_policy(&obs, &xi);
        sac.actor_loss_grad(&obs, alpha);
        let grad = sac.actor_grad().to_vec();
        let h = 1e-3f32; // small enough that few ReLU kinks fall inside ±h
        let mut num = vec![0.0f64; grad.len()];
        let params = sac.actor.params.clone();
        for i in 0..grad.len() {
            let mut loss = [0.0f64; 2];
            for (k, sign) in [1.0f32, -1.0].iter().enumerate() {
                sac.actor.params = params.clone();
                sac.actor.params[i] += sign * h;
                sac.sample_policy(&obs, &xi);
                loss[k] = sac.actor_loss_grad(&obs, alpha) as f64;
            }
            num[i] = (loss[0] - loss[1]) / (2.0 * h as f64);
        }
        let err: f64 = grad.iter().zip(&num).map(|(&a, &b)| (a as f64 - b).powi(2)).sum::<f64>().sqrt();
        let norm: f64 = num.iter().map(|b| b * b).sum::<f64>().sqrt();
        assert!(norm > 1e-3);
        assert!(err / norm < 2e-2, "actor gradient relative error {}", err / norm);
    }

    #[test]
    fn actor_gradient_matches_finite_differences() {
        check_actor_gradient(|_, _| {});
    }

    /// The anchor term's gradient. Its scale `mean|Q|` is not differentiated, so the critics here
    /// ignore the action (their action column is zero) and the scale is a constant of the actor.
    #[test]
    fn anchored_actor_gradient_matches_finite_differences() {
        check_actor_gradient(|sac, rng| {
            let sizes = sac.actor.sizes().to_vec();
            sac.anchor = Some(Anchor::new(Mlp::new(&sizes, rng), 3.0, 8));
            for net in sac.critics.iter_mut() {
                let inputs = net.sizes()[0];
                for row in 0..net.sizes()[1] {
                    net.params[row * inputs + OBS_DIM] = 0.0;
                }
                // small Q values, so that the loss's constant −Q does not drown the finite differences in f32
                let (w, _) = net.layer_offsets(net.num_layers() - 1);
                net.params[w..].iter_mut().for_each(|p| *p *= 0.1);
            }
        });
    }
}
