//! Analytic linearisation of the forward dynamics about a state and torque.

use nalgebra::{Matrix2, Matrix4, Matrix4x2, Vector2};

use super::plant::solve2;
use super::Plant;
use crate::{State, Torque};

/// Continuous-time linearisation `ẋ ≈ A (x − x0) + B (u − u0)` of `f(x, u) = [q̇; q̈]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization {
    /// State Jacobian `A = ∂f/∂x` (4×4, state order `[q1, q2, q̇1, q̇2]`); its upper rows are
    /// `[0 I]`.
    pub a: Matrix4<f64>,
    /// Input Jacobian `B = ∂f/∂u` (4×2): `[0; M⁻¹ B_act]` with the plant's actuation matrix
    /// `B_act`, so column `j` is the effect of the torque on joint `j + 1` (zero for a passive joint).
    pub b: Matrix4x2<f64>,
}

impl Linearization {
    /// Forward-Euler discretisation `A_d = I + dt·A`, `B_d = dt·B` (used by TVLQR).
    pub fn discretize_euler(&self, dt: f64) -> (Matrix4<f64>, Matrix4x2<f64>) {
        (Matrix4::identity() + self.a * dt, self.b * dt)
    }
}

impl Plant {
    /// Analytic Jacobians of `f` at `(x, u)`, valid for any motor inertia `Ir`:
    ///
    /// `∂q̈/∂x_i = −M⁻¹ (∂M/∂x_i) q̈ + M⁻¹ (∂G/∂x_i − ∂(C q̇)/∂x_i − ∂F/∂x_i)`, with
    /// `∂M/∂q2 = −h s2 [[2, 1], [1, 0]]` the only non-zero mass-matrix derivative, and
    /// `B_lin = [0; M⁻¹ B]`.
    pub fn linearize(&self, x: &State, u: &Torque) -> Linearization {
        let p = &self.params;
        let (s2, c2) = x[1].sin_cos();
        let c1 = x[0].cos();
        let c12 = (x[0] + x[1]).cos();
        let (qd1, qd2) = (x[2], x[3]);
        let h = self.h;
        let m = self.mass_matrix(x[1]);
        let qdd = self.forward_dynamics(x, u);

        let g12 = -self.m2gr2 * c12;
        let dg_dq1 = Vector2::new(-self.m1gr1 * c1 - self.m2g * p.l1 * c1 + g12, g12);
        let dg_dq2 = Vector2::new(g12, g12);
        let dm_dq2 = Matrix2::new(2.0, 1.0, 1.0, 0.0) * (-h * s2);
        let dcqd_dq2 = Vector2::new(-h * c2 * (2.0 * qd1 * qd2 + qd2 * qd2), h * c2 * qd1 * qd1);
        let dcqd_dqd1 = Vector2::new(-2.0 * h * s2 * qd2, 2.0 * h * s2 * qd1);
        let dcqd_dqd2 = Vector2::new(-2.0 * h * s2 * (qd1 + qd2), 0.0);
        let df1 = p.b1 + 100.0 * p.cf1 / (1.0 + (100.0 * qd1).powi(2));
        let df2 = p.b2 + 100.0 * p.cf2 / (1.0 + (100.0 * qd2).powi(2));

        let cols = [
            solve2(&m, &dg_dq1),
            solve2(&m, &(dg_dq2 - dcqd_dq2 - dm_dq2 * qdd)),
            solve2(&m, &(-dcqd_dqd1 - Vector2::new(df1, 0.0))),
            solve2(&m, &(-dcqd_dqd2 - Vector2::new(0.0, df2))),
        ];
        let mut a = Matrix4::zeros();
        a[(0, 2)] = 1.0;
        a[(1, 3)] = 1.0;
        for (j, col) in cols.iter().enumerate() {
            a[(2, j)] = col[0];
            a[(3, j)] = col[1];
        }
        let mut b = Matrix4x2::zeros();
        for j in 0..2 {
            let col = solve2(&m, &self.b.column(j).into_owned());
            b[(2, j)] = col[0];
            b[(3, j)] = col[1];
        }
        Linearization { a, b }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::plant::tests::p_c1;
    use crate::model::{ModelParams, Robot};
    use std::f64::consts::PI;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1.0)
    }

    #[test]
    #[allow(
        clippy::needless_range_loop,
        reason = "index loops follow the matrix formulas (several arrays share the index)"
    )]
    fn goal_linearization_matches_spec_7_5() {
        let lin = Plant::for_robot(p_c1(), Robot::Acrobot).linearize(&State::new(PI, 0.0, 0.0, 0.0), &Torque::zeros());
        let expect = [[34.453338630498166, -26.82090759365122], [-25.273895165408334, 74.53405851706304]];
        for i in 0..2 {
            for j in 0..2 {
                assert!(close(lin.a[(2 + i, j)], expect[i][j], 1e-12), "{i}{j}");
                assert!(lin.a[(2 + i, 2 + j)].abs() < 1e-15);
            }
        }
        assert!(close(lin.b[(2, 1)], -44.27265367757601, 1e-12) && close(lin.b[(3, 1)], 91.7725321717313, 1e-12));
        assert_eq!(lin.b.column(0).norm(), 0.0);
        let friction = ModelParams { b1: 0.001, b2: 0.001, cf1: 0.16, cf2: 0.12, ..p_c1() };
        let lin =
            Plant::for_robot(friction, Robot::Acrobot).linearize(&State::new(PI, 0.0, 0.0, 0.0), &Torque::zeros());
        let expect = [[-434.9061060860755, 531.3161167845897], [708.4067314948937, -1101.3621585929473]];
        for i in 0..2 {
            for j in 0..2 {
                assert!(close(lin.a[(2 + i, 2 + j)], expect[i][j], 1e-12));
            }
        }
    }

    /// Central finite differences with step 1e-6 have truncation error O(1e-12·f''') and rounding
    /// error O(1e-16·|f|/1e-6) ≈ 1e-8 relative: 1e-6 relative is a safe bound that still catches
    /// any wrong term (those are O(1)).
    #[test]
    fn jacobians_match_central_differences_with_motor_inertia_and_friction() {
        let params = ModelParams { b1: 0.02, b2: -0.01, cf1: 0.16, cf2: 0.12, Ir: 6.287203962819607e-05, ..p_c1() };
        let plant = Plant::new(params, nalgebra::Matrix2::identity());
        let points = [
            (State::new(0.3, -1.2, 0.05, -0.02), Torque::new(0.4, -1.3)),
            (State::new(2.5, 0.7, 1.5, -3.0), Torque::new(-2.0, 0.5)),
            (State::new(PI, 0.0, 0.0, 0.0), Torque::zeros()),
        ];
        let eps = 1e-6;
        for (x, u) in points {
            let lin = plant.linearize(&x, &u);
            for j in 0..4 {
                let mut dx = State::zeros();
                dx[j] = eps;
                let fd = (plant.rhs(&(x + dx), &u) - plant.rhs(&(x - dx), &u)) / (2.0 * eps);
                for i in 0..4 {
                    assert!(close(lin.a[(i, j)], fd[i], 1e-6), "A[{i},{j}] at {x:?}: {} vs {}", lin.a[(i, j)], fd[i]);
                }
            }
            for j in 0..2 {
                let mut du = Torque::zeros();
                du[j] = eps;
                let fd = (plant.rhs(&x, &(u + du)) - plant.rhs(&x, &(u - du))) / (2.0 * eps);
                for i in 0..4 {
                    assert!(close(lin.b[(i, j)], fd[i], 1e-6));
                }
            }
        }
    }
}
