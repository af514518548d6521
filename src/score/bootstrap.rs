//! Percentile-bootstrap confidence intervals of a statistic over resampled groups (e.g. the runs of
//! one reset schedule, or of one grid value), seeded and reproducible (`docs/scores.md`, "Intervals").

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Binomial, Distribution};

/// Default number of bootstrap resamples (a scenario's `[statistics] resamples`).
pub const DEFAULT_RESAMPLES: usize = 2000;

/// Confidence level of the intervals.
pub const LEVEL: f64 = 0.95;

/// How intervals are computed: the number of resamples and the seed of the resampling stream
/// (a scenario's seed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bootstrap {
    pub resamples: usize,
    pub seed: u64,
}

impl Default for Bootstrap {
    fn default() -> Self {
        Bootstrap { resamples: DEFAULT_RESAMPLES, seed: 0 }
    }
}

impl Bootstrap {
    /// The two-sided [`LEVEL`] percentile interval of `statistic` over `groups`: `resamples` times,
    /// draw `groups.len()` groups with replacement (indices uniform, from
    /// `ChaCha8Rng::seed_from_u64(seed::stream(seed, stream))`), and evaluate `statistic` on them;
    /// the bounds are the 2.5 % and 97.5 % quantiles of those values (linear interpolation between
    /// order statistics, NumPy's default). `stream` names the draw (e.g. the robot), so that
    /// intervals do not depend on which others are computed. `None` without groups or resamples, or
    /// when a resampled statistic is not finite.
    pub fn interval<G>(&self, groups: &[G], stream: &str, statistic: impl Fn(&[&G]) -> f64) -> Option<(f64, f64)> {
        if groups.is_empty() || self.resamples == 0 {
            return None;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(crate::seed::stream(self.seed, stream));
        let mut sample: Vec<&G> = Vec::with_capacity(groups.len());
        let mut values = Vec::with_capacity(self.resamples);
        for _ in 0..self.resamples {
            sample.clear();
            sample.extend((0..groups.len()).map(|_| &groups[rng.random_range(0..groups.len())]));
            let v = statistic(&sample);
            if !v.is_finite() {
                return None;
            }
            values.push(v);
        }
        Some(percentile_interval(&mut values))
    }

    /// The random stream of one named draw: `ChaCha8Rng::seed_from_u64(seed::stream(seed, stream))`.
    pub fn rng(&self, stream: &str) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(crate::seed::stream(self.seed, stream))
    }
}

/// The two-sided [`LEVEL`] percentile interval of resampled values (sorted in place): their
/// 2.5 % and 97.5 % quantiles.
pub fn percentile_interval(values: &mut [f64]) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    let tail = 0.5 * (1.0 - LEVEL);
    (quantile(values, tail), quantile(values, 1.0 - tail))
}

/// A resample of `n = Σ cells` items drawn with replacement from items that fall into `K` cells
/// with the given counts: the new counts, `Multinomial(n, cells / n)`, drawn as conditional
/// binomials (cell `i` gets `Binomial(n_left, c_i / c_left)`). For 0/1 outcomes (`K = 2`) this is
/// the number of successes of a with-replacement resample of the runs, in one draw instead of `n`.
pub fn resample_counts<const K: usize>(rng: &mut ChaCha8Rng, cells: &[u32; K]) -> [u32; K] {
    let mut out = [0u32; K];
    let (mut n_left, mut c_left) = (cells.iter().sum::<u32>(), cells.iter().sum::<u32>());
    for i in 0..K {
        if n_left == 0 {
            break;
        }
        let c = cells[i];
        if i == K - 1 || c == c_left {
            out[i] = n_left;
            break;
        }
        if c > 0 {
            let p = c as f64 / c_left as f64;
            let k = Binomial::new(n_left as u64, p).expect("0 < p < 1").sample(rng) as u32;
            out[i] = k;
            n_left -= k;
        }
        c_left -= c;
    }
    out
}

/// The mean of a resample of values (the statistic of the v3 scores).
pub fn mean_of(sample: &[&f64]) -> f64 {
    sample.iter().copied().sum::<f64>() / sample.len() as f64
}

/// Quantile `p` of sorted values, linear between order statistics (`(n − 1)·p`).
fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let (lo, frac) = (h.floor() as usize, h - h.floor());
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproducible_with_the_seed_and_covering_the_mean() {
        let values: Vec<f64> = (0..20).map(|i| (i * 7 % 13) as f64).collect();
        let b = Bootstrap { resamples: 500, seed: 42 };
        let a = b.interval(&values, "acrobot", mean_of).unwrap();
        assert_eq!(b.interval(&values, "acrobot", mean_of), Some(a));
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        assert!(a.0 < mean && mean < a.1, "{a:?} {mean}");
        // another seed or stream draws other resamples
        assert_ne!(Bootstrap { seed: 43, ..b }.interval(&values, "acrobot", mean_of), Some(a));
        assert_ne!(b.interval(&values, "pendubot", mean_of), Some(a));
    }

    #[test]
    fn identical_samples_give_a_zero_width_interval() {
        let b = Bootstrap::default();
        assert_eq!(b.interval(&[2.5; 7], "x", mean_of), Some((2.5, 2.5)));
        assert_eq!(b.interval(&[1.0], "x", mean_of), Some((1.0, 1.0)));
        assert_eq!(b.interval::<f64>(&[], "x", mean_of), None);
        assert_eq!(Bootstrap { resamples: 0, seed: 0 }.interval(&[1.0], "x", mean_of), None);
    }

    #[test]
    fn the_statistic_sees_whole_groups() {
        // groups of (successes, runs): the pooled fraction is a ratio of sums, not a mean of ratios
        let groups = [(1.0, 2.0), (3.0, 4.0), (0.0, 1.0)];
        let pooled = |s: &[&(f64, f64)]| s.iter().map(|g| g.0).sum::<f64>() / s.iter().map(|g| g.1).sum::<f64>();
        let (lo, hi) = Bootstrap { resamples: 300, seed: 1 }.interval(&groups, "g", pooled).unwrap();
        assert!(0.0 <= lo && lo <= hi && hi <= 1.0);
    }

    #[test]
    fn resampled_counts_keep_the_total_and_the_mean() {
        let mut rng = Bootstrap::default().rng("counts");
        let cells = [3u32, 0, 5, 2];
        let mut sum = [0.0; 4];
        for _ in 0..4000 {
            let r = resample_counts(&mut rng, &cells);
            assert_eq!(r.iter().sum::<u32>(), 10);
            assert_eq!(r[1], 0, "an empty cell stays empty");
            for i in 0..4 {
                sum[i] += r[i] as f64 / 4000.0;
            }
        }
        for i in 0..4 {
            assert!((sum[i] - cells[i] as f64).abs() < 0.1, "{sum:?}");
        }
        // all in one cell, or nothing: nothing random
        assert_eq!(resample_counts(&mut rng, &[0u32, 7]), [0, 7]);
        assert_eq!(resample_counts(&mut rng, &[0u32, 0]), [0, 0]);
    }

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert!((quantile(&v, 0.025) - 1.075).abs() < 1e-12);
    }
}
