//! Continuous-time algebraic Riccati equation (CARE) for the 4-state, 2-input plant:
//!
//! `Aᵀ S + S A − S G S + Q = 0`, `G = B R⁻¹ Bᵀ`,
//!
//! with the stabilising solution `S = Sᵀ ⪰ 0` (all eigenvalues of `A − G S` in the open left
//! half-plane). The gain of the LQR `u = −K x` is `K = R⁻¹ Bᵀ S`.
//!
//! Method: the matrix-sign function of the Hamiltonian `H = [[A, −G], [−Q, −Aᵀ]]` (Newton
//! iteration `Z ← (Z/c + c Z⁻¹)/2` with determinant scaling `c = |det Z|^{1/8}`). The stable
//! invariant subspace of `H` is the null space of `sign(H) + I` and is spanned by `[I; S]`, so `S`
//! solves the overdetermined system `[W12; W22 + I] S = −[W11 + I; W21]` (least squares via the
//! normal equations). The result is then refined by Newton–Kleinman steps: with
//! `K_k = R⁻¹ Bᵀ S_k`, `S_{k+1}` solves the Lyapunov equation
//! `(A − B K_k)ᵀ S + S (A − B K_k) + Q + K_kᵀ R K_k = 0`, which converges quadratically from any
//! stabilising start and removes the rounding of the sign iteration.

use nalgebra::{Matrix2, Matrix2x4, Matrix4, Matrix4x2, SMatrix, SVector};

/// Why no stabilising solution was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// `Q`, `R`, `A` or `B` has a non-finite entry, `Q` is not symmetric positive semi-definite
    /// or `R` is not symmetric positive definite.
    #[error("bad weights: {0}")]
    BadWeights(String),
    /// The pair `(A, B)` is not stabilisable or `(A, Q)` has an unobservable mode on the
    /// imaginary axis: the Hamiltonian has no n-dimensional stable subspace of the form `[I; S]`.
    #[error("no stabilising solution of the Riccati equation: {0}")]
    NoStabilisingSolution(String),
}

/// The stabilising solution with its diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CareSolution {
    /// `S`, symmetric.
    pub s: Matrix4<f64>,
    /// `K = R⁻¹ Bᵀ S`.
    pub k: Matrix2x4<f64>,
    /// `‖Aᵀ S + S A − S G S + Q‖_F / (‖Aᵀ S‖_F + ‖S A‖_F + ‖S G S‖_F + ‖Q‖_F)`.
    pub relative_residual: f64,
    /// Largest real part of the eigenvalues of `A − B K` (negative: Hurwitz).
    pub max_closed_loop_real_part: f64,
}

/// Relative residual above which a solution is rejected (the solver reaches ~1e-15).
const ACCEPT_RESIDUAL: f64 = 1e-8;
const SIGN_MAX_ITER: usize = 100;
const SIGN_TOL: f64 = 1e-13;
const NEWTON_MAX_ITER: usize = 20;

/// Solve the CARE for the stabilising `S` (see the module documentation).
#[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
pub(super) fn solve_care(
    a: &Matrix4<f64>,
    b: &Matrix4x2<f64>,
    q: &Matrix4<f64>,
    r: &Matrix2<f64>,
) -> Result<CareSolution, RiccatiError> {
    check_weights(a, b, q, r)?;
    let r_inv = r.try_inverse().ok_or_else(|| RiccatiError::BadWeights("R is singular".into()))?;
    let g = b * r_inv * b.transpose();

    let mut s = sign_solution(a, &g, q)?;
    // Newton–Kleinman refinement.
    let mut best = (residual(a, &g, q, &s), s);
    for _ in 0..NEWTON_MAX_ITER {
        let k = r_inv * b.transpose() * s;
        let acl = a - b * k;
        let rhs = -(q + k.transpose() * r * k);
        let Some(next) = solve_lyapunov(&acl, &rhs) else { break };
        let next = symmetrize(&next);
        let res = residual(a, &g, q, &next);
        if !res.is_finite() {
            break;
        }
        let improved = res < best.0;
        if improved {
            best = (res, next);
        }
        s = next;
        if res < 1e-15 || !improved {
            break;
        }
    }
    let (relative_residual, s) = best;
    let k = r_inv * b.transpose() * s;
    let max_re = max_real_eigenvalue(&(a - b * k));
    if !(relative_residual <= ACCEPT_RESIDUAL) {
        return Err(RiccatiError::NoStabilisingSolution(format!(
            "relative residual {relative_residual:.3e} after refinement (is (A, B) stabilisable?)"
        )));
    }
    if !(max_re < 0.0) {
        return Err(RiccatiError::NoStabilisingSolution(format!(
            "A − BK has an eigenvalue with real part {max_re:.3e} ≥ 0 (is (A, B) stabilisable?)"
        )));
    }
    Ok(CareSolution { s, k, relative_residual, max_closed_loop_real_part: max_re })
}

