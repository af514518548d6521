//! Time-varying LQR along a trajectory, as the reference computes it (`docs/controllers.md`,
//! `type = "tvlqr"`).
//!
//! Gains: at every sample `i` of the trajectory, `A_i, B_i` are the continuous Jacobians of the
//! plant at `(X_i, U_i)`, discretised by forward Euler, `A_d = I + Δt_i A_i`, `B_d = Δt_i B_i`
//! (`Δt_i = T_{i+1} − T_i`). Backwards from `P_{N−1} = Q_f`, `K_{N−1} = 0`:
//!
//! `K_i = (R + B_dᵀ P_{i+1} B_d)⁻¹ B_dᵀ P_{i+1} A_d`, `P_i = Q + A_dᵀ P_{i+1} (A_d − B_d K_i)`,
//!
//! with per-step (not dt-scaled) `Q`, `R` and an undivided `Q_f`, as in the reference.
//!
//! References, feed-forward torques and gains are 40-piece least-squares cubics of the samples
//! (`PiecewiseCubic`). Control law: `τ = min(t, t_end)`, `e = wrap_diff(x − x_ref(τ))`,
//! `u = u_ref(τ) − K(τ) e`, clipped to the torque limits; after the trajectory everything stays
//! frozen at `τ = t_end`.

use std::sync::Arc;

use nalgebra::{Matrix2, Matrix2x4, Matrix4};

use super::lqr::clip;
use super::pcw_polynomial::PiecewiseCubic;
use super::trajectory::Trajectory;
use super::{Controller, ControllerSpec};
use crate::model::wrap::wrap_diff;
use crate::model::{ModelParams, Plant, Robot};
use crate::sim::System;
use crate::{State, Torque};

/// The reference's number of fit pieces.
pub(crate) const NUM_BREAK: usize = 40;

/// Per-step weights of the discrete Riccati recursion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TvlqrWeights {
    /// State weight `Q` of every step (4×4), not scaled by the step length.
    pub q: Matrix4<f64>,
    /// Torque weight `R` of every step (2×2), not scaled by the step length.
    pub r: Matrix2<f64>,
    /// Final weight `Q_f = P_{N−1}` (4×4), where the recursion starts.
    pub qf: Matrix4<f64>,
}

/// The time-varying Riccati recursion failed at sample `sample` (time `t`, s).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// `R + B_dᵀ P_{i+1} B_d` cannot be inverted at this sample.
    #[error("R + BᵀPB is singular at sample {sample} (t = {t})")]
    Singular {
        /// Index `i` of the trajectory sample, from 0.
        sample: usize,
        /// The sample's time `t_i` (s).
        t: f64,
    },
    /// The gain `K_i` has a NaN or infinite entry (the recursion overflowed, or the trajectory
    /// holds a state where the plant's Jacobians are not finite).
    #[error("the Riccati recursion diverged at sample {sample} (t = {t})")]
    Diverged {
        /// Index `i` of the trajectory sample, from 0.
        sample: usize,
        /// The sample's time `t_i` (s).
        t: f64,
    },
}

/// For readers that report a key's problem as text.
impl From<RiccatiError> for String {
    fn from(e: RiccatiError) -> String {
        e.to_string()
    }
}

/// The raw gains `K_0 … K_{N−1}` of the recursion (`K_{N−1} = 0`). Panics if `traj` is empty.
pub fn riccati_gains(plant: &Plant, traj: &Trajectory, w: &TvlqrWeights) -> Result<Vec<Matrix2x4<f64>>, RiccatiError> {
    let n = traj.len();
    let mut gains = vec![Matrix2x4::zeros(); n];
    let mut p = w.qf;
    for i in (0..n - 1).rev() {
        let dt = traj.t[i + 1] - traj.t[i];
        let (ad, bd) = plant.linearize(&traj.x[i], &traj.u[i]).discretize_euler(dt);
        let pb = p * bd;
        let m = w.r + bd.transpose() * pb;
        let m_inv = m.try_inverse().ok_or(RiccatiError::Singular { sample: i, t: traj.t[i] })?;
        let k = m_inv * (pb.transpose() * ad);
        p = w.q + ad.transpose() * p * (ad - bd * k);
        p = (p + p.transpose()) * 0.5;
        if k.iter().any(|v| !v.is_finite()) {
            return Err(RiccatiError::Diverged { sample: i, t: traj.t[i] });
        }
        gains[i] = k;
    }
    Ok(gains)
}

/// A designed TVLQR: the fitted references and gains. It is its own (stateless) controller.
#[derive(Debug, Clone)]
pub struct TvlqrSpec {
    /// Series `[x_ref (4), u_ref (2), K row-major (8)]`.
    fit: Arc<PiecewiseCubic<14>>,
    /// The trajectory's last sample time (s); the references and gains stay frozen after it.
    pub t_end: f64,
    /// `|u_i| ≤ torque_limit_i` (N·m); the passive joint's limit is 0.
    pub torque_limit: Torque,
}

impl TvlqrSpec {
    /// Design on `params` for `robot` along `traj` with `num_break` fit pieces. Panics if `traj`
    /// is empty or `num_break` is 0 (the file reader refuses both).
    pub fn design(
        params: &ModelParams,
        robot: Robot,
        traj: &Trajectory,
        w: &TvlqrWeights,
        num_break: usize,
    ) -> Result<Self, RiccatiError> {
        let plant = Plant::for_robot(*params, robot);
        let gains = riccati_gains(&plant, traj, w)?;
        let samples: Vec<[f64; 14]> = (0..traj.len())
            .map(|i| {
                let mut s = [0.0; 14];
                s[..4].copy_from_slice(traj.x[i].as_slice());
                s[4] = traj.u[i][0];
                s[5] = traj.u[i][1];
                for r in 0..2 {
                    for c in 0..4 {
                        s[6 + 4 * r + c] = gains[i][(r, c)];
                    }
                }
                s
            })
            .collect();
        Ok(TvlqrSpec {
            fit: Arc::new(PiecewiseCubic::fit(&traj.t, &samples, num_break)),
            t_end: traj.t[traj.len() - 1],
            torque_limit: System::for_robot(*params, robot).torque_limit,
        })
    }

    /// Fitted `(x_ref, u_ref, K)` at `τ = min(t, t_end)`.
    #[inline]
    pub fn reference(&self, t: f64) -> (State, Torque, Matrix2x4<f64>) {
        let s = self.fit.eval(t.min(self.t_end));
        (
            State::new(s[0], s[1], s[2], s[3]),
            Torque::new(s[4], s[5]),
            Matrix2x4::new(s[6], s[7], s[8], s[9], s[10], s[11], s[12], s[13]),
        )
    }

    /// The control law.
    #[inline]
    pub fn torque(&self, t: f64, x: &State) -> Torque {
        let (x_ref, u_ref, k) = self.reference(t);
        let e = wrap_diff(&(x - x_ref));
        clip(&(u_ref - k * e), &self.torque_limit)
    }
}

impl Controller for TvlqrSpec {
    #[inline]
    fn control(&mut self, t: f64, x: &State) -> Torque {
        self.torque(t, x)
    }
}

impl ControllerSpec for TvlqrSpec {
    fn build(&self, _: u64) -> Box<dyn Controller> {
        Box::new(self.clone())
    }

    fn draws_from_seed(&self) -> bool {
        false
    }
}
