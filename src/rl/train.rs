//! The training loop: vector steps of the environments, SAC updates, periodic deterministic
//! evaluations, checkpoints, the best and the last policy, and the provenance file.
//!
//! Per vector step (SB3's `train_freq = 1 step`): all `n_envs` environments step once (random
//! actions until `learning_starts` steps); then, once more than `learning_starts` steps have
//! been collected, `gradient_steps` SAC updates on uniform minibatches. Every random draw comes
//! from one of four ChaCha8 streams derived from the seed, and everything runs on one thread,
//! so a seed reproduces a run bit for bit (also across a checkpoint/resume). With `[randomise]`
//! the environments run in rounds of whole episodes (`vec_env`); a round's draws come from a fifth
//! stream, and evaluations and checkpoints fall between rounds.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::checkpoint::{self, CheckpointError};
use super::config::TrainConfig;
use super::evaluate::{EvalError, EvalResult, Evaluator};
use super::export::{write_sb3_actor, ExportError};
use super::replay::Batch;
use super::sac::{UpdateStats, ACT_DIM};
use super::state::{Estimate, EvalRecord, TrainState};
use super::vec_env::{Collect, VecEnv};
use crate::io::{write_atomic, AtomicWriteError};

/// Why a training stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// An evaluation failed.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// Writing `policy.safetensors` or `last_policy.safetensors` failed.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// Writing the checkpoint failed.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// Writing `progress.csv` or `provenance.toml` failed.
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
}

/// Where a run writes.
pub struct OutPaths {
    /// The output directory (`train-sac --out`).
    pub dir: PathBuf,
}

impl OutPaths {
    /// `checkpoint.safetensors`: the whole training state, written at every evaluation.
    pub fn checkpoint(&self) -> PathBuf {
        self.dir.join("checkpoint.safetensors")
    }
    /// `policy.safetensors`: the actor of the best evaluation so far, as an SB3 policy.
    pub fn policy(&self) -> PathBuf {
        self.dir.join("policy.safetensors")
    }
    /// `last_policy.safetensors`: the actor of the latest evaluation.
    pub fn last_policy(&self) -> PathBuf {
        self.dir.join("last_policy.safetensors")
    }
    /// `provenance.toml`: command, counters, times, evaluations and configuration of the run.
    pub fn provenance(&self) -> PathBuf {
        self.dir.join("provenance.toml")
    }
    /// `progress.csv`: one row per evaluation.
    pub fn progress(&self) -> PathBuf {
        self.dir.join("progress.csv")
    }
}

/// What the loop reports after each evaluation.
pub struct Progress<'a> {
    /// The training state after the evaluation (its `history` ends with it).
    pub state: &'a TrainState,
    /// The configuration's `total_steps`.
    pub total_steps: u64,
    /// Environment steps per second of training since the previous evaluation (evaluations excluded).
    pub steps_per_s: f64,
    /// SAC updates per second over the same window.
    pub updates_per_s: f64,
    /// Mean return of the training episodes finished since the previous evaluation (the earlier value
    /// when none finished; `None` until one has).
    pub train_return: Option<f64>,
    /// Losses and α of the latest update (zeros before the first).
    pub last: &'a UpdateStats,
}

