//! `train.toml`: every setting of a SAC training, read strictly (unknown keys are errors).
//!
//! ```toml
//! robot = "pendubot"
//! model = "../../../scenarios/models/design_A.0_model_2.0_leaderboard.toml"  # relative to this file
//! seed = 0
//! total_steps = 3000000      # environment steps (all environments together)
//! n_envs = 16
//! learning_starts = 1000     # uniform random actions until this many steps
//! gradient_steps = 1         # updates per vector step
//! buffer_size = 1000000
//! time_limit_terminal = false
//! eval_interval = 2000       # vector steps between evaluations (also checkpoints)
//! [env]     dt, torque_max, v_max, episode_steps, reset_noise, reset_velocity_offset,
//!           reset_uniform_fraction, reset_uniform_velocity (optional, default 0: the reference),
//!           reset_uniform_until (optional: environment steps after which resets are near-rest only),
//!           history (optional, default 0: past observations and actions in the observation, 0..=16)
//! [sac]     hidden, learning_rate, gamma, tau, batch_size, target_entropy,
//!           actor_learning_rate, alpha_learning_rate (optional, default learning_rate; 0 keeps α fixed)
//! [reward]  q, r, r_line, r_vel, r_lqr, v_thresh, height_links, h_line,
//!           roa_s (16 numbers, row-major), roa_rho, roa_error, velocity_penalty,
//!           roa_bonus (optional, default "flat": the reference; "graded": r_lqr (1 − eᵀSe/ρ))
//! [eval]    episodes, t_final, controller (the SAC+LQR file, relative to this file),
//!           robust_episodes (optional, default 0: randomised episodes from rest, needs [randomise])
//! [eval.benchmark]  (optional: the benchmark's own estimate, `docs/training.md`, "Selection by the benchmark")
//!   scenario = "../../../scenarios/robustness.toml"   # relative to this file: a v1/v2 robustness scenario
//!   seeds = 4             # optional (default 1): the noise criteria under this many seeds of the training's own
//!   select = "combined"   # optional (default): keep the highest ½(RealAI + robustness); or "robustness"
//! [randomise]  (optional: domain randomisation, `docs/training.md`)
//!   measurement_noise = { probability = 0.3, range = [0.0, 0.5], components = "vel" }   # σ
//!   torque_noise = { probability = 0.3, range = [0.0, 1.1] }                          # σ, N·m
//!   response = { probability = 0.3, range = [0.1, 2.0] }                              # k at 2 ms
//!   delay = { probability = 0.3, range = [0.0, 0.04], mode = "posvel" }               # s
//!   curriculum = [2000000, 8000000]   # optional: ranges widen from nominal between these env steps
//!   [randomise.model]
//!   m2r2 = { probability = 0.3, relative = [0.75, 1.25] }
//!   b1 = { probability = 0.3, absolute = [-0.1, 0.1] }
//! ```
//! `reward.action_rate` (optional, default 0) weighs the action-rate term.
//!
//! `[init]` (optional) starts from a trained actor instead of a random one (a warm start):
//! `policy = "stage1/policy.safetensors"` (relative to this file, an SB3 actor with the `[sac]`
//! sizes), `critic_warmup` (environment steps during which only the critics learn; default 0),
//! `anchor` (weight of a penalty keeping the actor's mean near the initial actor's, relative to the
//! critic's scale; default 0) and `alpha` (the initial entropy coefficient α; default 1, SB3's).

use std::path::{Path, PathBuf};

use nalgebra::Matrix4;

use super::env::EnvConfig;
use super::export::sb3_actor_from_bytes;
use super::mlp::Mlp;
use super::randomise::{NoiseComponents, ParamRange, Randomisation, Range, BENCHMARK_DT};
use super::reward::{RewardConfig, RoaBonus, RoaError, VelocityPenalty};
use super::sac::{SacConfig, ACT_DIM};
use crate::model::{ModelParams, Robot};
use crate::toml_reader::{read_table, KeyError, TableReader};

