//! Additive torque perturbations: Gaussian pulses sampled on the simulation grid (robustness v2).

use rand::seq::SliceRandom;
use rand::Rng;

/// One Gaussian torque pulse `A·exp(−(t − μ)² / (2σ²))` on one joint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pulse {
    /// Joint the pulse acts on: 0 the shoulder (`u1`), 1 the elbow (`u2`).
    pub joint: usize,
    /// Centre μ (s).
    pub mu: f64,
    /// Width σ (s).
    pub sigma: f64,
    /// Peak torque A (N·m), signed.
    pub amplitude: f64,
}

/// Additive torque perturbations sampled on the grid `t_i = i·dt`, `i = 0 … ceil(tmax/dt) − 1`
/// (`docs/simulator.md`, "One step"). The simulator adds row `j` at index `trunc(t_k/dt)` after clipping.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbation {
    /// The pulses the rows are the sum of.
    pub pulses: Vec<Pulse>,
    /// Per joint, the summed pulse torque (N·m) at grid times `t_i = i·dt`, `ceil(tmax/dt)` samples.
    pub rows: [Vec<f64>; 2],
}

impl Perturbation {
    /// Sum of the given Gaussian pulses on the grid (`get_gaussian_perturbation_array`).
    pub fn from_pulses(tmax: f64, dt: f64, pulses: Vec<Pulse>) -> Self {
        let n = (tmax / dt).ceil() as usize;
        let mut rows = [vec![0.0; n], vec![0.0; n]];
        for p in &pulses {
            for (i, v) in rows[p.joint].iter_mut().enumerate() {
                let t = i as f64 * dt;
                *v += p.amplitude * (-(t - p.mu).powi(2) / (2.0 * p.sigma * p.sigma)).exp();
            }
        }
        Perturbation { pulses, rows }
    }

    /// The v2 random pulse generator (`get_random_gauss_perturbation_array`,
    /// `docs/simulator.md`, "Perturbations"): `2·n_per_joint` centres, consecutive ones
    /// `min_t_dist … min_t_dist + w` apart with `w = (tmax − (n + 1)·min_t_dist)/n`, shuffled, the
    /// first `n_per_joint` on joint 1; widths uniform in `sigma_range`; magnitudes uniform in
    /// `amplitude_range` with a random sign.
    pub fn random_gauss<R: Rng>(
        rng: &mut R,
        tmax: f64,
        dt: f64,
        n_per_joint: usize,
        min_t_dist: f64,
        sigma_range: [f64; 2],
        amplitude_range: [f64; 2],
    ) -> Self {
        let n = 2 * n_per_joint;
        let w = (tmax - (n as f64 + 1.0) * min_t_dist) / n as f64;
        let mut centres = Vec::with_capacity(n);
        let mut mu = 0.0;
        for _ in 0..n {
            mu += min_t_dist + rng.random::<f64>() * w;
            centres.push(mu);
        }
        centres.shuffle(rng);
        let sigmas: Vec<f64> =
            (0..n).map(|_| sigma_range[0] + rng.random::<f64>() * (sigma_range[1] - sigma_range[0])).collect();
        let spread = amplitude_range[1] - amplitude_range[0];
        let pulses = (0..n)
            .map(|i| {
                let a: f64 = -spread + rng.random::<f64>() * 2.0 * spread;
                Pulse {
                    joint: i / n_per_joint,
                    mu: centres[i],
                    sigma: sigmas[i],
                    amplitude: a + amplitude_range[0] * a.signum(),
                }
            })
            .collect();
        Self::from_pulses(tmax, dt, pulses)
    }

    /// The robustness v2 setting: 3 pulses per joint, ≥ 1 s apart, σ ∈ [0.05, 0.1] s,
    /// |A| ∈ [0.5, 5] N·m.
    pub fn robustness_v2<R: Rng>(rng: &mut R, tmax: f64, dt: f64) -> Self {
        Self::random_gauss(rng, tmax, dt, 3, 1.0, [0.05, 0.1], [0.5, 5.0])
    }

    /// Perturbation torque of joint `j` at grid index `i` (0 past the end of the row).
    #[inline]
    pub fn at(&self, j: usize, i: usize) -> f64 {
        self.rows[j].get(i).copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn spec_case_29_pulse_values_and_length() {
        let p = Perturbation::from_pulses(10.0, 0.002, vec![Pulse { joint: 0, mu: 2.0, sigma: 0.05, amplitude: 1.0 }]);
        assert_eq!(p.rows[0].len(), 5000);
        assert_eq!(p.rows[0][1000], 1.0);
        assert!((p.rows[0][1025] - 0.6065306597126334).abs() < 1e-12);
        assert!(p.rows[1].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn random_pulses_respect_the_v2_ranges() {
        for seed in 0..200 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let p = Perturbation::robustness_v2(&mut rng, 10.0, 0.002);
            assert_eq!(p.pulses.len(), 6);
            let mut mus: Vec<f64> = p.pulses.iter().map(|q| q.mu).collect();
            mus.sort_by(f64::total_cmp);
            assert!(mus[0] >= 1.0 && mus[0] < 1.5);
            assert!(mus.windows(2).all(|w| w[1] - w[0] >= 1.0 - 1e-12 && w[1] - w[0] < 1.5));
            assert!(mus[5] <= 9.0);
            for q in &p.pulses {
                assert!((0.05..0.1).contains(&q.sigma));
                assert!((0.5..5.0).contains(&q.amplitude.abs()));
            }
            assert_eq!(p.pulses.iter().filter(|q| q.joint == 0).count(), 3);
        }
    }
}