/// Run (or continue) a training until `cfg.total_steps` (or `stop_at`, for a run continued
/// later), evaluating and checkpointing every `eval_interval` vector steps and at the end.
/// `report` is called after each evaluation and `tick` after every vector step.
#[allow(clippy::too_many_arguments)]
pub fn train(
    cfg: &TrainConfig,
    seed_value: u64,
    stop_at: Option<u64>,
    state: &mut TrainState,
    evaluator: &mut dyn Evaluator,
    out: &OutPaths,
    report: &mut dyn FnMut(&Progress<'_>),
    tick: &mut dyn FnMut(u64),
) -> Result<(), TrainError> {
    let mut batch = Batch::new(cfg.sac.batch_size, cfg.env.obs_dim(), ACT_DIM);
    let mut last = UpdateStats::default();
    let mut window_start = (Instant::now(), state.steps, state.sac.updates);
    let mut session_start = Instant::now();
    let mut cpu_mark = user_cpu_s();
    let mut train_return = None;
    let end = stop_at.unwrap_or(u64::MAX).min(cfg.total_steps);
    // one vector step's learning: the SAC updates once enough transitions are stored, then `tick`
    let mut learn = |state: &mut TrainState, last: &mut UpdateStats| {
        state.steps += cfg.n_envs as u64;
        state.vector_steps += 1;
        if state.steps > cfg.learning_starts {
            state.sac.actor_frozen = cfg.init.as_ref().is_some_and(|i| state.steps <= i.critic_warmup);
            for _ in 0..cfg.gradient_steps {
                state.buffer.sample(&mut state.rngs.sample, &mut batch);
                *last = state.sac.update(&batch, &mut state.rngs.update);
            }
        }
        tick(state.steps);
    };
    while state.steps < end {
        // the second stage of a two-stage training: from here on, no exploring starts (applied before
        // any reset past the switch, also right after a resume, so the run stays bit-identical)
        if cfg.env.reset_uniform_until.is_some_and(|n| state.steps >= n) {
            state.envs.envs.iter_mut().for_each(|e| e.exploring = false);
        }
        match &cfg.randomise {
            None => {
                let (envs, c) = split(state, cfg, state.steps < cfg.learning_starts);
                envs.step(c);
                learn(state, &mut last);
            }
            // a round: every environment's episode, start to time limit (also past `end`, so that a
            // checkpoint always falls between rounds)
            Some(rnd) => {
                let setups = state.envs.draw_round(rnd, &cfg.env, state.steps, &mut state.rngs.randomise);
                let mut episodes = state.envs.start_round(&setups);
                for _ in 0..cfg.env.episode_steps {
                    let (envs, c) = split(state, cfg, state.steps < cfg.learning_starts);
                    envs.step_round(&mut episodes, c);
                    learn(state, &mut last);
                }
            }
        }
        let done = state.steps >= end;
        if state.vector_steps.is_multiple_of(cfg.eval_interval) || done {
            if let Some(r) = state.envs.take_finished() {
                train_return = Some(r);
            }
            let now = Instant::now();
            state.wall_s += now.duration_since(session_start).as_secs_f64();
            let before = user_cpu_s();
            let eval = evaluator.evaluate(&state.sac.actor)?;
            let cpu = user_cpu_s();
            // the evaluations count towards the CPU time (the budget), and are recorded on their own
            state.cpu_s += cpu - cpu_mark;
            cpu_mark = cpu;
            let rec = EvalRecord {
                steps: state.steps,
                updates: state.sac.updates,
                wall_s: state.wall_s,
                mean_return: eval.mean_return,
                success_rate: eval.success_rate,
                cpu_s: cpu - before,
                estimate: eval.estimate,
            };
            state.history.push(rec);
            let better = state.best.map(|i| rec.better_than(&state.history[i])).unwrap_or(true);
            if better {
                state.best = Some(state.history.len() - 1);
                write_sb3_actor(&out.policy(), &state.sac.actor, policy_metadata(cfg, seed_value, &rec))?;
            }
            write_sb3_actor(&out.last_policy(), &state.sac.actor, policy_metadata(cfg, seed_value, &rec))?;
            checkpoint::save(&out.checkpoint(), state, &checkpoint_key(cfg, seed_value))?;
            write_progress(&out.progress(), &state.history)?;
            write_provenance(&out.provenance(), cfg, seed_value, stop_at, state, evaluator, &eval)?;
            let dt = now.duration_since(window_start.0).as_secs_f64().max(1e-9);
            report(&Progress {
                state,
                total_steps: cfg.total_steps,
                steps_per_s: (state.steps - window_start.1) as f64 / dt,
                updates_per_s: (state.sac.updates - window_start.2) as f64 / dt,
                train_return,
                last: &last,
            });
            // evaluation and writing are not training time
            session_start = Instant::now();
            window_start = (session_start, state.steps, state.sac.updates);
        }
    }
    Ok(())
}

/// The environments and what they collect with, borrowed apart from one training state.
fn split<'a>(s: &'a mut TrainState, cfg: &'a TrainConfig, random: bool) -> (&'a mut VecEnv, Collect<'a>) {
    let c = Collect {
        actor: &s.sac.actor,
        random,
        reward: &cfg.reward,
        buffer: &mut s.buffer,
        time_limit_terminal: cfg.time_limit_terminal,
        explore_rng: &mut s.rngs.explore,
        reset_rng: &mut s.rngs.reset,
    };
    (&mut s.envs, c)
}