/// Evaluation settings.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalConfig {
    /// Deterministic episodes per evaluation: the first from rest, the others from the training
    /// reset distribution (seeded).
    pub episodes: usize,
    /// Length of an evaluation run (s).
    pub t_final: f64,
    /// The SAC+LQR controller file evaluated with the current actor (its `policy` is replaced).
    pub controller: PathBuf,
    /// Extra episodes from rest under randomisation drawn from the whole `[randomise]` ranges (0: none).
    pub robust_episodes: usize,
    /// `[eval.benchmark]`: estimate the benchmark's scores at every evaluation and keep the policy by them.
    pub benchmark: Option<BenchmarkEvalConfig>,
}

/// Which estimated score keeps a policy (`[eval.benchmark] select`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Select {
    /// The combined score `½ (RealAI + overall robustness)`: robustness and, through RealAI, swing-up time.
    Combined,
    /// The overall robustness alone.
    Robustness,
}

/// `[eval.benchmark]`: the scenario whose criteria, grids, simulation, success test and weights the
/// estimate uses, and how many noise seeds it averages.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchmarkEvalConfig {
    /// The scenario file (resolved against the configuration's directory).
    pub scenario: PathBuf,
    /// Seeds of the noise criteria (the scenario's own seed is never one of them).
    pub seeds: usize,
    /// Which estimated score keeps a policy (`select`, default combined).
    pub select: Select,
}

/// The most noise seeds `[eval.benchmark] seeds` accepts.
pub(crate) const MAX_BENCHMARK_SEEDS: usize = 100;

/// A warm start: the actor to start from, and how the fresh critics catch up with it.
#[derive(Debug, Clone, PartialEq)]
pub struct InitConfig {
    /// The policy file (as resolved against the configuration's directory).
    pub policy: PathBuf,
    /// The actor read from it.
    pub actor: Mlp,
    /// Environment steps during which the updates train the critics only (actor and α frozen).
    pub critic_warmup: u64,
    /// Weight of the anchor term keeping the actor's mean near the initial actor's (0: none).
    pub anchor: f64,
    /// FNV-1a hash of the policy file's bytes when it was given on the command line (`--init-policy`)
    /// instead of by `policy`; part of the checkpoint key then.
    pub cli_hash: Option<u64>,
}

/// A whole training configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainConfig {
    /// The configuration file, as given.
    pub path: PathBuf,
    /// The file's text, stored in checkpoints and provenance.
    pub text: String,
    /// The robot trained (`robot`); the action drives its actuated joint.
    pub robot: Robot,
    /// The model file (`model`, resolved against the file's folder): made frictionless for the training
    /// environment, used as written (friction included) by the simulator's evaluations.
    pub model_path: PathBuf,
    /// `seed`: the training's streams use it unless `train-sac --seed` overrides it; the evaluations'
    /// starts, draws and benchmark seeds always derive from this value.
    pub seed: u64,
    /// Environment steps of the whole training, all environments together.
    pub total_steps: u64,
    /// Environments stepped together per vector step.
    pub n_envs: usize,
    /// Environment steps taken with uniform random actions before the actor acts; the updates start once
    /// more than this many have been collected.
    pub learning_starts: u64,
    /// SAC updates per vector step once learning has started.
    pub gradient_steps: usize,
    /// Capacity of the replay buffer (transitions); the oldest are overwritten.
    pub buffer_size: usize,
    /// Whether a transition at the time limit is stored as terminal (no bootstrapping from `o′`).
    pub time_limit_terminal: bool,
    /// Vector steps between evaluations (each also writes a checkpoint).
    pub eval_interval: u64,
    /// The training environment (`[env]`).
    pub env: EnvConfig,
    /// The algorithm's hyper-parameters (`[sac]`, with `[init] alpha`).
    pub sac: SacConfig,
    /// The reward (`[reward]`, with the environment's torque and velocity bounds).
    pub reward: RewardConfig,
    /// The periodic evaluations (`[eval]`).
    pub eval: EvalConfig,
    /// Domain randomisation; `None` without a `[randomise]` table (the reference's environment).
    pub randomise: Option<Randomisation>,
    /// Warm start; `None` without an `[init]` table (a random actor, SB3's initialisation).
    pub init: Option<InitConfig>,
}

/// The longest `[env] history` accepted.
pub(super) const MAX_HISTORY: usize = 16;

