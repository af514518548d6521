//! Piecewise-cubic least-squares fits of sampled series (the reference's `pcw_polynomial.py`,
//! `docs/controllers.md`, `type = "tvlqr"`).
//!
//! The samples are split into `num_break` consecutive groups by NumPy's `array_split` rule (the
//! first `N mod num_break` groups get `⌈N/num_break⌉` samples, the rest `⌊N/num_break⌋`); each
//! group gets its own ordinary least-squares cubic `p(t)` (lower degree when a group has fewer
//! than 4 samples). Pieces are not joined. A piece is stored in locally scaled time
//! `s = (t − c)/h` (`c` the group's mean time, `h` its half-width), which is the same polynomial
//! as the reference's fit in absolute time, computed without its ill-conditioning.
//! Evaluation at `τ` uses the first group whose last sample time is `≥ τ` (the last group beyond
//! the end). A series that is identically zero fits to exactly zero.

use nalgebra::{DMatrix, DVector};

/// One group's cubics for all series: `p_j(t) = Σ_d coef[j][d] · s^d`, `s = (t − center)/scale`.
#[derive(Debug, Clone, PartialEq)]
struct Piece<const M: usize> {
    center: f64,
    scale: f64,
    coef: [[f64; 4]; M],
}

/// `M` series fitted on the same time grid and groups.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PiecewiseCubic<const M: usize> {
    /// Last sample time of each group, increasing.
    ends: Vec<f64>,
    pieces: Vec<Piece<M>>,
}

/// Group sizes by `numpy.array_split(range(n), groups)`.
pub(super) fn array_split_sizes(n: usize, groups: usize) -> Vec<usize> {
    let (q, r) = (n / groups, n % groups);
    (0..groups).map(|g| q + usize::from(g < r)).filter(|&s| s > 0).collect()
}

impl<const M: usize> PiecewiseCubic<M> {
    /// Fit `values[i][j]` (sample `i`, series `j`) at times `t[i]` with `num_break` groups.
    pub(super) fn fit(t: &[f64], values: &[[f64; M]], num_break: usize) -> Self {
        assert!(!t.is_empty() && t.len() == values.len() && num_break >= 1);
        let mut ends = Vec::new();
        let mut pieces = Vec::new();
        let mut start = 0;
        for size in array_split_sizes(t.len(), num_break) {
            let ts = &t[start..start + size];
            let vs = &values[start..start + size];
            let center = ts.iter().sum::<f64>() / size as f64;
            let half = (ts[size - 1] - ts[0]) / 2.0;
            let scale = if half > 0.0 { half } else { 1.0 };
            let degree = (size - 1).min(3);
            let v = DMatrix::from_fn(size, degree + 1, |i, d| ((ts[i] - center) / scale).powi(d as i32));
            let qr = v.qr();
            let mut coef = [[0.0; 4]; M];
            for (j, c) in coef.iter_mut().enumerate() {
                let y = DVector::from_iterator(size, vs.iter().map(|row| row[j]));
                if y.iter().all(|&v| v == 0.0) {
                    continue;
                }
                let qty = qr.q().transpose() * y;
                let sol = qr.r().solve_upper_triangular(&qty).unwrap_or_else(|| DVector::zeros(degree + 1));
                for d in 0..=degree {
                    c[d] = sol[d];
                }
            }
            ends.push(ts[size - 1]);
            pieces.push(Piece { center, scale, coef });
            start += size;
        }
        PiecewiseCubic { ends, pieces }
    }

    /// Index of the piece used at time `tau`.
    #[inline]
    pub(super) fn piece_index(&self, tau: f64) -> usize {
        self.ends.partition_point(|&e| e < tau).min(self.ends.len() - 1)
    }

    /// All `M` series at time `tau`.
    #[inline]
    pub(super) fn eval(&self, tau: f64) -> [f64; M] {
        let p = &self.pieces[self.piece_index(tau)];
        let s = (tau - p.center) / p.scale;
        let mut out = [0.0; M];
        for (o, c) in out.iter_mut().zip(&p.coef) {
            *o = ((c[3] * s + c[2]) * s + c[1]) * s + c[0];
        }
        out
    }

    /// The number of pieces (for the tests).
    #[cfg(test)]
    fn pieces(&self) -> usize {
        self.pieces.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_split_rule() {
        assert_eq!(array_split_sizes(5999, 40), [vec![150; 39], vec![149]].concat());
        assert_eq!(array_split_sizes(2000, 40), vec![50; 40]);
        assert_eq!(array_split_sizes(3, 40), vec![1, 1, 1]);
    }

    #[test]
    fn cubics_are_reproduced_and_pieces_chosen_by_end_time() {
        let t: Vec<f64> = (0..100).map(|i| 3.0 + i as f64 * 0.01).collect();
        let f = |t: f64| 2.0 * t * t * t - t + 0.5;
        let v: Vec<[f64; 2]> = t.iter().map(|&t| [f(t), 0.0]).collect();
        let fit = PiecewiseCubic::fit(&t, &v, 4);
        assert_eq!(fit.pieces(), 4);
        for &tau in &[3.0, 3.123, 3.5, 3.99, 4.5] {
            let y = fit.eval(tau);
            assert!((y[0] - f(tau)).abs() < 1e-9 * f(tau).abs(), "{tau}");
            assert_eq!(y[1], 0.0);
        }
        // group ends at 3.24, 3.49, ...: 3.245 lies between groups and goes to the later one
        assert_eq!(fit.piece_index(3.24), 0);
        assert_eq!(fit.piece_index(3.245), 1);
        assert_eq!(fit.piece_index(100.0), 3);
    }

    #[test]
    fn least_squares_not_interpolation() {
        // a step inside one group: the cubic cannot follow it; LSQ of 0,0,0,0,1,1,1,1 by a cubic
        // through symmetric points has the mean 0.5 at the centre by symmetry.
        let t: Vec<f64> = (0..8).map(|i| i as f64).collect();
        let v: Vec<[f64; 1]> = (0..8).map(|i| [if i < 4 { 0.0 } else { 1.0 }]).collect();
        let fit = PiecewiseCubic::fit(&t, &v, 1);
        assert!((fit.eval(3.5)[0] - 0.5).abs() < 1e-12);
        assert!(fit.eval(0.0)[0].abs() > 1e-3);
    }
}
