//! Success tests and the leaderboard's height-based swing-up time (`docs/simulator.md`, "Success
//! tests").

use super::{Observer, Trace};
use crate::model::wrap::wrap_top;
use crate::{State, Torque};

/// The leaderboards' goal `[π, 0, 0, 0]`.
pub const GOAL: [f64; 4] = [std::f64::consts::PI, 0.0, 0.0, 0.0];
/// v1 goal box half-widths.
pub const EPS_V1: [f64; 4] = [0.1, 0.1, 0.5, 0.5];
/// v2 goal box half-widths.
pub const EPS_V2: [f64; 4] = [0.35, 0.35, 1.0, 1.0];

/// Which recorded states a goal test examines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Check {
    /// Success if any recorded true state `x_0 … x_N` is in the box (v1).
    AnyState,
    /// Success if the final state `x_N` is in the box (v2).
    FinalState,
}

/// A goal-box success test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuccessTest {
    /// Goal state `[q1, q2, q̇1, q̇2]` (rad, rad/s), wrapped like the tested states.
    pub goal: State,
    /// Half-widths of the goal box per component (rad, rad, rad/s, rad/s); the bounds are strict.
    pub eps: [f64; 4],
    /// Which recorded states are tested.
    pub check: Check,
}

impl SuccessTest {
    /// Leaderboard v1: any recorded true state within [`EPS_V1`] of [`GOAL`].
    pub fn v1() -> Self {
        SuccessTest { goal: State::from(GOAL), eps: EPS_V1, check: Check::AnyState }
    }
    /// Leaderboard v2: the final true state within [`EPS_V2`] of [`GOAL`].
    pub fn v2() -> Self {
        SuccessTest { goal: State::from(GOAL), eps: EPS_V2, check: Check::FinalState }
    }

    /// Success on a recorded trace.
    pub fn evaluate(&self, trace: &Trace) -> bool {
        match self.check {
            Check::AnyState => trace.x.iter().any(|x| in_goal(x, &self.goal, &self.eps)),
            Check::FinalState => trace.x.last().is_some_and(|x| in_goal(x, &self.goal, &self.eps)),
        }
    }

    /// An observer that evaluates this test online, without storing the trace.
    pub fn tracker(&self) -> GoalTracker {
        GoalTracker { test: *self, any: false, last: false }
    }
}

/// `wrap_top(x)` lies strictly inside the box `|x_i − goal_i| < eps_i` (the goal itself is
/// wrapped the same way).
#[inline]
pub fn in_goal(x: &State, goal: &State, eps: &[f64; 4]) -> bool {
    let w = wrap_top(x);
    let g = wrap_top(goal);
    (0..4).all(|i| (w[i] - g[i]).abs() < eps[i])
}

/// Online goal test: tracks "any state in the box" and "final state in the box".
#[derive(Debug, Clone, Copy)]
pub struct GoalTracker {
    test: SuccessTest,
    any: bool,
    last: bool,
}

impl GoalTracker {
    /// The test's verdict on the samples seen so far (for [`Check::FinalState`], decided by `finish`).
    pub fn success(&self) -> bool {
        match self.test.check {
            Check::AnyState => self.any,
            Check::FinalState => self.last,
        }
    }
}

impl Observer for GoalTracker {
    #[inline]
    fn step(&mut self, _: f64, _: &State, x: &State, _: &Torque, _: &Torque) {
        if !self.any && self.test.check == Check::AnyState {
            self.any = in_goal(x, &self.test.goal, &self.test.eps);
        }
    }
    fn finish(&mut self, _: f64, x: &State) {
        self.last = in_goal(x, &self.test.goal, &self.test.eps);
        self.any |= self.last;
    }
}

/// The leaderboard's swing-up time (method "height", has_to_stay), on rows `t[0..N]`, `x[0..N]`
/// (the trace without its final row, as the reference scores `sim_swingup.csv`):
/// a row is up iff `−l1 cos q1 − l2 cos(q1 + q2) > 0.9 (l1 + l2)`; walking back from row
/// `N − 2` to row 1, the time is that of the first row of the final uninterrupted up stretch,
/// `T_{N−1}` if row `N − 2` is not up, and `+∞` if `T_{N−1} < 0.99 · t_final` (aborted data).
/// Index 0 and the last row are never examined.
pub fn swingup_time(t: &[f64], x: &[State], l1: f64, l2: f64, t_final: f64) -> f64 {
    let n = t.len().min(x.len());
    if n == 0 || t[n - 1] < 0.99 * t_final {
        return f64::INFINITY;
    }
    let threshold = 0.9 * (l1 + l2);
    let up = |i: usize| crate::model::end_effector_height(l1, l2, x[i][0], x[i][1]) > threshold;
    let mut j = n - 1;
    for i in (1..n.saturating_sub(1)).rev() {
        if up(i) {
            j = i;
        } else {
            break;
        }
    }
    t[j]
}

/// Swing-up success of the performance leaderboards: swing-up time strictly below `T_{N−1}`.
pub fn swingup_success(t: &[f64], swingup_time: f64) -> bool {
    t.last().is_some_and(|&end| swingup_time < end)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn goal_box_is_strict_and_wraps() {
        let goal = State::from(GOAL);
        assert!(in_goal(&State::new(3.0 * PI + 0.05, 2.0 * PI - 0.05, 0.4, -0.4), &goal, &EPS_V1));
        assert!(!in_goal(&State::new(PI + 0.1, 0.0, 0.0, 0.0), &goal, &[0.1, 0.1, 0.5, 0.5]));
        assert!(!in_goal(&State::new(PI, 0.0, 0.0, 0.6), &goal, &EPS_V1));
        assert!(in_goal(&State::new(PI, 0.0, 0.0, 0.6), &goal, &EPS_V2));
    }

    fn up() -> State {
        State::new(PI, 0.0, 0.0, 0.0)
    }

    #[test]
    fn swingup_time_has_to_stay() {
        let t: Vec<f64> = (0..10).map(|k| k as f64).collect();
        let mut x = vec![State::zeros(); 10];
        // up at rows 2..=3 (leaves again), then from row 6 to the end
        for i in [2, 3, 6, 7, 8, 9] {
            x[i] = up();
        }
        assert_eq!(swingup_time(&t, &x, 0.2, 0.3, 9.0), 6.0);
        assert!(swingup_success(&t, 6.0));
        // row N−2 down: failure, time = T_{N−1}
        x[8] = State::zeros();
        assert_eq!(swingup_time(&t, &x, 0.2, 0.3, 9.0), 9.0);
        assert!(!swingup_success(&t, 9.0));
        // row 0 is never examined
        let x = vec![up(); 10];
        assert_eq!(swingup_time(&t, &x, 0.2, 0.3, 9.0), 1.0);
        // aborted data
        assert_eq!(swingup_time(&t, &x, 0.2, 0.3, 10.0), f64::INFINITY);
    }
}