fn positive(r: &TableReader<'_>, key: &str, v: f64) -> Result<f64, KeyError> {
    if v > 0.0 {
        Ok(v)
    } else {
        Err(r.error(key, format!("expected a number > 0, found {v}")))
    }
}

fn count(r: &mut TableReader<'_>, key: &str) -> Result<u64, KeyError> {
    match r.opt_u64(key)? {
        Some(v) if v > 0 => Ok(v),
        Some(_) => Err(r.error(key, "expected an integer >= 1")),
        None => Err(r.error(key, "missing (expected an integer >= 1)")),
    }
}

impl TrainConfig {
    /// What training allocates, roughly (bytes): the replay buffer (observation, action, reward,
    /// next observation, done per transition, f32), the actor and the two critics with their target
    /// copies and Adam moments, a batch's activations and the environments. `train-sac` refuses a
    /// configuration beyond `--max-memory-mb` before allocating any of it.
    pub fn memory_estimate_bytes(&self) -> f64 {
        let (obs, act) = (self.env.obs_dim() as f64, 1.0);
        let buffer = self.buffer_size as f64 * (2.0 * obs + act + 2.0) * 4.0;
        let layers = |input: f64, output: f64| {
            let mut widths = vec![input];
            widths.extend(self.sac.hidden.iter().map(|&h| h as f64));
            widths.push(output);
            widths.windows(2).map(|w| (w[0] + 1.0) * w[1]).sum::<f64>()
        };
        let params = layers(obs, 2.0 * act) + 2.0 * layers(obs + act, 1.0);
        let widest = self.sac.hidden.iter().copied().max().unwrap_or(0) as f64;
        let activations = self.sac.batch_size as f64 * widest * (self.sac.hidden.len() as f64 + 2.0) * 3.0 * 4.0 * 4.0;
        buffer + params * 4.0 * 4.0 + activations + self.n_envs as f64 * 1024.0
    }

    /// The SB3 actor in `path` (a policy file), which must have this configuration's network sizes.
    pub fn read_actor(&self, path: &Path) -> Result<Mlp, String> {
        read_actor(path, self.env.obs_dim(), &self.sac)
    }

