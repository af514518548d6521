//! The benchmark's own estimate of an actor's scores during training (`[eval.benchmark]`,
//! `docs/training.md`, "Selection by the benchmark"): SAC+LQR with the actor run through the configured
//! robustness scenario — its criteria one imperfection at a time, its grids, simulator, success test and
//! weights — by the benchmark's runner ([`crate::bench::run_one`]) and scored by its scorer
//! ([`crate::score::score_runs`]). Only the seeds differ: the noise criteria run under seeds derived from
//! the training's seed (stream `eval_benchmark`, shifted to 63 bits), not under the scenario's own, and
//! the estimate is the mean of the scores over those seeds — what `dpbench run` of the scenario with that
//! `seed` and `--seeds n` measures. The runs no seed changes (the grid criteria and the nominal
//! run of the deterministic actor) run once, as in `dpbench run --seeds`.

use std::path::{Path, PathBuf};

use polars::prelude::DataFrame;

use super::config::{BenchmarkEvalConfig, Select, TrainConfig};
use super::evaluate::{EvalError, EvalResult, Evaluator, SimEvaluator};
use super::mlp::Mlp;
use super::state::Estimate;
use crate::bench::seeds::{rows_per_seed, seed_list, seed_plan};
use crate::bench::{expand, run_one, Scenario};
use crate::model::Robot;
use crate::schema::{score, COMBINED, REALAI, ROBUSTNESS};
use crate::score::{runs_dataframe, score_runs, RunRow, CRITERIA};
use crate::toml_reader::{read_table, KeyError};

/// [`SimEvaluator`]'s evaluation, then the benchmark estimate of the same actor.
pub struct BenchmarkEvaluator {
    inner: SimEvaluator,
    /// The configured scenario (for the description).
    source: PathBuf,
    /// `<out>/eval_scenario.toml`: the scenario with the training's robot and the evaluated controller only.
    scenario_file: PathBuf,
    /// The first noise seed; the others follow as in `dpbench run --seeds`.
    seed: u64,
    seeds: usize,
    select: Select,
}

impl BenchmarkEvaluator {
    /// The evaluator of `cfg` (which has an `[eval.benchmark]` table) writing into `out_dir`; the scenario
    /// is written and loaded once here (with `actor`), so that a scenario the benchmark refuses is an
    /// error before training starts.
    pub fn new(cfg: &TrainConfig, b: &BenchmarkEvalConfig, actor: &Mlp, out_dir: &Path) -> Result<Self, EvalError> {
        let inner = SimEvaluator::new(cfg, actor, out_dir)?;
        let controller = std::fs::canonicalize(inner.write_controller(actor)?)?;
        let scenario_file = out_dir.join("eval_scenario.toml");
        let text = toml::to_string(&scenario_for(&b.scenario, cfg.robot, &controller)?)?;
        crate::io::write_atomic(&scenario_file, text.as_bytes())?;
        let me = BenchmarkEvaluator {
            inner,
            source: b.scenario.clone(),
            scenario_file,
            // 63 bits, so that a scenario file can hold it (TOML integers are i64)
            seed: crate::seed::stream(cfg.seed, "eval_benchmark") >> 1,
            seeds: b.seeds,
            select: b.select,
        };
        me.scenario()?;
        Ok(me)
    }

    /// The scenario as written, its seed replaced by the evaluation's first noise seed.
    fn scenario(&self) -> Result<Scenario, EvalError> {
        let mut s = Scenario::load(&self.scenario_file)?;
        s.seed = self.seed;
        Ok(s)
    }

    /// The estimate for the controller last written (by [`SimEvaluator::write_controller`]).
    pub fn estimate(&self) -> Result<Estimate, EvalError> {
        let s = self.scenario()?;
        let plan = expand(&s);
        let seeds = seed_list(s.seed, self.seeds);
        let (all, dependent, others) = seed_plan(&s, &plan, &seeds);
        let rows: Vec<RunRow> = all.iter().map(|spec| run_one(&s, spec, false).0).collect();
        // per score key (robustness, RealAI, combined, the criteria), each seed's value
        let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(seeds.len()); 3 + CRITERIA.len()];
        for rows in rows_per_seed(&s, plan.len(), &dependent, &others, &seeds, &rows) {
            let scores = score_runs(&runs_dataframe(&rows)?, &s.weights)?;
            let keys = [ROBUSTNESS.key, REALAI.key, COMBINED.key].into_iter().chain(CRITERIA);
            for (v, key) in values.iter_mut().zip(keys) {
                v.push(score_of(&scores, key)?.unwrap_or(f64::NAN));
            }
        }
        let mean = values.iter().map(|v| mean_from_first(v)).collect::<Vec<f64>>();
        let [robustness, realai, combined] = [mean[0], mean[1], mean[2]];
        if !(robustness.is_finite() && realai.is_finite()) {
            let problem = "expected a scenario with a nominal run and weighted robustness criteria";
            return Err(KeyError::new(self.source.display().to_string(), "criteria", problem).into());
        }
        Ok(Estimate {
            robustness,
            realai,
            combined,
            selection: match self.select {
                Select::Combined => combined,
                Select::Robustness => robustness,
            },
            criteria: std::array::from_fn(|i| mean[3 + i]),
            runs: all.len(),
        })
    }
}

