//! The scores table (`scores.parquet`, `docs/formats.md`): computing it from the run table, and
//! reading it back.
//!
//! Long format, one row per (scenario, robot, controller, score): the per-criterion robustness
//! scores of the criteria that ran, `robustness` (overall, when a weighted criterion ran), `realai`
//! (from the `nominal` run), `combined` (when both exist). See [`super::robustness`] and
//! [`super::realai`] for the formulas.

use std::collections::BTreeMap;

use polars::prelude::*;

use super::robustness::{combined_score, criterion_robustness, overall_robustness, CRITERIA};
use super::runs_table::{check_runs, floats, nominal_runs, require_columns, strings};
use super::{ScoreError, Weights};
use crate::schema::{run, score, COMBINED, REALAI, ROBUSTNESS, SCORE_COLUMNS, SCORE_KEYS};

type Result<T> = std::result::Result<T, ScoreError>;

type Key = (String, String, String); // scenario, robot, controller

/// Score a run table with the given weights. Every `version` in the runs must be the weights'
/// version. Rows are sorted by scenario, robot, controller, then [`SCORE_KEYS`] order.
pub fn score_runs(runs: &DataFrame, weights: &Weights) -> Result<DataFrame> {
    check_runs(runs)?;
    for v in unique(runs, run::VERSION)? {
        if v != weights.version.name() {
            return Err(ScoreError::VersionMismatch { found: v, weights: weights.version });
        }
    }
    let mut table: BTreeMap<Key, Vec<(&'static str, f64)>> = BTreeMap::new();
    let per_criterion = criterion_robustness(runs)?;
    let (scenario, robot) = (strings(&per_criterion, run::SCENARIO)?, strings(&per_criterion, run::ROBOT)?);
    let (controller, criterion) = (strings(&per_criterion, run::CONTROLLER)?, strings(&per_criterion, run::CRITERION)?);
    let value = floats(&per_criterion, run::VALUE)?;
    for (i, c) in criterion.iter().enumerate() {
        let key = (scenario[i].clone(), robot[i].clone(), controller[i].clone());
        let c = CRITERIA.iter().find(|k| *k == c).expect("criterion_robustness checks the criteria");
        table.entry(key).or_default().push((c, value[i]));
    }
    for scores in table.values_mut() {
        scores.sort_by_key(|(c, _)| SCORE_KEYS.iter().position(|k| k == c));
        if let Some(r) = overall_robustness(scores, weights) {
            scores.push((ROBUSTNESS.key, r));
        }
    }
    for n in nominal_runs(runs)? {
        let scores = table.entry((n.scenario, n.robot, n.controller)).or_default();
        let realai = weights.realai.score(&n.performance);
        scores.push((REALAI.key, realai));
        if let Some((_, r)) = scores.iter().find(|(k, _)| *k == ROBUSTNESS.key) {
            let c = combined_score(realai, *r);
            scores.push((COMBINED.key, c));
        }
    }
    let rows: Vec<(&Key, &str, f64)> =
        table.iter().flat_map(|(k, s)| s.iter().map(move |(c, v)| (k, *c, *v))).collect();
    let version = weights.version.name();
    let columns = vec![
        Column::new(run::SCENARIO.into(), rows.iter().map(|r| r.0 .0.as_str()).collect::<Vec<_>>()),
        Column::new(run::VERSION.into(), vec![version; rows.len()]),
        Column::new(run::ROBOT.into(), rows.iter().map(|r| r.0 .1.as_str()).collect::<Vec<_>>()),
        Column::new(run::CONTROLLER.into(), rows.iter().map(|r| r.0 .2.as_str()).collect::<Vec<_>>()),
        Column::new(score::SCORE.into(), rows.iter().map(|r| r.1).collect::<Vec<_>>()),
        Column::new(score::VALUE.into(), rows.iter().map(|r| r.2).collect::<Vec<f64>>()),
        // interval bounds of `value`: not computed yet
        Column::full_null(score::CI_LOW.into(), rows.len(), &DataType::Float64),
        Column::full_null(score::CI_HIGH.into(), rows.len(), &DataType::Float64),
    ];
    Ok(DataFrame::new(rows.len(), columns)?)
}

/// Distinct values of a string column, sorted.
fn unique(df: &DataFrame, column: &str) -> Result<Vec<String>> {
    let mut v = strings(df, column)?;
    v.sort();
    v.dedup();
    Ok(v)
}

/// A scores table of one scenario, read into maps: robot → controller → score key → value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScoreTable {
    pub scenario: String,
    pub version: String,
    pub scores: BTreeMap<String, BTreeMap<String, BTreeMap<String, f64>>>,
}

