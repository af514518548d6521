//! McNemar's exact test on the discordant pairs of a paired comparison (`docs/scores.md`,
//! "Comparing two controllers").
//!
//! With `b` pairs where only A succeeds and `c` where only B does, under H0 (no difference) each
//! of the `N = b + c` discordant pairs is A's with probability ½, so the two-sided exact p-value is
//! `p = min(1, 2 Σ_{k=0}^{min(b, c)} C(N, k) / 2^N)`; `p = 1` without discordant pairs. The terms
//! are summed in log space, so any `N` works.

/// Two-sided exact McNemar p-value of `b` and `c` discordant pairs.
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b + c;
    let k_max = b.min(c);
    if n == 0 {
        return 1.0;
    }
    // ln C(N, k) − N ln 2, built up from k = 0
    let mut ln_term = -(n as f64) * std::f64::consts::LN_2;
    let mut tail = ln_term.exp();
    for k in 1..=k_max {
        ln_term += ((n - k + 1) as f64).ln() - (k as f64).ln();
        tail += ln_term.exp();
    }
    (2.0 * tail).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_values() {
        // N = 7, min 1: 2 (1 + 7) / 128 = 0.125
        assert!((mcnemar_exact(1, 6) - 0.125).abs() < 1e-15);
        assert_eq!(mcnemar_exact(6, 1), mcnemar_exact(1, 6));
        // N = 5, min 0: 2 / 32
        assert!((mcnemar_exact(0, 5) - 0.0625).abs() < 1e-15);
        // N = 12, min 2: 2 (1 + 12 + 66) / 4096 = 158 / 4096
        assert!((mcnemar_exact(2, 10) - 158.0 / 4096.0).abs() < 1e-15);
        // N = 20, min 5: 2 (1 + 20 + 190 + 1140 + 4845 + 15504) / 2^20 = 43400 / 1048576
        assert!((mcnemar_exact(5, 15) - 43400.0 / 1048576.0).abs() < 1e-14);
        // balanced or empty: no evidence at all
        assert_eq!(mcnemar_exact(4, 4), 1.0);
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        // large N does not underflow: 0 of 2000 is far below any level, 1000 of 2000 is 1
        assert!(mcnemar_exact(0, 2000) < 1e-300 || mcnemar_exact(0, 2000) == 0.0);
        assert_eq!(mcnemar_exact(1000, 1000), 1.0);
        let p = mcnemar_exact(950, 1050);
        assert!(p > 0.02 && p < 0.04, "{p}");
    }
}
