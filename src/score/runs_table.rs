//! Reading the run table (`runs.parquet`, `docs/formats.md`) for scoring: column checks with one
//! clear error per problem, and the nominal runs' performance.

use polars::prelude::*;

use super::realai::Performance;
use super::ScoreError;
use crate::schema::{run, ColumnDef, ColumnType, CriterionKind, PerformanceMetric, KEY_COLUMNS, RUN_COLUMNS};

type Result<T> = std::result::Result<T, ScoreError>;

/// The table library's type of a column.
pub(crate) fn dtype(ty: ColumnType) -> DataType {
    match ty {
        ColumnType::Str => DataType::String,
        ColumnType::F64 => DataType::Float64,
        ColumnType::U32 => DataType::UInt32,
        ColumnType::U64 => DataType::UInt64,
        ColumnType::Bool => DataType::Boolean,
    }
}

/// Check that `df` has each required column with its type and no nulls; the error names the
/// table, the column and the expected type. Columns not required are not checked.
pub(crate) fn require_columns(df: &DataFrame, table: &str, columns: &[ColumnDef]) -> Result<()> {
    for c in columns.iter().filter(|c| c.required) {
        let (name, dtype) = (c.name, dtype(c.ty));
        let err = |column: &str| (table.to_string(), column.to_string());
        match df.column(name) {
            Err(_) => {
                let (table, column) = err(name);
                return Err(ScoreError::MissingColumn { table, column, expected: dtype });
            }
            Ok(c) if c.dtype() != &dtype => {
                let (table, column) = err(name);
                return Err(ScoreError::ColumnType { table, column, found: c.dtype().clone(), expected: dtype });
            }
            Ok(c) if c.null_count() > 0 => {
                let (table, column) = err(name);
                return Err(ScoreError::Nulls { table, column, count: c.null_count() });
            }
            Ok(_) => {}
        }
    }
    Ok(())
}

/// Require the run-table columns `names`, optional in [`RUN_COLUMNS`], for what the caller scores:
/// present, of their type in the schema, without nulls (errors in the schema's column order).
pub(crate) fn require_run_columns(runs: &DataFrame, names: &[&str]) -> Result<()> {
    let defs: Vec<ColumnDef> =
        RUN_COLUMNS.iter().filter(|c| names.contains(&c.name)).map(|c| ColumnDef { required: true, ..*c }).collect();
    debug_assert_eq!(defs.len(), names.len(), "every name is a run-table column");
    require_columns(runs, "runs table", &defs)
}

/// Check the run table's columns: the required ones of [`RUN_COLUMNS`] present, typed as in
/// `docs/formats.md`, no nulls.
pub fn check_runs(runs: &DataFrame) -> Result<()> {
    require_columns(runs, "runs table", &RUN_COLUMNS)
}

/// The error for a `criterion` value `criterion` that is no criterion key; it lists every key.
pub(crate) fn unknown_criterion(criterion: &str) -> ScoreError {
    let keys: Vec<String> = CriterionKind::all_keys().map(|k| format!("`{k}`")).collect();
    ScoreError::UnknownCriterion { criterion: criterion.to_string(), expected: format!("one of {}", keys.join(", ")) }
}

/// The rows of `df` whose string columns hold the given values (`(column, value)` pairs, all of
/// them), in row order; a null never matches.
pub(crate) fn rows_where(df: &DataFrame, conditions: &[(&str, &str)]) -> Result<DataFrame> {
    let mut mask = BooleanChunked::full("mask".into(), true, df.height());
    for (column, value) in conditions {
        mask = &mask & &df.column(column)?.str()?.equal(*value).fill_null_with_values(false)?;
    }
    Ok(df.filter(&mask)?)
}

/// One string column as owned values (nulls, which [`check_runs`] rejects, as empty).
pub(crate) fn strings(df: &DataFrame, name: &str) -> Result<Vec<String>> {
    Ok(df.column(name)?.str()?.iter().map(|v| v.unwrap_or_default().to_string()).collect())
}

/// One f64 column (nulls as NaN).
pub(crate) fn floats(df: &DataFrame, name: &str) -> Result<Vec<f64>> {
    Ok(df.column(name)?.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// One bool column (nulls as false; [`check_runs`] rejects them).
pub(crate) fn bools(df: &DataFrame, name: &str) -> Result<Vec<bool>> {
    Ok(df.column(name)?.bool()?.iter().map(|v| v.unwrap_or(false)).collect())
}

/// The `nominal` run of one robot and controller: what the performance table and the RealAI score
/// are computed from.
#[derive(Debug, Clone, PartialEq)]
pub struct NominalRun {
    /// Scenario of the run.
    pub scenario: String,
    /// Score version name of the run.
    pub version: String,
    /// Robot of the run.
    pub robot: String,
    /// Controller of the run.
    pub controller: String,
    /// Swing-up success and the seven metrics of the run.
    pub performance: Performance,
    /// Why the run diverged, if it did (`failure_reason`; absent column = none).
    pub failure_reason: Option<String>,
    /// On a hardware stage's board, the logged experiment the row shows (its best); `None` for a
    /// simulated nominal run.
    pub experiment: Option<String>,
}

/// The nominal runs, sorted by (scenario, robot, controller). More than one nominal run for a
/// scenario, robot and controller is an error.
pub fn nominal_runs(runs: &DataFrame) -> Result<Vec<NominalRun>> {
    check_runs(runs)?;
    let nominal = rows_where(runs, &[(run::CRITERION, CriterionKind::Nominal.key())])?;
    let [scenario, version, robot, controller] = KEY_COLUMNS.map(|c| strings(&nominal, c));
    let (scenario, version, robot, controller) = (scenario?, version?, robot?, controller?);
    let success = bools(&nominal, run::SWINGUP_SUCCESS)?;
    let metrics: Vec<Vec<f64>> =
        PerformanceMetric::ALL.iter().map(|m| floats(&nominal, m.column())).collect::<Result<_>>()?;
    let reasons: Vec<Option<String>> = match nominal.column(run::FAILURE_REASON) {
        Ok(c) => c.str()?.iter().map(|v| v.map(str::to_string)).collect(),
        Err(_) => vec![None; nominal.height()],
    };
    let mut out: Vec<NominalRun> = (0..nominal.height())
        .map(|i| NominalRun {
            scenario: scenario[i].clone(),
            version: version[i].clone(),
            robot: robot[i].clone(),
            controller: controller[i].clone(),
            performance: Performance { swingup_success: success[i], values: std::array::from_fn(|m| metrics[m][i]) },
            failure_reason: reasons[i].clone(),
            experiment: None,
        })
        .collect();
    out.sort_by(|a, b| (&a.scenario, &a.robot, &a.controller).cmp(&(&b.scenario, &b.robot, &b.controller)));
    if let Some(w) = out
        .windows(2)
        .find(|w| (&w[0].scenario, &w[0].robot, &w[0].controller) == (&w[1].scenario, &w[1].robot, &w[1].controller))
    {
        return Err(ScoreError::DuplicateNominal { robot: w[0].robot.clone(), controller: w[0].controller.clone() });
    }
    Ok(out)
}
