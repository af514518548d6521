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
    #[inline]
    pub fn step(self, plant: &Plant, x: &State, u: &Torque, dt: f64) -> State {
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

    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
        }
    }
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
pub fn step_count(t0: f64, tf: f64, dt: f64) -> usize {
    let mut t = t0;
    let mut n = 0;
    while t < tf {
        t += dt;
        n += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_counts_follow_accumulated_time() {
        assert_eq!(step_count(0.0, 10.0, 0.002), 5000);
        assert_eq!(step_count(0.0, 3.0, 0.002), 1501);
        assert_eq!(step_count(0.0, 10.0, 0.001), 10001);
        assert_eq!(step_count(0.0, 10.0, 0.01), 1001);
        assert_eq!(step_count(0.0, 10.0, 0.1), 101);
        assert_eq!(step_count(0.0, 10.0, 1.0), 10);
    }
}
