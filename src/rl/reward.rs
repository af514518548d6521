//! The three-stage swing-up reward of the seed paper with the reference code's structure
//! (`docs/training.md`: the reward and the decisions).
//!
//! From the new observation `o` and the action `a`: `s = [π o1 + π, ((π o2 + 2π) mod 2π) − π,
//! v_max o3, v_max o4]`, `u = τ_max a`, `x* = [π, 0, 0, 0]`, `y = wrap_diff(s)`, and
//!
//! `r = −(s − x*)ᵀ Q (s − x*) − R u²`
//! `  + r_line`  if `h(y) = −l1 cos y1 − l2 cos(y1 + y2) ≥ h_line`, and then also
//! `  + r_LQR`   if `e ᵀ S e < ρ` (RoA of the LQR, `e` per [`RoaError`]; with [`RoaBonus::Graded`]
//!               `r_LQR (1 − eᵀSe/ρ)`),
//! `  − r_vel`   if `|y3| > v_thresh` or `|y4| > v_thresh` (once; per joint with
//!               [`VelocityPenalty::PerJoint`]).

use std::f64::consts::PI;

use nalgebra::Matrix4;

use crate::model::wrap::{wrap_diff_angle, wrap_pm_pi};
use crate::State;

/// How the RoA bonus measures the distance to the goal (`docs/controllers.md`, "Angle wrapping";
/// `docs/training.md`, `roa_error`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoaError {
    /// The reference: `e = wrap_diff(s) − x*`, which only counts `q1 mod 2π ≤ π` (one-sided).
    Reference,
    /// `e = [wrap_pm_pi(s1 − π), wrap_pm_pi(s2), s3, s4]`, the leaderboard's two-sided test.
    TwoSided,
}

/// How the velocity penalty counts fast joints (`docs/training.md`: the paper and the code differ).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocityPenalty {
    /// The reference code: one `r_vel` if either joint is fast.
    Once,
    /// The seed paper: `r_vel` per fast joint.
    PerJoint,
}

/// How the RoA bonus depends on where in the region the state is (`docs/training.md`, `roa_bonus`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoaBonus {
    /// The reference: `r_LQR` anywhere inside.
    Flat,
    /// `r_LQR (1 − eᵀSe/ρ)`: the whole bonus at the goal, none at the region's edge.
    Graded,
}

/// Reward constants.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardConfig {
    /// Diagonal of `Q_train`.
    pub q: [f64; 4],
    /// `R_train`.
    pub r: f64,
    /// Bonus when the height `h(y)` reaches `h_line`.
    pub r_line: f64,
    /// Penalty for a joint faster than `v_thresh` (once, or per joint), only above the line.
    pub r_vel: f64,
    /// Bonus inside the LQR region of attraction, only above the line.
    pub r_lqr: f64,
    /// Joint speed (rad/s) above which `r_vel` applies; 8 in the reference.
    pub v_thresh: f64,
    /// Link lengths of the height term; the reference hard-codes `[0.2, 0.3]` for both robots.
    pub height_links: [f64; 2],
    /// `h_line`; 0.4 = 0.8·(0.2 + 0.3) in the reference.
    pub h_line: f64,
    /// LQR cost-to-go matrix `S` and level `ρ` of the RoA bonus.
    pub roa_s: Matrix4<f64>,
    /// Level `ρ`: the state is in the RoA when `eᵀ S e < ρ`.
    pub roa_rho: f64,
    /// How the RoA test measures the error `e` from the goal.
    pub roa_error: RoaError,
    /// Whether the RoA bonus is flat or falls to 0 at the region's edge.
    pub roa_bonus: RoaBonus,
    /// Whether `r_vel` counts once or per fast joint.
    pub velocity_penalty: VelocityPenalty,
    /// Weight of the action-rate term `−action_rate·(u − u_prev)²` (u in N·m, `u_prev` the episode's
    /// previous torque, 0 at its start); 0 in the reference.
    pub action_rate: f64,
    /// Torque per unit action (N·m), to express `u`.
    pub torque_max: f64,
    /// Velocity normalisation (rad/s), to express `q̇` from the observation.
    pub v_max: f64,
}