#[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
fn check_weights(a: &Matrix4<f64>, b: &Matrix4x2<f64>, q: &Matrix4<f64>, r: &Matrix2<f64>) -> Result<(), RiccatiError> {
    let bad = |m: &str| RiccatiError::BadWeights(format!("{m} has a non-finite entry"));
    if a.iter().any(|v| !v.is_finite()) {
        return Err(bad("A"));
    }
    if b.iter().any(|v| !v.is_finite()) {
        return Err(bad("B"));
    }
    if q.iter().any(|v| !v.is_finite()) {
        return Err(bad("Q"));
    }
    if r.iter().any(|v| !v.is_finite()) {
        return Err(bad("R"));
    }
    let scale_q = q.norm().max(f64::MIN_POSITIVE);
    if (q - q.transpose()).norm() > 1e-12 * scale_q {
        return Err(RiccatiError::BadWeights("Q is not symmetric".into()));
    }
    let min_q = q.symmetric_eigen().eigenvalues.min();
    if min_q < -1e-12 * scale_q {
        return Err(RiccatiError::BadWeights(format!("Q is not positive semi-definite (eigenvalue {min_q:.3e})")));
    }
    if (r - r.transpose()).norm() > 1e-12 * r.norm() {
        return Err(RiccatiError::BadWeights("R is not symmetric".into()));
    }
    let min_r = r.symmetric_eigen().eigenvalues.min();
    if !(min_r > 0.0) {
        return Err(RiccatiError::BadWeights(format!("R is not positive definite (eigenvalue {min_r:.3e})")));
    }
    Ok(())
}

