//! Robustness scores (`docs/scores.md`).
//!
//! Per criterion `c` of one robot and controller, with runs `r` of success `s_r ∈ {0, 1}`:
//!
//! * `model` and `perturbation` pool all their runs: `R_c = Σ_r s_r / n` (model: all parameters ×
//!   values; perturbation: successes / draws);
//! * the other criteria score each value (a level, indexed by `value_index`) by the reference's
//!   majority rule over its repetitions — the level passes iff strictly more than half of them
//!   succeed (`2 Σ s > reps`, so 5 of 10 fails, 6 of 10 passes; with one repetition it is the run's
//!   success) — and `R_c` = passed levels / levels.
//!
//! Overall: `R = Σ_c w_c R_c / Σ_c w_c` over the criteria that ran with `w_c > 0`. With all of a
//! version's criteria run this is the reference's `0.2 Σ R_c` (v1) or `(1/6) Σ R_c` (v2); when a
//! scenario runs only some criteria it is their weighted mean. Combined: `½ (RealAI + R)`, the rule
//! inferred from the seed paper's numbers (no code in the reference combines them).

use std::collections::BTreeMap;

use polars::prelude::*;

use super::runs_table::{check_runs, strings, unknown_criterion};
use super::{ScoreError, Weights};
use crate::schema::{run, CriterionKind, Pooling, KEY_COLUMNS};

/// Criterion keys (the reference's score keys) in the canonical order of the benchmark.
pub const CRITERIA: [&str; CriterionKind::ROBUSTNESS.len()] = CriterionKind::robustness_keys();

/// The criterion of the ideal run, which supplies the performance metrics.
pub const NOMINAL: &str = CriterionKind::Nominal.key();

/// Per-criterion robustness of every (scenario, version, robot, controller) in the run table:
/// columns `scenario, version, robot, controller, criterion` (str) and `value` (f64), sorted by
/// the key columns and the criterion name. Unknown criteria are an error.
pub fn criterion_robustness(runs: &DataFrame) -> Result<DataFrame, ScoreError> {
    check_runs(runs)?;
    let criteria = runs.column(run::CRITERION)?.as_materialized_series().unique()?;
    for c in strings(&criteria.into_frame(), run::CRITERION)? {
        if CriterionKind::from_key(&c).is_none() {
            return Err(unknown_criterion(&c));
        }
    }
    // (scenario, version, robot, controller, criterion) → (parameter, value_index) → [successes, failures]
    type Levels = BTreeMap<(String, u32), [u32; 2]>;
    let mut groups: BTreeMap<[String; 5], Levels> = BTreeMap::new();
    let [scenario, version, robot, controller] = KEY_COLUMNS.map(|c| strings(runs, c));
    let (scenario, version, robot, controller) = (scenario?, version?, robot?, controller?);
    let (criterion, parameter) = (strings(runs, run::CRITERION)?, strings(runs, run::PARAMETER)?);
    let value_index = runs.column(run::VALUE_INDEX)?.u32()?;
    let success = runs.column(run::SUCCESS)?.bool()?;
    for i in 0..runs.height() {
        if CriterionKind::from_key(&criterion[i]).is_none_or(|c| c.def().pooling == Pooling::None) {
            continue;
        }
        let key = [&scenario[i], &version[i], &robot[i], &controller[i], &criterion[i]].map(|s| s.clone());
        let level = (parameter[i].clone(), value_index.get(i).unwrap_or(0));
        let counts = groups.entry(key).or_default().entry(level).or_default();
        counts[usize::from(!success.get(i).unwrap_or(false))] += 1;
    }
    let mut columns: [Vec<&str>; 5] = Default::default();
    let mut values = Vec::with_capacity(groups.len());
    for (key, levels) in &groups {
        let pooling = CriterionKind::from_key(&key[4]).expect("grouped above").def().pooling;
        let counts: Vec<[u32; 2]> = levels.values().copied().collect();
        for (c, k) in columns.iter_mut().zip(key) {
            c.push(k);
        }
        values.push(criterion_score(pooling, &counts));
    }
    let names = KEY_COLUMNS.iter().chain(&[run::CRITERION]);
    let mut out: Vec<Column> = names.zip(columns).map(|(name, c)| Column::new((*name).into(), c)).collect();
    let height = values.len();
    out.push(Column::new(run::VALUE.into(), values));
    Ok(DataFrame::new(height, out)?)
}

/// A criterion score from per-group `[successes, failures]`: majority → passed groups / groups;
/// pooled → successes / runs.
pub(crate) fn criterion_score(pooling: Pooling, groups: &[[u32; 2]]) -> f64 {
    match pooling {
        Pooling::Majority => groups.iter().filter(|g| 2 * g[0] > g[0] + g[1]).count() as f64 / groups.len() as f64,
        _ => {
            let (s, n) = groups.iter().fold((0u32, 0u32), |(s, n), g| (s + g[0], n + g[0] + g[1]));
            s as f64 / n as f64
        }
    }
}

/// Overall robustness `Σ w_c R_c / Σ w_c` over the given `(criterion, R_c)` with `w_c > 0`;
/// `None` when no weighted criterion is among them.
pub fn overall_robustness(scores: &[(&str, f64)], weights: &Weights) -> Option<f64> {
    let (num, den) = scores
        .iter()
        .map(|(c, r)| (weights.robustness_weight(c), *r))
        .filter(|(w, _)| *w > 0.0)
        .fold((0.0, 0.0), |(n, d), (w, r)| (n + w * r, d + w));
    (den > 0.0).then(|| num / den)
}