/// Which stages of the reward were reached (for diagnostics and the evaluation's success).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardTerms {
    /// The reward, without the action-rate term.
    pub reward: f64,
    /// The height `h(y)` reached `h_line`.
    pub above_line: bool,
    /// The state is in the LQR region of attraction (tested above the line or not).
    pub in_roa: bool,
}

impl RewardConfig {
    /// Reward of reaching observation `o` with action `a`.
    pub fn evaluate(&self, o: &[f64; 4], a: f64) -> RewardTerms {
        let s = State::new(
            PI * o[0] + PI,
            (PI * o[1] + PI + PI).rem_euclid(2.0 * PI) - PI,
            self.v_max * o[2],
            self.v_max * o[3],
        );
        let u = self.torque_max * a;
        let d = State::new(s[0] - PI, s[1], s[2], s[3]);
        let mut r = -(0..4).map(|i| self.q[i] * d[i] * d[i]).sum::<f64>() - self.r * u * u;
        let y1 = wrap_diff_angle(s[0]);
        let y2 = wrap_diff_angle(s[1]);
        let h = -self.height_links[0] * y1.cos() - self.height_links[1] * (y1 + y2).cos();
        let above_line = h >= self.h_line;
        let v = self.roa_value(&s);
        let in_roa = v < self.roa_rho;
        if above_line {
            if in_roa {
                r += match self.roa_bonus {
                    RoaBonus::Flat => self.r_lqr,
                    RoaBonus::Graded => self.r_lqr * (1.0 - v / self.roa_rho),
                };
            }
            let fast = [s[2].abs() > self.v_thresh, s[3].abs() > self.v_thresh];
            match self.velocity_penalty {
                VelocityPenalty::Once if fast[0] || fast[1] => r -= self.r_vel,
                VelocityPenalty::PerJoint => r -= self.r_vel * (fast[0] as u8 + fast[1] as u8) as f64,
                _ => {}
            }
            r += self.r_line;
        }
        RewardTerms { reward: r, above_line, in_roa }
    }

    /// The action-rate term for action `a` after `prev` (both in `[−1, 1]`): `−action_rate·(τ_max (a − prev))²`.
    #[inline]
    pub fn action_rate_term(&self, a: f64, prev: f64) -> f64 {
        let du = self.torque_max * (a - prev);
        -self.action_rate * du * du
    }

    /// `eᵀ S e < ρ` for the state `s` of [`RewardConfig::evaluate`].
    pub fn in_roa(&self, s: &State) -> bool {
        self.roa_value(s) < self.roa_rho
    }

