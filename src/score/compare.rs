//! Paired comparison of two controllers on the same runs (`docs/scores.md`, "Comparing two
//! controllers").
//!
//! Runs pair when they share robot, criterion, parameter, value index, repetition and seed — every
//! controller meets the same draws, so a pair differs only by the controller. Per criterion: the
//! score difference `R_c(A) − R_c(B)` with a paired bootstrap interval (the pairs of each level,
//! or the pooled draws, resampled together, [`super::intervals`]'s rules: grid criteria are fixed),
//! the discordant counts (A succeeds and B fails, and the reverse), and for the sampled criteria
//! McNemar's exact p-value on them. Overall: the difference of the overall robustness over the
//! criteria both ran, resample `r` combining resample `r` of each criterion. Streams:
//! `compare/<robot>/<A>/<B>/<criterion>` of the bootstrap seed.

use std::collections::BTreeMap;

use super::bootstrap::{percentile_interval, Bootstrap, CountResampler};
use super::intervals::{groups, Sampling};
use super::mcnemar::mcnemar_exact;
use super::outcomes::{Level, RunOutcomes};
use super::robustness::criterion_score;
use super::{overall_robustness, Weights};
use crate::schema::{CriterionKind, Pooling};

/// Why two controllers could not be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// The robot asked for has no runs in the table.
    #[error("unknown robot `{robot}`; the runs have {known}")]
    UnknownRobot {
        /// The robot asked for.
        robot: String,
        /// The runs' robots, quoted and comma-separated (`none` for an empty table).
        known: String,
    },
    /// A controller has no runs on the chosen robot (or, without one, on any robot the other
    /// controller ran).
    #[error("unknown controller `{controller}`{on}; the runs have {known}")]
    UnknownController {
        /// The controller not found.
        controller: String,
        /// Where it was looked for (`` on robot `r` ``, `` on the robots of `x` ``), or empty.
        on: String,
        /// The controllers of the robots looked at, quoted and comma-separated.
        known: String,
    },
    /// The runs come from more than one scenario (listed); a comparison needs one.
    #[error("the runs hold several scenarios ({0}); compare controllers within one")]
    SeveralScenarios(String),
    /// Runs of one controller have no partner run of the other with the same parameter, value
    /// index, repetition and seed (the two ran different plans or seeds).
    #[error("robot `{robot}`, criterion `{criterion}`: {count} run(s) of `{controller}` have no run of `{other}` with the same level, repetition and seed")]
    Unpaired {
        /// Robot of the runs.
        robot: String,
        /// Criterion key of the runs.
        criterion: String,
        /// The controller whose runs lack a partner.
        controller: String,
        /// The other controller.
        other: String,
        /// How many of its runs lack a partner.
        count: usize,
    },
    /// The two controllers ran no robustness criterion in common on the robot.
    #[error("robot `{robot}`: `{a}` and `{b}` have no robustness criterion in common")]
    NothingInCommon {
        /// Robot of the runs.
        robot: String,
        /// Controller A.
        a: String,
        /// Controller B.
        b: String,
    },
}

/// One criterion of a [`Comparison`].
#[derive(Debug, Clone, PartialEq)]
pub struct CriterionComparison {
    /// The compared criterion.
    pub criterion: CriterionKind,
    /// Whether the criterion samples anything (noise, perturbation); grid criteria do not.
    pub sampled: bool,
    /// A's robustness score of the criterion on the paired runs.
    pub score_a: f64,
    /// B's robustness score of the criterion on the same runs.
    pub score_b: f64,
    /// `score_a − score_b`.
    pub difference: f64,
    /// 95 % paired percentile-bootstrap interval of the difference (zero width for grid criteria).
    pub interval: (f64, f64),
    /// Pairs where A succeeds and B fails.
    pub a_only: u32,
    /// Pairs where B succeeds and A fails.
    pub b_only: u32,
    /// Paired runs: same parameter, value index, repetition and seed for both controllers.
    pub pairs: u32,
    /// McNemar's exact p-value on the discordant pairs (sampled criteria only).
    pub p_value: Option<f64>,
}

/// The overall robustness of a [`Comparison`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverallComparison {
    /// A's overall robustness over the criteria both ran, under the robustness weights.
    pub score_a: f64,
    /// B's overall robustness over the same criteria.
    pub score_b: f64,
    /// `score_a − score_b`.
    pub difference: f64,
    /// 95 % paired percentile-bootstrap interval of the difference (zero width when no weighted
    /// criterion is sampled).
    pub interval: (f64, f64),
}

