//! Angle wrapping (`docs/controllers.md`). All use the floor
//! modulo (`rem_euclid`), never the truncating `%`.

use std::f64::consts::{PI, TAU};

use crate::State;

/// `q mod 2π` in `[0, 2π)`.
#[inline]
pub fn wrap_0_2pi(q: f64) -> f64 {
    q.rem_euclid(TAU)
}

/// `((q + π) mod 2π) − π` in `[−π, π)`.
#[inline]
pub fn wrap_pm_pi(q: f64) -> f64 {
    (q + PI).rem_euclid(TAU) - PI
}

/// `q mod 2π`, then subtract 2π while `|q| > π`: result in `(−π, π]` (the reference's
/// `wrap_angles_diff`).
#[inline]
pub fn wrap_diff_angle(q: f64) -> f64 {
    let mut w = q.rem_euclid(TAU);
    while w.abs() > PI {
        w -= TAU;
    }
    w
}

/// `wrap_angles_top`: `q1` into `[0, 2π)`, `q2` into `[−π, π)`; velocities untouched.
#[inline]
pub fn wrap_top(x: &State) -> State {
    State::new(wrap_0_2pi(x[0]), wrap_pm_pi(x[1]), x[2], x[3])
}

/// `wrap_angles_diff` applied to both angles; velocities untouched.
#[inline]
pub fn wrap_diff(x: &State) -> State {
    State::new(wrap_diff_angle(x[0]), wrap_diff_angle(x[1]), x[2], x[3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    #[allow(clippy::approx_constant)] // the spec's printed values
    fn spec_case_30_wrap_top() {
        let w = wrap_top(&State::new(-FRAC_PI_2, 3.0 * FRAC_PI_2, 1.0, -2.0));
        assert_eq!(w, State::new(4.71238898038469, -1.5707963267948966, 1.0, -2.0));
    }

    #[test]
    fn wrap_diff_range() {
        assert!((wrap_diff_angle(3.0 * PI / 2.0) + FRAC_PI_2).abs() < 1e-15);
        assert_eq!(wrap_diff_angle(-0.5), -0.5);
        assert!((wrap_pm_pi(PI) + PI).abs() < 1e-15);
    }
}
