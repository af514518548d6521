//! The global baseline `type = "energy_lqr"`: energy-pumping swing-up with collocated partial
//! feedback linearisation (Spong's acrobot swing-up, and its analogue on the pendubot's
//! shoulder), handing over to an LQR at the top and back again when thrown out of its region.
//!
//! The law and every key are documented in `docs/controllers.md` ("energy_lqr"). In short, with
//! `a` the actuated and `p` the passive joint, the nominal model's `M(q)`, the right-hand side
//! `F = G(q) − C(q, q̇) q̇ − F_fric(q̇)` and the energy error `Ẽ = E(x) − E(x*)`:
//!
//! * outer loop, a desired acceleration of the actuated joint:
//!   `v = −kp·ẽ_a − kd·q̇_a + clip(ke·ũ, ±v_max)`, with `ẽ_a` the wrapped angle error of the
//!   actuated joint to its upright value (acrobot `q2 → 0`, pendubot `q1 → π`) and the pumping
//!   signal `ũ = Ẽ·q̇1` (acrobot, Spong's) or `ũ = −Ẽ·q̇1` (pendubot, whose `Ė = τ1·q̇1`); while the kinetic energy is below `kick_energy`, `kick` is added in the
//!   direction of the pumping term (it starts the pumping from rest);
//! * inner loop (collocated PFL): the torque that gives `q̈_a = v` exactly on the nominal model,
//!   `τ = (M_aa − M_ap M_pa / M_pp)·v + M_ap F_p / M_pp − F_a`, clipped to the torque limit;
//! * handover: an LQR designed by [`LqrSpec::design`] takes over when its cost-to-go
//!   `eᵀ S e < enter_level`, and hands back when `eᵀ S e > exit_level` (a [`CombinedSpec`]).

use std::path::Path;
use std::sync::Arc;

use super::combined::{CombinedSpec, Condition, ErrorWrap, Region};
use super::context::DesignContext;
use super::error::ControllerError;
use super::load_classical::{design_model, read_diagonal, read_r};
use super::lqr::{clip, LqrSpec, LqrWeights, UPRIGHT};
use super::{Controller, ControllerSpec};
use crate::model::wrap::wrap_pm_pi;
use crate::model::{ModelParams, Plant, Robot};
use crate::sim::System;
use crate::toml_reader::TableReader;
use crate::{State, Torque};

/// Gains of the swing-up stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyGains {
    /// Proportional gain on the actuated joint's wrapped error to its upright value (1/s²).
    pub kp: f64,
    /// Derivative gain on the actuated joint's velocity (1/s).
    pub kd: f64,
    /// Gain of the energy-pumping term `±Ẽ·q̇1` (1/(J·s): `ke·Ẽ·q̇1` is in rad/s²; the sign is the robot's).
    pub ke: f64,
    /// Saturation of the pumping term (rad/s²).
    pub v_max: f64,
    /// Extra desired acceleration (rad/s²) while the kinetic energy is below `kick_energy`, in the
    /// direction of the pumping term (+ when it is 0): it starts the pumping from rest, where
    /// `−Ẽ·q̇1` vanishes.
    pub kick: f64,
    /// Kinetic-energy threshold of the kick (J).
    pub kick_energy: f64,
}

/// The swing-up stage, designed on a nominal model: immutable and itself the per-run controller
/// (it has no state).
#[derive(Debug, Clone)]
pub struct EnergySwingUp {
    plant: Plant,
    robot: Robot,
    /// The gains of the outer loop.
    pub gains: EnergyGains,
    /// Total energy at the upright goal, `E(x*)` (J).
    pub e_top: f64,
    /// `|u_i| ≤ torque_limit_i`; the passive joint's limit is 0.
    pub torque_limit: Torque,
}

impl EnergySwingUp {
    /// Design on `params` for `robot`.
    pub fn design(params: &ModelParams, robot: Robot, gains: EnergyGains) -> Self {
        let plant = Plant::for_robot(*params, robot);
        let e_top = plant.total_energy(&UPRIGHT);
        EnergySwingUp { plant, robot, gains, e_top, torque_limit: System::for_robot(*params, robot).torque_limit }
    }