impl OverallComparison {
    /// Whether the difference is significant at the 5 % level: its 95 % interval excludes 0.
    pub fn significant(&self) -> bool {
        self.interval.0 > 0.0 || self.interval.1 < 0.0
    }
}

/// Controller A against B on one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Scenario of the runs.
    pub scenario: String,
    /// Robot the two controllers were compared on.
    pub robot: String,
    /// Controller A (named first).
    pub a: String,
    /// Controller B.
    pub b: String,
    /// The criteria both ran, in canonical order.
    pub criteria: Vec<CriterionComparison>,
    /// Over the criteria both ran; `None` without a weighted one.
    pub overall: Option<OverallComparison>,
    /// Criteria only one of the two ran (not compared).
    pub skipped: Vec<CriterionKind>,
}

/// Pair cells `[both, A only, B only, neither]` of each level; error on runs without a partner.
fn pair_cells(
    robot: &str,
    kind: CriterionKind,
    a: (&str, &[Level]),
    b: (&str, &[Level]),
) -> Result<Vec<[u32; 4]>, CompareError> {
    let index = |levels: &[Level]| -> BTreeMap<(String, u32, u32, u64), bool> {
        levels
            .iter()
            .flat_map(|l| {
                l.runs.iter().map(move |r| ((l.parameter.clone(), l.value_index, r.repetition, r.seed), r.success))
            })
            .collect()
    };
    let (ia, ib) = (index(a.1), index(b.1));
    for ((name, this), (other, that)) in [((a.0, &ia), (b.0, &ib)), ((b.0, &ib), (a.0, &ia))] {
        let count = this.keys().filter(|k| !that.contains_key(*k)).count();
        if count > 0 {
            return Err(CompareError::Unpaired {
                robot: robot.to_string(),
                criterion: kind.key().to_string(),
                controller: name.to_string(),
                other: other.to_string(),
                count,
            });
        }
    }
    let mut levels: BTreeMap<(String, u32), [u32; 4]> = BTreeMap::new();
    for (k, sa) in &ia {
        let sb = ib[k];
        let cell = match (*sa, sb) {
            (true, true) => 0,
            (true, false) => 1,
            (false, true) => 2,
            (false, false) => 3,
        };
        levels.entry((k.0.clone(), k.1)).or_default()[cell] += 1;
    }
    Ok(levels.into_values().collect())
}

/// `(score of A, score of B)` from pair cells.
fn scores(pooling: Pooling, groups: &[[u32; 4]]) -> (f64, f64) {
    let split = |g: &[u32; 4]| ([g[0] + g[1], g[2] + g[3]], [g[0] + g[2], g[1] + g[3]]);
    let (a, b): (Vec<[u32; 2]>, Vec<[u32; 2]>) = groups.iter().map(split).unzip();
    (criterion_score(pooling, &a), criterion_score(pooling, &b))
}

/// Compare controller `a` with `b` on `robot` (all robots where both ran when `None`), with the
/// weights' bootstrap and robustness weights.
pub fn compare(
    outcomes: &RunOutcomes,
    robot: Option<&str>,
    a: &str,
    b: &str,
    weights: &Weights,
) -> Result<Vec<Comparison>, CompareError> {
    let mut scenarios: Vec<&str> = outcomes.keys().map(|k| k.0.as_str()).collect();
    scenarios.dedup();
    if scenarios.len() > 1 {
        return Err(CompareError::SeveralScenarios(scenarios.join(", ")));
    }
    let robots: Vec<&str> = {
        let mut r: Vec<&str> = outcomes.keys().map(|k| k.1.as_str()).collect();
        r.sort();
        r.dedup();
        r
    };
    let list = |v: &[&str]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", ")
        }
    };
    if let Some(r) = robot {
        if !robots.contains(&r) {
            return Err(CompareError::UnknownRobot { robot: r.to_string(), known: list(&robots) });
        }
    }
    let controllers_of =
        |r: &str| -> Vec<&str> { outcomes.keys().filter(|k| k.1 == r).map(|k| k.2.as_str()).collect() };
    let on = |r: Option<&str>| r.map_or(String::new(), |r| format!(" on robot `{r}`"));
    let chosen: Vec<&str> = robot.map_or_else(|| robots.clone(), |r| vec![r]);
    let mut all: Vec<&str> = chosen.iter().flat_map(|r| controllers_of(r)).collect();
    all.sort();
    all.dedup();
    for c in [a, b] {
        if !all.contains(&c) {
            return Err(CompareError::UnknownController {
                controller: c.to_string(),
                on: on(robot),
                known: list(&all),
            });
        }
    }
    let both: Vec<&str> =
        chosen.into_iter().filter(|r| controllers_of(r).contains(&a) && controllers_of(r).contains(&b)).collect();
    if both.is_empty() {
        let missing = if robots.iter().any(|r| controllers_of(r).contains(&a)) { b } else { a };
        return Err(CompareError::UnknownController {
            controller: missing.to_string(),
            on: format!(" on the robots of `{}`", if missing == a { b } else { a }),
            known: list(&all),
        });
    }
    let scenario = scenarios.first().copied().unwrap_or_default();
    both.into_iter().map(|r| compare_on(outcomes, scenario, r, a, b, weights)).collect()
}

