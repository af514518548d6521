//! A controller combined from two children with the reference's switching rule
//! (`CombinedController`; `docs/controllers.md`, `type = "combined"`):
//!
//! the first child is active at the start of a run; on every call, if the *inactive* child's
//! condition holds at `(t, x)`, that child becomes active (in the same call); the active child's
//! torque is returned. A one-way switch gives the first child the condition [`Condition::Never`];
//! a two-way switch with hysteresis uses two different levels, e.g. "to LQR when `V < ρ`", "back
//! when `V > 1.1 ρ`".
//!
//! Regions are tested on an error vector `e` formed from the state by one of the reference's
//! wrappings ([`ErrorWrap`]): a cost-to-go level set `eᵀ S e < level` or a box
//! `max_i(|e_i| − ε_i) ≤ 0`.

use std::sync::Arc;

use nalgebra::Matrix4;

use super::{Controller, ControllerSpec};
use crate::model::wrap::{wrap_diff, wrap_pm_pi, wrap_top};
use crate::{seed, State, Torque};

/// How the error to the goal `x*` is formed (`docs/controllers.md`, "Angle wrapping").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorWrap {
    /// `wrap_top(x) − x*` (acrobot SAC→LQR switch, TVLQR→LQR box).
    Top,
    /// `wrap_diff(x − x*)` (pendubot SAC↔LQR switch): both angle errors into (−π, π].
    Diff,
    /// `wrap_diff(x) − x*`: the wrap applied to the state, not the difference (the SAC training
    /// reward's one-sided quirk).
    DiffOfState,
    /// `[wrap_pm_pi(q1 − q1*), wrap_pm_pi(q2 − q2*), q̇ − q̇*]` (the LQR's own error).
    Lqr,
}

impl ErrorWrap {
    /// The error vector `e` of state `x` to `goal` by this wrapping (angles in rad, velocities in
    /// rad/s).
    #[inline]
    pub fn error(self, x: &State, goal: &State) -> State {
        match self {
            ErrorWrap::Top => wrap_top(x) - goal,
            ErrorWrap::Diff => wrap_diff(&(x - goal)),
            ErrorWrap::DiffOfState => wrap_diff(x) - goal,
            ErrorWrap::Lqr => {
                let d = x - goal;
                State::new(wrap_pm_pi(d[0]), wrap_pm_pi(d[1]), d[2], d[3])
            }
        }
    }
}

/// A `wrap` name that is not one of the [`ErrorWrap`]s.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown wrap `{0}`; expected top, diff, diff_of_state or lqr")]
pub struct UnknownWrap(pub String);

/// For readers that report a key's problem as text.
impl From<UnknownWrap> for String {
    fn from(e: UnknownWrap) -> String {
        e.to_string()
    }
}

impl std::str::FromStr for ErrorWrap {
    type Err = UnknownWrap;
    fn from_str(s: &str) -> Result<Self, UnknownWrap> {
        match s {
            "top" => Ok(ErrorWrap::Top),
            "diff" => Ok(ErrorWrap::Diff),
            "diff_of_state" => Ok(ErrorWrap::DiffOfState),
            "lqr" => Ok(ErrorWrap::Lqr),
            other => Err(UnknownWrap(other.to_string())),
        }
    }
}

/// A region of the state space around a goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// The sublevel set `eᵀ S e < level`.
    CostToGo {
        /// The cost-to-go matrix `S` (4×4, symmetric), usually an LQR's Riccati solution.
        s: Matrix4<f64>,
        /// The goal `x*` the error is taken to.
        goal: State,
        /// The level `ρ` of the set (units of `eᵀ S e`).
        level: f64,
        /// How `e` is formed from the state and `goal`.
        wrap: ErrorWrap,
    },
    /// The box `|e_i| ≤ ε_i` for all `i`, tested as `max_i(|e_i| − ε_i) ≤ 0`.
    Box {
        /// The goal `x*` the error is taken to.
        goal: State,
        /// Half-widths `ε` of the box per state component (rad, rad, rad/s, rad/s).
        eps: [f64; 4],
        /// How `e` is formed from the state and `goal`.
        wrap: ErrorWrap,
    },
}

impl Region {
    /// The cost-to-go `eᵀ S e` (`None` for a box).
    #[inline]
    pub fn cost_to_go(&self, x: &State) -> Option<f64> {
        match self {
            Region::CostToGo { s, goal, wrap, .. } => {
                let e = wrap.error(x, goal);
                Some(e.dot(&(s * e)))
            }
            Region::Box { .. } => None,
        }
    }

    /// Whether `x` is in the region: `eᵀ S e < level` (strict) for a level set, `|e_i| ≤ ε_i` for
    /// all `i` (edges included) for a box. A state with a NaN error is in neither.
    #[inline]
    pub fn contains(&self, x: &State) -> bool {
        match self {
            Region::CostToGo { level, .. } => self.cost_to_go(x).unwrap() < *level,
            Region::Box { goal, eps, wrap } => {
                let e = wrap.error(x, goal);
                (0..4).all(|i| e[i].abs() <= eps[i])
            }
        }
    }