impl Evaluator for BenchmarkEvaluator {
    fn description(&self) -> String {
        format!(
            "{}; then the benchmark estimate: SAC+LQR (deterministic actor) through {} (its criteria one imperfection \
             at a time, grids, simulator, success test and weights; the benchmark's runner and scorer), the noise \
             criteria under {} seed(s) of the training's own (`dpbench run --seeds {}` with scenario seed {}), the \
             scores averaged over them; the policy kept by the highest {}",
            self.inner.description(),
            self.source.display(),
            self.seeds,
            self.seeds,
            self.seed,
            match self.select {
                Select::Combined => "combined score ½(RealAI + robustness), then success rate and return",
                Select::Robustness => "overall robustness, then success rate and return",
            }
        )
    }

    fn evaluate(&mut self, actor: &Mlp) -> Result<EvalResult, EvalError> {
        let mut res = self.inner.evaluate(actor)?;
        res.estimate = Some(self.estimate()?);
        Ok(res)
    }
}

/// The mean of `v` as `v₀ + Σ (vᵢ − v₀) / n`, so that equal values (a score no seed changes) give that
/// value to the last bit.
fn mean_from_first(v: &[f64]) -> f64 {
    let first = v[0];
    first + v.iter().map(|x| x - first).sum::<f64>() / v.len() as f64
}

/// The value of score `key` in a scores table of one robot and controller (`None`: not scored).
fn score_of(scores: &DataFrame, key: &str) -> Result<Option<f64>, EvalError> {
    let names = scores.column(score::SCORE)?.str()?;
    let values = scores.column(score::VALUE)?.f64()?;
    Ok(names.iter().zip(values.iter()).find(|(k, _)| *k == Some(key)).and_then(|(_, v)| v))
}

/// The scenario table of `path` with only `robot`'s entry, its model path made absolute and `controller`
/// as its only controller (an error naming the file and key for a v3 scenario, one without criteria or
/// without an entry for `robot`).
fn scenario_for(path: &Path, robot: Robot, controller: &Path) -> Result<toml::Table, KeyError> {
    let mut table = read_table(path)?;
    let v3 = table.get("version").and_then(toml::Value::as_str) == Some("v3");
    if v3 || !table.contains_key("criteria") {
        let problem = "expected a robustness scenario (v1 or v2, with [criteria])";
        return Err(KeyError::new(path.display().to_string(), "criteria", problem));
    }
    let dir = std::fs::canonicalize(path.parent().unwrap_or(Path::new(".")))
        .map_err(|e| KeyError::new(path.display().to_string(), "", e.to_string()))?;
    let missing =
        || KeyError::new(path.display().to_string(), "robots", format!("no [[robots]] entry for the {robot}"));
    let Some(toml::Value::Array(robots)) = table.get("robots") else { return Err(missing()) };
    let entry = robots
        .iter()
        .filter_map(toml::Value::as_table)
        .find(|t| t.get("robot").and_then(toml::Value::as_str) == Some(robot.name()))
        .ok_or_else(missing)?;
    let model = entry
        .get("model")
        .and_then(toml::Value::as_str)
        .ok_or_else(|| KeyError::new(path.display().to_string(), "robots.model", format!("missing for the {robot}")))?;
    let mut only = toml::Table::new();
    only.insert("robot".into(), robot.name().into());
    only.insert("model".into(), dir.join(model).display().to_string().into());
    only.insert("controllers".into(), toml::Value::Array(vec![controller.display().to_string().into()]));
    table.insert("robots".into(), toml::Value::Array(vec![toml::Value::Table(only)]));
    Ok(table)
}
