//! LQR stabilisation at the upright goal (`docs/controllers.md`, `type = "lqr"`).
//!
//! Design: `A = ∂f/∂x`, `B = ∂f/∂u` of the continuous plant at `(x*, u = 0)`; `S` the stabilising
//! solution of `Aᵀ S + S A − S B R⁻¹ Bᵀ S + Q = 0`; `K = R⁻¹ Bᵀ S`.
//!
//! Control law, per call:
//! 1. `e = [wrap_pm_pi(q1 − q1*), wrap_pm_pi(q2 − q2*), q̇1 − q̇1*, q̇2 − q̇2*]` (angles into [−π, π));
//! 2. `u = −K e`;
//! 3. if `eᵀ S e > cost_to_go_cut`, both torques become `failure_value`;
//! 4. `u_i` clipped to `[−tl_i, tl_i]` (NaN stays NaN).

use nalgebra::{Matrix2, Matrix2x4, Matrix4};

use super::riccati::{solve_care, CareSolution, RiccatiError};
use super::{Controller, ControllerSpec};
use crate::model::wrap::{wrap_0_2pi, wrap_pm_pi};
use crate::model::{ModelParams, Plant, Robot};
use crate::sim::System;
use crate::{State, Torque};

/// The upright goal `[π, 0, 0, 0]`.
pub const UPRIGHT: State = State::new(std::f64::consts::PI, 0.0, 0.0, 0.0);

/// The reference's default cost-to-go cut.
pub(crate) const DEFAULT_COST_TO_GO_CUT: f64 = 15.0;

/// Weights and settings of an LQR design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrWeights {
    /// State weight `Q` (4×4, symmetric positive semi-definite).
    pub q: Matrix4<f64>,
    /// Torque weight `R` (2×2, symmetric positive definite).
    pub r: Matrix2<f64>,
    /// Above this cost-to-go the output is `failure_value`.
    pub cost_to_go_cut: f64,
    /// Torque output outside the cut (the reference's default is NaN; every leaderboard uses 0).
    pub failure_value: f64,
}

impl LqrWeights {
    /// Diagonal `Q = diag(q)`, `R = r·I₂`.
    pub fn diagonal(q: [f64; 4], r: f64, cost_to_go_cut: f64, failure_value: f64) -> Self {
        LqrWeights {
            q: Matrix4::from_diagonal(&State::from(q)),
            r: Matrix2::identity() * r,
            cost_to_go_cut,
            failure_value,
        }
    }
}

/// A designed LQR: immutable, shareable, and itself the per-run controller (it has no state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrSpec {
    /// The goal as stored by the reference: `[q1* mod 2π, wrap_pm_pi(q2*), q̇1*, q̇2*]`.
    pub goal: State,
    /// The stabilising CARE solution `S` (4×4, symmetric); the cost-to-go is `eᵀ S e`.
    pub s: Matrix4<f64>,
    /// The gain `K = R⁻¹ Bᵀ S` (2×4) of `u = −K e`; with a diagonal `R` the passive joint's row
    /// is zero.
    pub k: Matrix2x4<f64>,
    /// Above this cost-to-go `eᵀ S e` both torques are `failure_value` (step 3 of the law).
    pub cost_to_go_cut: f64,
    /// Torque (N·m) output on both joints beyond the cut, before clipping (NaN stays NaN).
    pub failure_value: f64,
    /// `|u_i| ≤ torque_limit_i`; the passive joint's limit is 0.
    pub torque_limit: Torque,
    /// Diagnostics of the Riccati solution.
    pub care: CareSolution,
}

impl LqrSpec {
    /// Design on `params` for `robot` at `goal` (linearised with `u = 0`). The torque limits are
    /// the model's, with 0 on the passive joint.
    pub fn design(params: &ModelParams, robot: Robot, goal: State, w: &LqrWeights) -> Result<Self, RiccatiError> {
        let plant = Plant::for_robot(*params, robot);
        let goal = State::new(wrap_0_2pi(goal[0]), wrap_pm_pi(goal[1]), goal[2], goal[3]);
        let lin = plant.linearize(&goal, &Torque::zeros());
        let care = solve_care(&lin.a, &lin.b, &w.q, &w.r)?;
        Ok(LqrSpec {
            goal,
            s: care.s,
            k: care.k,
            cost_to_go_cut: w.cost_to_go_cut,
            failure_value: w.failure_value,
            torque_limit: System::for_robot(*params, robot).torque_limit,
            care,
        })
    }

    /// The LQR error `e` (step 1 of the control law).
    #[inline]
    pub fn error(&self, x: &State) -> State {
        State::new(
            wrap_pm_pi(x[0] - self.goal[0]),
            wrap_pm_pi(x[1] - self.goal[1]),
            x[2] - self.goal[2],
            x[3] - self.goal[3],
        )
    }