    /// Strictly outside: `eᵀ S e > level` for a level set; not [`contains`](Self::contains) for a box.
    #[inline]
    pub fn strictly_outside(&self, x: &State) -> bool {
        match self {
            Region::CostToGo { level, .. } => self.cost_to_go(x).unwrap() > *level,
            Region::Box { .. } => !self.contains(x),
        }
    }
}

/// A custom switching rule `(t, x) ↦ bool`.
pub(super) type ConditionFn = Arc<dyn Fn(f64, &State) -> bool + Send + Sync>;

/// A switching condition, a function of `(t, x)` (time first, as the reference's).
#[derive(Clone)]
pub enum Condition {
    /// Never fires (a one-way switch's first-child condition).
    Never,
    /// Fires inside the region.
    Inside(Region),
    /// Fires strictly outside the region.
    Outside(Region),
    /// Fires from time `t ≥ t_switch` (s) on.
    After(f64),
    /// Any other rule.
    Custom(ConditionFn),
}

impl Condition {
    /// Whether the condition fires at time `t` (s) and state `x`.
    #[inline]
    pub fn holds(&self, t: f64, x: &State) -> bool {
        match self {
            Condition::Never => false,
            Condition::Inside(r) => r.contains(x),
            Condition::Outside(r) => r.strictly_outside(x),
            Condition::After(ts) => t >= *ts,
            Condition::Custom(f) => f(t, x),
        }
    }
}

impl std::fmt::Debug for Condition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Condition::Never => write!(f, "Never"),
            Condition::Inside(r) => write!(f, "Inside({r:?})"),
            Condition::Outside(r) => write!(f, "Outside({r:?})"),
            Condition::After(t) => write!(f, "After({t})"),
            Condition::Custom(_) => write!(f, "Custom(..)"),
        }
    }
}

/// Two controller specs and the conditions that make each active.
#[derive(Debug, Clone)]
pub struct CombinedSpec {
    /// Child 0, active at the start of every run.
    pub first: Arc<dyn ControllerSpec>,
    /// Child 1, active from the call at which `to_second` holds (until `to_first` does).
    pub second: Arc<dyn ControllerSpec>,
    /// Makes the second child active while the first is.
    pub to_second: Condition,
    /// Makes the first child active again while the second is ([`Condition::Never`]: one-way).
    pub to_first: Condition,
    /// Also evaluate the inactive child every call and discard its torque (the reference's
    /// `compute_both`; matters only for children with per-call state).
    pub compute_both: bool,
}

impl CombinedSpec {
    /// Switch once from `first` to `second` when `to_second` holds; never back.
    pub fn one_way(first: Arc<dyn ControllerSpec>, second: Arc<dyn ControllerSpec>, to_second: Condition) -> Self {
        CombinedSpec { first, second, to_second, to_first: Condition::Never, compute_both: false }
    }

    /// Switch to `second` when `to_second` holds and back to `first` when `to_first` holds.
    pub fn two_way(
        first: Arc<dyn ControllerSpec>,
        second: Arc<dyn ControllerSpec>,
        to_second: Condition,
        to_first: Condition,
    ) -> Self {
        CombinedSpec { first, second, to_second, to_first, compute_both: false }
    }

    /// A fresh instance; the children's seeds are derived from `seed` (`first`, `second`).
    pub fn instance(&self, seed: u64) -> Combined {
        Combined {
            children: [self.first.build(seed::stream(seed, "first")), self.second.build(seed::stream(seed, "second"))],
            conditions: [self.to_first.clone(), self.to_second.clone()],
            compute_both: self.compute_both,
            active: 0,
            switches: 0,
        }
    }
}

impl ControllerSpec for CombinedSpec {
    fn build(&self, seed: u64) -> Box<dyn Controller> {
        Box::new(self.instance(seed))
    }
    fn draws_from_seed(&self) -> bool {
        self.first.draws_from_seed() || self.second.draws_from_seed()
    }
}

/// A running combined controller.
pub struct Combined {
    children: [Box<dyn Controller>; 2],
    /// `conditions[j]` makes child `j` active.
    conditions: [Condition; 2],
    compute_both: bool,
    active: usize,
    switches: usize,
}

impl Combined {
    /// Index of the active child (0 first, 1 second).
    pub fn active(&self) -> usize {
        self.active
    }

    /// How many switches happened so far.
    pub fn switches(&self) -> usize {
        self.switches
    }
}

impl Controller for Combined {
    fn control(&mut self, t: f64, x: &State) -> Torque {
        let inactive = 1 - self.active;
        if self.conditions[inactive].holds(t, x) {
            self.active = inactive;
            self.switches += 1;
        }
        if self.compute_both {
            let other = 1 - self.active;
            let _ = self.children[other].control(t, x);
        }
        self.children[self.active].control(t, x)
    }