    /// The energy error `Ẽ = E(x) − E(x*)` on the nominal model (J).
    #[inline]
    pub fn energy_error(&self, x: &State) -> f64 {
        self.plant.total_energy(x) - self.e_top
    }

    /// The desired acceleration `v` of the actuated joint (outer loop): PD to the actuated joint's
    /// upright value plus the clipped pumping term `ke·ũ` (`ũ = Ẽ q̇1` acrobot, `−Ẽ q̇1` pendubot).
    #[inline]
    pub fn desired_acceleration(&self, x: &State) -> f64 {
        let g = &self.gains;
        let pumping = match self.robot {
            Robot::Acrobot => self.energy_error(x) * x[2],
            Robot::Pendubot => -self.energy_error(x) * x[2],
        };
        let mut pump = (g.ke * pumping).clamp(-g.v_max, g.v_max);
        if self.plant.kinetic_energy(x) < g.kick_energy {
            pump += if pump < 0.0 { -g.kick } else { g.kick };
        }
        let (err, vel) = match self.robot {
            Robot::Acrobot => (wrap_pm_pi(x[1]), x[3]),
            Robot::Pendubot => (wrap_pm_pi(x[0] - std::f64::consts::PI), x[2]),
        };
        -g.kp * err - g.kd * vel + pump
    }

    /// The torque of the swing-up stage (collocated PFL of [`desired_acceleration`](Self::desired_acceleration)), clipped.
    #[inline]
    pub fn torque(&self, x: &State) -> Torque {
        let v = self.desired_acceleration(x);
        let m = self.plant.mass_matrix(x[1]);
        let f = self.plant.gravity(x) - self.plant.coriolis_times_qd(x) - self.plant.friction(x);
        let (a, p) = match self.robot {
            Robot::Acrobot => (1, 0),
            Robot::Pendubot => (0, 1),
        };
        // passive row: M_pp q̈_p + M_pa v = F_p  →  q̈_p; actuated row gives the torque.
        let qdd_p = (f[p] - m[(p, a)] * v) / m[(p, p)];
        let tau = m[(a, a)] * v + m[(a, p)] * qdd_p - f[a];
        let mut u = Torque::zeros();
        u[a] = tau;
        clip(&u, &self.torque_limit)
    }
}

impl Controller for EnergySwingUp {
    #[inline]
    fn control(&mut self, _: f64, x: &State) -> Torque {
        self.torque(x)
    }
}

impl ControllerSpec for EnergySwingUp {
    fn build(&self, _: u64) -> Box<dyn Controller> {
        Box::new(self.clone())
    }
    fn draws_from_seed(&self) -> bool {
        false
    }
}

/// A designed `energy_lqr` controller: the swing-up, the LQR and the two-way switch between them.
#[derive(Debug, Clone)]
pub struct EnergyLqrSpec {
    /// The swing-up stage, active at the start of a run and whenever the LQR hands back.
    pub swingup: EnergySwingUp,
    /// The balancing LQR at the upright goal; its `S` also defines the handover levels.
    pub lqr: LqrSpec,
    /// To the LQR when `eᵀ S e < enter_level`.
    pub enter_level: f64,
    /// Back to the swing-up when `eᵀ S e > exit_level`.
    pub exit_level: f64,
    combined: CombinedSpec,
}

impl EnergyLqrSpec {
    /// Assemble from a designed swing-up and LQR; `enter_level ≤ exit_level` (hysteresis).
    pub fn new(swingup: EnergySwingUp, lqr: LqrSpec, enter_level: f64, exit_level: f64) -> Self {
        let region = |level| Region::CostToGo { s: lqr.s, goal: lqr.goal, level, wrap: ErrorWrap::Lqr };
        let combined = CombinedSpec::two_way(
            Arc::new(swingup.clone()),
            Arc::new(lqr),
            Condition::Inside(region(enter_level)),
            Condition::Outside(region(exit_level)),
        );
        EnergyLqrSpec { swingup, lqr, enter_level, exit_level, combined }
    }
}

impl ControllerSpec for EnergyLqrSpec {
    fn build(&self, seed: u64) -> Box<dyn Controller> {
        self.combined.build(seed)
    }
    fn draws_from_seed(&self) -> bool {
        self.combined.draws_from_seed()
    }
}

