//! Observation normalisation and action scaling of the reference's gym environment
//! ("state representation 2"; `docs/controllers.md`, `type = "sac"`):
//!
//! `o1 = ((q1 mod 2π) − π)/π`, `o2 = ((q2 mod 2π) − π)/π`, `o3,4 = clip(q̇1,2, ±v_max)/v_max`,
//! and the action `a ∈ [−1, 1]` becomes the torque `τ_max·a` on the actuated joint (0 on the
//! passive one). `q2` is normalised like `q1`, so the upright goal maps to `[0, −1, 0, 0]` and
//! the hanging start to `[−1, −1, 0, 0]`.

use std::f64::consts::{PI, TAU};

use crate::model::Robot;
use crate::{State, Torque};

/// The reference's scales: `τ_max = 5` N·m, `v_max = 20` rad/s.
pub(crate) const REFERENCE_TORQUE_SCALE: f64 = 5.0;
pub(crate) const REFERENCE_VELOCITY_SCALE: f64 = 20.0;

/// Scales between the physical state/torque and the policy's observation/action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    /// `τ_max` (N·m): torque of the action `a = 1`.
    pub torque: f64,
    /// `v_max` (rad/s): velocities are clipped to `±v_max` and divided by it.
    pub velocity: f64,
}

impl Default for Scaling {
    fn default() -> Self {
        Scaling { torque: REFERENCE_TORQUE_SCALE, velocity: REFERENCE_VELOCITY_SCALE }
    }
}

impl Scaling {
    /// The observation of state `x`.
    #[inline]
    pub fn observe(&self, x: &State) -> [f64; 4] {
        let angle = |q: f64| (q.rem_euclid(TAU) - PI) / PI;
        let v = self.velocity;
        [angle(x[0]), angle(x[1]), x[2].clamp(-v, v) / v, x[3].clamp(-v, v) / v]
    }

    /// The torque vector of action `a` for `robot`.
    #[inline]
    pub fn torque(&self, robot: Robot, a: f64) -> Torque {
        let mut u = Torque::zeros();
        u[robot.actuated_joint()] = self.torque * a;
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_6_1_mapping() {
        let s = Scaling::default();
        assert_eq!(s.observe(&State::zeros()), [-1.0, -1.0, 0.0, 0.0]);
        let up = s.observe(&State::new(PI, 0.0, 0.0, 0.0));
        assert_eq!(up, [0.0, -1.0, 0.0, 0.0]);
        // floor modulo: negative angles wrap into [0, 2π); velocities clip at ±20
        let o = s.observe(&State::new(-PI / 2.0, 5.0 * PI / 2.0, 30.0, -10.0));
        assert!((o[0] - 0.5).abs() < 1e-15 && (o[1] + 0.5).abs() < 1e-15, "{o:?}");
        assert_eq!([o[2], o[3]], [1.0, -0.5]);
        assert_eq!(s.torque(Robot::Pendubot, 0.5), Torque::new(2.5, 0.0));
        assert_eq!(s.torque(Robot::Acrobot, -1.0), Torque::new(0.0, -5.0));
    }
}
