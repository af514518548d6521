//! The plant equations: mass matrix, Coriolis, gravity, friction, forward dynamics and energy.

use nalgebra::{Matrix2, Vector2};

use super::{ModelParams, Robot};
use crate::{State, Torque};

/// The double-pendulum plant of `docs/simulator.md` ("Plant") with a fixed actuation matrix `B`:
///
/// `q̈ = M(q)⁻¹ · (G(q) + B·u − C(q, q̇)·q̇ − F(q̇))`.
///
/// Constants are folded in the reference's left-to-right evaluation order, so folding does not
/// change a bit. Friction terms are skipped when all of `b`, `cf` are zero (same bits: `F = 0`).
#[derive(Debug, Clone)]
pub struct Plant {
    /// The physical parameters the constants below were folded from (change them only through
    /// [`Plant::new`], or the folded constants go stale).
    pub params: ModelParams,
    /// Actuation matrix `B` (2×2, diagonal 0/1 in every use of the reference).
    pub b: Matrix2<f64>,
    /// `h = m2·l1·r2`.
    pub(super) h: f64,
    /// `I1 + I2 + m2·l1²`.
    m11_const: f64,
    /// `gr²·Ir` and `Ir`, the motor-inertia terms.
    gr2_ir: f64,
    gr_ir: f64,
    /// `m1·g·r1`, `m2·g`, `m2·g·r2`.
    pub(super) m1gr1: f64,
    pub(super) m2g: f64,
    pub(super) m2gr2: f64,
    has_friction: bool,
}

impl Plant {
    /// Plant with an explicit actuation matrix `B` (use `Matrix2::identity()` for the simulation
    /// leaderboards' full `B`, `docs/simulator.md`).
    pub fn new(params: ModelParams, b: Matrix2<f64>) -> Self {
        let p = params;
        Plant {
            params,
            b,
            h: p.m2 * p.l1 * p.r2,
            m11_const: p.I1 + p.I2 + p.m2 * (p.l1 * p.l1),
            gr2_ir: p.gr * p.gr * p.Ir,
            gr_ir: p.gr * p.Ir,
            m1gr1: p.m1 * p.g * p.r1,
            m2g: p.m2 * p.g,
            m2gr2: p.m2 * p.g * p.r2,
            has_friction: p.b1 != 0.0 || p.b2 != 0.0 || p.cf1 != 0.0 || p.cf2 != 0.0,
        }
    }

    /// Plant with the robot's reduced `B` (the robustness benchmark's plant).
    pub fn for_robot(params: ModelParams, robot: Robot) -> Self {
        Self::new(params, robot.actuation())
    }

    /// Mass matrix `M(q)` including motor inertia: `M11 = I1 + I2 + m2 l1² + 2h c2 + gr² Ir + Ir`,
    /// `M12 = M21 = I2 + h c2 − gr Ir`, `M22 = I2 + gr² Ir`.
    #[inline(always)]
    pub fn mass_matrix(&self, q2: f64) -> Matrix2<f64> {
        let p = &self.params;
        let hc2 = self.h * q2.cos();
        let m11 = self.m11_const + 2.0 * hc2 + self.gr2_ir + p.Ir;
        let m12 = p.I2 + hc2 - self.gr_ir;
        let m22 = p.I2 + self.gr2_ir;
        Matrix2::new(m11, m12, m12, m22)
    }

    /// Coriolis/centrifugal term `C(q, q̇)·q̇ = [−h s2 (2 q̇1 q̇2 + q̇2²), h s2 q̇1²]`, evaluated as the
    /// reference does: `C` first, then the product as NumPy's `dot` computes it (`matvec2`).
    #[inline(always)]
    pub fn coriolis_times_qd(&self, x: &State) -> Vector2<f64> {
        let hs2 = self.h * x[1].sin();
        let c11 = -2.0 * hs2 * x[3];
        let c12 = -hs2 * x[3];
        let c21 = hs2 * x[2];
        Vector2::new(dot2(c11, x[2], c12, x[3]), c21 * x[2] + 0.0 * x[3])
    }

