//! Column names and types of the tables (`docs/formats.md`): `runs.parquet`, `scores.parquet`
//! and the trace files.

use super::PerformanceMetric;

/// Type of a column (mapped to the table library's types by the readers and writers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    Str,
    F64,
    U32,
    U64,
    Bool,
}

/// One column of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnDef {
    pub name: &'static str,
    pub ty: ColumnType,
    /// Whether readers require it (present, of this type, without nulls); the others may be
    /// absent (files written before the column existed) or null.
    pub required: bool,
}

const fn req(name: &'static str, ty: ColumnType) -> ColumnDef {
    ColumnDef { name, ty, required: true }
}

const fn opt(name: &'static str, ty: ColumnType) -> ColumnDef {
    ColumnDef { name, ty, required: false }
}

/// Column names of `runs.parquet` (the metric columns are [`PerformanceMetric::column`]).
pub mod run {
    pub const SCENARIO: &str = "scenario";
    pub const VERSION: &str = "version";
    pub const ROBOT: &str = "robot";
    pub const CONTROLLER: &str = "controller";
    pub const CRITERION: &str = "criterion";
    pub const PARAMETER: &str = "parameter";
    pub const VALUE: &str = "value";
    pub const VALUE_INDEX: &str = "value_index";
    pub const REPETITION: &str = "repetition";
    pub const SEED: &str = "seed";
    pub const SUCCESS: &str = "success";
    pub const SWINGUP_SUCCESS: &str = "swingup_success";
    pub const COST: &str = "cost";
    pub const FAILURE_REASON: &str = "failure_reason";
    /// Runs with resets (v3): time up (s), counted swing-ups, RealAI v3 of the run.
    pub const UPTIME_S: &str = "uptime_s";
    pub const SWINGUPS: &str = "swingups";
    pub const REALAI_V3: &str = "realai_v3";
    /// What the controller asked of the passive joint outside resets, `Σ |u_cmd,passive| · dt` (N·m·s).
    pub const PASSIVE_IMPULSE_NMS: &str = "passive_impulse_nms";
    /// The passive-joint rule the run ran under: `clip` or `reference-v3`.
    pub const PASSIVE_JOINT: &str = "passive_joint";
    /// Logged real-robot experiments (`dpbench score-logs`): the experiment folder, the log's path
    /// relative to the logs folder, the experiment's RealAI under the stage's weights.
    pub const EXPERIMENT: &str = "experiment";
    pub const SOURCE: &str = "source";
    pub const REALAI: &str = "realai";
}

/// Column names of `scores.parquet` besides the key columns.
pub mod score {
    pub const SCORE: &str = "score";
    pub const VALUE: &str = "value";
    pub const CI_LOW: &str = "ci_low";
    pub const CI_HIGH: &str = "ci_high";
}

/// Columns of `seeds.parquet` (before the score columns) and of `seed_spread.parquet` (after the
/// key and `score` columns), `dpbench run --seeds N`.
pub mod spread {
    /// Position of the seed in the seed list (0: the scenario seed).
    pub const SEED_INDEX: &str = "seed_index";
    /// The scenario seed the row was scored under.
    pub const SEED: &str = "seed";
    pub const SEEDS: &str = "seeds";
    pub const MEAN: &str = "mean";
    pub const SD: &str = "sd";
    pub const MIN: &str = "min";
    pub const MAX: &str = "max";
}

/// Key columns identifying a (scenario, robot, controller), in both tables.
pub const KEY_COLUMNS: [&str; 4] = [run::SCENARIO, run::VERSION, run::ROBOT, run::CONTROLLER];

