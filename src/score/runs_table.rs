//! Reading the run table (`runs.parquet`, `docs/formats.md`) for scoring: column checks with one
//! clear error per problem, and the nominal runs' performance.

use anyhow::{bail, Result};
use polars::prelude::*;

use super::realai::{Performance, PerformanceMetric};

/// Key columns identifying a (scenario, robot, controller).
pub const KEY_COLUMNS: [&str; 4] = ["scenario", "version", "robot", "controller"];

/// Check that `df` has each column with the given type; the error names the table, the column and
/// the expected type.
pub fn require_columns(df: &DataFrame, table: &str, columns: &[(&str, DataType)]) -> Result<()> {
    for (name, dtype) in columns {
        match df.column(name) {
            Err(_) => bail!("{table}: column `{name}` is missing (expected {dtype})"),
            Ok(c) if c.dtype() != dtype => bail!("{table}: column `{name}` has type {}, expected {dtype}", c.dtype()),
            Ok(c) if c.null_count() > 0 => {
                bail!("{table}: column `{name}` has {} null value(s); expected none", c.null_count())
            }
            Ok(_) => {}
        }
    }
    Ok(())
}

/// Columns of the run table the scorer reads.
pub fn runs_schema() -> Vec<(&'static str, DataType)> {
    let mut cols: Vec<(&'static str, DataType)> = KEY_COLUMNS.iter().map(|c| (*c, DataType::String)).collect();
    cols.extend([
        ("criterion", DataType::String),
        ("parameter", DataType::String),
        ("value", DataType::Float64),
        ("value_index", DataType::UInt32),
        ("success", DataType::Boolean),
        ("swingup_success", DataType::Boolean),
    ]);
    cols.extend(PerformanceMetric::ALL.iter().map(|m| (m.column(), DataType::Float64)));
    cols
}

/// Check the run table's columns: present, typed as in `docs/formats.md`, no nulls.
pub fn check_runs(runs: &DataFrame) -> Result<()> {
    require_columns(runs, "runs table", &runs_schema())
}

/// One string column as owned values (nulls, which [`check_runs`] rejects, as empty).
pub fn strings(df: &DataFrame, name: &str) -> Result<Vec<String>> {
    Ok(df.column(name)?.str()?.iter().map(|v| v.unwrap_or_default().to_string()).collect())
}

/// One f64 column (nulls as NaN).
pub fn floats(df: &DataFrame, name: &str) -> Result<Vec<f64>> {
    Ok(df.column(name)?.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// One bool column (nulls as false; [`check_runs`] rejects them).
pub fn bools(df: &DataFrame, name: &str) -> Result<Vec<bool>> {
    Ok(df.column(name)?.bool()?.iter().map(|v| v.unwrap_or(false)).collect())
}

/// The `nominal` run of one robot and controller: what the performance table and the RealAI score
/// are computed from.
#[derive(Debug, Clone, PartialEq)]
pub struct NominalRun {
    pub scenario: String,
    pub version: String,
    pub robot: String,
    pub controller: String,
    pub performance: Performance,
    /// Why the run diverged, if it did (`failure_reason`; absent column = none).
    pub failure_reason: Option<String>,
}

/// The nominal runs, sorted by (scenario, robot, controller). More than one nominal run for a
/// scenario, robot and controller is an error.
pub fn nominal_runs(runs: &DataFrame) -> Result<Vec<NominalRun>> {
    check_runs(runs)?;
    let nominal = runs.clone().lazy().filter(col("criterion").eq(lit("nominal"))).collect()?;
    let [scenario, version, robot, controller] = KEY_COLUMNS.map(|c| strings(&nominal, c));
    let (scenario, version, robot, controller) = (scenario?, version?, robot?, controller?);
    let success = bools(&nominal, "swingup_success")?;
    let metrics: Vec<Vec<f64>> =
        PerformanceMetric::ALL.iter().map(|m| floats(&nominal, m.column())).collect::<Result<_>>()?;
    let reasons: Vec<Option<String>> = match nominal.column("failure_reason") {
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
        })
        .collect();
    out.sort_by(|a, b| (&a.scenario, &a.robot, &a.controller).cmp(&(&b.scenario, &b.robot, &b.controller)));
    if let Some(w) = out
        .windows(2)
        .find(|w| (&w[0].scenario, &w[0].robot, &w[0].controller) == (&w[1].scenario, &w[1].robot, &w[1].controller))
    {
        bail!("runs table: more than one `nominal` run for robot `{}`, controller `{}`", w[0].robot, w[0].controller);
    }
    Ok(out)
}