    /// Gravity vector `G(q)` (a generalized force on the right-hand side):
    /// `G1 = −m1 g r1 s1 − m2 g (l1 s1 + r2 s12)`, `G2 = −m2 g r2 s12`.
    #[inline(always)]
    pub fn gravity(&self, x: &State) -> Vector2<f64> {
        let s1 = x[0].sin();
        let s12 = (x[0] + x[1]).sin();
        let g1 = -self.m1gr1 * s1 - self.m2g * (self.params.l1 * s1 + self.params.r2 * s12);
        Vector2::new(g1, -self.m2gr2 * s12)
    }

    /// Friction `F_i = b_i q̇_i + cf_i·atan(100 q̇_i)`.
    #[inline(always)]
    pub fn friction(&self, x: &State) -> Vector2<f64> {
        let p = &self.params;
        Vector2::new(p.b1 * x[2] + p.cf1 * (100.0 * x[2]).atan(), p.b2 * x[3] + p.cf2 * (100.0 * x[3]).atan())
    }

    /// Forward dynamics `q̈ = M⁻¹ (G + B u − C q̇ − F)`, in the reference's floating-point operations:
    /// the inverse as `np.linalg.inv` computes it (`inverse_sym_lapack`), then the product as
    /// `np.dot` does (`matvec2`). `docs/simulator.md`, "Bit for bit".
    #[inline(always)]
    pub fn forward_dynamics(&self, x: &State, u: &Torque) -> Vector2<f64> {
        let mut force = self.gravity(x) + self.b * u - self.coriolis_times_qd(x);
        if self.has_friction {
            force -= self.friction(x);
        }
        let m = self.mass_matrix(x[1]);
        matvec2(&inverse_sym_lapack(m[(0, 0)], m[(0, 1)], m[(1, 1)]), &force)
    }

    /// State derivative `ẋ = f(x, u) = [q̇1, q̇2, q̈1, q̈2]`.
    #[inline(always)]
    pub fn rhs(&self, x: &State, u: &Torque) -> State {
        let qdd = self.forward_dynamics(x, u);
        State::new(x[2], x[3], qdd[0], qdd[1])
    }

    /// Kinetic energy `½ q̇ᵀ M(q) q̇` (with the full `M`, including motor inertia).
    pub fn kinetic_energy(&self, x: &State) -> f64 {
        let qd = Vector2::new(x[2], x[3]);
        0.5 * qd.dot(&(self.mass_matrix(x[1]) * qd))
    }

    /// Potential energy with zero level at the shoulder: `−m1 g r1 c1 − m2 g (l1 c1 + r2 c12)`.
    pub fn potential_energy(&self, x: &State) -> f64 {
        let c1 = x[0].cos();
        let c12 = (x[0] + x[1]).cos();
        -self.m1gr1 * c1 - self.m2g * (self.params.l1 * c1 + self.params.r2 * c12)
    }

    /// Total mechanical energy `E = T + V` (J): [`kinetic_energy`](Self::kinetic_energy) plus
    /// [`potential_energy`](Self::potential_energy).
    pub fn total_energy(&self, x: &State) -> f64 {
        self.kinetic_energy(x) + self.potential_energy(x)
    }

    /// Forward kinematics: `[elbow, end effector]` positions `(x, y)` in the plane, y up.
    pub fn forward_kinematics(&self, q1: f64, q2: f64) -> [[f64; 2]; 2] {
        let p = &self.params;
        let elbow = [p.l1 * q1.sin(), -p.l1 * q1.cos()];
        let ee = [elbow[0] + p.l2 * (q1 + q2).sin(), elbow[1] - p.l2 * (q1 + q2).cos()];
        [elbow, ee]
    }