/// Combined competition score `½ (RealAI + robustness)` (inferred from the seed paper).
pub fn combined_score(realai: f64, robustness: f64) -> f64 {
    0.5 * (realai + robustness)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{run, runs};

    fn scores_of(df: &DataFrame) -> Vec<(String, String, f64)> {
        let c = strings(df, "controller").unwrap();
        let k = strings(df, "criterion").unwrap();
        let v = df.column("value").unwrap().f64().unwrap().into_no_null_iter().collect::<Vec<_>>();
        c.into_iter().zip(k).zip(v).map(|((c, k), v)| (c, k, v)).collect()
    }

    #[test]
    fn majority_rule_five_of_ten_fails_six_of_ten_passes() {
        // u_noise: level 0 has 6/10 successes (passes), level 1 5/10 (fails), level 2 10/10
        let mut rows = Vec::new();
        for (level, wins) in [(0u32, 6), (1, 5), (2, 10)] {
            for rep in 0..10u32 {
                rows.push(run("lqr", "u_noise", "u_noise", level, rep, rep < wins));
            }
        }
        let df = criterion_robustness(&runs(rows)).unwrap();
        assert_eq!(scores_of(&df), vec![("lqr".into(), "u_noise".into(), 2.0 / 3.0)]);
    }

    #[test]
    fn model_pools_parameters_and_values_and_perturbation_is_a_fraction() {
        let mut rows = Vec::new();
        // 2 parameters × 3 values, 4 of 6 successes → 4/6 (a per-parameter majority would differ)
        for (p, wins) in [("m2", [true, true, true]), ("I2", [false, true, false])] {
            for (i, s) in wins.into_iter().enumerate() {
                rows.push(run("lqr", "model", p, i as u32, 0, s));
            }
        }
        // perturbation: 50 draws, 39 successes, value_index = repetition
        for d in 0..50u32 {
            rows.push(run("lqr", "perturbation", "perturbation", d, d, d < 39));
        }
        rows.push(run("lqr", "nominal", "nominal", 0, 0, true));
        let got = scores_of(&criterion_robustness(&runs(rows)).unwrap());
        assert_eq!(got, vec![("lqr".into(), "model".into(), 4.0 / 6.0), ("lqr".into(), "perturbation".into(), 0.78)]);
    }

    #[test]
    fn single_repetition_criteria_count_successes_and_controllers_stay_apart() {
        let mut rows = Vec::new();
        for i in 0..21u32 {
            rows.push(run("a", "delay", "delay", i, 0, i < 5));
            rows.push(run("b", "delay", "delay", i, 0, i < 16));
        }
        let got = scores_of(&criterion_robustness(&runs(rows)).unwrap());
        assert_eq!(got, vec![("a".into(), "delay".into(), 5.0 / 21.0), ("b".into(), "delay".into(), 16.0 / 21.0)]);
    }

    #[test]
    fn unknown_criterion_is_an_error_naming_it() {
        let e = criterion_robustness(&runs(vec![run("a", "dealy", "dealy", 0, 0, true)])).unwrap_err();
        assert!(e.to_string().contains("unknown criterion `dealy`"), "{e}");
        // every accepted key is listed, the ones without a robustness score too
        for key in CriterionKind::all_keys() {
            assert!(e.to_string().contains(&format!("`{key}`")), "{key} missing from: {e}");
        }
    }

    #[test]
    fn overall_reproduces_the_published_acrobot_v2_tvlqr_row() {
        // cross-check with the published scores.yml of acrobot v2 TVLQR → 0.6070
        let s = [
            ("delay", 0.23809523809523808),
            ("measurement_noise", 0.19047619047619047),
            ("model", 0.48095238095238096),
            ("perturbation", 0.78),
            ("u_noise", 1.0),
            ("u_responsiveness", 0.9523809523809523),
        ];
        let r = overall_robustness(&s, &Weights::v2()).unwrap();
        let exact = s.iter().map(|(_, v)| v).sum::<f64>() / 6.0;
        assert!((r - exact).abs() < 1e-15);
        assert_eq!(format!("{r:.3}"), "0.607");
        // v1 ignores perturbation: acrobot v1 TVLQR 59.0/95.2/100/100/76.2 → 0.861
        let v1 = [
            ("model", 0.590),
            ("measurement_noise", 0.952),
            ("u_noise", 1.0),
            ("u_responsiveness", 1.0),
            ("delay", 0.762),
            ("perturbation", 0.0),
        ];
        assert_eq!(format!("{:.3}", overall_robustness(&v1, &Weights::v1()).unwrap()), "0.861");
    }

    #[test]
    fn overall_of_a_partial_run_is_the_weighted_mean_and_none_without_weighted_criteria() {
        let r = overall_robustness(&[("delay", 0.5), ("model", 1.0)], &Weights::v1()).unwrap();
        assert!((r - 0.75).abs() < 1e-15, "{r}");
        assert_eq!(overall_robustness(&[("perturbation", 0.5)], &Weights::v1()), None);
        assert_eq!(overall_robustness(&[], &Weights::v2()), None);
        assert!((combined_score(0.801, 0.916) - 0.8585).abs() < 1e-15);
    }
}
