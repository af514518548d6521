//! Region of attraction of an LQR by simulation: the largest sublevel set
//! `{x : x̄ᵀ S x̄ < ρ}` (`x̄` the LQR's wrapped error) from which no sampled closed-loop run failed.
//!
//! Samples lie on level sets: a level `ρ_i` uniform in `(0, ρ_hi]` and a direction `z_i` uniform on
//! the unit 3-sphere give `x̄_i = √ρ_i · L⁻ᵀ z_i` with `S = L Lᵀ`, so `x̄_iᵀ S x̄_i = ρ_i` exactly.
//! Each start `x* + x̄_i` is simulated with the LQR in the loop (RK4, the system's torque limits);
//! a run succeeds when its final error is below [`CONVERGED`] in every component. The estimate is
//! `ρ = min{ρ_i : run i failed}` (`ρ_hi` if none failed). `ρ_hi` is found first by doubling from
//! 0.01 until a pilot batch on the level set `ρ_hi` has a failure.
//!
//! This is an upper estimate of the true (invariant) sublevel set — a failure between samples can
//! be missed — whereas the reference's SOS values are certified lower
//! bounds of a Taylor-approximated system; see `docs/controllers.md` for the comparison.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

use super::lqr::LqrSpec;
use crate::sim::{simulate, Integrator, SimConfig, System};
use crate::{seed, State};

/// Final-error threshold of a successful run (rad, rad/s).
pub const CONVERGED: f64 = 1e-3;

/// Settings of the estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoaSettings {
    /// Number of sampled starts on levels in `(0, ρ_hi]` (the main batch).
    pub samples: usize,
    /// Runs per pilot level while searching `ρ_hi`.
    pub pilot_samples: usize,
    /// Length of each closed-loop run (s); its final error decides success.
    pub t_final: f64,
    /// RK4 time step of the runs (s).
    pub dt: f64,
    /// Seed of the sampled levels and directions (stream `roa`).
    pub seed: u64,
}

impl Default for RoaSettings {
    fn default() -> Self {
        RoaSettings { samples: 2000, pilot_samples: 64, t_final: 5.0, dt: 0.002, seed: 0 }
    }
}

/// The estimate and what it rests on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoaEstimate {
    /// The estimated level `ρ`: the lowest level of a failed run, or `ρ_hi` if none failed.
    pub rho: f64,
    /// Upper end of the sampled levels.
    pub rho_hi: f64,
    /// `(π²/2) ρ² / √det S`, the volume of the sublevel set.
    pub volume: f64,
    /// Number of runs in the main batch (the pilot runs not counted).
    pub samples: usize,
    /// Number of those runs that did not converge.
    pub failures: usize,
}

/// The start `x* + √ρ L⁻ᵀ z/|z|` for a Gaussian `g` (direction) and level `rho`.
fn start_on_level(lqr: &LqrSpec, l_inv_t: &nalgebra::Matrix4<f64>, g: &State, rho: f64) -> State {
    let z = g / g.norm();
    lqr.goal + l_inv_t * z * rho.sqrt()
}

/// Does the closed loop converge from `x0`?
pub(crate) fn converges(lqr: &LqrSpec, system: &System, x0: State, s: &RoaSettings) -> bool {
    let cfg = SimConfig {
        integrator: Integrator::Rk4,
        dt: s.dt,
        t0: 0.0,
        t_final: s.t_final,
        x0,
        ..SimConfig::leaderboard()
    };
    let mut c = *lqr;
    let out = simulate(system, &cfg, &mut c, 0, &mut ());
    out.divergence.is_none() && lqr.error(&out.x_end).amax() < CONVERGED
}

/// Estimate `ρ` for `lqr` on `system` (see the module documentation). `None` when `S` is not
/// positive definite.
pub fn estimate_rho(lqr: &LqrSpec, system: &System, s: &RoaSettings) -> Option<RoaEstimate> {
    let chol = lqr.s.cholesky()?;
    let l_inv_t = chol.l().try_inverse()?.transpose();
    let mut rng = ChaCha8Rng::seed_from_u64(seed::stream(s.seed, "roa"));
    let gauss = |rng: &mut ChaCha8Rng| State::from_fn(|_, _| rng.sample(StandardNormal));
    // pilot: double ρ_hi until a run on its level set fails
    let mut rho_hi = 0.01;
    while rho_hi < 1e4 {
        let dirs: Vec<State> = (0..s.pilot_samples).map(|_| gauss(&mut rng)).collect();
        let all_ok = dirs.par_iter().all(|g| converges(lqr, system, start_on_level(lqr, &l_inv_t, g, rho_hi), s));
        if !all_ok {
            break;
        }
        rho_hi *= 2.0;
    }
    let draws: Vec<(State, f64)> = (0..s.samples).map(|_| (gauss(&mut rng), rng.random::<f64>())).collect();
    let failed: Vec<f64> = draws
        .par_iter()
        .filter_map(|(g, v)| {
            let level = rho_hi * (1.0 - v); // in (0, ρ_hi]
            (!converges(lqr, system, start_on_level(lqr, &l_inv_t, g, level), s)).then_some(level)
        })
        .collect();
    let rho = failed.iter().copied().fold(rho_hi, f64::min);
    let volume = std::f64::consts::PI.powi(2) / 2.0 * rho * rho / lqr.s.determinant().sqrt();
    Some(RoaEstimate { rho, rho_hi, volume, samples: s.samples, failures: failed.len() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::lqr::{LqrWeights, UPRIGHT};
    use crate::model::{ModelParams, Robot};

    #[test]
    fn starts_lie_on_their_level_set_and_estimate_is_consistent() {
        let p = ModelParams::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/models/design_A.0_model_2.0_leaderboard.toml"
        )))
        .unwrap();
        let lqr = LqrSpec::design(
            &p,
            Robot::Pendubot,
            UPRIGHT,
            &LqrWeights::diagonal([1.92, 1.92, 0.3, 0.3], 0.82, 100.0, 0.0),
        )
        .unwrap();
        let l_inv_t = lqr.s.cholesky().unwrap().l().try_inverse().unwrap().transpose();
        let x = start_on_level(&lqr, &l_inv_t, &State::new(0.3, -1.0, 2.0, 0.1), 0.25);
        assert!((lqr.cost_to_go(&x) - 0.25).abs() < 1e-12);
        let system = System::for_robot(p, Robot::Pendubot);
        let s = RoaSettings { samples: 100, pilot_samples: 16, t_final: 3.0, ..RoaSettings::default() };
        let est = estimate_rho(&lqr, &system, &s).unwrap();
        assert!(est.failures > 0 && est.rho < est.rho_hi && est.rho > 0.0, "{est:?}");
        // deterministic in the seed
        assert_eq!(estimate_rho(&lqr, &system, &s).unwrap(), est);
    }
}
