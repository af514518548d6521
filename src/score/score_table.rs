//! The scores table (`scores.parquet`, `docs/formats.md`): computing it from the run table, and
//! reading it back.
//!
//! Long format, one row per (scenario, robot, controller, score): the per-criterion robustness
//! scores of the criteria that ran, `robustness` (overall, when a weighted criterion ran), `realai`
//! (from the `nominal` run), `combined` (when both exist), each with its 95 % interval in
//! `ci_low`/`ci_high` ([`super::intervals`]). v3 instead: `uptime_s`, `swingups` and
//! `realai` as means over the reset schedules with bootstrap intervals (`ci_low`, `ci_high`).
//! Hardware stages: `realai_best`, `realai_average` (with its interval over the experiments),
//! `swingup_successes` and `experiments` per controller ([`super::hardware`]). See
//! [`super::robustness`], [`super::realai`] and [`super::bootstrap`] for the formulas.

use std::collections::BTreeMap;

use polars::prelude::*;

use super::bootstrap::mean_of;
use super::intervals::controller_intervals;
use super::outcomes::RunOutcomes;
use super::robustness::{combined_score, criterion_robustness, overall_robustness, CRITERIA};
use super::runs_table::{check_runs, floats, nominal_runs, require_columns, require_run_columns, rows_where, strings};
use super::{ScoreError, Weights};
use crate::schema::{
    run, score, CriterionKind, COMBINED, EXPERIMENTS, REALAI, REALAI_AVERAGE, REALAI_BEST, ROBUSTNESS, SCORE_COLUMNS,
    SCORE_KEYS, SWINGUPS, SWINGUP_SUCCESSES, UPTIME_S,
};

type Result<T> = std::result::Result<T, ScoreError>;

type Key = (String, String, String); // scenario, robot, controller

/// Score a run table with the given weights. Every `version` in the runs must be the weights'
/// version. Rows are sorted by scenario, robot, controller, then [`SCORE_KEYS`] order (v3: the
/// version's score keys, uptime_s, swingups, realai).
pub fn score_runs(runs: &DataFrame, weights: &Weights) -> Result<DataFrame> {
    check_runs(runs)?;
    for v in unique(runs, run::VERSION)? {
        if v != weights.version.name() {
            return Err(ScoreError::VersionMismatch { found: v, weights: weights.version });
        }
    }
    let table = if weights.hardware.is_some() {
        hardware_scores(runs, weights)?
    } else if weights.version.def().uptime.is_some() {
        uptime_scores(runs, weights)?
    } else {
        robustness_scores(runs, weights)?
    };
    let rows: Vec<TableRow> =
        table.iter().flat_map(|(k, s)| s.iter().map(move |(c, v, ci)| (k, *c, *v, *ci))).collect();
    let version = weights.version.name();
    let columns = vec![
        Column::new(run::SCENARIO.into(), rows.iter().map(|r| r.0 .0.as_str()).collect::<Vec<_>>()),
        Column::new(run::VERSION.into(), vec![version; rows.len()]),
        Column::new(run::ROBOT.into(), rows.iter().map(|r| r.0 .1.as_str()).collect::<Vec<_>>()),
        Column::new(run::CONTROLLER.into(), rows.iter().map(|r| r.0 .2.as_str()).collect::<Vec<_>>()),
        Column::new(score::SCORE.into(), rows.iter().map(|r| r.1).collect::<Vec<_>>()),
        Column::new(score::VALUE.into(), rows.iter().map(|r| r.2).collect::<Vec<f64>>()),
        // interval bounds of `value`: null where no interval is computed
        Column::new(score::CI_LOW.into(), rows.iter().map(|r| r.3.map(|c| c.0)).collect::<Vec<Option<f64>>>()),
        Column::new(score::CI_HIGH.into(), rows.iter().map(|r| r.3.map(|c| c.1)).collect::<Vec<Option<f64>>>()),
    ];
    Ok(DataFrame::new(rows.len(), columns)?)
}

/// One row of the scores table: (scenario, robot, controller), score key, value, interval.
type TableRow<'a> = (&'a Key, &'a str, f64, Option<(f64, f64)>);