/// The columns of `runs.parquet`, in file order. The scorer requires those marked required
/// (`seed`, `repetition`, `cost` and `failure_reason` are for people and other tools).
pub const RUN_COLUMNS: [ColumnDef; RUN_HEAD.len() + PerformanceMetric::COUNT + RUN_TAIL.len()] = {
    let mut out = [req("", ColumnType::Str); RUN_HEAD.len() + PerformanceMetric::COUNT + RUN_TAIL.len()];
    let mut i = 0;
    while i < RUN_HEAD.len() {
        out[i] = RUN_HEAD[i];
        i += 1;
    }
    let mut k = 0;
    while k < PerformanceMetric::COUNT {
        out[i] = req(PerformanceMetric::ALL[k].column(), ColumnType::F64);
        i += 1;
        k += 1;
    }
    k = 0;
    while k < RUN_TAIL.len() {
        out[i] = RUN_TAIL[k];
        i += 1;
        k += 1;
    }
    out
};

/// The run columns before the metrics.
const RUN_HEAD: [ColumnDef; 12] = {
    use ColumnType::*;
    [
        req(run::SCENARIO, Str),
        req(run::VERSION, Str),
        req(run::ROBOT, Str),
        req(run::CONTROLLER, Str),
        req(run::CRITERION, Str),
        req(run::PARAMETER, Str),
        req(run::VALUE, F64),
        req(run::VALUE_INDEX, U32),
        opt(run::REPETITION, U32),
        opt(run::SEED, U64),
        req(run::SUCCESS, Bool),
        req(run::SWINGUP_SUCCESS, Bool),
    ]
};

/// The run columns after the metrics (the v3 columns are null on runs without resets, the passive-joint
/// columns on logged experiments, the hardware columns on simulated runs; all absent in files written
/// before they existed).
const RUN_TAIL: [ColumnDef; 10] = [
    opt(run::COST, ColumnType::F64),
    opt(run::FAILURE_REASON, ColumnType::Str),
    opt(run::UPTIME_S, ColumnType::F64),
    opt(run::SWINGUPS, ColumnType::U32),
    opt(run::REALAI_V3, ColumnType::F64),
    opt(run::PASSIVE_IMPULSE_NMS, ColumnType::F64),
    opt(run::PASSIVE_JOINT, ColumnType::Str),
    opt(run::EXPERIMENT, ColumnType::Str),
    opt(run::SOURCE, ColumnType::Str),
    opt(run::REALAI, ColumnType::F64),
];

/// The columns of `scores.parquet`, in file order. `ci_low` and `ci_high` (interval bounds of
/// `value`; the v3 scores have them, the others are null) may be absent in older files.
pub const SCORE_COLUMNS: [ColumnDef; 8] = {
    use ColumnType::*;
    [
        req(run::SCENARIO, Str),
        req(run::VERSION, Str),
        req(run::ROBOT, Str),
        req(run::CONTROLLER, Str),
        req(score::SCORE, Str),
        req(score::VALUE, F64),
        opt(score::CI_LOW, F64),
        opt(score::CI_HIGH, F64),
    ]
};

/// How many columns a trace has.
pub const TRACE_COLUMN_COUNT: usize = 13;

/// Columns of a trace file (all f64): time, measured state, true state, commanded torques,
/// applied torques. The last row holds `t` and the true state; its other columns are NaN.
pub const TRACE_COLUMNS: [&str; TRACE_COLUMN_COUNT] =
    ["t", "q1_meas", "q2_meas", "dq1_meas", "dq2_meas", "q1", "q2", "dq1", "dq2", "u1_cmd", "u2_cmd", "u1", "u2"];

/// The extra trace column of runs with resets, after [`TRACE_COLUMNS`] (f64): 1 on rows whose
/// torque came from the reset controller, else 0; NaN on the final row. Optional for readers.
pub const TRACE_RESET: &str = "reset";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_metric_is_a_run_column_once() {
        for m in PerformanceMetric::ALL {
            assert_eq!(RUN_COLUMNS.iter().filter(|c| c.name == m.column()).count(), 1);
        }
        let names: Vec<&str> = RUN_COLUMNS.iter().map(|c| c.name).collect();
        let mut unique = names.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), names.len());
    }
}