impl ScoreTable {
    /// Read and check a scores frame: the required columns of [`SCORE_COLUMNS`] (files without
    /// the later `ci_low`/`ci_high` columns are read too), one scenario and version, known score
    /// keys, finite values, no duplicate rows.
    pub fn from_frame(df: &DataFrame) -> Result<Self> {
        require_columns(df, "scores table", &SCORE_COLUMNS)?;
        let mut table = ScoreTable::default();
        for (field, column) in [(&mut table.scenario, run::SCENARIO), (&mut table.version, run::VERSION)] {
            match unique(df, column)?.as_slice() {
                [] => {}
                [one] => *field = one.clone(),
                many => return Err(ScoreError::SeveralValues { column: column.to_string(), values: many.join(", ") }),
            }
        }
        let [robot, controller, key] = [run::ROBOT, run::CONTROLLER, score::SCORE].map(|c| strings(df, c));
        let (robot, controller, key) = (robot?, controller?, key?);
        for (i, v) in floats(df, score::VALUE)?.into_iter().enumerate() {
            let names = || (key[i].clone(), robot[i].clone(), controller[i].clone());
            if !SCORE_KEYS.contains(&key[i].as_str()) {
                return Err(ScoreError::UnknownScore { score: key[i].clone(), expected: SCORE_KEYS.join(", ") });
            }
            if !v.is_finite() {
                let (score, robot, controller) = names();
                return Err(ScoreError::NonFiniteScore { score, robot, controller, value: v });
            }
            let slot = table.scores.entry(robot[i].clone()).or_default().entry(controller[i].clone()).or_default();
            if slot.insert(key[i].clone(), v).is_some() {
                let (score, robot, controller) = names();
                return Err(ScoreError::DuplicateScore { score, robot, controller });
            }
        }
        Ok(table)
    }

    /// One score, if present.
    pub fn get(&self, robot: &str, controller: &str, score: &str) -> Option<f64> {
        self.scores.get(robot)?.get(controller)?.get(score).copied()
    }

