//! Coverage of the score intervals on synthetic data with a known truth (`docs/scores.md`,
//! "Intervals"): over seeded trials, the 95 % interval must cover the true value in 93–97 % of
//! them, for (a) a success fraction of 210 Bernoulli(0.8) runs and (b) the majority-rule score of
//! 21 levels × 10 repetitions with known per-level rates.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use dpbench::schema::CriterionKind;
use dpbench::score::{controller_intervals, Bootstrap, Level, RunOutcome, Weights};

const TRIALS: u64 = 1000;

/// P(Binomial(n, p) > n / 2): the probability that a level passes the majority rule.
fn majority_probability(n: u32, p: f64) -> f64 {
    let mut binom = 1.0; // C(n, k)
    let mut total = 0.0;
    for k in 0..=n {
        if 2 * k > n {
            total += binom * p.powi(k as i32) * (1.0 - p).powi((n - k) as i32);
        }
        binom = binom * (n - k) as f64 / (k + 1) as f64;
    }
    total
}

/// One trial: levels with `reps` runs each, run `r` of level `l` a success with probability `p[l]`.
fn draw_levels(rng: &mut ChaCha8Rng, p: &[f64], reps: u32) -> Vec<Level> {
    p.iter()
        .enumerate()
        .map(|(l, p)| Level {
            parameter: "x".into(),
            value_index: l as u32,
            runs: (0..reps)
                .map(|r| RunOutcome { repetition: r, seed: r as u64, success: rng.random_bool(*p) })
                .collect(),
        })
        .collect()
}

/// The fraction of trials whose interval of `kind` covers `truth`, with the default resamples.
fn coverage(kind: CriterionKind, p: &[f64], reps: u32, truth: f64, name: &str) -> f64 {
    let (mut covered, mut outside) = (0, 0);
    for trial in 0..TRIALS {
        let seed = dpbench::seed::derive(dpbench::seed::hash_str(name), &[trial]);
        let mut rng = ChaCha8Rng::seed_from_u64(dpbench::seed::stream(seed, "data"));
        let mut criteria = BTreeMap::new();
        criteria.insert(kind, draw_levels(&mut rng, p, reps));
        let mut weights = Weights::v2();
        weights.bootstrap = Bootstrap { seed, ..Bootstrap::default() };
        let got = controller_intervals(&criteria, "acrobot", &weights);
        let (_, value, (lo, hi)) = got.criteria[0];
        assert!(lo <= hi && (0.0..=1.0).contains(&lo) && hi <= 1.0, "{lo} {hi}");
        covered += u32::from(lo <= truth && truth <= hi);
        outside += u32::from(!(lo <= value && value <= hi));
    }
    println!("{name}: the estimate lies outside its percentile interval in {outside} of {TRIALS} trials");
    covered as f64 / TRIALS as f64
}

#[test]
fn a_success_fraction_of_210_bernoulli_runs() {
    // perturbation pools its draws: 210 draws with success probability 0.8
    let c = coverage(CriterionKind::Perturbation, &[0.8; 210], 1, 0.8, "a");
    println!("coverage (a), 210 Bernoulli(0.8): {:.1} %", 100.0 * c);
    assert!((0.93..=0.97).contains(&c), "coverage {c}");
}

/// Per-level success rates of a real noise curve: acrobot `sac_lqr` under velocity noise in the
/// shipped robustness scenario (its observed fractions of 10 repetitions).
const SAC_VELOCITY_NOISE: [f64; 21] =
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.6, 0.8, 0.5, 0.3, 0.1, 0.2, 0.1, 0.1];

#[test]
fn the_majority_rule_score_of_21_levels_of_10_repetitions() {
    let truth = SAC_VELOCITY_NOISE.iter().map(|p| majority_probability(10, *p)).sum::<f64>() / 21.0;
    assert!((truth - 0.7158).abs() < 1e-4, "{truth}");
    let c = coverage(CriterionKind::MeasurementNoise, &SAC_VELOCITY_NOISE, 10, truth, "b");
    println!("coverage (b), 21 levels × 10 repetitions, majority rule: {:.1} %", 100.0 * c);
    assert!((0.93..=0.97).contains(&c), "coverage {c}");
}

/// Other per-level profiles (`cargo test --release --test all score_intervals:: --
/// --ignored --nocapture`): the percentile interval never undercovers; where it errs it is conservative.
#[test]
#[ignore]
fn coverage_over_other_profiles() {
    let logistic = |centre: f64, scale: f64| -> Vec<f64> {
        (0..21).map(|l| 1.0 / (1.0 + ((l as f64 - centre) / scale).exp())).collect()
    };
    let profiles: Vec<(&str, Vec<f64>)> = vec![
        ("logistic, centre 10, scale 1", logistic(10.0, 1.0)),
        ("logistic, centre 12, scale 1.5", logistic(12.0, 1.5)),
        ("logistic, centre 8, scale 3", logistic(8.0, 3.0)),
        ("linear 1 → 0", (0..21).map(|l| 1.0 - l as f64 / 20.0).collect()),
        ("flat 0.7", vec![0.7; 21]),
        (
            "acrobot sac_lqr torque noise",
            vec![
                1.0, 1.0, 0.9, 0.8, 0.9, 1.0, 0.7, 0.9, 0.7, 0.8, 0.9, 0.7, 0.5, 0.8, 0.7, 0.6, 0.6, 0.8, 0.7, 1.0, 0.7,
            ],
        ),
    ];
    for (name, p) in profiles {
        let truth = p.iter().map(|p| majority_probability(10, *p)).sum::<f64>() / 21.0;
        let c = coverage(CriterionKind::MeasurementNoise, &p, 10, truth, name);
        println!("{name}: truth {truth:.4}, coverage {:.1} %", 100.0 * c);
        assert!(c >= 0.93, "{name}: {c}");
    }
}

#[test]
fn grid_criteria_have_zero_width_intervals() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for kind in [CriterionKind::Model, CriterionKind::UResponsiveness, CriterionKind::Delay] {
        let mut criteria = BTreeMap::new();
        criteria.insert(kind, draw_levels(&mut rng, &[0.5; 21], 1));
        let got = controller_intervals(&criteria, "acrobot", &Weights::v1());
        let (_, value, ci) = got.criteria[0];
        assert_eq!(ci, (value, value), "{kind:?}");
        assert_eq!(got.overall.unwrap().1, (value, value));
    }
}