/// `S` from the matrix sign of the Hamiltonian.
fn sign_solution(a: &Matrix4<f64>, g: &Matrix4<f64>, q: &Matrix4<f64>) -> Result<Matrix4<f64>, RiccatiError> {
    let mut z = SMatrix::<f64, 8, 8>::zeros();
    z.fixed_view_mut::<4, 4>(0, 0).copy_from(a);
    z.fixed_view_mut::<4, 4>(0, 4).copy_from(&(-g));
    z.fixed_view_mut::<4, 4>(4, 0).copy_from(&(-q));
    z.fixed_view_mut::<4, 4>(4, 4).copy_from(&(-a.transpose()));
    let no_solution = || {
        RiccatiError::NoStabilisingSolution(
            "the Hamiltonian has eigenvalues on the imaginary axis (an uncontrollable or unobservable mode there)"
                .into(),
        )
    };
    let mut converged = false;
    for _ in 0..SIGN_MAX_ITER {
        let lu = z.lu();
        let det = lu.determinant();
        let Some(z_inv) = lu.try_inverse() else { return Err(no_solution()) };
        let c = det.abs().powf(1.0 / 8.0);
        if !(c.is_finite() && c > 0.0) {
            return Err(no_solution());
        }
        let next = (z / c + z_inv * c) * 0.5;
        let change = (next - z).norm() / next.norm();
        z = next;
        if !change.is_finite() {
            return Err(no_solution());
        }
        if change < SIGN_TOL {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(no_solution());
    }
    // [W12; W22 + I] S = −[W11 + I; W21]
    let mut lhs = SMatrix::<f64, 8, 4>::zeros();
    let mut rhs = SMatrix::<f64, 8, 4>::zeros();
    lhs.fixed_view_mut::<4, 4>(0, 0).copy_from(&z.fixed_view::<4, 4>(0, 4));
    lhs.fixed_view_mut::<4, 4>(4, 0).copy_from(&(z.fixed_view::<4, 4>(4, 4) + Matrix4::identity()));
    rhs.fixed_view_mut::<4, 4>(0, 0).copy_from(&(-(z.fixed_view::<4, 4>(0, 0) + Matrix4::identity())));
    rhs.fixed_view_mut::<4, 4>(4, 0).copy_from(&(-z.fixed_view::<4, 4>(4, 0)));
    let normal = lhs.transpose() * lhs;
    let s = normal.lu().solve(&(lhs.transpose() * rhs)).ok_or_else(|| {
        RiccatiError::NoStabilisingSolution("the stable subspace of the Hamiltonian is not of the form [I; S]".into())
    })?;
    if s.iter().any(|v| !v.is_finite()) {
        return Err(RiccatiError::NoStabilisingSolution("the sign iteration produced a non-finite S".into()));
    }
    Ok(symmetrize(&s))
}

fn symmetrize(s: &Matrix4<f64>) -> Matrix4<f64> {
    (s + s.transpose()) * 0.5
}

/// Relative residual of the CARE (see [`CareSolution::relative_residual`]).
pub(super) fn residual(a: &Matrix4<f64>, g: &Matrix4<f64>, q: &Matrix4<f64>, s: &Matrix4<f64>) -> f64 {
    let ats = a.transpose() * s;
    let sa = s * a;
    let sgs = s * g * s;
    let res = ats + sa - sgs + q;
    res.norm() / (ats.norm() + sa.norm() + sgs.norm() + q.norm())
}

/// Solve `Aᵀ X + X A = C` for `X` through the Kronecker form
/// `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec X = vec C` (16×16, LU with partial pivoting).
pub(super) fn solve_lyapunov(a: &Matrix4<f64>, c: &Matrix4<f64>) -> Option<Matrix4<f64>> {
    let at = a.transpose();
    let mut big = SMatrix::<f64, 16, 16>::zeros();
    // vec is column-major: index (i, j) ↦ i + 4 j.
    // (Aᵀ X)_{ij} = Σ_k Aᵀ_{ik} X_{kj};  (X A)_{ij} = Σ_k X_{ik} A_{kj}.
    for j in 0..4 {
        for i in 0..4 {
            let row = i + 4 * j;
            for k in 0..4 {
                big[(row, k + 4 * j)] += at[(i, k)];
                big[(row, i + 4 * k)] += a[(k, j)];
            }
        }
    }
    let rhs = SVector::<f64, 16>::from_column_slice(c.as_slice());
    let x = big.lu().solve(&rhs)?;
    let x = Matrix4::from_column_slice(x.as_slice());
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Largest real part of the eigenvalues of a real 4×4 matrix (Schur decomposition).
pub(super) fn max_real_eigenvalue(m: &Matrix4<f64>) -> f64 {
    m.complex_eigenvalues().iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn double_integrator() -> (Matrix4<f64>, Matrix4x2<f64>) {
        let mut a = Matrix4::zeros();
        a[(0, 2)] = 1.0;
        a[(1, 3)] = 1.0;
        let mut b = Matrix4x2::zeros();
        b[(2, 0)] = 1.0;
        b[(3, 1)] = 1.0;
        (a, b)
    }

    /// Two decoupled double integrators with `Q = I`, `R = I`: the scalar CARE gives
    /// `S = [[√3, 1], [1, √3]]` per axis (closed form).
    #[test]
    fn double_integrator_closed_form() {
        let (a, b) = double_integrator();
        let sol = solve_care(&a, &b, &Matrix4::identity(), &Matrix2::identity()).unwrap();
        let r3 = 3f64.sqrt();
        let expect = Matrix4::new(r3, 0.0, 1.0, 0.0, 0.0, r3, 0.0, 1.0, 1.0, 0.0, r3, 0.0, 0.0, 1.0, 0.0, r3);
        assert!((sol.s - expect).norm() < 1e-13, "{}", sol.s);
        assert!(sol.relative_residual < 1e-14);
        assert!(sol.max_closed_loop_real_part < 0.0);
    }

    #[test]
    fn lyapunov_solution_satisfies_its_equation() {
        let a = Matrix4::new(-1.0, 2.0, 0.0, 0.3, 0.0, -2.0, 1.0, 0.0, 0.5, 0.0, -3.0, 1.0, 0.0, 0.1, 0.0, -0.5);
        let c = -Matrix4::identity();
        let x = solve_lyapunov(&a, &c).unwrap();
        assert!((a.transpose() * x + x * a - c).norm() < 1e-13);
    }

    #[test]
    fn uncontrollable_unstable_mode_is_an_error() {
        let (mut a, mut b) = double_integrator();
        b[(3, 1)] = 0.0; // second axis unactuated
        a[(3, 1)] = 1.0; // and unstable
        let err = solve_care(&a, &b, &Matrix4::identity(), &Matrix2::identity()).unwrap_err();
        assert!(matches!(err, RiccatiError::NoStabilisingSolution(_)), "{err}");
    }

    #[test]
    fn uncontrollable_oscillator_is_an_error() {
        let (mut a, mut b) = double_integrator();
        b[(3, 1)] = 0.0;
        a[(3, 1)] = -1.0; // undamped, unactuated oscillator: eigenvalues ±i
        let err = solve_care(&a, &b, &Matrix4::identity(), &Matrix2::identity()).unwrap_err();
        assert!(matches!(err, RiccatiError::NoStabilisingSolution(_)), "{err}");
    }

    #[test]
    fn bad_weights_are_errors() {
        let (a, b) = double_integrator();
        let q = Matrix4::identity();
        let e = solve_care(&a, &b, &q, &Matrix2::new(1.0, 0.0, 0.0, 0.0)).unwrap_err();
        assert!(e.to_string().contains("R is not positive definite"), "{e}");
        let e = solve_care(&a, &b, &-q, &Matrix2::identity()).unwrap_err();
        assert!(e.to_string().contains("Q is not positive semi-definite"), "{e}");
        let mut qn = q;
        qn[(0, 1)] = 0.5;
        assert!(solve_care(&a, &b, &qn, &Matrix2::identity()).unwrap_err().to_string().contains("not symmetric"));
        qn[(0, 1)] = f64::NAN;
        assert!(solve_care(&a, &b, &qn, &Matrix2::identity()).unwrap_err().to_string().contains("non-finite"));
    }

    /// `Q = 0` with an unstable `A`: the stabilising solution still exists (it mirrors the
    /// unstable poles), `S ≠ 0`.
    #[test]
    fn zero_state_weight_unstable_plant() {
        let (mut a, b) = double_integrator();
        a[(2, 0)] = 4.0;
        a[(3, 1)] = 1.0;
        let sol = solve_care(&a, &b, &Matrix4::zeros(), &Matrix2::identity()).unwrap();
        assert!(sol.max_closed_loop_real_part < 0.0 && sol.s.norm() > 1.0);
        assert!(sol.relative_residual < 1e-12);
    }
}
