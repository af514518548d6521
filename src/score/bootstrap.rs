//! Percentile-bootstrap confidence intervals of a statistic over resampled groups (e.g. the runs of
//! one reset schedule, or of one grid value), seeded and reproducible (`docs/scores.md`, "Intervals").

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Default number of bootstrap resamples (a scenario's `[statistics] resamples`).
pub const DEFAULT_RESAMPLES: usize = 2000;

/// Confidence level of the intervals.
pub const LEVEL: f64 = 0.95;

/// How intervals are computed: the number of resamples and the seed of the resampling stream
/// (a scenario's seed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bootstrap {
    /// Bootstrap resamples per interval (0: no intervals).
    pub resamples: usize,
    /// Seed of the resampling streams (the scenario seed); each named draw's stream is derived from it.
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

/// Resamples of `n = Σ cells` items drawn with replacement from items that fall into `K` cells
/// with fixed counts: the new counts, `Multinomial(n, cells / n)`, drawn as conditional binomials
/// (cell `i` gets `Binomial(n_left, c_i / c_left)` of the `n_left` items not yet placed, `c_left`
/// the count of cells `i…K−1`). For 0/1 outcomes (`K = 2`) a draw is the number of successes of a
/// with-replacement resample of the runs, in one draw instead of `n`.
///
/// Each binomial is drawn by inverting its CDF with one uniform `u ∈ [0, 1)`: the smallest `k` with
/// `F(k) > u`. The CDFs (every `n_left` of each cell) are tabulated once, since the cells stay fixed
/// over the resamples; the pmf is built in log space, `ln C(m, k) + k ln p + (m − k) ln(1 − p)`, so no
/// term underflows to a wrong zero.
#[derive(Debug, Clone)]
pub struct CountResampler<const K: usize> {
    cells: [u32; K],
    /// Per cell `i < K − 1` with `0 < c_i < c_left`: `cdf[i][m]` = CDF of `Binomial(m, c_i / c_left)`
    /// for `m = 0…n` (cell 0 only needs `m = n`); empty where the cell is decided without a draw.
    cdf: Vec<Vec<Vec<f64>>>,
}

impl<const K: usize> CountResampler<K> {
    /// Tabulate the binomial CDFs of the fixed cell counts `cells` (the items per cell).
    pub fn new(cells: [u32; K]) -> Self {
        let n = cells.iter().sum::<u32>() as usize;
        let mut c_left = n as u32;
        let mut cdf = Vec::with_capacity(K);
        for (i, &c) in cells.iter().enumerate() {
            let random = i + 1 < K && c > 0 && c < c_left;
            let tables = if random {
                let p = c as f64 / c_left as f64;
                (0..=n).map(|m| if i == 0 && m != n { Vec::new() } else { binomial_cdf(m, p) }).collect()
            } else {
                Vec::new()
            };
            cdf.push(tables);
            c_left -= c;
        }
        CountResampler { cells, cdf }
    }

    /// One resample of the counts.
    #[allow(clippy::needless_range_loop, reason = "the cells, their CDF and the output share the index")]
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> [u32; K] {
        let mut out = [0u32; K];
        let (mut n_left, mut c_left) = (self.cells.iter().sum::<u32>(), self.cells.iter().sum::<u32>());
        for i in 0..K {
            let c = self.cells[i];
            if n_left == 0 {
                break;
            }
            if i == K - 1 || c == c_left {
                out[i] = n_left;
                break;
            }
            if c > 0 {
                let cdf = &self.cdf[i][n_left as usize];
                let u: f64 = rng.random();
                let k = cdf.partition_point(|f| *f <= u).min(n_left as usize) as u32;
                out[i] = k;
                n_left -= k;
            }
            c_left -= c;
        }
        out
    }
}

/// CDF of `Binomial(m, p)` at `k = 0…m`, `0 < p < 1`, the last entry exactly 1.
fn binomial_cdf(m: usize, p: f64) -> Vec<f64> {
    let (lp, lq) = (p.ln(), (1.0 - p).ln());
    let mut ln_choose = 0.0; // ln C(m, k)
    let mut total = 0.0;
    let mut out = Vec::with_capacity(m + 1);
    for k in 0..=m {
        if k > 0 {
            ln_choose += ((m - k + 1) as f64).ln() - (k as f64).ln();
        }
        total += (ln_choose + k as f64 * lp + (m - k) as f64 * lq).exp();
        out.push(total.min(1.0));
    }
    if let Some(last) = out.last_mut() {
        *last = 1.0;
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
        let resampler = CountResampler::new(cells);
        let mut sum = [0.0; 4];
        for _ in 0..4000 {
            let r = resampler.draw(&mut rng);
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
        assert_eq!(CountResampler::new([0u32, 7]).draw(&mut rng), [0, 7]);
        assert_eq!(CountResampler::new([7u32, 0]).draw(&mut rng), [7, 0]);
        assert_eq!(CountResampler::new([0u32, 0]).draw(&mut rng), [0, 0]);
    }

    #[test]
    fn binomial_draws_have_the_binomial_moments() {
        // 8 of 10: mean 8, variance 10 · 0.8 · 0.2 = 1.6
        let mut rng = Bootstrap::default().rng("binomial");
        let r = CountResampler::new([8u32, 2]);
        let draws: Vec<f64> = (0..20000).map(|_| r.draw(&mut rng)[0] as f64).collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let var = draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / draws.len() as f64;
        assert!((mean - 8.0).abs() < 0.03 && (var - 1.6).abs() < 0.06, "{mean} {var}");
        // a CDF in log space: no underflow for long tails, ends at 1
        let cdf = binomial_cdf(1000, 0.999);
        assert_eq!(cdf.len(), 1001);
        assert_eq!(cdf[1000], 1.0);
        assert!(cdf[990] > 0.0 && cdf[990] < 0.01 && cdf.windows(2).all(|w| w[0] <= w[1]));
        // exact small case: Binomial(2, ½) = ¼, ¾, 1
        let small = binomial_cdf(2, 0.5);
        assert!((small[0] - 0.25).abs() < 1e-15 && (small[1] - 0.75).abs() < 1e-15 && small[2] == 1.0, "{small:?}");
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