/// One score row: key, value, interval.
type ScoreRow = (&'static str, f64, Option<(f64, f64)>);

/// v1/v2: the per-criterion robustness scores and the overall robustness with their intervals
/// ([`super::intervals`]), RealAI of the nominal run (one run: a zero-width interval) and the
/// combined score (`½ (realai + bound)` of the robustness interval).
fn robustness_scores(runs: &DataFrame, weights: &Weights) -> Result<BTreeMap<Key, Vec<ScoreRow>>> {
    let mut table: BTreeMap<Key, Vec<ScoreRow>> = BTreeMap::new();
    let per_criterion = criterion_robustness(runs)?;
    let outcomes = RunOutcomes::from_runs(runs)?;
    let (scenario, robot) = (strings(&per_criterion, run::SCENARIO)?, strings(&per_criterion, run::ROBOT)?);
    let (controller, criterion) = (strings(&per_criterion, run::CONTROLLER)?, strings(&per_criterion, run::CRITERION)?);
    let value = floats(&per_criterion, run::VALUE)?;
    for (i, c) in criterion.iter().enumerate() {
        let key = (scenario[i].clone(), robot[i].clone(), controller[i].clone());
        let c = CRITERIA.iter().find(|k| *k == c).expect("criterion_robustness checks the criteria");
        table.entry(key).or_default().push((c, value[i], None));
    }
    for (key, scores) in table.iter_mut() {
        let empty = BTreeMap::new();
        let criteria = outcomes.criteria(&key.0, &key.1, &key.2).unwrap_or(&empty);
        let intervals = controller_intervals(criteria, &key.1, weights);
        for (c, _, ci) in scores.iter_mut() {
            *ci = intervals.criteria.iter().find(|(k, _, _)| k.key() == *c).map(|(_, _, ci)| *ci);
        }
        scores.sort_by_key(|(c, _, _)| SCORE_KEYS.iter().position(|k| k == c));
        let pairs: Vec<(&'static str, f64)> = scores.iter().map(|(c, v, _)| (*c, *v)).collect();
        if let Some(r) = overall_robustness(&pairs, weights) {
            scores.push((ROBUSTNESS.key, r, intervals.overall.map(|o| o.1)));
        }
    }
    for n in nominal_runs(runs)? {
        let scores = table.entry((n.scenario, n.robot, n.controller)).or_default();
        let realai = weights.realai.score(&n.performance);
        scores.push((REALAI.key, realai, Some((realai, realai))));
        if let Some((_, r, ci)) = scores.iter().find(|(k, _, _)| *k == ROBUSTNESS.key) {
            let c = combined_score(realai, *r);
            let ci = ci.map(|(lo, hi)| (combined_score(realai, lo), combined_score(realai, hi)));
            scores.push((COMBINED.key, c, ci));
        }
    }
    Ok(table)
}

/// v3: per robot and controller, the means over its `resets` runs (one per reset schedule) of the
/// uptime, the counted swing-ups and RealAI v3, each with its percentile-bootstrap interval over
/// the schedules. The resamples are drawn per robot (stream = robot name), so every controller of a
/// robot is resampled with the same schedule indices and its three scores jointly.
fn uptime_scores(runs: &DataFrame, weights: &Weights) -> Result<BTreeMap<Key, Vec<ScoreRow>>> {
    let resets = rows_where(runs, &[(run::CRITERION, CriterionKind::Resets.key())])?;
    require_run_columns(&resets, &[run::UPTIME_S, run::SWINGUPS, run::REALAI_V3])?;
    let [scenario, robot, controller] = [run::SCENARIO, run::ROBOT, run::CONTROLLER].map(|c| strings(&resets, c));
    let (scenario, robot, controller) = (scenario?, robot?, controller?);
    let uptime = floats(&resets, run::UPTIME_S)?;
    let swingups: Vec<f64> = resets.column(run::SWINGUPS)?.u32()?.iter().map(|v| v.unwrap_or(0) as f64).collect();
    let realai = floats(&resets, run::REALAI_V3)?;
    let repetition: Vec<u32> = match resets.column(run::REPETITION) {
        Ok(c) => c.u32()?.iter().map(|v| v.unwrap_or(0)).collect(),
        Err(_) => (0..resets.height() as u32).collect(),
    };
    // per key: (schedule, [uptime, swingups, realai]) sorted by schedule
    let mut groups: BTreeMap<Key, Vec<(u32, [f64; 3])>> = BTreeMap::new();
    for i in 0..resets.height() {
        let key = (scenario[i].clone(), robot[i].clone(), controller[i].clone());
        groups.entry(key).or_default().push((repetition[i], [uptime[i], swingups[i], realai[i]]));
    }
    let mut table: BTreeMap<Key, Vec<ScoreRow>> = BTreeMap::new();
    for (key, mut schedules) in groups {
        schedules.sort_by_key(|s| s.0);
        let mut rows = Vec::with_capacity(3);
        for (j, score) in [UPTIME_S.key, SWINGUPS.key, REALAI.key].into_iter().enumerate() {
            let values: Vec<f64> = schedules.iter().map(|s| s.1[j]).collect();
            let all: Vec<&f64> = values.iter().collect();
            let interval = weights.bootstrap.interval(&values, &key.1, mean_of);
            rows.push((score, mean_of(&all), interval));
        }
        table.insert(key, rows);
    }
    Ok(table)
}

/// Hardware stages: per robot and controller the best experiment's RealAI (a zero-width interval),
/// the mean over the experiments with its percentile-bootstrap interval over the experiments
/// (stream = robot name), the swing-up count and the experiment count
/// ([`super::hardware_controllers`]).
fn hardware_scores(runs: &DataFrame, weights: &Weights) -> Result<BTreeMap<Key, Vec<ScoreRow>>> {
    let mut table: BTreeMap<Key, Vec<ScoreRow>> = BTreeMap::new();
    for c in super::hardware_controllers(runs, weights)? {
        let scores = c.scores();
        let all: Vec<&f64> = scores.iter().collect();
        let best = scores[c.best()];
        let rows = vec![
            (REALAI_BEST.key, best, Some((best, best))),
            (REALAI_AVERAGE.key, mean_of(&all), weights.bootstrap.interval(&scores, &c.robot, mean_of)),
            (SWINGUP_SUCCESSES.key, c.successes() as f64, None),
            (EXPERIMENTS.key, scores.len() as f64, None),
        ];
        table.insert((c.scenario, c.robot, c.controller), rows);
    }
    Ok(table)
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
    /// The table's scenario (empty for an empty table).
    pub scenario: String,
    /// The table's score version name (empty for an empty table).
    pub version: String,
    /// robot → controller → score key → `value`.
    pub scores: BTreeMap<String, BTreeMap<String, BTreeMap<String, f64>>>,
    /// `(robot, controller, score)` → `(ci_low, ci_high)`, for the rows with both bounds.
    pub intervals: BTreeMap<(String, String, String), (f64, f64)>,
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
        let bound = |name: &str| -> Result<Vec<f64>> {
            match df.column(name) {
                Ok(c) if c.dtype() == &DataType::Float64 => floats(df, name),
                _ => Ok(vec![f64::NAN; df.height()]),
            }
        };
        let (low, high) = (bound(score::CI_LOW)?, bound(score::CI_HIGH)?);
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
            if low[i].is_finite() && high[i].is_finite() {
                table.intervals.insert((robot[i].clone(), controller[i].clone(), key[i].clone()), (low[i], high[i]));
            }
        }
        Ok(table)
    }

    /// One score, if present.
    pub fn get(&self, robot: &str, controller: &str, score: &str) -> Option<f64> {
        self.scores.get(robot)?.get(controller)?.get(score).copied()
    }

    /// The interval `(ci_low, ci_high)` of one score, if it has one.
    pub fn interval(&self, robot: &str, controller: &str, score: &str) -> Option<(f64, f64)> {
        self.intervals.get(&(robot.to_string(), controller.to_string(), score.to_string())).copied()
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
        // the interval bounds are written: here only grid criteria and the nominal run, zero width
        assert_eq!(df.column("ci_low").unwrap().null_count(), 0);
        assert_eq!(df.column("ci_high").unwrap().dtype(), &DataType::Float64);
        let t = ScoreTable::from_frame(&df).unwrap();
        for score in ["model", "delay", "robustness", "realai", "combined"] {
            let v = t.get("acrobot", "tvlqr", score).unwrap();
            assert_eq!(t.interval("acrobot", "tvlqr", score), Some((v, v)), "{score}");
        }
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
    fn v3_scores_are_means_over_schedules_with_intervals() {
        use crate::score::testing::v3_run;
        let mut rows = Vec::new();
        for (rep, (up, n)) in [(12.0, 3), (18.0, 5), (15.0, 4)].into_iter().enumerate() {
            rows.push(v3_run("acrobot", "energy_lqr", rep as u32, up, n));
            rows.push(v3_run("acrobot", "zero", rep as u32, 1.0, 1));
        }
        let df = score_runs(&runs(rows.clone()), &Weights::for_version(crate::schema::ScoreVersion::V3)).unwrap();
        assert_eq!(
            strings(&df, "score").unwrap(),
            ["uptime_s", "swingups", "realai", "uptime_s", "swingups", "realai"]
        );
        let t = ScoreTable::from_frame(&df).unwrap();
        assert_eq!(t.get("acrobot", "energy_lqr", "uptime_s"), Some(15.0));
        assert_eq!(t.get("acrobot", "energy_lqr", "swingups"), Some(4.0));
        assert_eq!(t.get("acrobot", "energy_lqr", "realai"), Some((12.0 / 60.0 + 18.0 / 60.0 + 15.0 / 60.0) / 3.0));
        let (lo, hi) = t.interval("acrobot", "energy_lqr", "uptime_s").unwrap();
        assert!((12.0..15.0).contains(&lo) && (15.0..=18.0).contains(&hi), "{lo} {hi}");
        // identical schedules: a zero-width interval
        assert_eq!(t.interval("acrobot", "zero", "uptime_s"), Some((1.0, 1.0)));
        // the row order of the runs does not matter
        rows.reverse();
        let again = score_runs(&runs(rows), &Weights::for_version(crate::schema::ScoreVersion::V3)).unwrap();
        assert!(again.equals_missing(&df));
        // v3 scores need the uptime columns
        let e = score_runs(
            &runs(vec![v3_run("acrobot", "zero", 0, 1.0, 1)]).drop("uptime_s").unwrap(),
            &Weights::for_version(crate::schema::ScoreVersion::V3),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(e, "runs table: column `uptime_s` is missing (expected f64)");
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
        let (old, new) = (ScoreTable::from_frame(&back).unwrap(), ScoreTable::from_frame(&good).unwrap());
        assert_eq!(old.scores, new.scores);
        assert!(old.intervals.is_empty() && !new.intervals.is_empty());
    }
}
