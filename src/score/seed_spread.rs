//! Seed spread of the scores (`dpbench run --seeds N`, `docs/scores.md`): the scores of every seed
//! in one table (`seeds.parquet`) and, per score, the mean, sample standard deviation, minimum and
//! maximum across the seeds (`seed_spread.parquet`, read back as [`SeedSpread`]).

use std::collections::BTreeMap;

use polars::prelude::*;

use super::runs_table::{floats, require_columns, strings};
use super::ScoreError;
use crate::schema::{run, score, spread, ColumnDef, ColumnType, SCORE_COLUMNS};

type Result<T> = std::result::Result<T, ScoreError>;

/// The scores tables of the seeds, `(seed, scores)` in seed-list order, as one table: the columns
/// `seed_index` (u32) and `seed` (u64), then the scores table's columns.
pub fn seeds_dataframe(per_seed: &[(u64, DataFrame)]) -> Result<DataFrame> {
    let mut out: Option<DataFrame> = None;
    for (i, (seed, scores)) in per_seed.iter().enumerate() {
        let n = scores.height();
        let mut columns = vec![
            Column::new(spread::SEED_INDEX.into(), vec![i as u32; n]),
            Column::new(spread::SEED.into(), vec![*seed; n]),
        ];
        columns.extend(scores.columns().iter().cloned());
        let df = DataFrame::new(n, columns)?;
        match &mut out {
            None => out = Some(df),
            Some(o) => {
                o.vstack_mut(&df)?;
            }
        }
    }
    Ok(out.unwrap_or_default())
}

