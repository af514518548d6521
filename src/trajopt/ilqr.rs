//! iLQR (iterative LQR) swing-up trajectory optimisation for one actuated joint.
//!
//! Problem: states `x_0 … x_{N−1}`, controls `u_0 … u_{N−2}` (the active joint's torque),
//! `x_{i+1} = F(x_i, clamp(u_i, ±u_max))` with `F` one simulator step (RK4 or Euler), minimising
//!
//! `J = Σ_{i<N−1} [eᵢᵀ Q eᵢ + r uᵢ²] / (N − 1) + e_{N−1}ᵀ Q_f e_{N−1}`, `eᵢ = xᵢ − x*`,
//!
//! with diagonal `Q = diag(sCp1, sCp2, sCv1, sCv2)`, `r = sCu`, `Q_f = diag(fCp1, fCp2, fCv1, fCv2)`
//! (the reference's parametrisation, `docs/controllers.md` "Trajectory optimisation", without its energy terms and
//! with the unwrapped error: the swing-up goes to `x*` itself).
//!
//! Each iteration: exact step Jacobians `A_i = ∂F/∂x`, `B_i = ∂F/∂u` (chain rule through the RK4
//! stages with the analytic continuous Jacobians); the backward pass
//! `Q_x = ℓ_x + Aᵀ V_x`, `Q_u = ℓ_u + Bᵀ V_x`, `Q_xx = ℓ_xx + Aᵀ V_xx A`, `Q_ux = Bᵀ V_xx A`,
//! `Q_uu = ℓ_uu + Bᵀ V_xx B`, `k = −Q_u/(Q_uu + μ)`, `K = −Q_ux/(Q_uu + μ)`, clamped to the torque box
//! (if `u + k` leaves `[−u_max, u_max]`, `k` is clamped and `K = 0`: the scalar box-DDP step),
//! `V_x = Q_x + Kᵀ Q_uu k + Kᵀ Q_u + Q_uxᵀ k`, `V_xx = Q_xx + Kᵀ Q_uu K + Kᵀ Q_ux + Q_uxᵀ K`;
//! then a forward pass `ûᵢ = clamp(uᵢ + α kᵢ + Kᵢ (x̂ᵢ − xᵢ))` with a backtracking line search on
//! `α ∈ {1, ½, ¼, …}`, accepted when the actual reduction is at least 10⁻⁴ of the expected
//! `−(α Σ k Q_u + ½ α² Σ k² Q_uu)`. Accepted: `μ ← max(0.7 μ, μ_min)`; no step accepted:
//! `μ ← 2 μ` (stop when `μ > μ_max`). Converged when the expected reduction of a full step falls
//! below `break_cost_redu`. Stored controls are the clamped ones, so the trajectory satisfies the
//! torque limit and the dynamics exactly.

use nalgebra::{Matrix4, RowVector4, Vector4};

use crate::model::Plant;
use crate::sim::Integrator;
use crate::{State, Torque};

/// Cost weights (the reference's names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IlqrCost {
    /// Stage weights `[sCp1, sCp2, sCv1, sCv2]` (divided by `N − 1`).
    pub stage: [f64; 4],
    /// Stage control weight `sCu` (divided by `N − 1`).
    pub control: f64,
    /// Final weights `[fCp1, fCp2, fCv1, fCv2]`.
    pub fin: [f64; 4],
}

/// The optimisation problem.
#[derive(Debug, Clone)]
pub struct IlqrProblem {
    /// The plant with the robot's actuation.
    pub plant: Plant,
    /// The integrator of one step `F` (the simulator's RK4 or Euler step).
    pub integrator: Integrator,
    /// Step length (s); the horizon is `(N − 1)·dt`.
    pub dt: f64,
    /// Number of states `N` (`N − 1` controls).
    pub n: usize,
    /// The start state `x_0` (rad, rad/s).
    pub x0: State,
    /// The goal `x*` of the cost's error `x − x*`, not wrapped (rad, rad/s).
    pub goal: State,
    /// Index of the actuated joint.
    pub joint: usize,
    /// `|u| ≤ u_max` on the actuated joint.
    pub u_max: f64,
    /// The cost weights.
    pub cost: IlqrCost,
}