/// A number > 0 (`required`) or ≥ 0.
fn read_gain(r: &mut TableReader<'_>, key: &str, positive: bool) -> Result<f64, ControllerError> {
    let v = r.f64(key)?;
    let ok = if positive { v > 0.0 } else { v >= 0.0 };
    if !ok || !v.is_finite() {
        let what = if positive { "> 0" } else { ">= 0" };
        return Err(r.error(key, format!("expected a finite number {what}, found {v}")).into());
    }
    Ok(v)
}

/// `type = "energy_lqr"`: `kp`, `kd`, `ke`, `v_max`, `kick`, `kick_energy` (the swing-up gains), `enter_level`,
/// `exit_level` (cost-to-go levels of the handover), `model` (optional), and the table `[lqr]`
/// with `Q` and `R` (the LQR at the top, designed on the same model).
pub fn read_energy_lqr(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
) -> Result<EnergyLqrSpec, ControllerError> {
    let params = design_model(r, dir, ctx)?;
    let gains = EnergyGains {
        kp: read_gain(r, "kp", true)?,
        kd: read_gain(r, "kd", true)?,
        ke: read_gain(r, "ke", false)?,
        v_max: read_gain(r, "v_max", false)?,
        kick: read_gain(r, "kick", false)?,
        kick_energy: read_gain(r, "kick_energy", false)?,
    };
    let enter_level = read_gain(r, "enter_level", true)?;
    let exit_level = read_gain(r, "exit_level", true)?;
    if exit_level < enter_level {
        return Err(r
            .error("exit_level", format!("expected a level >= enter_level ({enter_level}), found {exit_level}"))
            .into());
    }
    let mut l = r.opt_table("lqr")?.ok_or_else(|| r.error("lqr", "missing (expected a table with `Q` and `R`)"))?;
    let q =
        read_diagonal(&mut l, "Q")?.ok_or_else(|| l.error("Q", "missing (expected 4 numbers, the diagonal of Q)"))?;
    let rr = read_r(&mut l, "R")?;
    // No cut inside the LQR: leaving its region is the switch back to the swing-up.
    let w = LqrWeights::diagonal(q, rr, f64::INFINITY, 0.0);
    let lqr = LqrSpec::design(&params, ctx.robot, UPRIGHT, &w)
        .map_err(|e| l.error("Q", format!("LQR design failed: {e}")))?;
    l.finish()?;
    Ok(EnergyLqrSpec::new(EnergySwingUp::design(&params, ctx.robot, gains), lqr, enter_level, exit_level))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn params() -> ModelParams {
        ModelParams::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/models/design_C.1_model_1.0_leaderboard.toml"),
        )
        .unwrap()
    }

    /// The PFL torque gives the actuated joint exactly the desired acceleration on the nominal model.
    #[test]
    fn pfl_realises_the_desired_acceleration() {
        let gains = EnergyGains { kp: 20.0, kd: 4.0, ke: 1.0, v_max: 10.0, kick: 5.0, kick_energy: 0.01 };
        for robot in Robot::ALL {
            let s =
                EnergySwingUp { torque_limit: Torque::repeat(1e9), ..EnergySwingUp::design(&params(), robot, gains) };
            let a = robot.actuated_joint();
            for k in 0..20 {
                let t = k as f64 * 0.61;
                let x = State::new(3.0 * t.sin(), 2.0 * (1.7 * t).cos(), 2.0 * t.cos(), -3.0 * (0.4 * t).sin());
                let u = s.torque(&x);
                let qdd: Vector2<f64> = s.plant.forward_dynamics(&x, &u);
                let v = s.desired_acceleration(&x);
                assert!((qdd[a] - v).abs() < 1e-9 * v.abs().max(1.0), "{robot}: {} vs {v}", qdd[a]);
                assert_eq!(u[1 - a], 0.0);
            }
        }
    }

    #[test]
    fn energy_error_is_zero_at_the_top() {
        let gains = EnergyGains { kp: 1.0, kd: 1.0, ke: 0.0, v_max: 0.0, kick: 0.0, kick_energy: 0.0 };
        let s = EnergySwingUp::design(&params(), Robot::Acrobot, gains);
        assert!(s.energy_error(&UPRIGHT).abs() < 1e-15);
        assert!((s.energy_error(&State::zeros()) + 2.0 * s.e_top).abs() < 1e-12);
    }
}
