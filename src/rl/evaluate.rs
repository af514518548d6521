//! Periodic deterministic evaluations of the policy during training: SAC+LQR in the real
//! 500 Hz simulator (success), and the actor alone in the training environment (return).

use std::path::PathBuf;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::TrainConfig;
use super::env::{near_rest_start, unnormalise, TrainEnv};
use super::export::{write_sb3_actor, ExportError};
use super::mlp::{Mlp, MlpCache};
use super::reward::{RewardConfig, RoaError};
use crate::control::{load_controller, ControllerError, DesignContext};
use crate::io::AtomicWriteError;
use crate::model::{ModelError, ModelParams};
use crate::sim::success::{in_goal, SuccessTest};
use crate::sim::{simulate, Observer, SimConfig, System};
use crate::toml_reader::KeyError;
use crate::{State, Torque};

/// Result of one evaluation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EvalResult {
    /// Mean training-reward return of the deterministic episodes in the training environment.
    pub mean_return: f64,
    /// Fraction of successful episodes (see the evaluator).
    pub success_rate: f64,
    /// Episodes evaluated (the denominator of `success_rate`).
    pub episodes: usize,
    /// The benchmark's scores as estimated by [`super::benchmark_eval::BenchmarkEvaluator`].
    pub estimate: Option<super::state::Estimate>,
}

/// Why an evaluation (or setting one up) failed.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The `[eval] controller` file, the `[eval.benchmark]` scenario, or the estimate's scores have a
    /// problem at a key.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// The training's model file cannot be loaded.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A path cannot be made absolute (canonicalised).
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The evaluated controller file or scenario cannot be written as TOML.
    #[error(transparent)]
    Toml(#[from] toml::ser::Error),
    /// The evaluated actor cannot be written as a policy file.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// Writing the evaluated controller file or scenario failed.
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
    /// The controller loader refuses the evaluated SAC+LQR controller.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The benchmark refuses the `[eval.benchmark]` scenario.
    #[error(transparent)]
    Scenario(#[from] crate::bench::ScenarioError),
    /// Boxed: a scores error names tables, columns and types, and is large.
    #[error(transparent)]
    Score(Box<crate::score::ScoreError>),
    /// Building or reading the estimate's runs and scores tables failed.
    #[error(transparent)]
    Polars(#[from] polars::prelude::PolarsError),
}

impl From<crate::score::ScoreError> for EvalError {
    fn from(e: crate::score::ScoreError) -> Self {
        EvalError::Score(Box::new(e))
    }
}

/// Evaluates an actor.
pub trait Evaluator {
    /// What counts as success, for logs and provenance.
    fn description(&self) -> String;
    /// Evaluate `actor` on the evaluator's episodes (the same starts and seeds at every evaluation).
    fn evaluate(&mut self, actor: &Mlp) -> Result<EvalResult, EvalError>;
}

/// Deterministic actor (`tanh μ`) in the training environment. The first episode starts at
/// rest, hanging down; the others from the training reset distribution with a fixed seed (the
/// same starts at every evaluation). Success: the state enters the LQR region of attraction
/// (two-sided test) — the moment SAC+LQR hands over to LQR.
pub(crate) struct TrainEnvEvaluator {
    env: TrainEnv,
    reward: RewardConfig,
    roa: RewardConfig,
    episodes: usize,
    steps: usize,
    seed: u64,
    cache: MlpCache,
    /// The policy's observation (with history).
    obs: Vec<f32>,
}

impl TrainEnvEvaluator {
    pub(crate) fn new(cfg: &TrainConfig, actor: &Mlp) -> Self {
        let steps = (cfg.eval.t_final / cfg.env.dt).round() as usize;
        let mut env_cfg = cfg.env.clone();
        env_cfg.episode_steps = usize::MAX;
        env_cfg.reset_uniform_fraction = 0.0; // evaluations start near rest, hanging down
        TrainEnvEvaluator {
            env: TrainEnv::new(env_cfg),
            reward: cfg.reward.clone(),
            roa: RewardConfig { roa_error: RoaError::TwoSided, ..cfg.reward.clone() },
            episodes: cfg.eval.episodes,
            steps,
            seed: crate::seed::stream(cfg.seed, "eval_starts"),
            cache: MlpCache::new(actor, 1),
            obs: vec![0.0; cfg.env.obs_dim()],
        }
    }
}

impl Evaluator for TrainEnvEvaluator {
    fn description(&self) -> String {
        format!(
            "deterministic actor in the training environment for {} steps (success there: enters the LQR RoA)",
            self.steps
        )
    }

    fn evaluate(&mut self, actor: &Mlp) -> Result<EvalResult, EvalError> {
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
                self.env.observation(&mut self.obs);
                let a = actor.forward(&self.obs, 1, &mut self.cache)[0].tanh() as f64;
                self.env.step(a);
                let terms = self.reward.evaluate(&self.env.obs, a);
                total += terms.reward;
                let s = super::env::unnormalise(&self.env.obs, self.env.cfg.v_max);
                entered |= self.roa.in_roa(&s);
            }
            ok += entered as usize;
        }
        let n = self.episodes.max(1) as f64;
        Ok(EvalResult { mean_return: total / n, success_rate: ok as f64 / n, episodes: self.episodes, estimate: None })
    }
}