/// Solver settings (the reference's names and meaning; `docs/controllers.md`, "Trajectory optimisation").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IlqrOptions {
    /// Most iterations (one backward pass and line search each).
    pub max_iter: usize,
    /// Initial regularisation `μ` added to `Q_uu`.
    pub regu_init: f64,
    /// Lower bound of `μ` (after a successful step `μ ← max(0.7 μ, min_regu)`).
    pub min_regu: f64,
    /// The solver stops when a failure doubles `μ` beyond this.
    pub max_regu: f64,
    /// Converged when the expected reduction of a full step is below this (cost units).
    pub break_cost_redu: f64,
    /// Line-search steps `α = 2^{−j}`, `j = 0 … line_search_steps − 1`.
    pub line_search_steps: usize,
}

impl Default for IlqrOptions {
    fn default() -> Self {
        IlqrOptions {
            max_iter: 1000,
            regu_init: 100.0,
            min_regu: 0.01,
            max_regu: 1e6,
            break_cost_redu: 1e-6,
            line_search_steps: 12,
        }
    }
}

/// One iteration, for progress reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationInfo {
    /// The iteration's number, from 1.
    pub iteration: usize,
    /// The cost `J` after the iteration (unchanged when no step was accepted).
    pub cost: f64,
    /// The regularisation `μ` after the iteration's update.
    pub mu: f64,
    /// The accepted step length (`None`: rejected, μ increased).
    pub alpha: Option<f64>,
    /// Expected reduction of a full step (NaN when the backward pass failed).
    pub expected_reduction: f64,
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Expected reduction below `break_cost_redu`.
    Converged,
    /// `max_iter` iterations done without converging.
    MaxIterations,
    /// No step accepted with `μ` at its maximum.
    RegularisationLimit,
}

/// The optimised trajectory.
#[derive(Debug, Clone)]
pub struct IlqrSolution {
    /// States `x_0 … x_{N−1}`, the exact rollout of `u` from `x0`.
    pub x: Vec<State>,
    /// Active-joint torques `u_0 … u_{N−2}` (within the limit).
    pub u: Vec<f64>,
    /// Feedback gains at the solution (`u = u_ref + k + K (x − x_ref)`), one per control.
    pub gains: Vec<RowVector4<f64>>,
    /// Feed-forward corrections `k_i` (N·m) of the last backward pass, one per control (all 0
    /// when that pass failed, as are then the gains).
    pub feedforward: Vec<f64>,
    /// The cost `J` of the solution.
    pub cost: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Why the solver stopped.
    pub stop: StopReason,
}

impl IlqrProblem {
    #[inline]
    fn torque(&self, u: f64) -> Torque {
        let mut t = Torque::zeros();
        t[self.joint] = u.clamp(-self.u_max, self.u_max);
        t
    }

    /// One step `x_{i+1} = F(x_i, clamp(u))`, bit-identical to the simulator's step.
    #[inline]
    pub fn step(&self, x: &State, u: f64) -> State {
        self.integrator.step(&self.plant, x, &self.torque(u), self.dt)
    }