    /// The RoA test's `eᵀ S e` for the state `s` of [`RewardConfig::evaluate`].
    fn roa_value(&self, s: &State) -> f64 {
        let e = match self.roa_error {
            RoaError::Reference => State::new(wrap_diff_angle(s[0]) - PI, wrap_diff_angle(s[1]), s[2], s[3]),
            RoaError::TwoSided => State::new(wrap_pm_pi(s[0] - PI), wrap_pm_pi(s[1]), s[2], s[3]),
        };
        e.dot(&(self.roa_s * e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> RewardConfig {
        RewardConfig {
            q: [10.0, 10.0, 0.2, 0.2],
            r: 1e-4,
            r_line: 500.0,
            r_vel: 1e4,
            r_lqr: 1e4,
            v_thresh: 8.0,
            height_links: [0.2, 0.3],
            h_line: 0.4,
            roa_s: Matrix4::identity(),
            roa_rho: 0.1,
            roa_error: RoaError::Reference,
            roa_bonus: RoaBonus::Flat,
            velocity_penalty: VelocityPenalty::Once,
            action_rate: 0.0,
            torque_max: 5.0,
            v_max: 20.0,
        }
    }

    #[test]
    fn hanging_down_is_the_quadratic_term_only() {
        // o = [−1, −1, 0, 0] → s = [0, 0, 0, 0]: r = −10 π² − 1e−4·(5·0.5)².
        let t = cfg().evaluate(&[-1.0, -1.0, 0.0, 0.0], 0.5);
        assert!((t.reward - (-10.0 * PI * PI - 1e-4 * 6.25)).abs() < 1e-9);
        assert!(!t.above_line && !t.in_roa);
    }

    #[test]
    fn goal_earns_line_and_lqr_bonus_and_fast_is_penalised_once() {
        let c = cfg();
        // goal: o = [0, −1, 0, 0] → s = [π, 0, 0, 0]; y1 = wrap_diff(π) = π ≤ π so inside.
        let t = c.evaluate(&[0.0, -1.0, 0.0, 0.0], 0.0);
        assert_eq!((t.above_line, t.in_roa), (true, true));
        assert!((t.reward - 10500.0).abs() < 1e-9);
        // near the top, both joints at 10 rad/s: −0.2·2·100 + 500 − 1e4 (once), not in the RoA.
        let t = c.evaluate(&[0.0, -1.0, 0.5, -0.5], 0.0);
        assert!(!t.in_roa);
        assert!((t.reward - (-40.0 + 500.0 - 1e4)).abs() < 1e-9, "{}", t.reward);
        let per = RewardConfig { velocity_penalty: VelocityPenalty::PerJoint, ..c.clone() };
        assert!((per.evaluate(&[0.0, -1.0, 0.5, -0.5], 0.0).reward - (-40.0 + 500.0 - 2e4)).abs() < 1e-9);
    }

    #[test]
    fn reference_roa_is_one_sided_two_sided_is_symmetric() {
        let c = cfg();
        let eps = 0.01;
        // q1 = π + 0.01: wrap_diff gives −π + 0.01, error −2π + 0.01 → outside (reference quirk).
        let above = State::new(PI + eps, 0.0, 0.0, 0.0);
        let below = State::new(PI - eps, 0.0, 0.0, 0.0);
        assert!(!c.in_roa(&above) && c.in_roa(&below));
        let two = RewardConfig { roa_error: RoaError::TwoSided, ..c };
        assert!(two.in_roa(&above) && two.in_roa(&below));
    }

    #[test]
    fn graded_bonus_is_whole_at_the_goal_and_falls_linearly_to_the_edge() {
        let c = RewardConfig { roa_error: RoaError::TwoSided, roa_bonus: RoaBonus::Graded, q: [0.0; 4], ..cfg() };
        // S = I, ρ = 0.1: at the goal the whole 1e4 (+ r_line), at e = (0.2, 0, 0, 0) eᵀSe = 0.04 → 0.6·1e4.
        assert!((c.evaluate(&[0.0, -1.0, 0.0, 0.0], 0.0).reward - 10500.0).abs() < 1e-9);
        let o = [0.2 / PI, -1.0, 0.0, 0.0];
        let t = c.evaluate(&o, 0.0);
        assert!(t.in_roa && (t.reward - (500.0 + 0.6e4)).abs() < 1e-6, "{}", t.reward);
        let flat = RewardConfig { roa_bonus: RoaBonus::Flat, ..c };
        assert!((flat.evaluate(&o, 0.0).reward - 10500.0).abs() < 1e-6);
    }

    #[test]
    fn action_rate_term_is_quadratic_in_the_torque_change() {
        let c = RewardConfig { action_rate: 0.5, ..cfg() };
        assert_eq!(c.action_rate_term(0.3, 0.3), 0.0);
        // Δu = 5·(0.5 − (−0.1)) = 3 N·m → −0.5·9
        assert!((c.action_rate_term(0.5, -0.1) + 4.5).abs() < 1e-12);
        assert_eq!(cfg().action_rate_term(1.0, -1.0), 0.0);
    }
}