    /// Cost-to-go `eᵀ S e`.
    #[inline]
    pub fn cost_to_go(&self, x: &State) -> f64 {
        let e = self.error(x);
        e.dot(&(self.s * e))
    }

    /// The control law (steps 1–4).
    #[inline]
    pub fn torque(&self, x: &State) -> Torque {
        let e = self.error(x);
        let mut u = -(self.k * e);
        if e.dot(&(self.s * e)) > self.cost_to_go_cut {
            u = Torque::repeat(self.failure_value);
        }
        clip(&u, &self.torque_limit)
    }
}

/// Clip each component to `[−limit_i, limit_i]`; NaN stays NaN.
#[inline]
pub fn clip(u: &Torque, limit: &Torque) -> Torque {
    Torque::new(clip1(u[0], limit[0]), clip1(u[1], limit[1]))
}

#[inline]
fn clip1(u: f64, l: f64) -> f64 {
    if u > l {
        l
    } else if u < -l {
        -l
    } else {
        u
    }
}

impl Controller for LqrSpec {
    #[inline]
    fn control(&mut self, _: f64, x: &State) -> Torque {
        self.torque(x)
    }
}

impl ControllerSpec for LqrSpec {
    fn build(&self, _: u64) -> Box<dyn Controller> {
        Box::new(*self)
    }

