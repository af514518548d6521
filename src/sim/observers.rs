//! Observer combinators: pairs and optional observers fed the same samples.

use super::Observer;
use crate::{State, Torque};

/// Two observers fed the same samples.
impl<A: Observer, B: Observer> Observer for (A, B) {
    #[inline]
    fn step(&mut self, t: f64, x_meas: &State, x: &State, u_cmd: &Torque, u: &Torque) {
        self.0.step(t, x_meas, x, u_cmd, u);
        self.1.step(t, x_meas, x, u_cmd, u);
    }
    fn finish(&mut self, t: f64, x: &State) {
        self.0.finish(t, x);
        self.1.finish(t, x);
    }
    fn reset_row(&mut self, active: bool) {
        self.0.reset_row(active);
        self.1.reset_row(active);
    }
}

/// An observer that may be absent.
impl<A: Observer> Observer for Option<A> {
    #[inline]
    fn step(&mut self, t: f64, x_meas: &State, x: &State, u_cmd: &Torque, u: &Torque) {
        if let Some(o) = self {
            o.step(t, x_meas, x, u_cmd, u);
        }
    }
    fn finish(&mut self, t: f64, x: &State) {
        if let Some(o) = self {
            o.finish(t, x);
        }
    }
    fn reset_row(&mut self, active: bool) {
        if let Some(o) = self {
            o.reset_row(active);
        }
    }
}