/// User CPU time of this process (s, all its threads), 0 where `getrusage` fails.
pub fn user_cpu_s() -> f64 {
    // SAFETY: getrusage only writes the struct it is given
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return 0.0;
    }
    u.ru_utime.tv_sec as f64 + u.ru_utime.tv_usec as f64 * 1e-6
}

/// What a checkpoint must match to be resumed: the configuration text and the seed (and the hash of an
/// `--init-policy` file).
pub fn checkpoint_key(cfg: &TrainConfig, seed_value: u64) -> String {
    let init = cfg.init.as_ref().and_then(|i| i.cli_hash).map(|h| format!("init_policy = {h:016x}\n"));
    format!("seed = {seed_value}\n{}{}", init.unwrap_or_default(), cfg.text)
}

/// The policy file's metadata: one entry (`dpbench`, a TOML text), so the file's bytes are
/// deterministic (safetensors writes a map's entries in hash order).
fn policy_metadata(cfg: &TrainConfig, seed_value: u64, rec: &EvalRecord) -> HashMap<String, String> {
    let text = format!(
        "format = \"sb3-sac-actor\"\nproducer = \"dpbench {} train-sac\"\nrobot = \"{}\"\nseed = {seed_value}\nsteps = {}\nupdates = {}\n\
         observation = \"[((q1 mod 2pi) - pi)/pi, ((q2 mod 2pi) - pi)/pi, clip(dq1, +-{v})/{v}, clip(dq2, +-{v})/{v}]\"\naction_scale_nm = {}\n",
        env!("CARGO_PKG_VERSION"),
        cfg.robot,
        rec.steps,
        rec.updates,
        cfg.env.torque_max,
        v = cfg.env.v_max,
    );
    // with history: how many past observations and actions follow, and their spacing (the run-time
    // controller's `history` and `history_dt` keys must agree); absent for none, as before
    let k = cfg.env.history;
    let text = if k > 0 {
        format!(
            "{text}history = {k}\nhistory_dt = {}\nobservation_history = \"then the {k} previous observations and the {k} previous actions, newest first, history_dt apart\"\n",
            cfg.env.dt
        )
    } else {
        text
    };
    HashMap::from([("dpbench".to_string(), text)])
}

/// `progress.csv`: per evaluation the counters, wall time, return, success rate and CPU time, and with
/// `[eval.benchmark]` the estimate (overall robustness, RealAI, combined, selection score, the criteria; empty
/// where not estimated).
fn write_progress(path: &Path, history: &[EvalRecord]) -> Result<(), AtomicWriteError> {
    let estimated = history.iter().any(|r| r.estimate.is_some());
    let mut s = String::from("steps,updates,wall_s,eval_mean_return,eval_success_rate,eval_cpu_s");
    if estimated {
        s.push_str(",est_robustness,est_realai,est_combined,est_selection");
        for c in crate::score::CRITERIA {
            s.push_str(&format!(",est_{c}"));
        }
    }
    s.push('\n');
    for r in history {
        s.push_str(&format!(
            "{},{},{:.3},{:.6e},{},{:.3}",
            r.steps, r.updates, r.wall_s, r.mean_return, r.success_rate, r.cpu_s
        ));
        if estimated {
            let values = match &r.estimate {
                Some(e) => [e.robustness, e.realai, e.combined, e.selection].into_iter().chain(e.criteria).collect(),
                None => vec![f64::NAN; 4 + crate::score::CRITERIA.len()],
            };
            // a criterion the scenario does not run (or an evaluation without an estimate): empty
            for v in values {
                s.push_str(&if v.is_nan() { ",".to_string() } else { format!(",{v}") });
            }
        }
        s.push('\n');
    }
    write_atomic(path, s.as_bytes())
}