    /// End-effector height `y_ee = −l1 cos q1 − l2 cos(q1 + q2)`.
    pub fn end_effector_height(&self, q1: f64, q2: f64) -> f64 {
        end_effector_height(self.params.l1, self.params.l2, q1, q2)
    }
}

/// End-effector height for link lengths `l1`, `l2`.
#[inline]
pub fn end_effector_height(l1: f64, l2: f64, q1: f64, q2: f64) -> f64 {
    -l1 * q1.cos() - l2 * (q1 + q2).cos()
}

/// `a·x + b·y` as NumPy's `dot` of a 2×2 matrix row with a 2-vector computes it through OpenBLAS's
/// `dgemv` kernel on an FMA machine: `fma(a, x, b·y)` (one rounding less than the plain sum).
#[inline(always)]
fn dot2(a: f64, x: f64, b: f64, y: f64) -> f64 {
    a.mul_add(x, b * y)
}

/// `A·r` for a 2×2 matrix, each row by [`dot2`] (NumPy's `A.dot(r)`).
#[inline(always)]
pub(crate) fn matvec2(a: &Matrix2<f64>, r: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(dot2(a[(0, 0)], r[0], a[(0, 1)], r[1]), dot2(a[(1, 0)], r[0], a[(1, 1)], r[1]))
}

/// The inverse of the symmetric matrix `[[a, b], [b, d]]` in the floating-point operations of
/// `np.linalg.inv` (LAPACK `dgesv` against the identity, as OpenBLAS computes it): `getrf` with
/// partial pivoting (rows swapped when `|b| > |a|`) scales the column below the pivot by the pivot's
/// reciprocal and updates `d' = d − l·u`; `getrs` solves the unit-lower then the upper triangle
/// column by column, multiplying by the reciprocal of each diagonal element.
/// Zero pivots give infinities or NaN (the simulator then reports a divergence).
#[inline(always)]
pub(crate) fn inverse_sym_lapack(a: f64, b: f64, d: f64) -> Matrix2<f64> {
    if b.abs() > a.abs() {
        // P·A = [[b, d], [a, b]] = L·U with L = [[1, 0], [l, 1]], U = [[b, d], [0, d']]
        let l = a * (1.0 / b);
        let (inv_u11, inv_u22) = (1.0 / b, 1.0 / (b - l * d));
        // the permuted identity's columns [0, 1] and [1, −l] through U⁻¹
        let (x1c0, x1c1) = (inv_u22, -l * inv_u22);
        Matrix2::new((0.0 - d * x1c0) * inv_u11, (1.0 - d * x1c1) * inv_u11, x1c0, x1c1)
    } else {
        // A = L·U with L = [[1, 0], [l, 1]], U = [[a, b], [0, d']]
        let l = b * (1.0 / a);
        let (inv_u11, inv_u22) = (1.0 / a, 1.0 / (d - l * b));
        // the identity's columns through L⁻¹: [1, −l] and [0, 1], then through U⁻¹
        let (x1c0, x1c1) = (-l * inv_u22, inv_u22);
        Matrix2::new((1.0 - b * x1c0) * inv_u11, (0.0 - b * x1c1) * inv_u11, x1c0, x1c1)
    }
}