/// SAC+LQR with the current actor, built by the controller loader from the configured
/// controller file (`[eval] controller`, `type = "sac_lqr"`) with its `policy` replaced by the
/// actor written to `<out>/eval_policy.safetensors`, simulated on the leaderboard's v1 settings
/// (RK4, 500 Hz, 10 s unless `[eval] t_final` says otherwise) on the training model. Episode 0
/// starts hanging down at rest (the leaderboard's start); the others from the training reset
/// distribution (fixed seed); then `[eval] robust_episodes` from rest, each with model errors and
/// imperfections drawn once (fixed seed) from the whole `[randomise]` ranges, the controller designed
/// on the nominal model as in the benchmark. Success: the v1 success test (a state in the goal box)
/// and the final state still in the goal box, over all episodes. The mean return is
/// `TrainEnvEvaluator`'s.
pub struct SimEvaluator {
    returns: TrainEnvEvaluator,
    controller: toml::Table,
    controller_file: PathBuf,
    policy_path: PathBuf,
    ctx: DesignContext,
    system: System,
    sim: SimConfig,
    starts: Vec<State>,
    /// Randomised episodes from rest (`[eval] robust_episodes`): the system, settings and noise seed of
    /// each, drawn once from the whole `[randomise]` ranges at the simulator's 2 ms step.
    robust: Vec<(System, SimConfig, u64)>,
    /// The training's `[env] history` and its spacing `dt` (s), given to the controller.
    history: (usize, f64),
}

impl SimEvaluator {
    /// The evaluator of `cfg`, writing its controller and policy files into `out_dir`: reads the
    /// `[eval] controller` file and the model, and draws the starts and randomised episodes once.
    pub fn new(cfg: &TrainConfig, actor: &Mlp, out_dir: &std::path::Path) -> Result<Self, EvalError> {
        let path = cfg.eval.controller.clone();
        let mut controller = crate::toml_reader::read_table(&path)?;
        // the copy lives in the output directory: make the file's own relative paths absolute
        let dir = std::fs::canonicalize(path.parent().unwrap_or(std::path::Path::new(".")))?;
        absolutise(&mut controller, &["rho_file", "model"], &dir);
        if let Some(toml::Value::Table(lqr)) = controller.get_mut("lqr") {
            absolutise(lqr, &["model"], &dir);
        }
        let params = ModelParams::load(&cfg.model_path)?;
        let mut sim = SimConfig::leaderboard();
        sim.t_final = cfg.eval.t_final;
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::stream(cfg.seed, "eval_starts"));
        let starts = (0..cfg.eval.episodes)
            .map(|k| {
                if k == 0 {
                    State::zeros()
                } else {
                    let o = near_rest_start(cfg.env.reset_noise, cfg.env.reset_velocity_offset, &mut rng);
                    unnormalise(&o, cfg.env.v_max)
                }
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::stream(cfg.seed, "eval_randomise"));
        let robust = match &cfg.randomise {
            Some(rnd) => (0..cfg.eval.robust_episodes)
                .map(|_| {
                    let d = rnd.draw(&params, cfg.robot, sim.dt, 1.0, &mut rng);
                    let run = SimConfig { imperfections: d.imperfections, ..sim.clone() };
                    (System::for_robot(d.params, cfg.robot), run, d.noise_seed)
                })
                .collect(),
            None => Vec::new(),
        };
        Ok(SimEvaluator {
            returns: TrainEnvEvaluator::new(cfg, actor),
            controller,
            controller_file: out_dir.join("eval_controller.toml"),
            policy_path: out_dir.join("eval_policy.safetensors"),
            ctx: DesignContext::new(params, cfg.robot),
            system: System::for_robot(params, cfg.robot),
            sim,
            starts,
            robust,
            history: (cfg.env.history, cfg.env.dt),
        })
    }
}