    /// `(∂F/∂x, ∂F/∂u)` at `(x, u)`; `∂F/∂u = 0` where the torque is saturated (`|u| > u_max`).
    pub fn step_jacobian(&self, x: &State, u: f64) -> (Matrix4<f64>, Vector4<f64>) {
        let tq = self.torque(u);
        let j = self.joint;
        let du_on = if u.abs() <= self.u_max { 1.0 } else { 0.0 };
        let h = self.dt;
        let i4 = Matrix4::identity();
        let lin = |x: &State| {
            let l = self.plant.linearize(x, &tq);
            (l.a, Vector4::from(l.b.column(j)) * du_on)
        };
        match self.integrator {
            Integrator::Euler => {
                let (a, b) = lin(x);
                (i4 + a * h, b * h)
            }
            Integrator::Rk4 => {
                let f = |x: &State| self.plant.rhs(x, &tq);
                let k1 = f(x);
                let (a1, b1) = lin(x);
                let x2 = x + k1 * (0.5 * h);
                let k2 = f(&x2);
                let (a2, b2) = lin(&x2);
                let d2x = a2 * (i4 + a1 * (0.5 * h));
                let d2u = a2 * (b1 * (0.5 * h)) + b2;
                let x3 = x + k2 * (0.5 * h);
                let k3 = f(&x3);
                let (a3, b3) = lin(&x3);
                let d3x = a3 * (i4 + d2x * (0.5 * h));
                let d3u = a3 * (d2u * (0.5 * h)) + b3;
                let x4 = x + k3 * h;
                let (a4, b4) = lin(&x4);
                let d4x = a4 * (i4 + d3x * h);
                let d4u = a4 * (d3u * h) + b4;
                (i4 + (a1 + (d2x + d3x) * 2.0 + d4x) * (h / 6.0), (b1 + (d2u + d3u) * 2.0 + d4u) * (h / 6.0))
            }
        }
    }

    /// Roll the controls out from `x0`, clamping them to the limit in place.
    pub fn rollout(&self, u: &mut [f64], x: &mut Vec<State>) {
        x.clear();
        x.push(self.x0);
        for ui in u.iter_mut() {
            *ui = ui.clamp(-self.u_max, self.u_max);
            let next = self.step(x.last().unwrap(), *ui);
            x.push(next);
        }
    }

    fn stage_weights(&self) -> (Vector4<f64>, f64) {
        let norm = (self.n - 1) as f64;
        (Vector4::from(self.cost.stage) / norm, self.cost.control / norm)
    }

    /// The cost `J` of a trajectory.
    pub fn total_cost(&self, x: &[State], u: &[f64]) -> f64 {
        let (q, r) = self.stage_weights();
        let qf = Vector4::from(self.cost.fin);
        let mut j = 0.0;
        for (xi, ui) in x.iter().zip(u) {
            let e = xi - self.goal;
            j += q.dot(&e.component_mul(&e)) + r * ui * ui;
        }
        let e = x[x.len() - 1] - self.goal;
        j + qf.dot(&e.component_mul(&e))
    }

    /// Final state error `x_{N−1} − x*`.
    pub fn final_error(&self, x: &[State]) -> State {
        x[x.len() - 1] - self.goal
    }
}

/// Backward pass result.
struct Backward {
    k: Vec<f64>,
    gains: Vec<RowVector4<f64>>,
    /// `Σ k Q_u` and `½ Σ k² Q_uu` (expected change `α dv1 + α² dv2`).
    dv1: f64,
    dv2: f64,
}

#[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
fn backward(
    p: &IlqrProblem,
    x: &[State],
    u: &[f64],
    jac: &[(Matrix4<f64>, Vector4<f64>)],
    mu: f64,
    out: &mut Backward,
) -> bool {
    let (q, r) = p.stage_weights();
    let qf = Vector4::from(p.cost.fin);
    let e = x[x.len() - 1] - p.goal;
    let mut vx = (qf * 2.0).component_mul(&e);
    let mut vxx = Matrix4::from_diagonal(&(qf * 2.0));
    let lxx = Matrix4::from_diagonal(&(q * 2.0));
    out.dv1 = 0.0;
    out.dv2 = 0.0;
    for i in (0..u.len()).rev() {
        let (a, b) = &jac[i];
        let e = x[i] - p.goal;
        let lx = (q * 2.0).component_mul(&e);
        let lu = 2.0 * r * u[i];
        let luu = 2.0 * r;
        let qx = lx + a.transpose() * vx;
        let qu = lu + b.dot(&vx);
        let vxx_a = vxx * a;
        let qxx = lxx + a.transpose() * vxx_a;
        let qux: RowVector4<f64> = b.transpose() * vxx_a;
        let quu = luu + b.dot(&(vxx * b));
        let quu_reg = quu + mu;
        if !(quu_reg > 0.0) {
            return false;
        }
        let mut k = -qu / quu_reg;
        let mut kk = -qux / quu_reg;
        let (lo, hi) = (-p.u_max - u[i], p.u_max - u[i]);
        if k < lo || k > hi {
            k = k.clamp(lo, hi);
            kk = RowVector4::zeros();
        }
        out.dv1 += k * qu;
        out.dv2 += 0.5 * k * k * quu;
        vx = qx + kk.transpose() * (quu * k) + kk.transpose() * qu + qux.transpose() * k;
        vxx = qxx + kk.transpose() * quu * kk + kk.transpose() * qux + qux.transpose() * kk;
        vxx = (vxx + vxx.transpose()) * 0.5;
        out.k[i] = k;
        out.gains[i] = kk;
        if !(vx.iter().all(|v| v.is_finite())) {
            return false;
        }
    }
    true
}

