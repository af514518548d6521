//! Column names and types of the tables (`docs/formats.md`): `runs.parquet`, `scores.parquet`
//! and the trace files.

use super::PerformanceMetric;

/// Type of a column (mapped to the table library's types by the readers and writers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    /// UTF-8 text (polars `String`).
    Str,
    /// 64-bit float (polars `Float64`).
    F64,
    /// Unsigned 32-bit integer (polars `UInt32`).
    U32,
    /// Unsigned 64-bit integer (polars `UInt64`).
    U64,
    /// Boolean (polars `Boolean`).
    Bool,
}

/// One column of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnDef {
    /// Column name in the file.
    pub name: &'static str,
    /// Type the writers write and the readers expect.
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
    /// Scenario file stem (logged experiments: the hardware stage's name).
    pub const SCENARIO: &str = "scenario";
    /// Score version: `v1`, `v2` or `v3`.
    pub const VERSION: &str = "version";
    /// `acrobot` or `pendubot`.
    pub const ROBOT: &str = "robot";
    /// Controller name: the file stem, or the folder name of a `controller.toml`.
    pub const CONTROLLER: &str = "controller";
    /// Criterion key: `nominal`, a robustness criterion (`model`, …, `perturbation`), `resets` or `hardware`.
    pub const CRITERION: &str = "criterion";
    /// The varied model parameter (`Ir`, `m1r1`, …) for `model`; otherwise the criterion key.
    pub const PARAMETER: &str = "parameter";
    /// The varied value in the criterion's unit (model parameter in SI, σ in rad/s or N·m, delay in s,
    /// response factor); NaN where nothing is varied on a grid (`nominal`, `perturbation`, `resets`, `hardware`).
    pub const VALUE: &str = "value";
    /// Index of `value` in the criterion's grid (0 where there is no grid).
    pub const VALUE_INDEX: &str = "value_index";
    /// Repetition index within a level (v3: the reset schedule's index; logged experiments: the index in
    /// sorted folder order).
    pub const REPETITION: &str = "repetition";
    /// The run seed its random streams are derived from (`seed::derive`; 0 for logged experiments).
    pub const SEED: &str = "seed";
    /// The scenario's success test (goal box; v3: at least one counted swing-up); false for a diverged run.
    pub const SUCCESS: &str = "success";
    /// Height-based swing-up success of the performance leaderboards (end effector above 0.9 (l1 + l2)).
    pub const SWINGUP_SUCCESS: &str = "swingup_success";
    /// The reference's free cost `J` of the run (quadratic state and torque cost, unwrapped angles); no
    /// score uses it.
    pub const COST: &str = "cost";
    /// Why the run ended early (`diverged at t = … s: …`, `controller failed at t = … s: …`); null otherwise.
    pub const FAILURE_REASON: &str = "failure_reason";
    /// Runs with resets (v3): time up (s), counted swing-ups, RealAI v3 of the run.
    pub const UPTIME_S: &str = "uptime_s";
    /// Runs with resets: counted swing-ups (rising edges of "up" more than 1 s after the last counted one).
    pub const SWINGUPS: &str = "swingups";
    /// Runs with resets: the run's RealAI v3, `1.0 · uptime_s / 60`.
    pub const REALAI_V3: &str = "realai_v3";
    /// What the controller asked of the passive joint outside resets, `Σ |u_cmd,passive| · dt` (N·m·s).
    pub const PASSIVE_IMPULSE_NMS: &str = "passive_impulse_nms";
    /// The passive-joint rule the run ran under: `clip` or `reference-v3`.
    pub const PASSIVE_JOINT: &str = "passive_joint";
    /// Logged real-robot experiments (`dpbench score-logs`): the experiment folder, the log's path
    /// relative to the logs folder, the experiment's RealAI under the stage's weights.
    pub const EXPERIMENT: &str = "experiment";
    /// Logged experiments: the log's path relative to the logs folder.
    pub const SOURCE: &str = "source";
    /// Logged experiments: the experiment's RealAI under the stage's weights (0 without a swing-up or
    /// for a log that could not be read).
    pub const REALAI: &str = "realai";
}

/// Column names of `scores.parquet` besides the key columns.
pub mod score {
    /// Score key: a criterion key or an aggregate (`robustness`, `realai`, `combined`, …).
    pub const SCORE: &str = "score";
    /// The score; in [0, 1] except v1 RealAI (can be negative), v3's `uptime_s` (s) and `swingups` (a
    /// count). Higher is better.
    pub const VALUE: &str = "value";
    /// Lower bound of the 95 % interval of `value` (nullable).
    pub const CI_LOW: &str = "ci_low";
    /// Upper bound of the 95 % interval of `value` (nullable).
    pub const CI_HIGH: &str = "ci_high";
}

/// Columns of `seeds.parquet` (before the score columns) and of `seed_spread.parquet` (after the
/// key and `score` columns), `dpbench run --seeds N`.
pub mod spread {
    /// Position of the seed in the seed list (0: the scenario seed).
    pub const SEED_INDEX: &str = "seed_index";
    /// The scenario seed the row was scored under.
    pub const SEED: &str = "seed";
    /// `seed_spread.parquet`: how many seeds the row summarises.
    pub const SEEDS: &str = "seeds";
    /// `seed_spread.parquet`: mean of `value` over the seeds.
    pub const MEAN: &str = "mean";
    /// `seed_spread.parquet`: sample standard deviation (n − 1) of `value` over the seeds; 0 for one seed.
    pub const SD: &str = "sd";
    /// `seed_spread.parquet`: smallest `value` over the seeds.
    pub const MIN: &str = "min";
    /// `seed_spread.parquet`: largest `value` over the seeds.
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