/// One criterion in a comparison: key, score of A, score of B, and the resampled (A, B) scores (`None`
/// when nothing is sampled).
type CriterionDraws = (&'static str, f64, f64, Option<Vec<(f64, f64)>>);

/// [`compare`] on one robot that both controllers ran.
pub fn compare_on(
    outcomes: &RunOutcomes,
    scenario: &str,
    robot: &str,
    a: &str,
    b: &str,
    weights: &Weights,
) -> Result<Comparison, CompareError> {
    let empty = BTreeMap::new();
    let ca = outcomes.criteria(scenario, robot, a).unwrap_or(&empty);
    let cb = outcomes.criteria(scenario, robot, b).unwrap_or(&empty);
    let boot: &Bootstrap = &weights.bootstrap;
    let mut out = Comparison {
        scenario: scenario.to_string(),
        robot: robot.to_string(),
        a: a.to_string(),
        b: b.to_string(),
        criteria: Vec::new(),
        overall: None,
        skipped: ca.keys().chain(cb.keys()).filter(|k| !(ca.contains_key(k) && cb.contains_key(k))).copied().collect(),
    };
    out.skipped.sort();
    out.skipped.dedup();
    let mut resampled: Vec<CriterionDraws> = Vec::new();
    for (kind, la) in ca {
        let Some(lb) = cb.get(kind) else { continue };
        let cells = pair_cells(robot, *kind, (a, la), (b, lb))?;
        let sampling = Sampling::of(*kind);
        let pooling = kind.def().pooling;
        let groups = groups(sampling, &cells);
        let (score_a, score_b) = scores(pooling, &groups);
        let draws = (sampling.sampled() && boot.resamples > 0).then(|| {
            let mut rng = boot.rng(&format!("compare/{robot}/{a}/{b}/{}", kind.key()));
            let resamplers: Vec<CountResampler<4>> = groups.iter().map(|g| CountResampler::new(*g)).collect();
            let mut resample = groups.clone();
            (0..boot.resamples)
                .map(|_| {
                    for (r, g) in resample.iter_mut().zip(&resamplers) {
                        *r = g.draw(&mut rng);
                    }
                    scores(pooling, &resample)
                })
                .collect::<Vec<_>>()
        });
        let difference = score_a - score_b;
        let interval = match &draws {
            Some(d) => percentile_interval(&mut d.iter().map(|(x, y)| x - y).collect::<Vec<_>>()),
            None => (difference, difference),
        };
        let total = cells.iter().fold([0u32; 4], |mut t, c| {
            (0..4).for_each(|i| t[i] += c[i]);
            t
        });
        out.criteria.push(CriterionComparison {
            criterion: *kind,
            sampled: sampling.sampled(),
            score_a,
            score_b,
            difference,
            interval,
            a_only: total[1],
            b_only: total[2],
            pairs: total.iter().sum(),
            p_value: sampling.sampled().then(|| mcnemar_exact(total[1] as u64, total[2] as u64)),
        });
        resampled.push((kind.key(), score_a, score_b, draws));
    }
    if out.criteria.is_empty() {
        return Err(CompareError::NothingInCommon { robot: robot.to_string(), a: a.to_string(), b: b.to_string() });
    }
    let overall_of = |pick: &dyn Fn(&CriterionDraws) -> f64| {
        let pairs: Vec<(&str, f64)> = resampled.iter().map(|c| (c.0, pick(c))).collect();
        overall_robustness(&pairs, weights)
    };
    if let (Some(oa), Some(ob)) = (overall_of(&|c| c.1), overall_of(&|c| c.2)) {
        let difference = oa - ob;
        let sampled = resampled.iter().any(|c| c.3.is_some() && weights.robustness_weight(c.0) > 0.0);
        let interval = if sampled {
            let mut d: Vec<f64> = (0..boot.resamples)
                .map(|r| {
                    let at = |c: &CriterionDraws, first: bool| {
                        c.3.as_ref().map_or(if first { c.1 } else { c.2 }, |d| if first { d[r].0 } else { d[r].1 })
                    };
                    let a = overall_of(&|c| at(c, true)).expect("same criteria");
                    let b = overall_of(&|c| at(c, false)).expect("same criteria");
                    a - b
                })
                .collect();
            percentile_interval(&mut d)
        } else {
            (difference, difference)
        };
        out.overall = Some(OverallComparison { score_a: oa, score_b: ob, difference, interval });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{run, runs};

    fn table() -> RunOutcomes {
        let mut rows = Vec::new();
        for (k, wins_delay, noise) in
            [("a", 16u32, [10u32, 9, 8, 7, 6, 6, 5, 3]), ("b", 12, [10, 10, 9, 5, 4, 3, 1, 0])]
        {
            for i in 0..21u32 {
                rows.push(run(k, "delay", "delay", i, 0, i < wins_delay));
            }
            for (level, w) in noise.iter().enumerate() {
                for rep in 0..10u32 {
                    rows.push(run(k, "u_noise", "u_noise", level as u32, rep, rep < *w));
                }
            }
        }
        RunOutcomes::from_runs(&runs(rows)).unwrap()
    }

    #[test]
    fn a_controller_against_itself_differs_by_nothing() {
        let t = table();
        let c = &compare(&t, Some("acrobot"), "a", "a", &Weights::v1()).unwrap()[0];
        for k in &c.criteria {
            assert_eq!((k.difference, k.interval, k.a_only, k.b_only), (0.0, (0.0, 0.0), 0, 0), "{k:?}");
        }
        assert_eq!(c.criteria[0].p_value, Some(1.0), "u_noise is sampled");
        assert_eq!(c.criteria[1].p_value, None, "delay is a grid");
        let o = c.overall.unwrap();
        assert_eq!((o.difference, o.interval, o.significant()), (0.0, (0.0, 0.0), false));
    }

    #[test]
    fn grid_counts_are_exact_and_noise_is_tested() {
        let t = table();
        let c = &compare(&t, None, "a", "b", &Weights::v1()).unwrap()[0];
        let noise = &c.criteria[0];
        assert_eq!(noise.criterion, CriterionKind::UNoise);
        // levels pass (a): 10 9 8 7 6 6 → 6 of 8; (b): 10 10 9 → 3 of 8
        assert_eq!((noise.score_a, noise.score_b), (6.0 / 8.0, 3.0 / 8.0));
        // per level, A's successes are reps < wa, B's reps < wb: discordant |wa − wb|, A only where wa > wb
        assert_eq!((noise.a_only, noise.b_only, noise.pairs), (2 + 2 + 3 + 4 + 3, 1 + 1, 80));
        assert!((noise.p_value.unwrap() - mcnemar_exact(14, 2)).abs() < 1e-15);
        assert!(noise.interval.0 <= noise.difference && noise.difference <= noise.interval.1);
        let delay = &c.criteria[1];
        assert_eq!((delay.a_only, delay.b_only, delay.pairs, delay.p_value), (4, 0, 21, None));
        assert_eq!(delay.interval, (4.0 / 21.0, 4.0 / 21.0));
        let o = c.overall.unwrap();
        assert!((o.difference - 0.5 * (3.0 / 8.0 + 4.0 / 21.0)).abs() < 1e-12);
        assert!(o.significant(), "{o:?}");
        // reversed: the negated difference
        let r = &compare(&t, None, "b", "a", &Weights::v1()).unwrap()[0];
        assert_eq!(r.criteria[1].difference, -delay.difference);
        assert_eq!((r.criteria[0].a_only, r.criteria[0].b_only), (2, 14));
    }

    #[test]
    fn unknown_names_and_unpaired_runs_are_errors() {
        let t = table();
        let e = compare(&t, Some("pendubot"), "a", "b", &Weights::v1()).unwrap_err().to_string();
        assert_eq!(e, "unknown robot `pendubot`; the runs have `acrobot`");
        let e = compare(&t, None, "a", "zz", &Weights::v1()).unwrap_err().to_string();
        assert_eq!(e, "unknown controller `zz`; the runs have `a`, `b`");
        let mut rows = vec![run("a", "delay", "delay", 0, 0, true), run("b", "delay", "delay", 0, 0, true)];
        rows[1].seed = 99;
        let e = compare(&RunOutcomes::from_runs(&runs(rows)).unwrap(), None, "a", "b", &Weights::v1()).unwrap_err();
        assert!(e.to_string().contains("1 run(s) of `a` have no run of `b`"), "{e}");
    }
}