/// One score's spread across seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Seeds the score was computed under.
    pub seeds: u32,
    /// Mean of the score over the seeds.
    pub mean: f64,
    /// Sample standard deviation (n − 1; 0 for one seed).
    pub sd: f64,
    /// Smallest value over the seeds.
    pub min: f64,
    /// Largest value over the seeds.
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (not empty).
    pub fn of(values: &[f64]) -> Spread {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
        Spread {
            seeds: values.len() as u32,
            mean,
            sd: if values.len() > 1 { (ss / (n - 1.0)).sqrt() } else { 0.0 },
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// The columns of `seed_spread.parquet`, in file order.
pub const SPREAD_COLUMNS: [ColumnDef; 10] = {
    use ColumnType::*;
    [
        SCORE_COLUMNS[0],
        SCORE_COLUMNS[1],
        SCORE_COLUMNS[2],
        SCORE_COLUMNS[3],
        SCORE_COLUMNS[4],
        ColumnDef { name: spread::SEEDS, ty: U32, required: true },
        ColumnDef { name: spread::MEAN, ty: F64, required: true },
        ColumnDef { name: spread::SD, ty: F64, required: true },
        ColumnDef { name: spread::MIN, ty: F64, required: true },
        ColumnDef { name: spread::MAX, ty: F64, required: true },
    ]
};

/// The spread of every score of a seeds table ([`seeds_dataframe`]), one row per (scenario,
/// version, robot, controller, score) in the seeds table's first-seen order.
pub fn seed_spread(seeds: &DataFrame) -> Result<DataFrame> {
    require_columns(seeds, "seeds table", &SCORE_COLUMNS)?;
    let keys: Vec<Vec<String>> = SCORE_COLUMNS[..5].iter().map(|c| strings(seeds, c.name)).collect::<Result<_>>()?;
    let value = floats(seeds, score::VALUE)?;
    let mut order: Vec<Vec<&str>> = Vec::new();
    let mut groups: BTreeMap<Vec<&str>, Vec<f64>> = BTreeMap::new();
    for (i, v) in value.iter().enumerate() {
        let key: Vec<&str> = keys.iter().map(|k| k[i].as_str()).collect();
        let slot = groups.entry(key.clone()).or_default();
        if slot.is_empty() {
            order.push(key);
        }
        slot.push(*v);
    }
    let spreads: Vec<Spread> = order.iter().map(|k| Spread::of(&groups[k])).collect();
    let mut columns: Vec<Column> = (0..5)
        .map(|j| Column::new(SCORE_COLUMNS[j].name.into(), order.iter().map(|k| k[j]).collect::<Vec<&str>>()))
        .collect();
    columns.push(Column::new(spread::SEEDS.into(), spreads.iter().map(|s| s.seeds).collect::<Vec<u32>>()));
    for (name, f) in [
        (spread::MEAN, (|s: &Spread| s.mean) as fn(&Spread) -> f64),
        (spread::SD, |s| s.sd),
        (spread::MIN, |s| s.min),
        (spread::MAX, |s| s.max),
    ] {
        columns.push(Column::new(name.into(), spreads.iter().map(f).collect::<Vec<f64>>()));
    }
    Ok(DataFrame::new(order.len(), columns)?)
}

/// A seed-spread table read back: (robot, controller, score) → spread.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SeedSpread {
    /// Scenario of the table's first row (empty for an empty table).
    pub scenario: String,
    /// `(robot, controller, score key)` → its spread.
    pub spreads: BTreeMap<(String, String, String), Spread>,
}

impl SeedSpread {
    /// Read and check a `seed_spread.parquet` frame.
    pub fn from_frame(df: &DataFrame) -> Result<SeedSpread> {
        require_columns(df, "seed spread table", &SPREAD_COLUMNS)?;
        let [scenario, robot, controller, key] =
            [run::SCENARIO, run::ROBOT, run::CONTROLLER, score::SCORE].map(|c| strings(df, c));
        let (robot, controller, key) = (robot?, controller?, key?);
        let seeds: Vec<u32> = df.column(spread::SEEDS)?.u32()?.iter().map(|v| v.unwrap_or(0)).collect();
        let [mean, sd, min, max] = [spread::MEAN, spread::SD, spread::MIN, spread::MAX].map(|c| floats(df, c));
        let (mean, sd, min, max) = (mean?, sd?, min?, max?);
        let mut out = SeedSpread { scenario: scenario?.first().cloned().unwrap_or_default(), ..Default::default() };
        for i in 0..df.height() {
            let s = Spread { seeds: seeds[i], mean: mean[i], sd: sd[i], min: min[i], max: max[i] };
            out.spreads.insert((robot[i].clone(), controller[i].clone(), key[i].clone()), s);
        }
        Ok(out)
    }

    /// The spread of one score, if the table has it.
    pub fn get(&self, robot: &str, controller: &str, score: &str) -> Option<Spread> {
        self.spreads.get(&(robot.to_string(), controller.to_string(), score.to_string())).copied()
    }

    /// The most seeds any score was computed under.
    pub fn seeds(&self) -> u32 {
        self.spreads.values().map(|s| s.seeds).max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{run, runs};
    use crate::score::{score_runs, Weights};

    #[test]
    fn spread_of_known_values() {
        let s = Spread::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!((s.seeds, s.mean, s.min, s.max), (4, 2.5, 1.0, 4.0));
        assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(Spread::of(&[0.7]).sd, 0.0);
    }

    #[test]
    fn seeds_table_and_spread_round_trip() {
        let scores = |wins: u32| {
            let mut rows = vec![run("lqr", "nominal", "nominal", 0, 0, true)];
            for i in 0..4u32 {
                rows.push(run("lqr", "delay", "delay", i, 0, i < wins));
            }
            score_runs(&runs(rows), &Weights::v1()).unwrap()
        };
        let seeds = seeds_dataframe(&[(11, scores(1)), (12, scores(3))]).unwrap();
        assert_eq!(seeds.height(), 2 * scores(1).height());
        assert_eq!(seeds.get_column_names()[..2], ["seed_index", "seed"]);
        let spread = SeedSpread::from_frame(&seed_spread(&seeds).unwrap()).unwrap();
        let d = spread.get("acrobot", "lqr", "delay").unwrap();
        assert_eq!((d.seeds, d.mean, d.min, d.max), (2, 0.5, 0.25, 0.75));
        assert!((d.sd - 0.5f64.sqrt() * 0.5).abs() < 1e-15);
        assert_eq!(spread.get("acrobot", "lqr", "realai").unwrap().sd, 0.0);
        assert_eq!(spread.seeds(), 2);
        // a scores table is not a spread table: the error names the table and the column
        let err = SeedSpread::from_frame(&scores(1)).unwrap_err().to_string();
        assert!(err.contains("seed spread table") && err.contains("seeds"), "{err}");
    }
}