/// Replace the relative paths under `keys` by paths inside `dir`.
fn absolutise(table: &mut toml::Table, keys: &[&str], dir: &std::path::Path) {
    for key in keys {
        if let Some(toml::Value::String(p)) = table.get_mut(*key) {
            if std::path::Path::new(p.as_str()).is_relative() {
                *p = dir.join(p.as_str()).display().to_string();
            }
        }
    }
}

/// Records whether any state, and the final state, are in the v1 goal box.
struct UpAtEnd {
    test: SuccessTest,
    any: bool,
    last: bool,
}

impl Observer for UpAtEnd {
    fn step(&mut self, _: f64, _: &State, x: &State, _: &Torque, _: &Torque) {
        self.any = self.any || in_goal(x, &self.test.goal, &self.test.eps);
    }
    fn finish(&mut self, _: f64, x: &State) {
        self.last = in_goal(x, &self.test.goal, &self.test.eps);
        self.any |= self.last;
    }
}

impl Evaluator for SimEvaluator {
    fn description(&self) -> String {
        let robust = match self.robust.len() {
            0 => String::new(),
            n => format!(
                " and {n} randomised episodes from rest (model errors and imperfections drawn from the whole \
                 [randomise] ranges)"
            ),
        };
        format!(
            "SAC+LQR (deterministic actor) in the simulator, RK4 dt {} s, {} s, {} starts (first at rest){robust}; \
             success = v1 success test and the final state in the v1 goal box; return: {}",
            self.sim.dt,
            self.sim.t_final,
            self.starts.len(),
            self.returns.description()
        )
    }

    fn evaluate(&mut self, actor: &Mlp) -> Result<EvalResult, EvalError> {
        let mut res = self.returns.evaluate(actor)?;
        let loaded = load_controller(&self.write_controller(actor)?, &self.ctx)?;
        let mut ok = 0usize;
        let nominal = self.starts.iter().enumerate().map(|(k, x0)| {
            let cfg = SimConfig { x0: *x0, ..self.sim.clone() };
            (&self.system, cfg, k as u64)
        });
        let robust = self.robust.iter().map(|(system, cfg, seed)| (system, cfg.clone(), *seed));
        for (k, (system, cfg, noise_seed)) in nominal.chain(robust).enumerate() {
            let mut controller = loaded.spec.build(k as u64);
            let mut obs = UpAtEnd { test: SuccessTest::v1(), any: false, last: false };
            let out = simulate(system, &cfg, controller.as_mut(), noise_seed, &mut obs);
            ok += (out.divergence.is_none() && obs.any && obs.last) as usize;
        }
        res.episodes = self.starts.len() + self.robust.len();
        res.success_rate = ok as f64 / res.episodes.max(1) as f64;
        Ok(res)
    }
}

impl SimEvaluator {
    /// Write `actor` to `<out>/eval_policy.safetensors` and the `[eval] controller` file with its `policy`
    /// replaced by it (and the training's history) to `<out>/eval_controller.toml`; returns the latter's path.
    pub fn write_controller(&self, actor: &Mlp) -> Result<PathBuf, EvalError> {
        write_sb3_actor(&self.policy_path, actor, Default::default())?;
        let mut table = self.controller.clone();
        table.insert(
            "policy".into(),
            toml::Value::String(std::fs::canonicalize(&self.policy_path)?.display().to_string()),
        );
        if self.history.0 > 0 {
            // the training's history, so the controller gives the actor what it was trained on
            table.insert("history".into(), toml::Value::Integer(self.history.0 as i64));
            table.insert("history_dt".into(), toml::Value::Float(self.history.1));
        }
        crate::io::write_atomic(&self.controller_file, toml::to_string(&table)?.as_bytes())?;
        Ok(self.controller_file.clone())
    }
}
