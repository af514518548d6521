//! `dpbench train-sac`: SAC training of a policy from a train.toml, with resume.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use dpbench::rl::benchmark_eval::BenchmarkEvaluator;
use dpbench::rl::evaluate::{Evaluator, SimEvaluator};
use dpbench::rl::mlp::Mlp;
use dpbench::rl::train::{checkpoint_key, estimate_toml, Progress};
use dpbench::rl::{checkpoint, train, OutPaths, TrainConfig, TrainState};

#[derive(clap::Args, Debug)]
pub(super) struct Args {
    /// Training configuration (`controllers/<robot>/sac_lqr/train.toml`).
    #[arg(long)]
    config: PathBuf,
    /// Seed (overrides the configuration's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory: policy.safetensors (best evaluation), last_policy.safetensors,
    /// checkpoint.safetensors, progress.csv, provenance.toml.
    #[arg(long)]
    out: PathBuf,
    /// Continue from `<out>/checkpoint.safetensors` (same configuration and seed).
    #[arg(long)]
    resume: bool,
    /// Stop (evaluated and checkpointed) once this many environment steps are reached, to be
    /// continued later with `--resume`.
    #[arg(long)]
    stop_at: Option<u64>,
    /// Start from this policy instead of the configuration's `[init] policy` (each seed's second stage
    /// from its own first stage); a resume needs the same file.
    #[arg(long, value_name = "POLICY")]
    init_policy: Option<PathBuf>,
    /// Do not train: evaluate this policy file (an SB3 actor of the configuration's sizes) once with the
    /// configured evaluation, print the result and write it to `<out>/evaluation.toml`.
    #[arg(long, value_name = "POLICY", conflicts_with_all = ["resume", "stop_at"])]
    evaluate: Option<PathBuf>,
    /// Refuse a configuration whose replay buffer, networks and batches need more memory than this (MiB).
    #[arg(long, default_value_t = 8192)]
    max_memory_mb: u64,
}

pub(super) fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut cfg = TrainConfig::load(&args.config)?;
    if let Some(p) = &args.init_policy {
        cfg.override_init_policy(p).map_err(|e| anyhow::anyhow!("--init-policy: {e}"))?;
    }
    let mb = cfg.memory_estimate_bytes() / (1024.0 * 1024.0);
    anyhow::ensure!(
        mb <= args.max_memory_mb as f64,
        "{}: buffer_size {}, [sac] hidden {:?}, batch_size {} and n_envs {} need about {mb:.0} MiB, more than the limit \
         of {} MiB (raise it with --max-memory-mb)",
        args.config.display(),
        cfg.buffer_size,
        cfg.sac.hidden,
        cfg.sac.batch_size,
        cfg.n_envs,
        args.max_memory_mb
    );
    let seed = args.seed.unwrap_or(cfg.seed);
    let out = OutPaths { dir: args.out.clone() };
    super::stale::clear_dirs(&[&out.dir]);
    std::fs::create_dir_all(&out.dir).with_context(|| format!("could not create {}", out.dir.display()))?;
    if let Some(policy) = &args.evaluate {
        let actor = cfg.read_actor(policy).map_err(|e| anyhow::anyhow!("--evaluate: {e}"))?;
        return evaluate_once(&cfg, &actor, &out, policy);
    }
    let mut state = TrainState::new(&cfg, seed);
    if args.resume {
        checkpoint::load(&out.checkpoint(), &mut state, &checkpoint_key(&cfg, seed))?;
        eprintln!("resumed from {} at {} steps", out.checkpoint().display(), state.steps);
    } else if out.checkpoint().exists() {
        anyhow::bail!("{} exists: pass --resume to continue it, or choose another --out", out.checkpoint().display());
    }
    let mut evaluator = evaluator(&cfg, &state.sac.actor, &out)?;
    let bar = ProgressBar::new(cfg.total_steps);
    bar.set_style(ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} steps  {msg}").unwrap());
    bar.set_position(state.steps);
    let mut report = |p: &Progress<'_>| {
        let r = p.state.history.last().unwrap();
        let estimate = r.estimate.map(|e| {
            format!(", estimate: robustness {:.3}, RealAI {:.3} ({:.1} s CPU)", e.robustness, e.realai, r.cpu_s)
        });
        let line = format!(
            "{:.0} steps/s, {:.0} updates/s, train return {}, eval return {:.4e}, eval success {:.0}%, alpha {:.3e}{}",
            p.steps_per_s,
            p.updates_per_s,
            p.train_return.map(|r| format!("{r:.4e}")).unwrap_or_else(|| "-".into()),
            r.mean_return,
            100.0 * r.success_rate,
            p.last.alpha,
            estimate.unwrap_or_default(),
        );
        bar.set_message(line.clone());
        bar.suspend(|| {
            eprintln!("[{:>9} steps, {:>7} updates, {:>7.1} s] {line}", p.state.steps, p.state.sac.updates, r.wall_s)
        });
    };
    let mut tick = |steps: u64| bar.set_position(steps);
    train(&cfg, seed, args.stop_at, &mut state, evaluator.as_mut(), &out, &mut report, &mut tick)?;
    bar.finish();
    eprintln!("wrote {} and {}", out.policy().display(), out.provenance().display());
    Ok(ExitCode::SUCCESS)
}

/// The configured evaluation: with `[eval.benchmark]` the benchmark estimate, else the simulator's.
fn evaluator(cfg: &TrainConfig, actor: &Mlp, out: &OutPaths) -> anyhow::Result<Box<dyn Evaluator>> {
    Ok(match &cfg.eval.benchmark {
        Some(b) => Box::new(BenchmarkEvaluator::new(cfg, b, actor, &out.dir)?),
        None => Box::new(SimEvaluator::new(cfg, actor, &out.dir)?),
    })
}

/// `--evaluate`: one evaluation of `actor` (read from `policy`), printed and written to `evaluation.toml`
/// with the CPU time it took.
fn evaluate_once(cfg: &TrainConfig, actor: &Mlp, out: &OutPaths, policy: &std::path::Path) -> anyhow::Result<ExitCode> {
    let mut evaluator = evaluator(cfg, actor, out)?;
    let before = dpbench::rl::train::user_cpu_s();
    let r = evaluator.evaluate(actor)?;
    let cpu = dpbench::rl::train::user_cpu_s() - before;
    let mut text = format!(
        "# `dpbench train-sac --config {} --evaluate {}`\npolicy = {}\nevaluation = {}\ncpu_time_s = {cpu:.3}\n\
         mean_return = {}\nsuccess_rate = {}\nepisodes = {}\n",
        cfg.path.display(),
        policy.display(),
        toml::Value::String(policy.display().to_string()),
        toml::Value::String(evaluator.description()),
        r.mean_return,
        r.success_rate,
        r.episodes
    );
    if let Some(e) = &r.estimate {
        text.push_str(&format!("\n[estimate]\n{}", estimate_toml(e)));
    }
    let path = out.dir.join("evaluation.toml");
    dpbench::io::write_atomic(&path, text.as_bytes()).with_context(|| format!("could not write {}", path.display()))?;
    print!("{text}");
    Ok(ExitCode::SUCCESS)
}