/// An estimate as TOML lines (`key = value`), for the provenance and `train-sac --evaluate`.
pub fn estimate_toml(e: &Estimate) -> String {
    let f = |v: f64| toml::Value::Float(v).to_string();
    let mut s = format!(
        "robustness = {}\nrealai = {}\ncombined = {}\nselection = {}\nruns = {}\n",
        f(e.robustness),
        f(e.realai),
        f(e.combined),
        f(e.selection),
        e.runs
    );
    for (c, v) in crate::score::CRITERIA.iter().zip(&e.criteria) {
        if !v.is_nan() {
            s.push_str(&format!("{c} = {}\n", f(*v)));
        }
    }
    s
}

fn toml_str(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

fn write_provenance(
    path: &Path,
    cfg: &TrainConfig,
    seed_value: u64,
    stop_at: Option<u64>,
    state: &TrainState,
    evaluator: &dyn Evaluator,
    last: &EvalResult,
) -> Result<(), AtomicWriteError> {
    let mut stop = stop_at.map(|s| format!(" --stop-at {s}")).unwrap_or_default();
    if let Some(init) = cfg.init.as_ref().filter(|i| i.cli_hash.is_some()) {
        stop.push_str(&format!(" --init-policy {}", init.policy.display()));
    }
    let best = state.best.map(|i| state.history[i]);
    let mut s = String::new();
    s.push_str("# Provenance of a policy trained by `dpbench train-sac` (written by the trainer).\n");
    s.push_str(&format!("producer = {}\n", toml_str(&format!("dpbench {}", env!("CARGO_PKG_VERSION")))));
    s.push_str(&format!(
        "command = {}\n",
        toml_str(&format!("dpbench train-sac --config {} --seed {seed_value}{stop} --out <DIR>", cfg.path.display()))
    ));
    s.push_str(&format!("robot = {}\nseed = {seed_value}\nthreads = 1\n", toml_str(cfg.robot.name())));
    s.push_str(&format!(
        "steps = {}\nupdates = {}\nepisodes = {}\nwall_time_s = {:.3}\ncpu_time_s = {:.3}\n",
        state.steps, state.sac.updates, state.envs.episodes, state.wall_s, state.cpu_s
    ));
    s.push_str(&format!("alpha = {}\n", state.sac.alpha()));
    if let Some(init) = &cfg.init {
        s.push_str(&format!("init_policy = {}\n", toml_str(&init.policy.display().to_string())));
    }
    s.push_str(&format!("evaluation = {}\n", toml_str(&evaluator.description())));
    // CPU time of the evaluations (part of cpu_time_s); unknown for those from before it was recorded
    let timed: Vec<f64> = state.history.iter().map(|r| r.cpu_s).filter(|c| !c.is_nan()).collect();
    s.push_str(&format!(
        "evaluations = {}\nevaluation_cpu_time_s = {:.3}\n",
        state.history.len(),
        timed.iter().sum::<f64>()
    ));
    s.push_str(&format!(
        "\n[last_evaluation]\nsteps = {}\nmean_return = {}\nsuccess_rate = {}\nepisodes = {}\n",
        state.steps, last.mean_return, last.success_rate, last.episodes
    ));
    if let Some(e) = &last.estimate {
        s.push_str(&format!("\n[last_evaluation.estimate]\n{}", estimate_toml(e)));
    }
    if let Some(b) = best {
        s.push_str(&format!(
            "\n# policy.safetensors is the actor of this evaluation; last_policy.safetensors the last one.\n[best_evaluation]\nsteps = {}\nupdates = {}\nwall_time_s = {:.1}\nmean_return = {}\nsuccess_rate = {}\n",
            b.steps, b.updates, b.wall_s, b.mean_return, b.success_rate
        ));
        if let Some(e) = &b.estimate {
            s.push_str(&format!("\n[best_evaluation.estimate]\n{}", estimate_toml(e)));
        }
    }
    s.push_str(&format!(
        "\n[config]\npath = {}\ntext = {}\n",
        toml_str(&cfg.path.display().to_string()),
        toml_str(&cfg.text)
    ));
    write_atomic(path, s.as_bytes())
}
