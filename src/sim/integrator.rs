//! Fixed-step integrators (explicit Euler, classic RK4) and the reference's step count.

use std::str::FromStr;

use crate::model::Plant;
use crate::{State, Torque};

/// Fixed-step integrators; the torque is held constant over the step (zero-order hold).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// `x_{k+1} = x_k + dt·f(x_k, u)`.
    Euler,
    /// Classical RK4, with the reference's association
    /// `x_{k+1} = x_k + dt·((k1 + 2·(k2 + k3) + k4) / 6)`.
    Rk4,
}

impl Integrator {
    /// One step of `dt` from `x` under the held torque `u`.
    ///
    /// The plant's fused multiply-adds (`docs/simulator.md`, "Bit for bit") are correctly rounded
    /// whichever way they run; on an x86-64 CPU with FMA the step is compiled with FMA instructions
    /// (`fma_cpu`), elsewhere `f64::mul_add` calls libm's `fma`. Both give the same bits.
    #[inline]
    pub fn step(self, plant: &Plant, x: &State, u: &Torque, dt: f64) -> State {
        #[cfg(target_arch = "x86_64")]
        if fma_cpu() {
            // SAFETY: `fma_cpu` checked that this CPU has the `fma` feature (and the OS its AVX state).
            return unsafe { self.step_fma(plant, x, u, dt) };
        }
        self.step_any(plant, x, u, dt)
    }

    /// [`Integrator::step`] compiled with the `fma` target feature, so the plant's `mul_add`s are
    /// instructions rather than calls into libm (20–35 % of a step's time without it).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    unsafe fn step_fma(self, plant: &Plant, x: &State, u: &Torque, dt: f64) -> State {
        self.step_any(plant, x, u, dt)
    }

    #[inline(always)]
    fn step_any(self, plant: &Plant, x: &State, u: &Torque, dt: f64) -> State {
        match self {
            Integrator::Euler => x + plant.rhs(x, u) * dt,
            Integrator::Rk4 => {
                let half = 0.5 * dt;
                let k1 = plant.rhs(x, u);
                let k2 = plant.rhs(&(x + k1 * half), u);
                let k3 = plant.rhs(&(x + k2 * half), u);
                let k4 = plant.rhs(&(x + k3 * dt), u);
                x + ((k1 + (k2 + k3) * 2.0 + k4) / 6.0) * dt
            }
        }
    }

    /// The name in scenario files and outputs, `"euler"` or `"rk4"` (parsed back by `from_str`).
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
        }
    }
}

/// Whether this CPU runs FMA instructions (std caches the CPUID probe; this is one atomic load).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn fma_cpu() -> bool {
    std::arch::is_x86_feature_detected!("fma")
}

/// An integrator name that is neither `rk4` (alias `runge_kutta`) nor `euler`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown integrator `{0}`: expected `rk4` or `euler`")]
pub struct UnknownIntegrator(pub String);

/// For readers that report a key's problem as text.
impl From<UnknownIntegrator> for String {
    fn from(e: UnknownIntegrator) -> String {
        e.to_string()
    }
}

impl FromStr for Integrator {
    type Err = UnknownIntegrator;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "rk4" | "runge_kutta" => Ok(Integrator::Rk4),
            "euler" => Ok(Integrator::Euler),
            other => Err(UnknownIntegrator(other.to_string())),
        }
    }
}

/// Number of steps the reference's loop takes: `t ← t0; while t < tf { step; t ← t + dt }` with
/// `t` accumulated by repeated floating-point addition. This is not `round((tf − t0)/dt)`:
/// 5000 steps for dt 0.002 s over 10 s, but 1501 for 3 s and 10001 for dt 0.001 s over 10 s.
/// Where adding `dt` no longer moves `t` (a `tf` far beyond `t0 + 2⁵³·dt`) the loop would never end:
/// the count is then `usize::MAX`, which every caller's step limit rejects.
pub fn step_count(t0: f64, tf: f64, dt: f64) -> usize {
    let mut t = t0;
    let mut n = 0;
    while t < tf {
        let next = t + dt;
        if next <= t || next.is_nan() {
            return usize::MAX;
        }
        t = next;
        n += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelParams;
    use nalgebra::Matrix2;

    /// The FMA-compiled step and the portable one (libm's `fma`) agree to the bit, over states from
    /// rest to 20 rad/s and torques to ±6 N·m, with friction and motor inertia (every plant term).
    #[test]
    fn fma_instructions_and_libm_fma_give_the_same_bits() {
        let text = include_str!("../../scenarios/models/design_C.1_model_1.0.toml");
        let params = ModelParams::from_toml_str(text, "design_C.1_model_1.0.toml").unwrap();
        let params = ModelParams { b1: 0.001, b2: 0.001, cf1: 0.16, cf2: 0.12, Ir: 6.3e-5, ..params };
        let plant = Plant::new(params, Matrix2::identity());
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut draw = |scale: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            scale * ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
        };
        for _ in 0..2000 {
            let x = State::new(draw(7.0), draw(7.0), draw(20.0), draw(20.0));
            let u = Torque::new(draw(6.0), draw(6.0));
            for integrator in [Integrator::Rk4, Integrator::Euler] {
                let (fast, portable) =
                    (integrator.step(&plant, &x, &u, 0.002), integrator.step_any(&plant, &x, &u, 0.002));
                for i in 0..4 {
                    assert_eq!(fast[i].to_bits(), portable[i].to_bits(), "{integrator:?} from {x:?}, u {u:?}");
                }
            }
        }
    }

    #[test]
    fn step_counts_follow_accumulated_time() {
        assert_eq!(step_count(0.0, 10.0, 0.002), 5000);
        assert_eq!(step_count(0.0, 3.0, 0.002), 1501);
        assert_eq!(step_count(0.0, 10.0, 0.001), 10001);
        assert_eq!(step_count(0.0, 10.0, 0.01), 1001);
        assert_eq!(step_count(0.0, 10.0, 0.1), 101);
        assert_eq!(step_count(0.0, 10.0, 1.0), 10);
        // time that stops advancing, or a step of zero or NaN: no endless loop
        assert_eq!(step_count(1e17, 1e18, 0.002), usize::MAX);
        assert_eq!(step_count(0.0, 1.0, 0.0), usize::MAX);
        assert_eq!(step_count(0.0, 1.0, f64::NAN), usize::MAX);
    }
}