/// Optimise from the initial controls `u_init` (`N − 1` values). `progress` is called after
/// every iteration.
pub fn solve(
    p: &IlqrProblem,
    u_init: &[f64],
    opts: &IlqrOptions,
    progress: &mut dyn FnMut(&IterationInfo),
) -> IlqrSolution {
    assert_eq!(u_init.len() + 1, p.n, "N − 1 initial controls");
    let m = u_init.len();
    let mut u = u_init.to_vec();
    let mut x = Vec::with_capacity(p.n);
    p.rollout(&mut u, &mut x);
    let mut cost = p.total_cost(&x, &u);
    let mut mu = opts.regu_init;
    let mut jac = vec![(Matrix4::zeros(), Vector4::zeros()); m];
    let mut bw = Backward { k: vec![0.0; m], gains: vec![RowVector4::zeros(); m], dv1: 0.0, dv2: 0.0 };
    let mut x_new = Vec::with_capacity(p.n);
    let mut u_new = vec![0.0; m];
    let mut stop = StopReason::MaxIterations;
    let mut iterations = 0;
    let mut need_jacobian = true;
    for it in 0..opts.max_iter {
        iterations = it + 1;
        if need_jacobian {
            for i in 0..m {
                jac[i] = p.step_jacobian(&x[i], u[i]);
            }
            need_jacobian = false;
        }
        if !backward(p, &x, &u, &jac, mu, &mut bw) {
            mu *= 2.0;
            progress(&IterationInfo { iteration: iterations, cost, mu, alpha: None, expected_reduction: f64::NAN });
            if mu > opts.max_regu {
                stop = StopReason::RegularisationLimit;
                break;
            }
            continue;
        }
        let expected_full = -(bw.dv1 + bw.dv2);
        let mut accepted = None;
        let mut alpha = 1.0;
        for _ in 0..opts.line_search_steps {
            x_new.clear();
            x_new.push(p.x0);
            for i in 0..m {
                let dx = x_new[i] - x[i];
                let ui = (u[i] + alpha * bw.k[i] + (bw.gains[i] * dx)[0]).clamp(-p.u_max, p.u_max);
                u_new[i] = ui;
                let next = p.step(&x_new[i], ui);
                x_new.push(next);
            }
            let c = p.total_cost(&x_new, &u_new);
            let expected = -(alpha * bw.dv1 + alpha * alpha * bw.dv2);
            if c.is_finite() && c < cost && (cost - c) >= 1e-4 * expected {
                accepted = Some((alpha, c));
                break;
            }
            alpha *= 0.5;
        }
        match accepted {
            Some((a, c)) => {
                std::mem::swap(&mut x, &mut x_new);
                std::mem::swap(&mut u, &mut u_new);
                cost = c;
                mu = (mu * 0.7).max(opts.min_regu);
                need_jacobian = true;
                progress(&IterationInfo {
                    iteration: iterations,
                    cost,
                    mu,
                    alpha: Some(a),
                    expected_reduction: expected_full,
                });
            }
            None => {
                mu = (mu * 2.0).max(opts.min_regu);
                progress(&IterationInfo {
                    iteration: iterations,
                    cost,
                    mu,
                    alpha: None,
                    expected_reduction: expected_full,
                });
                if mu > opts.max_regu {
                    stop = StopReason::RegularisationLimit;
                    break;
                }
            }
        }
        if expected_full.abs() < opts.break_cost_redu {
            stop = StopReason::Converged;
            break;
        }
    }
    // gains at the final nominal trajectory
    for i in 0..m {
        jac[i] = p.step_jacobian(&x[i], u[i]);
    }
    if !backward(p, &x, &u, &jac, opts.min_regu, &mut bw) {
        bw.k.iter_mut().for_each(|v| *v = 0.0);
        bw.gains.iter_mut().for_each(|g| *g = RowVector4::zeros());
    }
    IlqrSolution { x, u, gains: bw.gains, feedforward: bw.k, cost, iterations, stop }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelParams, Robot};
    use std::f64::consts::PI;

    fn pendubot_problem(n: usize, dt: f64) -> IlqrProblem {
        let params = ModelParams::from_toml_str(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/scenarios/models/design_A.0_model_2.0_leaderboard.toml"
            ))
            .unwrap(),
            "pendubot",
        )
        .unwrap();
        IlqrProblem {
            plant: Plant::for_robot(params, Robot::Pendubot),
            integrator: Integrator::Rk4,
            dt,
            n,
            x0: State::zeros(),
            goal: State::new(PI, 0.0, 0.0, 0.0),
            joint: 0,
            u_max: 5.0,
            cost: IlqrCost { stage: [0.1, 0.2, 0.0, 0.0], control: 1.0, fin: [10.0, 20.0, 10.0, 20.0] },
        }
    }

    /// The chain-rule RK4 Jacobian against central differences of the step (step 1e-6:
    /// truncation ~1e-12, rounding ~1e-10 relative to entries of order 1).
    #[test]
    fn step_jacobian_matches_finite_differences() {
        for integrator in [Integrator::Rk4, Integrator::Euler] {
            let p = IlqrProblem { integrator, ..pendubot_problem(10, 0.01) };
            let x = State::new(0.7, -1.1, 2.0, -3.0);
            let u = 1.3;
            let (a, b) = p.step_jacobian(&x, u);
            let eps = 1e-6;
            for j in 0..4 {
                let mut d = State::zeros();
                d[j] = eps;
                let fd = (p.step(&(x + d), u) - p.step(&(x - d), u)) / (2.0 * eps);
                assert!((a.column(j) - fd).norm() < 1e-7, "{integrator:?} column {j}");
            }
            let fd = (p.step(&x, u + eps) - p.step(&x, u - eps)) / (2.0 * eps);
            assert!((b - fd).norm() < 1e-8);
            // saturated: no torque derivative
            assert_eq!(p.step_jacobian(&x, 7.0).1, Vector4::zeros());
        }
    }

    /// A short pendubot problem: 3.0 s (N = 301 states) at dt 0.01 towards the top; the optimiser
    /// must lower the cost monotonically, respect the limit and reach the goal closely.
    #[test]
    fn short_swing_up_converges() {
        let p = IlqrProblem {
            cost: IlqrCost { stage: [1.0, 1.0, 0.1, 0.1], control: 0.1, fin: [1000.0, 1000.0, 100.0, 100.0] },
            ..pendubot_problem(301, 0.01)
        };
        let u0: Vec<f64> = (0..300).map(|i| 1e-4 * ((i * 7919) % 100) as f64 / 100.0).collect();
        let mut costs = Vec::new();
        let sol = solve(&p, &u0, &IlqrOptions { max_iter: 400, regu_init: 1.0, ..IlqrOptions::default() }, &mut |i| {
            costs.push(i.cost)
        });
        assert!(costs.windows(2).all(|w| w[1] <= w[0]), "cost never increases");
        assert!(sol.u.iter().all(|u| u.abs() <= 5.0));
        let e = p.final_error(&sol.x);
        assert!(e.norm() < 0.05, "final error {e:?} after {} iterations ({:?})", sol.iterations, sol.stop);
    }
}
