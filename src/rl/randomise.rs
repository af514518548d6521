//! Domain randomisation of the training environment (`docs/training.md`, "Domain randomisation"): per
//! episode, model-parameter errors and the benchmark's imperfections are drawn from the `[randomise]`
//! ranges of `train.toml`, each with its own probability, and the episode then runs on the simulator's
//! own [`crate::sim::Episode`] with those imperfections.
//!
//! Every entry takes exactly two draws per episode from the randomisation stream (one for "is it on",
//! one for the value), whether it turns out on or not, and the episode's noise seed one more: the draws
//! of one entry never shift another's, and a resumed run draws the same episodes.

use rand::Rng;

use crate::model::{variation, ModelParams, Robot};
use crate::sim::{DelayMode, Imperfections, Integrator, SimConfig, System};
use crate::{State, Torque};

/// A uniform range `[low, high]` applied with `probability` (else the nominal value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Chance (0 ..= 1) that an episode draws from the range rather than keeping the nominal value.
    pub probability: f64,
    /// Lower bound, in the entry's unit (a factor for a relative model entry).
    pub low: f64,
    /// Upper bound, in the entry's unit.
    pub high: f64,
}

impl Range {
    /// `Some(value)` with the range's probability, else `None`; always two draws. The value is pulled
    /// towards `nominal` by the curriculum's `scale` (1: the whole range).
    fn draw<R: Rng>(&self, nominal: f64, scale: f64, rng: &mut R) -> Option<f64> {
        let on = rng.random::<f64>() < self.probability;
        let u = rng.random::<f64>();
        on.then_some(nominal + scale * (self.low + (self.high - self.low) * u - nominal))
    }
}

/// One model parameter's error: `value = nominal·factor` (relative) or `value` itself (absolute),
/// the number drawn from `range` (through [`variation::vary`], so `m1r1`, `m2r2` change `r`).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamRange {
    /// The parameter's model-file name (e.g. `m2r2`, `b1`).
    pub name: String,
    /// The drawn number is a factor on the nominal value (`relative`), else the value itself (`absolute`).
    pub relative: bool,
    /// The range drawn from and its probability.
    pub range: Range,
}

/// Which measured components get noise: the velocities (`vel`) or all four (`posvel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseComponents {
    /// Noise on `q̇1` and `q̇2` only (the default).
    Vel,
    /// Noise on all four components, the same σ (rad, rad/s) on each.
    Posvel,
}

/// The `[randomise]` table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Randomisation {
    /// Model-parameter errors, one per `[randomise.model]` entry.
    pub model: Vec<ParamRange>,
    /// σ of Gaussian measurement noise.
    pub measurement_noise: Option<(Range, NoiseComponents)>,
    /// σ of Gaussian torque noise on the actuated joint (N·m).
    pub torque_noise: Option<Range>,
    /// Torque responsiveness `k` as the benchmark applies it at its 2 ms step; converted to the
    /// training step by [`response_per_step`].
    pub response: Option<Range>,
    /// Measurement delay (s), whole training steps `trunc(delay/dt)` as in the simulator.
    pub delay: Option<(Range, DelayMode)>,
    /// Curriculum `[start, full]` (environment steps): no randomisation before `start`, the ranges
    /// widening linearly about the nominal values up to their whole width at `full`.
    pub curriculum: Option<[u64; 2]>,
}

/// What one episode runs with.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeDraw {
    /// The episode's model: the nominal one with the drawn parameter errors.
    pub params: ModelParams,
    /// The episode's measurement noise, torque noise, responsiveness (per training step) and delay; no
    /// perturbation, no resets.
    pub imperfections: Imperfections,
    /// Seed of the episode's measurement- and torque-noise streams.
    pub noise_seed: u64,
}

/// The benchmark's step, at which `response` ranges are given.
pub const BENCHMARK_DT: f64 = 0.002;

/// `k` per training step of `dt` that leaves the same error as `k` applied at every 2 ms step:
/// `1 − (1 − k)^(dt/0.002)` (`dt` a whole multiple of 2 ms, checked when the file is read).
pub fn response_per_step(k: f64, dt: f64) -> f64 {
    let n = (dt / BENCHMARK_DT).round() as i32;
    1.0 - (1.0 - k).powi(n)
}

impl Randomisation {
    /// The curriculum's scale of the ranges after `steps` environment steps (1 without a curriculum).
    pub fn scale(&self, steps: u64) -> f64 {
        match self.curriculum {
            None => 1.0,
            Some([start, _]) if steps < start => 0.0,
            Some([start, full]) if steps < full => (steps - start) as f64 / (full - start) as f64,
            Some(_) => 1.0,
        }
    }