    /// Start from the policy file `path` instead of `[init] policy` (`train-sac --init-policy`: each seed's
    /// stage 2 from its own stage 1); an error without an `[init]` table or for a file of other sizes.
    pub fn override_init_policy(&mut self, path: &Path) -> Result<(), String> {
        let (obs_dim, file) = (self.env.obs_dim(), self.path.display().to_string());
        let actor = read_actor(path, obs_dim, &self.sac)?;
        let bytes = crate::io::read_input(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let init = self.init.as_mut().ok_or_else(|| format!("{file} has no [init] table to start from the policy"))?;
        init.actor = actor;
        init.policy = path.to_path_buf();
        init.cli_hash = Some(crate::seed::hash_bytes(&bytes));
        Ok(())
    }

    /// Read `path` (relative paths in it are relative to its folder).
    pub fn load(path: &Path) -> Result<Self, KeyError> {
        let table = read_table(path)?;
        let file = path.display().to_string();
        let text = crate::io::read_input_to_string(path).unwrap_or_default();
        let mut r = TableReader::new(file.clone(), &table);
        let robot: Robot = r.str("robot")?.parse().map_err(|e: crate::model::UnknownRobot| r.error("robot", e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let model_path = dir.join(r.str("model")?);
        let params = ModelParams::load(&model_path).map_err(|e| r.error("model", e.to_string()))?;
        let seed = r.opt_u64("seed")?.ok_or_else(|| r.error("seed", "missing (expected a non-negative integer)"))?;
        let total_steps = count(&mut r, "total_steps")?;
        let n_envs = count(&mut r, "n_envs")? as usize;
        let learning_starts = r.opt_u64("learning_starts")?.ok_or_else(|| r.error("learning_starts", "missing"))?;
        let gradient_steps = count(&mut r, "gradient_steps")? as usize;
        let buffer_size = count(&mut r, "buffer_size")? as usize;
        let time_limit_terminal = r
            .opt_bool("time_limit_terminal")?
            .ok_or_else(|| r.error("time_limit_terminal", "missing (expected true or false)"))?;
        let eval_interval = count(&mut r, "eval_interval")?;

        let env = read_env(r.opt_table("env")?.ok_or_else(|| r.error("env", "missing table"))?, robot, &params)?;
        let mut sac = read_sac(r.opt_table("sac")?.ok_or_else(|| r.error("sac", "missing table"))?)?;
        let w = r.opt_table("reward")?.ok_or_else(|| r.error("reward", "missing table"))?;
        let reward = read_reward(w, env.torque_max, env.v_max)?;
        let has_randomise = r.has("randomise");
        let eval =
            read_eval(r.opt_table("eval")?.ok_or_else(|| r.error("eval", "missing table"))?, dir, has_randomise)?;
        let randomise = match r.opt_table("randomise")? {
            None => None,
            Some(mut t) => {
                let rnd = read_randomisation(&mut t, env.dt)?;
                if !eval_interval.is_multiple_of(env.episode_steps as u64) {
                    return Err(t.error(
                        "",
                        format!(
                            "randomised episodes run in rounds, so eval_interval ({eval_interval}) must be a multiple of env.episode_steps ({})",
                            env.episode_steps
                        ),
                    ));
                }
                t.finish()?;
                Some(rnd)
            }
        };
        let init = match r.opt_table("init")? {
            None => None,
            Some(t) => Some(read_init(t, dir, env.obs_dim(), &mut sac)?),
        };
        r.finish()?;
        if sac.batch_size > buffer_size {
            return Err(KeyError::new(file, "sac.batch_size", "expected at most buffer_size"));
        }
        Ok(TrainConfig {
            path: path.to_path_buf(),
            text,
            robot,
            model_path,
            seed,
            total_steps,
            n_envs,
            learning_starts,
            gradient_steps,
            buffer_size,
            time_limit_terminal,
            eval_interval,
            env,
            sac,
            reward,
            eval,
            randomise,
            init,
        })
    }
}

/// A number at `key` that must be > 0.
fn positive_f64(t: &mut TableReader<'_>, key: &str) -> Result<f64, KeyError> {
    let v = t.f64(key)?;
    positive(t, key, v)
}

/// The `[env]` table: the training environment on the frictionless `params`.
fn read_env(mut e: TableReader<'_>, robot: Robot, params: &ModelParams) -> Result<EnvConfig, KeyError> {
    let env = EnvConfig {
        robot,
        params: params.frictionless(),
        dt: positive_f64(&mut e, "dt")?,
        torque_max: positive_f64(&mut e, "torque_max")?,
        v_max: positive_f64(&mut e, "v_max")?,
        episode_steps: count(&mut e, "episode_steps")? as usize,
        reset_noise: e.f64("reset_noise")?,
        reset_velocity_offset: e.f64("reset_velocity_offset")?,
        reset_uniform_fraction: e.opt_f64("reset_uniform_fraction")?.unwrap_or(0.0),
        reset_uniform_velocity: e.opt_f64("reset_uniform_velocity")?.unwrap_or(0.0),
        reset_uniform_until: e.opt_u64("reset_uniform_until")?,
        history: e.opt_u64("history")?.unwrap_or(0) as usize,
    };
    if env.history > MAX_HISTORY {
        return Err(e.error("history", format!("expected an integer in 0..={MAX_HISTORY}, found {}", env.history)));
    }
    if !(0.0..=1.0).contains(&env.reset_uniform_fraction) {
        return Err(e.error(
            "reset_uniform_fraction",
            format!("expected a number in [0, 1], found {}", env.reset_uniform_fraction),
        ));
    }
    if env.reset_uniform_velocity < 0.0 || env.reset_uniform_velocity > env.v_max {
        return Err(e.error(
            "reset_uniform_velocity",
            format!("expected a number in [0, v_max], found {}", env.reset_uniform_velocity),
        ));
    }
    e.finish()?;
    Ok(env)
}

/// The `[sac]` table (the initial α is SB3's until an `[init]` table sets it).
fn read_sac(mut s: TableReader<'_>) -> Result<SacConfig, KeyError> {
    let hidden = s
        .opt_f64_array("hidden", None)?
        .ok_or_else(|| s.error("hidden", "missing (expected an array of layer widths)"))?;
    if hidden.is_empty() || hidden.iter().any(|&h| h < 1.0 || h.fract() != 0.0) {
        return Err(s.error("hidden", "expected a non-empty array of positive integers"));
    }
    let lr = positive_f64(&mut s, "learning_rate")? as f32;
    let gamma = s.f64("gamma")?;
    if !(0.0..1.0).contains(&gamma) {
        return Err(s.error("gamma", format!("expected a number in [0, 1), found {gamma}")));
    }
    let tau = s.f64("tau")?;
    if !(tau > 0.0 && tau <= 1.0) {
        return Err(s.error("tau", format!("expected a number in (0, 1], found {tau}")));
    }
    // optional per-network rates (a warm start's slow actor; α fixed with 0)
    let mut rate = |key: &str, zero_ok: bool| -> Result<f32, KeyError> {
        match s.opt_f64(key)? {
            None => Ok(lr),
            Some(v) if v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0)) => Ok(v as f32),
            Some(v) => {
                Err(s.error(key, format!("expected a number {} 0, found {v}", if zero_ok { ">=" } else { ">" })))
            }
        }
    };
    let lr_actor = rate("actor_learning_rate", false)?;
    let lr_alpha = rate("alpha_learning_rate", true)?;
    let sac = SacConfig {
        hidden: hidden.iter().map(|&h| h as usize).collect(),
        lr_actor,
        lr_critic: lr,
        lr_alpha,
        gamma: gamma as f32,
        tau: tau as f32,
        batch_size: count(&mut s, "batch_size")? as usize,
        target_entropy: s.f64("target_entropy")? as f32,
        init_log_alpha: 0.0,
    };
    s.finish()?;
    Ok(sac)
}

/// The `[reward]` table, with the environment's torque and velocity bounds.
pub fn read_reward(mut w: TableReader<'_>, torque_max: f64, v_max: f64) -> Result<RewardConfig, KeyError> {
    let q = w.opt_f64_array("q", Some(4))?.ok_or_else(|| w.error("q", "missing (expected 4 numbers)"))?;
    let links = w
        .opt_f64_array("height_links", Some(2))?
        .ok_or_else(|| w.error("height_links", "missing (expected 2 numbers)"))?;
    let s_flat = w
        .opt_f64_array("roa_s", Some(16))?
        .ok_or_else(|| w.error("roa_s", "missing (expected 16 numbers, row-major)"))?;
    let roa_s = Matrix4::from_row_slice(&s_flat);
    if (roa_s - roa_s.transpose()).amax() > 1e-9 * roa_s.amax() {
        return Err(w.error("roa_s", "expected a symmetric matrix"));
    }
    let roa_error = match w.str("roa_error")? {
        "reference" => RoaError::Reference,
        "two_sided" => RoaError::TwoSided,
        other => return Err(w.error("roa_error", format!("expected `reference` or `two_sided`, found `{other}`"))),
    };
    let velocity_penalty = match w.str("velocity_penalty")? {
        "once" => VelocityPenalty::Once,
        "per_joint" => VelocityPenalty::PerJoint,
        other => return Err(w.error("velocity_penalty", format!("expected `once` or `per_joint`, found `{other}`"))),
    };
    let roa_bonus = match w.opt_str("roa_bonus")? {
        None | Some("flat") => RoaBonus::Flat,
        Some("graded") => RoaBonus::Graded,
        Some(other) => return Err(w.error("roa_bonus", format!("expected `flat` or `graded`, found `{other}`"))),
    };
    let reward = RewardConfig {
        q: q.try_into().unwrap(),
        r: w.f64("r")?,
        r_line: w.f64("r_line")?,
        r_vel: w.f64("r_vel")?,
        r_lqr: w.f64("r_lqr")?,
        v_thresh: w.f64("v_thresh")?,
        height_links: links.try_into().unwrap(),
        h_line: w.f64("h_line")?,
        roa_s,
        roa_rho: positive_f64(&mut w, "roa_rho")?,
        roa_error,
        roa_bonus,
        velocity_penalty,
        action_rate: match w.opt_f64("action_rate")? {
            Some(v) if v < 0.0 => return Err(w.error("action_rate", format!("expected a number >= 0, found {v}"))),
            v => v.unwrap_or(0.0),
        },
        torque_max,
        v_max,
    };
    w.finish()?;
    Ok(reward)
}

/// The `[eval]` table (`controller` relative to `dir`); robust episodes need a `[randomise]` table.
fn read_eval(mut v: TableReader<'_>, dir: &Path, has_randomise: bool) -> Result<EvalConfig, KeyError> {
    let eval = EvalConfig {
        episodes: count(&mut v, "episodes")? as usize,
        t_final: positive_f64(&mut v, "t_final")?,
        controller: dir.join(v.str("controller")?),
        robust_episodes: v.opt_u64("robust_episodes")?.unwrap_or(0) as usize,
        benchmark: match v.opt_table("benchmark")? {
            None => None,
            Some(b) => Some(read_benchmark_eval(b, dir)?),
        },
    };
    // the evaluation allocates its starts and runs each for t_final at the simulator's 2 ms
    if eval.robust_episodes > 0 && !has_randomise {
        return Err(v.error("robust_episodes", "needs a [randomise] table to draw the episodes from"));
    }
    if eval.episodes + eval.robust_episodes > 10_000 {
        return Err(v.error(
            "episodes",
            format!(
                "expected at most 10000 episodes with robust_episodes, found {} + {} = {}",
                eval.episodes,
                eval.robust_episodes,
                eval.episodes + eval.robust_episodes
            ),
        ));
    }
    if eval.t_final / crate::sim::SimConfig::leaderboard().dt > 1e9 {
        return Err(v.error("t_final", format!("{} s is more than 10⁹ steps of 2 ms per episode", eval.t_final)));
    }
    v.finish()?;
    Ok(eval)
}

/// The `[eval.benchmark]` table (`scenario` relative to `dir`; the scenario itself is read by the evaluator).
fn read_benchmark_eval(mut b: TableReader<'_>, dir: &Path) -> Result<BenchmarkEvalConfig, KeyError> {
    let scenario = dir.join(b.str("scenario")?);
    if !scenario.is_file() {
        return Err(b.error("scenario", format!("file `{}` not found", scenario.display())));
    }
    let seeds = match b.opt_u64("seeds")? {
        None => 1,
        Some(n) if (1..=MAX_BENCHMARK_SEEDS as u64).contains(&n) => n as usize,
        Some(n) => return Err(b.error("seeds", format!("expected an integer in 1..={MAX_BENCHMARK_SEEDS}, found {n}"))),
    };
    let select = match b.opt_str("select")? {
        None | Some("combined") => Select::Combined,
        Some("robustness") => Select::Robustness,
        Some(other) => return Err(b.error("select", format!("expected `combined` or `robustness`, found `{other}`"))),
    };
    b.finish()?;
    Ok(BenchmarkEvalConfig { scenario, seeds, select })
}

/// The SB3 actor in `path` with the `[sac]` sizes for `obs_dim` observations (an error naming the file and,
/// for a file of other sizes, the tensor).
fn read_actor(path: &Path, obs_dim: usize, sac: &SacConfig) -> Result<Mlp, String> {
    let mut sizes = vec![obs_dim];
    sizes.extend(&sac.hidden);
    sizes.push(2 * ACT_DIM);
    let bytes = crate::io::read_input(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    sb3_actor_from_bytes(&bytes, &sizes).map_err(|e| format!("{}: {e}", path.display()))
}

/// The `[init]` table: the actor (read now, so a bad file is an error of this key) and the
/// initial α (into `sac`).
fn read_init(mut t: TableReader<'_>, dir: &Path, obs_dim: usize, sac: &mut SacConfig) -> Result<InitConfig, KeyError> {
    let policy = dir.join(t.str("policy")?);
    let actor = read_actor(&policy, obs_dim, sac).map_err(|e| t.error("policy", e))?;
    let critic_warmup = t.opt_u64("critic_warmup")?.unwrap_or(0);
    let anchor = match t.opt_f64("anchor")? {
        Some(v) if !(v >= 0.0 && v.is_finite()) => {
            return Err(t.error("anchor", format!("expected a number >= 0, found {v}")))
        }
        v => v.unwrap_or(0.0),
    };
    if let Some(alpha) = t.opt_f64("alpha")? {
        let alpha = positive(&t, "alpha", alpha)?;
        sac.init_log_alpha = alpha.ln() as f32;
    }
    t.finish()?;
    Ok(InitConfig { policy, actor, critic_warmup, anchor, cli_hash: None })
}

/// An entry `{ probability = p, <range_key> = [low, high] }` (its own table `t`), with
/// `min <= low <= high`.
fn read_range(t: &mut TableReader<'_>, range_key: &str, min: f64) -> Result<Range, KeyError> {
    let probability = t.f64("probability")?;
    if !(0.0..=1.0).contains(&probability) {
        return Err(t.error("probability", format!("expected a number in [0, 1], found {probability}")));
    }
    let lh =
        t.opt_f64_array(range_key, Some(2))?.ok_or_else(|| t.error(range_key, "missing (expected [low, high])"))?;
    if !(lh[0] <= lh[1] && lh[0] >= min) {
        return Err(t.error(range_key, format!("expected [low, high] with {min} <= low <= high, found {lh:?}")));
    }
    Ok(Range { probability, low: lh[0], high: lh[1] })
}

/// The entries of a `[randomise]` table (`t` its reader, not finished: the caller may check more) for
/// episodes stepped at `dt` (s).
pub fn read_randomisation(t: &mut TableReader<'_>, dt: f64) -> Result<Randomisation, KeyError> {
    let mut rnd = Randomisation::default();
    if let Some(mut m) = t.opt_table("model")? {
        let names: Vec<String> = m.table().keys().cloned().collect();
        for name in names {
            if !crate::model::variation::is_variable(&name) {
                return Err(m.error(&name, "not a model parameter that can be varied"));
            }
            let mut p = m.opt_table(&name)?.expect("a key of the table");
            let relative = match (p.has("relative"), p.has("absolute")) {
                (true, false) => true,
                (false, true) => false,
                _ => {
                    return Err(
                        p.error("", "expected exactly one of `relative = [low, high]` or `absolute = [low, high]`")
                    )
                }
            };
            let range =
                if relative { read_range(&mut p, "relative", 0.0)? } else { read_range(&mut p, "absolute", f64::MIN)? };
            if relative && range.low <= 0.0 {
                return Err(p.error("relative", "expected factors > 0"));
            }
            p.finish()?;
            rnd.model.push(ParamRange { name, relative, range });
        }
        m.finish()?;
    }
    if let Some(mut m) = t.opt_table("measurement_noise")? {
        let range = read_range(&mut m, "range", 0.0)?;
        let components = match m.opt_str("components")? {
            None | Some("vel") => NoiseComponents::Vel,
            Some("posvel") => NoiseComponents::Posvel,
            Some(other) => return Err(m.error("components", format!("expected `vel` or `posvel`, found `{other}`"))),
        };
        m.finish()?;
        rnd.measurement_noise = Some((range, components));
    }
    if let Some(mut m) = t.opt_table("torque_noise")? {
        rnd.torque_noise = Some(read_range(&mut m, "range", 0.0)?);
        m.finish()?;
    }
    if let Some(mut m) = t.opt_table("response")? {
        let steps = dt / BENCHMARK_DT;
        if (steps - steps.round()).abs() > 1e-9 || steps < 0.5 {
            return Err(
                m.error("", format!("needs env.dt a whole multiple of the benchmark's {BENCHMARK_DT} s, found {dt}"))
            );
        }
        rnd.response = Some(read_range(&mut m, "range", 0.0)?);
        m.finish()?;
    }
    if let Some(mut m) = t.opt_table("delay")? {
        let range = read_range(&mut m, "range", 0.0)?;
        let mode = match m.opt_str("mode")? {
            None | Some("posvel") => crate::sim::DelayMode::Posvel,
            Some("vel") => crate::sim::DelayMode::Vel,
            Some(other) => return Err(m.error("mode", format!("expected `posvel` or `vel`, found `{other}`"))),
        };
        m.finish()?;
        rnd.delay = Some((range, mode));
    }
    if let Some(v) = t.opt_f64_array("curriculum", Some(2))? {
        if !(v.iter().all(|x| *x >= 0.0 && x.fract() == 0.0) && v[0] < v[1]) {
            return Err(t.error(
                "curriculum",
                format!("expected [start, full] environment steps with start < full, found {v:?}"),
            ));
        }
        rnd.curriculum = Some([v[0] as u64, v[1] as u64]);
    }
    Ok(rnd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_configs_load_with_the_seed_paper_constants() {
        let p = TrainConfig::load(Path::new("controllers/pendubot/sac_lqr/train.toml")).unwrap();
        assert_eq!(
            (p.robot, p.reward.q, p.reward.r_vel, p.reward.r_lqr),
            (Robot::Pendubot, [8.0, 5.0, 0.1, 0.1], 0.0, 1e4)
        );
        assert_eq!((p.env.episode_steps, p.env.reset_uniform_fraction), (500, 0.0));
        assert!(p.eval.controller.ends_with("sac_lqr.toml"));
        let a = TrainConfig::load(Path::new("controllers/acrobot/sac_lqr/train.toml")).unwrap();
        assert_eq!(
            (a.robot, a.reward.q, a.reward.r_vel, a.reward.r_line),
            (Robot::Acrobot, [10.0, 10.0, 0.2, 0.2], 1e4, 500.0)
        );
        assert_eq!((a.env.episode_steps, a.env.reset_uniform_fraction), (1000, 0.5));
        assert_eq!(a.reward.roa_s[(0, 0)], 977.0536750948697);
        // the acrobot's stage 1 is the reference-environment policy; stage 2 fine-tunes it, randomised
        let a1 = TrainConfig::load(Path::new("controllers/acrobot/sac_lqr/stage1/train.toml")).unwrap();
        assert!(a1.randomise.is_none() && a1.init.is_none() && a1.reward.action_rate == 0.0);
        assert_eq!(a1.env.reset_uniform_fraction, 0.5);
        let init = a.init.as_ref().expect("the acrobot's stage 2 is a warm start");
        assert!(init.policy.ends_with("stage1/policy.safetensors") && init.anchor == 10.0);
        assert!(a.randomise.as_ref().is_some_and(|r| r.model.len() == 10) && a.eval.robust_episodes == 40);
        let tried = TrainConfig::load(Path::new("controllers/acrobot/sac_lqr/train_randomised.toml")).unwrap();
        assert_eq!(tried.env.reset_uniform_until, Some(8_000_000));
        // the pendubot's policy is trained in one stage, nominal, with the graded bonus, kept by the benchmark's
        // estimate; its earlier recipe from scratch randomised with a curriculum
        assert!(p.randomise.is_none() && p.init.is_none() && p.reward.roa_bonus == RoaBonus::Graded);
        assert_eq!(p.eval.benchmark.as_ref().map(|b| (b.seeds, b.select)), Some((2, Select::Combined)));
        assert!(p.eval.benchmark.as_ref().is_some_and(|b| b.scenario.ends_with("scenarios/robustness.toml")));
        assert_eq!((p.reward.action_rate, a.reward.roa_bonus), (0.3, RoaBonus::Flat));
        let p1 = TrainConfig::load(Path::new("controllers/pendubot/sac_lqr/train_randomised.toml")).unwrap();
        assert!(p1.init.is_none() && p1.reward.roa_bonus == RoaBonus::Flat);
        // and the acrobot's stage 1 with the graded bonus, tried
        let ag = TrainConfig::load(Path::new("controllers/acrobot/sac_lqr/stage1/train_graded.toml")).unwrap();
        assert!(ag.reward.roa_bonus == RoaBonus::Graded && ag.env.reset_uniform_fraction == 0.5);
        assert_eq!(ag.eval.benchmark.as_ref().map(|b| b.seeds), Some(2));
        for (c, robust) in [(&p1, 16), (&tried, 16)] {
            let rnd = c.randomise.as_ref().expect("the tried randomised recipes randomise");
            assert!(rnd.curriculum.is_some() && c.eval.robust_episodes == robust);
            assert_eq!(rnd.model.len(), 10, "every parameter the robustness benchmark varies");
            assert_eq!(rnd.delay.map(|d| (d.0.high, d.1)), Some((0.04, crate::sim::DelayMode::Posvel)));
            assert_eq!(c.reward.action_rate, 0.3);
        }
    }
}
