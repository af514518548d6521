//! The cost of a plan before it is simulated — runs, steps and the memory of the traces it keeps —
//! and the limits `dpbench run` refuses a plan beyond (`docs/robustness-of-inputs.md`).

use super::{variation, Criterion, RunSpec, Scenario};
use crate::schema::ScoreVersion;

/// Bytes one kept step of a trace costs: its columns in memory (t, measured and true state, commanded
/// and applied torque, reset flag: 105 bytes), once more for the trace table written from it.
pub const TRACE_BYTES_PER_STEP: u64 = 2 * (8 + 32 + 32 + 16 + 16 + 1);

/// The most steps one run may take, whatever the limits (a run of more would need a trace and
/// trackers larger than any machine's memory): checked when a scenario is loaded.
pub const MAX_STEPS_PER_RUN: f64 = 1e9;

/// Limits on a plan; each has a `dpbench run` flag that raises it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// `--max-runs`: runs in the scenario's whole plan (before `--only` and `--shard`).
    pub max_runs: u64,
    /// `--max-steps`: simulated steps of the runs to do, summed.
    pub max_steps: u64,
    /// `--max-trace-mb`: memory of the kept traces (MiB).
    pub max_trace_mb: u64,
}

impl Default for Limits {
    /// Above 100× every shipped scenario: robustness.toml has 8076 runs and 4.0·10⁷ steps,
    /// simulation_v3.toml keeps 12 traces of 30 000 steps (72 MiB).
    fn default() -> Self {
        Limits { max_runs: 2_000_000, max_steps: 10_000_000_000, max_trace_mb: 8192 }
    }
}

/// A plan beyond a limit; the message gives the numbers and the flag that raises the limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanLimitError {
    /// The scenario's whole plan (before `--only` and `--shard`) has more runs than [`Limits::max_runs`].
    #[error("{file}: the plan has {runs} runs, more than the limit of {max} (raise it with --max-runs)")]
    Runs {
        /// The scenario file.
        file: String,
        /// Runs of the whole plan, counted without expanding it.
        runs: u128,
        /// The limit exceeded.
        max: u64,
    },
    /// The runs to do would simulate more steps, summed, than [`Limits::max_steps`].
    #[error(
        "{file}: the plan simulates {runs} runs × {steps_per_run} steps = {total:.3e} steps, more than the limit of \
         {max:.3e} (raise it with --max-steps, or lower [simulation] t_final or raise dt)"
    )]
    Steps {
        /// The scenario file.
        file: String,
        /// Runs to do.
        runs: usize,
        /// Steps of one run, from [`crate::sim::SimConfig::steps_estimate`].
        steps_per_run: u64,
        /// `runs × steps_per_run`.
        total: f64,
        /// The limit exceeded (steps).
        max: f64,
    },
    /// The traces the runs to do keep (nominal runs; v3: schedule 0) would need more memory than
    /// [`Limits::max_trace_mb`], at [`TRACE_BYTES_PER_STEP`] per step.
    #[error(
        "{file}: the plan keeps {traces} traces of {steps_per_run} steps, {mb:.0} MiB, more than the limit of {max} MiB \
         (raise it with --max-trace-mb, or lower [simulation] t_final)"
    )]
    TraceMemory {
        /// The scenario file.
        file: String,
        /// Traces kept.
        traces: usize,
        /// Steps of one run, from [`crate::sim::SimConfig::steps_estimate`].
        steps_per_run: u64,
        /// Their estimated memory (MiB).
        mb: f64,
        /// The limit exceeded (MiB).
        max: u64,
    },
}

/// The number of runs [`super::expand`] gives, counted without building the plan.
pub fn plan_len(s: &Scenario) -> u128 {
    let mut total: u128 = 0;
    for entry in &s.robots {
        let mut cases: u128 = if s.version == ScoreVersion::V3 { s.repetitions as u128 } else { 1 };
        for c in &s.criteria {
            let len = |values: Result<Vec<f64>, String>| values.map(|v| v.len()).unwrap_or_default() as u128;
            cases += match c {
                Criterion::Model { parameters } => parameters
                    .iter()
                    .map(|(name, g)| len(g.values(variation::nominal(&entry.model, name))))
                    .sum::<u128>(),
                Criterion::MeasurementNoise { values, repetitions, .. } | Criterion::UNoise { values, repetitions } => {
                    len(values.values(None)) * *repetitions as u128
                }
                Criterion::UResponsiveness { values } | Criterion::Delay { values, .. } => len(values.values(None)),
                Criterion::Perturbation { repetitions, .. } => *repetitions as u128,
            };
        }
        total += cases * entry.controllers.len() as u128;
    }
    total
}

impl Limits {
    /// Refuse a scenario whose plan has more runs than `max_runs` (before it is expanded).
    pub fn check_plan_len(&self, s: &Scenario) -> Result<(), PlanLimitError> {
        let runs = plan_len(s);
        if runs > self.max_runs as u128 {
            return Err(PlanLimitError::Runs { file: s.path.display().to_string(), runs, max: self.max_runs });
        }
        Ok(())
    }

    /// Refuse `runs` runs of `s` if their steps are beyond `max_steps`.
    pub fn check_steps(&self, s: &Scenario, runs: usize) -> Result<(), PlanLimitError> {
        let steps = s.sim.steps_estimate();
        let total = steps * runs as f64;
        if total > self.max_steps as f64 {
            return Err(PlanLimitError::Steps {
                file: s.path.display().to_string(),
                runs,
                steps_per_run: steps as u64,
                total,
                max: self.max_steps as f64,
            });
        }
        Ok(())
    }

    /// Refuse the runs `indices` of `plan` if their steps or kept traces are beyond the limits.
    pub fn check_runs(&self, s: &Scenario, plan: &[RunSpec], indices: &[usize]) -> Result<(), PlanLimitError> {
        self.check_steps(s, indices.len())?;
        let file = s.path.display().to_string();
        let steps = s.sim.steps_estimate();
        let traces = indices.iter().filter(|&&i| plan[i].keeps_trace()).count();
        let mb = traces as f64 * steps * TRACE_BYTES_PER_STEP as f64 / (1024.0 * 1024.0);
        if mb > self.max_trace_mb as f64 {
            return Err(PlanLimitError::TraceMemory {
                file,
                traces,
                steps_per_run: steps as u64,
                mb,
                max: self.max_trace_mb,
            });
        }
        Ok(())
    }
}