    fn draws_from_seed(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;
    use std::path::Path;

    fn model(name: &str) -> ModelParams {
        ModelParams::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/models").join(name)).unwrap()
    }

    fn assert_rel(got: &Matrix4<f64>, expect: &[[f64; 4]; 4], rel: f64) {
        for i in 0..4 {
            for j in 0..4 {
                let e = expect[i.min(j)][i.max(j)];
                assert!((got[(i, j)] - e).abs() <= rel * e.abs(), "S[{i},{j}] = {} vs {e}", got[(i, j)]);
            }
        }
    }

    /// The S hard-coded in the reference's acrobot `con_sac_lqr.py` (16 digits), to 1e-8 relative
    /// per entry (`docs/controllers.md`, reference solutions under `type = "lqr"`).
    #[test]
    #[allow(
        clippy::needless_range_loop,
        reason = "index loops follow the matrix formulas (several arrays share the index)"
    )]
    fn acrobot_v1_s_matrix() {
        let w = LqrWeights::diagonal([0.97, 0.93, 0.39, 0.26], 0.11, 15.0, 0.0);
        let lqr =
            LqrSpec::design(&model("design_C.0_model_3.0_leaderboard.toml"), Robot::Acrobot, UPRIGHT, &w).unwrap();
        let s = [
            [977.0536750948697, 441.2387317512778, 199.0562043567418, 101.8948893750672],
            [0.0, 199.9223464452055, 89.9590046922645, 46.0528032453164],
            [0.0, 0.0, 40.5938111396686, 20.7791243002144],
            [0.0, 0.0, 0.0, 10.6379394779002],
        ];
        assert_rel(&lqr.s, &s, 1e-8);
        assert!(lqr.care.relative_residual <= 1e-10 && lqr.care.max_closed_loop_real_part < 0.0);
        let k = [-292.5566, -127.8298, -60.18928, -28.97736];
        for j in 0..4 {
            assert!((lqr.k[(1, j)] - k[j]).abs() <= 5e-7 * k[j].abs(), "K[1,{j}]");
            assert_eq!(lqr.k[(0, j)], 0.0, "passive row exactly zero");
        }
    }

    /// Pendubot A.0/2.0 S of `con_sac_lqr.py`, and the S of `ilqr_tvlqr_lqr`'s LQR stage (printed
    /// to 9 digits: 5e-9 relative; `docs/controllers.md`, reference solutions).
    #[test]
    #[allow(
        clippy::needless_range_loop,
        reason = "index loops follow the matrix formulas (several arrays share the index)"
    )]
    fn pendubot_v1_s_matrices() {
        let p = model("design_A.0_model_2.0_leaderboard.toml");
        let w = LqrWeights::diagonal([1.92, 1.92, 0.3, 0.3], 0.82, 100.0, 0.0);
        let lqr = LqrSpec::design(&p, Robot::Pendubot, UPRIGHT, &w).unwrap();
        let s = [
            [78.57934201124567, 56.53751913776947, 17.89996146741197, 8.073612858295814],
            [0.0, 43.62786774581156, 13.06971194928728, 6.041705515910111],
            [0.0, 0.0, 4.125964000971944, 1.864116086667296],
            [0.0, 0.0, 0.0, 0.8609202333737846],
        ];
        assert_rel(&lqr.s, &s, 1e-8);
        assert!(lqr.care.relative_residual <= 1e-10 && lqr.care.max_closed_loop_real_part < 0.0);
        let k = [-28.13906, -27.51267, -6.635081, -3.886093];
        for j in 0..4 {
            assert!((lqr.k[(0, j)] - k[j]).abs() <= 5e-7 * k[j].abs());
            assert_eq!(lqr.k[(1, j)], 0.0);
        }
        let w = LqrWeights::diagonal([0.97, 0.93, 0.39, 0.26], 0.11, 1000.0, 0.0);
        let lqr = LqrSpec::design(&p, Robot::Pendubot, UPRIGHT, &w).unwrap();
        let s = [
            [30.3321243, 23.4874171, 7.14767890, 3.12594093],
            [0.0, 19.3912576, 5.66239228, 2.49965335],
            [0.0, 0.0, 1.73374938, 0.757233717],
            [0.0, 0.0, 0.0, 0.336008029],
        ];
        assert_rel(&lqr.s, &s, 5e-9);
        let k = [-49.09137, -47.13083, -11.55436, -6.914613];
        for j in 0..4 {
            assert!((lqr.k[(0, j)] - k[j]).abs() <= 5e-7 * k[j].abs());
        }
    }

    /// Design C.1 (model 1.1 = model 1.0 with the leaderboard overrides): S11 to the printed 8
    /// digits and K to the printed 7 (`docs/controllers.md`, reference solutions).
    #[test]
    fn design_c1_values() {
        let p = model("design_C.1_model_1.0_leaderboard.toml");
        let w = LqrWeights::diagonal([0.97, 0.93, 0.39, 0.26], 0.11, 1000.0, 0.0);
        let a = LqrSpec::design(&p, Robot::Acrobot, UPRIGHT, &w).unwrap();
        assert!((a.s[(0, 0)] - 1298.4814).abs() < 5e-5, "{}", a.s[(0, 0)]);
        for (j, k) in [-332.6368, -138.8714, -70.46574, -32.08092].iter().enumerate() {
            assert!((a.k[(1, j)] - k).abs() <= 5e-7 * k.abs(), "K[{j}] {}", a.k[(1, j)]);
        }
        let w = LqrWeights::diagonal([1.92, 1.92, 0.3, 0.3], 0.82, 100.0, 0.0);
        let pb = LqrSpec::design(&p, Robot::Pendubot, UPRIGHT, &w).unwrap();
        assert!((pb.s[(0, 0)] - 135.5276).abs() < 5e-5, "{}", pb.s[(0, 0)]);
        for (j, k) in [-37.45798, -36.58744, -8.751746, -6.430108].iter().enumerate() {
            assert!((pb.k[(0, j)] - k).abs() <= 5e-7 * k.abs(), "K[{j}] {}", pb.k[(0, j)]);
        }
    }

    #[test]
    fn control_law_wraps_cuts_and_clips() {
        let p = model("design_C.0_model_3.0_leaderboard.toml");
        let w = LqrWeights::diagonal([0.97, 0.93, 0.39, 0.26], 0.11, 15.0, 0.0);
        let lqr =
            LqrSpec::design(&p, Robot::Acrobot, State::new(3.0 * std::f64::consts::PI, 0.0, 0.0, 0.0), &w).unwrap();
        assert!((lqr.goal[0] - std::f64::consts::PI).abs() < 1e-15);
        let x = State::new(std::f64::consts::PI + 0.001, -0.002, 0.01, 0.0);
        let u = lqr.torque(&x);
        let e = State::new(0.001, -0.002, 0.01, 0.0);
        assert!((u[1] + (lqr.k * e)[1]).abs() < 1e-9 && u[0] == 0.0);
        // a full turn of either angle changes nothing
        let turned = x + State::new(2.0 * TAU, -TAU, 0.0, 0.0);
        assert!((lqr.torque(&turned) - u).norm() < 1e-9);
        // clipped at 6 N·m
        let big = State::new(std::f64::consts::PI + 0.05, 0.0, 0.0, 0.0);
        assert!(lqr.cost_to_go(&big) < 15.0);
        assert_eq!(lqr.torque(&big)[1].abs(), 6.0);
        // beyond the cut: the failure value
        let far = State::new(std::f64::consts::PI + 0.3, 0.0, 0.0, 0.0);
        assert!(lqr.cost_to_go(&far) > 15.0);
        assert_eq!(lqr.torque(&far), Torque::zeros());
        let nan = LqrSpec { failure_value: f64::NAN, ..lqr };
        assert!(nan.torque(&far)[1].is_nan());
    }
}