    fn failure(&self) -> Option<String> {
        self.children.iter().find_map(|c| c.failure())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[derive(Debug)]
    struct Constant(f64);
    impl Controller for Constant {
        fn control(&mut self, _: f64, _: &State) -> Torque {
            Torque::new(self.0, 0.0)
        }
    }
    impl ControllerSpec for Constant {
        fn build(&self, _: u64) -> Box<dyn Controller> {
            Box::new(Constant(self.0))
        }
    }

    fn level(level: f64) -> Region {
        Region::CostToGo { s: Matrix4::identity(), goal: State::new(PI, 0.0, 0.0, 0.0), level, wrap: ErrorWrap::Diff }
    }

    fn up(d: f64) -> State {
        State::new(PI + d, 0.0, 0.0, 0.0)
    }

    #[test]
    fn two_way_with_hysteresis() {
        let spec = CombinedSpec::two_way(
            Arc::new(Constant(1.0)),
            Arc::new(Constant(2.0)),
            Condition::Inside(level(0.01)),
            Condition::Outside(level(0.011)),
        );
        let mut c = spec.instance(0);
        assert_eq!(c.control(0.0, &up(0.2))[0], 1.0);
        assert_eq!(c.control(0.0, &up(0.099))[0], 2.0, "switches in the same call");
        assert_eq!(c.control(0.0, &up(0.104))[0], 2.0, "inside the hysteresis band: stays");
        assert_eq!(c.control(0.0, &up(-0.105 + 2.0 * PI))[0], 1.0, "beyond 1.1ρ (after wrapping): back");
        assert_eq!(c.switches(), 2);
        // a fresh instance starts with the first child again
        assert_eq!(spec.instance(1).active(), 0);
    }

    /// A diverged state (NaN in one error component) is inside neither a box nor a level set,
    /// and strictly outside a box (not inside it).
    #[test]
    fn nan_state_is_not_inside() {
        let goal = State::new(PI, 0.0, 0.0, 0.0);
        let boxed = Region::Box { goal, eps: [0.05, 0.05, 0.1, 0.1], wrap: ErrorWrap::Top };
        for i in 0..4 {
            let mut x = goal;
            x[i] = f64::NAN;
            assert!(!boxed.contains(&x) && boxed.strictly_outside(&x), "NaN in component {i}");
            assert!(!level(0.01).contains(&x), "NaN in component {i}");
            assert!(!Condition::Inside(boxed).holds(0.0, &x) && Condition::Outside(boxed).holds(0.0, &x));
        }
        assert!(boxed.contains(&goal) && !boxed.strictly_outside(&goal));
    }

    #[test]
    fn one_way_box_and_time() {
        let boxed =
            Region::Box { goal: State::new(PI, 0.0, 0.0, 0.0), eps: [0.05, 0.05, 0.1, 0.1], wrap: ErrorWrap::Top };
        let spec = CombinedSpec::one_way(Arc::new(Constant(1.0)), Arc::new(Constant(2.0)), Condition::Inside(boxed));
        let mut c = spec.instance(0);
        assert_eq!(c.control(0.0, &State::new(PI + 0.06, 0.0, 0.0, 0.0))[0], 1.0);
        assert_eq!(
            c.control(0.0, &State::new(3.0 * PI + 0.049, -0.049, 0.1, -0.1))[0],
            2.0,
            "the velocity edge counts"
        );
        assert_eq!(c.control(0.0, &State::zeros())[0], 2.0, "never back");
        let mut t =
            CombinedSpec::one_way(Arc::new(Constant(1.0)), Arc::new(Constant(2.0)), Condition::After(1.0)).instance(0);
        assert_eq!(t.control(0.999, &State::zeros())[0], 1.0);
        assert_eq!(t.control(1.0, &State::zeros())[0], 2.0);
    }

    #[test]
    fn error_wraps_follow_the_spec() {
        let goal = State::new(PI, 0.0, 0.0, 0.0);
        let x = State::new(-PI + 0.1, 2.0 * PI - 0.2, 1.0, 2.0);
        let top = ErrorWrap::Top.error(&x, &goal);
        assert!((top[0] - 0.1).abs() < 1e-12 && (top[1] + 0.2).abs() < 1e-12);
        let diff = ErrorWrap::Diff.error(&x, &goal);
        assert!((diff[0] - 0.1).abs() < 1e-12 && (diff[1] + 0.2).abs() < 1e-12 && diff[2] == 1.0);
        // wrap_diff of the state maps q1 = π + 0.1 to −π + 0.1: error ≈ −2π + 0.1 (one-sided quirk)
        let q = ErrorWrap::DiffOfState.error(&State::new(PI + 0.1, 0.0, 0.0, 0.0), &goal);
        assert!((q[0] - (0.1 - 2.0 * PI)).abs() < 1e-12);
        let l = ErrorWrap::Lqr.error(&x, &goal);
        assert!((l[0] - 0.1).abs() < 1e-12 && (l[1] + 0.2).abs() < 1e-12);
    }
}