/// `M⁻¹ r` for a 2×2 matrix by the explicit inverse (equal to a general inverse up to rounding).
#[inline]
pub(crate) fn solve2(m: &Matrix2<f64>, r: &Vector2<f64>) -> Vector2<f64> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    Vector2::new((m[(1, 1)] * r[0] - m[(0, 1)] * r[1]) / det, (m[(0, 0)] * r[1] - m[(1, 0)] * r[0]) / det)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// The golden parameter set P (design C.1 / model 1.0 after leaderboard overrides).
    pub(crate) fn p_c1() -> ModelParams {
        ModelParams {
            m1: 0.5234602302310271,
            m2: 0.6255677234174437,
            l1: 0.2,
            l2: 0.3,
            r1: 0.2,
            r2: 0.25569305436052964,
            I1: 0.031887199591513114,
            I2: 0.05086984812807257,
            b1: 0.0,
            b2: 0.0,
            cf1: 0.0,
            cf2: 0.0,
            Ir: 0.0,
            gr: 6.0,
            g: 9.81,
            tl1: 6.0,
            tl2: 6.0,
        }
    }

    fn p_full() -> ModelParams {
        ModelParams { b1: 0.001, b2: 0.001, cf1: 0.16, cf2: 0.12, Ir: 6.287203962819607e-05, ..p_c1() }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn spec_test_vectors_plant_terms() {
        let plant = Plant::new(p_c1(), Matrix2::identity());
        let m = plant.mass_matrix(0.0);
        assert!(close(m[(0, 0)], 0.17176108542027113) && close(m[(0, 1)], 0.08286051251006642));
        let m = Plant::new(p_full(), Matrix2::identity()).mass_matrix(0.0);
        assert!(close(m[(0, 0)], 0.1740873508865144) && close(m[(1, 1)], 0.05313324155468763));
        let g = plant.gravity(&State::new(FRAC_PI_2, 0.0, 0.0, 0.0));
        assert!(close(g[0], -3.823534932995098) && close(g[1], -1.5691420879367979));
        let c = plant.coriolis_times_qd(&State::new(0.0, FRAC_PI_2, 1.0, 2.0));
        assert!(close(c[0], -0.2559253150559508) && close(c[1], 0.03199066438199385));
        let f = Plant::new(p_full(), Matrix2::identity()).friction(&State::new(0.0, 0.0, 1.0, -1.0));
        assert!(close(f[0], 0.250727465617317) && close(f[1], -0.18829559921298777));
    }

    #[test]
    fn spec_test_vectors_forward_dynamics() {
        let acro = Plant::for_robot(p_c1(), Robot::Acrobot);
        let qdd = acro.forward_dynamics(&State::new(FRAC_PI_2, 0.0, 0.0, 0.0), &Torque::zeros());
        assert!(close(qdd[0], -34.45333863049819) && close(qdd[1], 25.27389516540838));
        let qdd = acro.forward_dynamics(&State::zeros(), &Torque::new(1.0, 1.0));
        assert!(close(qdd[0], -44.27265367757601) && close(qdd[1], 91.7725321717313));
        let full = Plant::new(p_c1(), Matrix2::identity());
        let qdd = full.forward_dynamics(&State::zeros(), &Torque::new(1.0, 1.0));
        assert!(close(qdd[0], -17.092720793001583) && close(qdd[1], 47.49987849415529));
        let pf = Plant::for_robot(p_full(), Robot::Acrobot);
        let qdd = pf.forward_dynamics(&State::new(FRAC_PI_2, 0.0, 0.5, -0.3), &Torque::new(0.0, 0.7));
        assert!(close(qdd[0], -65.37136820654472) && close(qdd[1], 88.60178109953537));
        let qdd = full.forward_dynamics(&State::new(PI, 0.0, 0.0, 0.0), &Torque::zeros());
        assert!(qdd.norm() < 1e-12);
    }

    /// The frictionless fast path gives the same bits as evaluating the full right-hand side.
    #[test]
    fn fast_path_without_friction_gives_the_same_bits() {
        let plant = Plant::new(p_c1(), Matrix2::identity());
        assert!(!plant.has_friction);
        for k in 0..200 {
            let s = k as f64 * 0.37;
            let x = State::new(s.sin() * 3.0, (1.3 * s).cos() * 3.0, 7.0 * (0.7 * s).sin(), -6.0 * (0.3 * s).cos());
            let u = Torque::new(s.cos(), -s.sin());
            let full = plant.gravity(&x) + plant.b * u - plant.coriolis_times_qd(&x) - plant.friction(&x);
            let m = plant.mass_matrix(x[1]);
            let expect = matvec2(&inverse_sym_lapack(m[(0, 0)], m[(0, 1)], m[(1, 1)]), &full);
            let got = plant.forward_dynamics(&x, &u);
            assert_eq!(got[0].to_bits(), expect[0].to_bits());
            assert_eq!(got[1].to_bits(), expect[1].to_bits());
        }
    }

    fn numpy_rows(csv: &str, width: usize) -> Vec<Vec<f64>> {
        let rows: Vec<Vec<f64>> =
            csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect()).collect();
        assert!(rows.len() >= 400 && rows.iter().all(|r| r.len() == width));
        rows
    }

    /// Bit for bit what `np.linalg.inv` gives for symmetric 2×2 matrices, with and without the row swap
    /// (`tests/fixtures/numpy_bits/`: numpy 2.3.5, OpenBLAS 0.3.30, an FMA CPU). The explicit inverse
    /// `solve2` disagrees in the last bit on most of them, which a 60-s run amplifies to different runs.
    #[test]
    fn inverse_has_the_bits_of_numpy_linalg_inv() {
        let rows = numpy_rows(include_str!("../../tests/fixtures/numpy_bits/inverse.csv"), 7);
        let (mut swapped, mut solve2_differs) = (0, 0);
        for r in &rows {
            let inv = inverse_sym_lapack(r[0], r[1], r[2]);
            for (k, (i, j)) in [(0, 0), (0, 1), (1, 0), (1, 1)].into_iter().enumerate() {
                assert_eq!(inv[(i, j)].to_bits(), r[3 + k].to_bits(), "inv({}, {}, {})[{i}][{j}]", r[0], r[1], r[2]);
            }
            swapped += usize::from(r[1].abs() > r[0].abs());
            let m = Matrix2::new(r[0], r[1], r[1], r[2]);
            let e0 = solve2(&m, &Vector2::new(1.0, 0.0));
            solve2_differs += usize::from(e0[0] != r[3] || e0[1] != r[5]);
        }
        assert!(swapped >= 100, "both pivot branches are covered ({swapped} swapped)");
        assert!(solve2_differs >= 100, "the fixture tells the two inverses apart ({solve2_differs})");
    }

    /// Bit for bit what `A.dot(x)` gives for a 2×2 `A` (`fma(a00, x0, a01·x1)` per row).
    #[test]
    fn matrix_vector_product_has_the_bits_of_numpy_dot() {
        let rows = numpy_rows(include_str!("../../tests/fixtures/numpy_bits/dot.csv"), 8);
        let mut plain_differs = 0;
        for r in &rows {
            let y = matvec2(&Matrix2::new(r[0], r[1], r[2], r[3]), &Vector2::new(r[4], r[5]));
            assert_eq!((y[0].to_bits(), y[1].to_bits()), (r[6].to_bits(), r[7].to_bits()), "row {r:?}");
            plain_differs += usize::from(r[0] * r[4] + r[1] * r[5] != r[6]);
        }
        assert!(plain_differs >= 50, "the fixture tells fma from the plain sum apart ({plain_differs})");
    }

    #[test]
    fn spec_test_vectors_energy_and_kinematics() {
        let plant = Plant::new(p_c1(), Matrix2::identity());
        assert!(close(plant.kinetic_energy(&State::new(0.0, 0.0, 1.0, -1.0)), 0.028454954264105433));
        let full = Plant::new(p_full(), Matrix2::identity());
        assert!(close(full.kinetic_energy(&State::new(0.0, 0.0, 1.0, -1.0)), 0.031127015948303763));
        assert!(close(plant.potential_energy(&State::new(PI, 0.0, 0.0, 0.0)), 3.823534932995098));
        assert!(close(plant.potential_energy(&State::zeros()), -3.823534932995098));
        let [elbow, ee] = plant.forward_kinematics(FRAC_PI_2, 0.0);
        assert!(close(elbow[0], 0.2) && close(ee[0], 0.5) && ee[1].abs() < 1e-15);
        assert!(close(plant.end_effector_height(PI, 0.0), 0.5));
    }
}