    /// One episode's draw around `nominal` for a training step of `dt`, the ranges scaled by `scale`
    /// ([`Randomisation::scale`]; 1 for the whole ranges).
    pub fn draw<R: Rng>(&self, nominal: &ModelParams, robot: Robot, dt: f64, scale: f64, rng: &mut R) -> EpisodeDraw {
        let mut params = *nominal;
        for p in &self.model {
            let base = variation::nominal(nominal, &p.name).expect("checked when the file was read");
            if let Some(v) = p.range.draw(if p.relative { 1.0 } else { base }, scale, rng) {
                let value = if p.relative { base * v } else { v };
                params = variation::vary(&params, &p.name, value).expect("checked when the file was read");
            }
        }
        let mut imp = Imperfections::default();
        if let Some((range, on)) = &self.measurement_noise {
            if let Some(s) = range.draw(0.0, scale, rng) {
                imp.meas_noise_sigma = match on {
                    NoiseComponents::Vel => [0.0, 0.0, s, s],
                    NoiseComponents::Posvel => [s; 4],
                };
            }
        }
        if let Some(range) = &self.torque_noise {
            if let Some(s) = range.draw(0.0, scale, rng) {
                imp.torque_noise_sigma[robot.actuated_joint()] = s;
            }
        }
        if let Some(range) = &self.response {
            if let Some(k) = range.draw(1.0, scale, rng) {
                imp.response = response_per_step(k, dt);
            }
        }
        if let Some((range, mode)) = &self.delay {
            if let Some(d) = range.draw(0.0, scale, rng) {
                imp.delay_s = d;
                imp.delay_mode = *mode;
            }
        }
        EpisodeDraw { params, imperfections: imp, noise_seed: rng.random() }
    }
}

/// An episode ready for [`crate::sim::Episode::new`].
#[derive(Debug, Clone)]
pub struct EpisodeSetup {
    /// The simulated system: the drawn model's plant and the torque limits.
    pub system: System,
    /// Integrator, step, length, start and imperfections of the episode.
    pub sim: SimConfig,
    /// Seed of the episode's measurement- and torque-noise streams.
    pub noise_seed: u64,
}

impl EpisodeDraw {
    /// The simulator's system and settings of this episode from `x0`: RK4 at `dt`, the action's
    /// torque scale as the actuated joint's limit, long enough for `steps` steps.
    pub fn setup(&self, robot: Robot, dt: f64, torque_max: f64, steps: usize, x0: State) -> EpisodeSetup {
        let mut system = System::for_robot(self.params, robot);
        system.torque_limit = Torque::zeros();
        system.torque_limit[robot.actuated_joint()] = torque_max;
        let cfg = SimConfig {
            integrator: Integrator::Rk4,
            dt,
            t0: 0.0,
            // one step beyond the episode, so accumulated rounding never ends it early
            t_final: (steps + 1) as f64 * dt,
            x0,
            imperfections: self.imperfections.clone(),
        };
        EpisodeSetup { system, sim: cfg, noise_seed: self.noise_seed }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn nominal() -> ModelParams {
        ModelParams::load(std::path::Path::new("scenarios/models/design_A.0_model_2.0_leaderboard.toml"))
            .unwrap()
            .frictionless()
    }

    fn full() -> Randomisation {
        let r = |p, low, high| Range { probability: p, low, high };
        Randomisation {
            model: vec![
                ParamRange { name: "m2r2".into(), relative: true, range: r(0.5, 0.75, 1.25) },
                ParamRange { name: "b1".into(), relative: false, range: r(1.0, -0.1, 0.1) },
            ],
            measurement_noise: Some((r(0.25, 0.0, 0.5), NoiseComponents::Vel)),
            torque_noise: Some(r(1.0, 0.0, 1.1)),
            response: Some(r(0.5, 0.1, 2.0)),
            delay: Some((r(0.5, 0.0, 0.04), DelayMode::Posvel)),
            curriculum: None,
        }
    }

    #[test]
    fn draws_cover_their_ranges_with_their_probabilities() {
        let (p0, rnd) = (nominal(), full());
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 20_000;
        let draws: Vec<EpisodeDraw> = (0..n).map(|_| rnd.draw(&p0, Robot::Pendubot, 0.01, 1.0, &mut rng)).collect();
        let frac = |f: &dyn Fn(&EpisodeDraw) -> bool| draws.iter().filter(|d| f(d)).count() as f64 / n as f64;
        // 3σ of a binomial fraction at n = 20 000 is below 0.011
        let m2r2 = |d: &EpisodeDraw| d.params.m2 * d.params.r2 / (p0.m2 * p0.r2);
        assert!((frac(&|d| m2r2(d) != 1.0) - 0.5).abs() < 0.011);
        assert!(draws.iter().all(|d| (0.75..=1.25).contains(&m2r2(d)) && d.params.m2 == p0.m2));
        assert!(draws.iter().all(|d| (-0.1..=0.1).contains(&d.params.b1)));
        // uniform: the mean of the absolute draw is the middle, its variance (0.2)²/12
        let b1: Vec<f64> = draws.iter().map(|d| d.params.b1).collect();
        let mean = b1.iter().sum::<f64>() / n as f64;
        let var = b1.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 3.0 * (0.04f64 / 12.0 / n as f64).sqrt(), "{mean}");
        assert!((var - 0.04 / 12.0).abs() < 0.05 * 0.04 / 12.0, "{var}");
        let noisy = frac(&|d| d.imperfections.meas_noise_sigma[2] > 0.0);
        assert!((noisy - 0.25).abs() < 0.011, "{noisy}");
        assert!(draws.iter().all(|d| {
            let s = d.imperfections.meas_noise_sigma;
            s[0] == 0.0 && s[1] == 0.0 && s[2] == s[3] && s[2] <= 0.5
        }));
        assert!(draws.iter().all(|d| d.imperfections.torque_noise_sigma[1] == 0.0
            && (0.0..=1.1).contains(&d.imperfections.torque_noise_sigma[0])));
        let lo = response_per_step(0.1, 0.01);
        assert!(draws.iter().all(|d| d.imperfections.response == 1.0 || d.imperfections.response >= lo));
        assert!((frac(&|d| d.imperfections.delay_mode == DelayMode::Posvel) - 0.5).abs() < 0.011);
        assert!(draws.iter().all(|d| d.imperfections.delay_s <= 0.04));
        let seeds: std::collections::BTreeSet<u64> = draws.iter().map(|d| d.noise_seed).collect();
        assert_eq!(seeds.len(), n, "every episode its own noise seed");
    }

