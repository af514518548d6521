//! 95 % intervals of the robustness scores (`docs/scores.md`, "Intervals"): a percentile
//! bootstrap that resamples what is random in a criterion and keeps what is fixed.
//!
//! * noise criteria (`measurement_noise`, `u_noise`): the repetitions of each level, independently
//!   per level; a resample of a level's `n` runs with `s` successes has `s* ~ Binomial(n, s/n)`
//!   successes (the same distribution as drawing `n` runs with replacement), and the level passes
//!   by the majority rule `2 s* > n`;
//! * `perturbation`: the draws, all pooled: `s* ~ Binomial(n, s/n)`, score `s*/n`;
//! * grid criteria (`model`, `u_responsiveness`, `delay`): one run per grid value, nothing
//!   sampled, so nothing is resampled and the interval is `[R_c, R_c]`.
//!
//! Resample `r` of the overall robustness combines resample `r` of every criterion,
//! `R*_r = Σ_c w_c R*_{c,r} / Σ_c w_c`. Each criterion draws from its own stream,
//! `ci/<robot>/<criterion>` of the scenario seed — the same for every controller of the robot, so
//! identical runs get identical intervals, and an interval never depends on which other intervals
//! are computed.

use super::bootstrap::{percentile_interval, Bootstrap, CountResampler};
use super::outcomes::Level;
use super::robustness::criterion_score;
use super::{overall_robustness, Weights};
use crate::schema::CriterionKind;

/// What is random in a criterion's runs, and so what its bootstrap resamples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// One run per grid value, no random draw: nothing is resampled (zero-width interval).
    Grid,
    /// Seeded repetitions at each level: resampled within each level.
    WithinLevel,
    /// Independent random draws (one run each): resampled as one pool.
    Draws,
}

impl Sampling {
    /// The sampling of a robustness criterion.
    pub fn of(kind: CriterionKind) -> Sampling {
        match kind {
            CriterionKind::MeasurementNoise | CriterionKind::UNoise => Sampling::WithinLevel,
            CriterionKind::Perturbation => Sampling::Draws,
            _ => Sampling::Grid,
        }
    }

    /// Whether anything in the criterion is random.
    pub fn sampled(self) -> bool {
        self != Sampling::Grid
    }
}

/// The groups a criterion is resampled in: counts of `K` cells per group (`[successes,
/// failures]` for one controller; the four success pairs for two).
pub(crate) fn groups<const K: usize>(sampling: Sampling, levels: &[[u32; K]]) -> Vec<[u32; K]> {
    match sampling {
        Sampling::Draws => {
            vec![levels.iter().fold([0u32; K], |mut acc, l| {
                (0..K).for_each(|i| acc[i] += l[i]);
                acc
            })]
        }
        _ => levels.to_vec(),
    }
}

/// The bootstrap of one controller's criterion: `None` for a grid criterion (fixed), else the
/// `resamples` resampled scores.
fn criterion_resamples(kind: CriterionKind, levels: &[Level], b: &Bootstrap, stream: &str) -> Option<Vec<f64>> {
    let sampling = Sampling::of(kind);
    if !sampling.sampled() || b.resamples == 0 {
        return None;
    }
    let counts: Vec<[u32; 2]> = levels.iter().map(Level::counts).collect();
    let groups = groups(sampling, &counts);
    let pooling = kind.def().pooling;
    let mut rng = b.rng(stream);
    let resamplers: Vec<CountResampler<2>> = groups.iter().map(|g| CountResampler::new(*g)).collect();
    let mut resample = groups.clone();
    Some(
        (0..b.resamples)
            .map(|_| {
                for (r, g) in resample.iter_mut().zip(&resamplers) {
                    *r = g.draw(&mut rng);
                }
                criterion_score(pooling, &resample)
            })
            .collect(),
    )
}

/// Point value and interval of each criterion of one controller, and of its overall robustness.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerIntervals {
    /// `(criterion, value, (ci_low, ci_high))` in canonical order.
    pub criteria: Vec<(CriterionKind, f64, (f64, f64))>,
    /// Overall robustness and its interval, when a weighted criterion ran.
    pub overall: Option<(f64, (f64, f64))>,
}