    /// The controllers of a robot, sorted by name.
    pub fn controllers(&self, robot: &str) -> Vec<&str> {
        self.scores.get(robot).map(|c| c.keys().map(String::as_str).collect()).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{metrics, run, runs};
    use crate::score::RunRow;

    fn rows_for(controller: &str, model_wins: usize, delay_wins: u32, swingup: f64) -> Vec<RunRow> {
        let mut rows = vec![RunRow {
            metrics: metrics(swingup),
            ..run(controller, "nominal", "nominal", 0, 0, swingup.is_finite())
        }];
        for i in 0..4u32 {
            rows.push(run(controller, "model", "m2", i, 0, (i as usize) < model_wins));
            rows.push(run(controller, "delay", "delay", i, 0, i < delay_wins));
        }
        rows
    }

    #[test]
    fn scores_come_in_canonical_order_with_overall_realai_and_combined() {
        let mut rows = rows_for("tvlqr", 3, 2, 3.0);
        rows.extend(rows_for("lqr", 1, 4, f64::INFINITY));
        let df = score_runs(&runs(rows), &Weights::v1()).unwrap();
        let names: Vec<&str> = SCORE_COLUMNS.iter().map(|c| c.name).collect();
        assert_eq!(df.get_column_names().iter().map(|c| c.as_str()).collect::<Vec<_>>(), names);
        // the interval bounds are written, all null
        assert_eq!(df.column("ci_low").unwrap().null_count(), df.height());
        assert_eq!(df.column("ci_high").unwrap().dtype(), &DataType::Float64);
        let t = ScoreTable::from_frame(&df).unwrap();
        assert_eq!((t.scenario.as_str(), t.version.as_str()), ("test", "v1"));
        assert_eq!(strings(&df, "score").unwrap()[..5], ["model", "delay", "robustness", "realai", "combined"]);
        assert_eq!(t.controllers("acrobot"), ["lqr", "tvlqr"]);
        assert_eq!(t.get("acrobot", "tvlqr", "model"), Some(0.75));
        assert_eq!(t.get("acrobot", "tvlqr", "robustness"), Some(0.625));
        let realai = Weights::v1().realai.score(&(&metrics(3.0)).into());
        assert_eq!(t.get("acrobot", "tvlqr", "realai"), Some(realai));
        assert_eq!(t.get("acrobot", "tvlqr", "combined"), Some(0.5 * (realai + 0.625)));
        // failed swing-up: RealAI 0, combined = robustness / 2
        assert_eq!(t.get("acrobot", "lqr", "realai"), Some(0.0));
        assert_eq!(t.get("acrobot", "lqr", "combined"), Some(0.5 * 0.625));
        assert_eq!(t.get("acrobot", "lqr", "u_noise"), None);
        let values = floats(&df, "value").unwrap();
        assert!(values.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn a_performance_scenario_has_only_realai() {
        let df = score_runs(&runs(vec![run("lqr", "nominal", "nominal", 0, 0, true)]), &Weights::v1()).unwrap();
        assert_eq!(strings(&df, "score").unwrap(), ["realai"]);
    }

    #[test]
    fn version_mismatch_missing_columns_and_duplicate_nominals_are_errors() {
        let df = runs(rows_for("lqr", 1, 1, 3.0));
        let e = score_runs(&df, &Weights::v2()).unwrap_err().to_string();
        assert!(e.contains("`version` holds `v1`") && e.contains("v2 weights"), "{e}");
        let e = score_runs(&df.drop("success").unwrap(), &Weights::v1()).unwrap_err().to_string();
        assert_eq!(e, "runs table: column `success` is missing (expected bool)");
        let mut rows = rows_for("lqr", 1, 1, 3.0);
        rows.push(run("lqr", "nominal", "nominal", 0, 1, true));
        let e = score_runs(&runs(rows), &Weights::v1()).unwrap_err().to_string();
        assert!(e.contains("more than one `nominal` run"), "{e}");
    }

    #[test]
    fn the_scores_reader_rejects_bad_tables() {
        let good = score_runs(&runs(rows_for("lqr", 1, 1, 3.0)), &Weights::v1()).unwrap();
        let mut bad = good.clone();
        bad.replace("score", Column::new("score".into(), vec!["modle"; good.height()])).unwrap();
        assert!(ScoreTable::from_frame(&bad).unwrap_err().to_string().contains("unknown score `modle`"));
        let doubled = good.vstack(&good).unwrap();
        assert!(ScoreTable::from_frame(&doubled).unwrap_err().to_string().contains("appears twice"));
        let e = ScoreTable::from_frame(&good.drop("value").unwrap()).unwrap_err().to_string();
        assert!(e.contains("column `value` is missing (expected f64)"), "{e}");
    }

    #[test]
    fn a_scores_file_without_interval_columns_reads_the_same() {
        let good = score_runs(&runs(rows_for("lqr", 1, 1, 3.0)), &Weights::v1()).unwrap();
        let old = good.drop("ci_low").unwrap().drop("ci_high").unwrap();
        let mut bytes = Vec::new();
        ParquetWriter::new(&mut bytes).finish(&mut old.clone()).unwrap();
        let back = ParquetReader::new(std::io::Cursor::new(bytes)).finish().unwrap();
        assert_eq!(ScoreTable::from_frame(&back).unwrap(), ScoreTable::from_frame(&good).unwrap());
    }
}
