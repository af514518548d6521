//! The simulation-v3 score of one run: uptime (time with the end effector up) and the number of
//! swing-ups, computed over the recorded rows as the reference's leaderboard does (`docs/scores.md`).

use crate::model::end_effector_height;
use crate::sim::{numpy_sum, Observer};
use crate::{State, Torque};

/// Fraction of the full length `l1 + l2` the end effector must exceed to count as up.
pub const UP_HEIGHT: f64 = 0.9;
/// A rising edge counts as a swing-up only this long (s) after the last counted one.
pub const SWINGUP_DEADTIME_S: f64 = 1.0;

/// The v3 figures of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uptime {
    /// `Σ_k Δt_k · up_k` over the rows with a torque (s), `Δt = diff(t, prepend = 0)`.
    pub uptime_s: f64,
    /// Counted swing-ups: rising edges of "up" more than [`SWINGUP_DEADTIME_S`] after the last counted one.
    pub swingups: u32,
}

impl Uptime {
    /// RealAI v3: uptime over the run length.
    pub fn realai_v3(&self, t_final: f64) -> f64 {
        self.uptime_s / t_final
    }
}

/// Observer of the rows `k = 0 … N−1` (the final state, which has no torque, is left out, as in the
/// reference's saved trajectory). Keeps the Δt of the up rows (allocated once) to sum them in NumPy's
/// order.
#[derive(Debug, Clone)]
pub struct UptimeTracker {
    l1: f64,
    l2: f64,
    up_dts: Vec<f64>,
    t_prev: f64,
    was_up: bool,
    last_swingup_t: f64,
    swingups: u32,
}

impl UptimeTracker {
    /// For link lengths `l1`, `l2` of the scoring model and room for `steps` rows.
    pub fn new(l1: f64, l2: f64, steps: usize) -> Self {
        UptimeTracker {
            l1,
            l2,
            up_dts: Vec::with_capacity(steps),
            t_prev: 0.0,
            was_up: false,
            last_swingup_t: -SWINGUP_DEADTIME_S,
            swingups: 0,
        }
    }

    /// Feed one row: its time and true state.
    #[inline]
    pub fn row(&mut self, t: f64, x: &State) {
        let up = end_effector_height(self.l1, self.l2, x[0], x[1]) > UP_HEIGHT * (self.l1 + self.l2);
        if up {
            self.up_dts.push(t - self.t_prev);
            if !self.was_up && t - self.last_swingup_t > SWINGUP_DEADTIME_S {
                self.swingups += 1;
                self.last_swingup_t = t;
            }
        }
        self.was_up = up;
        self.t_prev = t;
    }

    /// Uptime and swing-ups of the rows fed so far.
    pub fn uptime(&self) -> Uptime {
        Uptime { uptime_s: numpy_sum(&self.up_dts), swingups: self.swingups }
    }
}

impl Observer for UptimeTracker {
    #[inline]
    fn step(&mut self, t: f64, _: &State, x: &State, _: &Torque, _: &Torque) {
        self.row(t, x);
    }
    fn finish(&mut self, _: f64, _: &State) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(q1: f64) -> State {
        State::new(q1, 0.0, 0.0, 0.0)
    }

    #[test]
    fn uptime_and_swingups_on_a_synthetic_height_series() {
        let mut u = UptimeTracker::new(0.2, 0.3, 16);
        // up at 0.5 (a swing-up), down at 0.8, up again at 1.2 (0.7 s after the counted one: not counted),
        // down at 2.0, up at 3.0 (counted)
        let rows = [(0.0, 0.0), (0.5, 3.1), (0.8, 0.0), (1.2, 3.1), (1.4, 3.1), (2.0, 0.0), (3.0, 3.1)];
        for (t, q1) in rows {
            u.row(t, &at(q1));
        }
        let r = u.uptime();
        // Δt of the up rows: 0.5, 0.4, 0.2, 1.0
        assert!((r.uptime_s - 2.1).abs() < 1e-12, "{r:?}");
        assert_eq!(r.swingups, 2);
        assert_eq!(r.realai_v3(4.0), r.uptime_s / 4.0);
    }

    #[test]
    fn the_height_line_is_strict_and_the_first_row_counts_with_prepended_zero() {
        let mut u = UptimeTracker::new(0.2, 0.3, 4);
        u.row(0.25, &at(std::f64::consts::PI));
        let r = u.uptime();
        assert_eq!(r.uptime_s, 0.25, "Δt_0 = t_0 − 0");
        assert_eq!(r.swingups, 1);
        let mut u = UptimeTracker::new(0.2, 0.3, 4);
        // exactly at 0.45 m is not up: q1 with −0.5 cos q1 = 0.45
        let q1 = (-0.9f64).acos();
        let h = end_effector_height(0.2, 0.3, q1, 0.0);
        u.row(0.1, &at(q1));
        assert_eq!(u.uptime().uptime_s > 0.0, h > 0.45);
    }
}