/// The intervals of one controller's robustness scores from its levels (`criteria`, as
/// [`super::RunOutcomes::criteria`] gives them), with the streams named after `robot`.
pub fn controller_intervals(
    criteria: &std::collections::BTreeMap<CriterionKind, Vec<Level>>,
    robot: &str,
    weights: &Weights,
) -> ControllerIntervals {
    let b = &weights.bootstrap;
    let mut out = ControllerIntervals { criteria: Vec::new(), overall: None };
    let mut resampled: Vec<(&'static str, f64, Option<Vec<f64>>)> = Vec::new();
    for (kind, levels) in criteria {
        let counts: Vec<[u32; 2]> = levels.iter().map(Level::counts).collect();
        let value = criterion_score(kind.def().pooling, &groups(Sampling::of(*kind), &counts));
        let stream = format!("ci/{robot}/{}", kind.key());
        let values = criterion_resamples(*kind, levels, b, &stream);
        // sorted on a copy: resample r of every criterion must stay aligned for the overall score
        let interval = values.as_ref().map_or((value, value), |v| percentile_interval(&mut v.clone()));
        out.criteria.push((*kind, value, interval));
        resampled.push((kind.key(), value, values));
    }
    let pairs: Vec<(&str, f64)> = resampled.iter().map(|(c, v, _)| (*c, *v)).collect();
    if let Some(overall) = overall_robustness(&pairs, weights) {
        let interval = if resampled.iter().any(|(c, _, v)| v.is_some() && weights.robustness_weight(c) > 0.0) {
            let mut values: Vec<f64> = (0..b.resamples)
                .map(|r| {
                    let pairs: Vec<(&str, f64)> =
                        resampled.iter().map(|(c, v, s)| (*c, s.as_ref().map_or(*v, |s| s[r]))).collect();
                    overall_robustness(&pairs, weights).expect("the same criteria as the point value")
                })
                .collect();
            percentile_interval(&mut values)
        } else {
            (overall, overall)
        };
        out.overall = Some((overall, interval));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::outcomes::RunOutcome;

    fn level(index: u32, successes: u32, reps: u32) -> Level {
        let runs = (0..reps).map(|r| RunOutcome { repetition: r, seed: r as u64, success: r < successes }).collect();
        Level { parameter: "p".into(), value_index: index, runs }
    }

    #[test]
    fn grid_criteria_have_zero_width_and_noise_criteria_spread() {
        let mut criteria = std::collections::BTreeMap::new();
        criteria.insert(CriterionKind::Delay, (0..21).map(|i| level(i, (i < 16) as u32, 1)).collect::<Vec<_>>());
        let wins = [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 7, 6, 6, 5, 5, 4, 3, 2, 1, 0, 0];
        let noise: Vec<Level> = wins.iter().enumerate().map(|(i, w)| level(i as u32, *w, 10)).collect();
        criteria.insert(CriterionKind::MeasurementNoise, noise);
        let w = Weights::v1();
        let got = controller_intervals(&criteria, "acrobot", &w);
        let (kind, value, ci) = got.criteria[0];
        assert_eq!((kind, value), (CriterionKind::MeasurementNoise, 13.0 / 21.0));
        assert!(ci.0 < value && value < ci.1, "{ci:?} {value}");
        let (kind, delay, dci) = got.criteria[1];
        assert_eq!(kind, CriterionKind::Delay);
        assert_eq!((delay, dci), (16.0 / 21.0, (16.0 / 21.0, 16.0 / 21.0)), "grid: zero width, not faked");
        // overall = (noise + delay) / 2 with delay fixed: the noise interval, halved and shifted
        let (overall, oci) = got.overall.unwrap();
        assert!((overall - 0.5 * (value + delay)).abs() < 1e-15);
        assert!((oci.0 - 0.5 * (ci.0 + delay)).abs() < 1e-12 && (oci.1 - 0.5 * (ci.1 + delay)).abs() < 1e-12);
        // reproducible, and independent of which other criteria are computed
        assert_eq!(controller_intervals(&criteria, "acrobot", &w), got);
        criteria.remove(&CriterionKind::Delay);
        assert_eq!(controller_intervals(&criteria, "acrobot", &w).criteria[0], got.criteria[0]);
    }

    #[test]
    fn perturbation_draws_are_pooled() {
        let mut criteria = std::collections::BTreeMap::new();
        criteria.insert(CriterionKind::Perturbation, (0..50).map(|d| level(d, (d < 39) as u32, 1)).collect());
        let got = controller_intervals(&criteria, "acrobot", &Weights::v2());
        let (_, value, (lo, hi)) = got.criteria[0];
        assert_eq!(value, 0.78);
        // binomial standard error √(0.78 · 0.22 / 50) ≈ 0.059: a ±1.96 σ interval ≈ [0.66, 0.90]
        assert!((0.62..0.72).contains(&lo) && (0.86..0.94).contains(&hi), "{lo} {hi}");
        assert_eq!(got.overall.map(|o| o.0), Some(0.78));
    }
}