    #[test]
    fn draws_are_reproducible_and_entries_independent() {
        let (p0, rnd) = (nominal(), full());
        let run = |r: &Randomisation, seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..50).map(|_| r.draw(&p0, Robot::Pendubot, 0.01, 1.0, &mut rng)).collect::<Vec<_>>()
        };
        assert_eq!(run(&rnd, 3), run(&rnd, 3));
        assert_ne!(run(&rnd, 3), run(&rnd, 4));
        // switching torque noise off leaves every other draw as it was
        let off = Randomisation { torque_noise: Some(Range { probability: 0.0, low: 0.0, high: 1.1 }), ..rnd.clone() };
        for (a, b) in run(&rnd, 3).iter().zip(run(&off, 3)) {
            assert_eq!(a.params, b.params);
            assert_eq!(a.imperfections.delay_s, b.imperfections.delay_s);
            assert_eq!(b.imperfections.torque_noise_sigma, [0.0, 0.0]);
        }
    }

    #[test]
    fn the_curriculum_widens_the_ranges_about_the_nominal_values() {
        let (p0, rnd) = (nominal(), Randomisation { curriculum: Some([100, 300]), ..full() });
        assert_eq!(
            (rnd.scale(0), rnd.scale(100), rnd.scale(200), rnd.scale(300), rnd.scale(u64::MAX)),
            (0.0, 0.0, 0.5, 1.0, 1.0)
        );
        let draws = |scale| {
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            (0..200).map(|_| rnd.draw(&p0, Robot::Pendubot, 0.01, scale, &mut rng)).collect::<Vec<_>>()
        };
        let (none, half, whole) = (draws(0.0), draws(0.5), draws(1.0));
        for ((n, h), w) in none.iter().zip(&half).zip(&whole) {
            // scale 0 is the nominal episode; the same draws at 1/2 sit half way between it and the whole range
            let i = &n.imperfections;
            assert_eq!(
                (i.meas_noise_sigma, i.torque_noise_sigma, i.response, i.delay_s),
                ([0.0; 4], [0.0; 2], 1.0, 0.0)
            );
            assert_eq!(n.params.b1, p0.b1);
            assert!((n.params.m2 * n.params.r2 / (p0.m2 * p0.r2) - 1.0).abs() < 1e-15);
            assert!((h.params.b1 - w.params.b1 / 2.0).abs() < 1e-15);
            assert!((h.imperfections.delay_s - w.imperfections.delay_s / 2.0).abs() < 1e-15);
            let (kh, kw) = (h.imperfections.response, w.imperfections.response);
            assert_eq!(kh == 1.0, kw == 1.0);
            assert_eq!(n.noise_seed, w.noise_seed, "the same draws, only scaled");
        }
    }

    #[test]
    fn response_matches_the_benchmark_step_over_a_training_step() {
        // k = 0.3 at every 2 ms for five steps leaves 0.7⁵ of a step change, as k' once at 10 ms
        let k = response_per_step(0.3, 0.01);
        assert!((1.0 - k - 0.7f64.powi(5)).abs() < 1e-15);
        assert!((response_per_step(0.3, 0.002) - 0.3).abs() < 1e-15);
        // k = 2 alternates about the command; so does its 10 ms equivalent
        assert_eq!(response_per_step(2.0, 0.01), 2.0);
        assert_eq!(response_per_step(1.0, 0.01), 1.0);
    }
}
