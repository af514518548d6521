//! The resets of simulation v3 inside a run: the reference's state machine (when a reset starts and
//! ends) and its reset controller (a PID on the unwrapped position error plus gravity compensation),
//! with every quirk of the reference kept (`docs/simulator.md`, "Resets (v3)").

use nalgebra::Matrix2;

use super::ResetSchedule;
use crate::model::{ModelParams, Plant};
use crate::{State, Torque};

/// Gains and timing of the reset controller. The defaults are the reference's v3 values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetParams {
    /// Proportional gain (N·m/rad) on the position error `target − q`.
    pub kp: f64,
    /// Integral gain (N·m/(rad·s)) on `Σ e · pid_dt` over every PID call of the run.
    pub ki: f64,
    /// Derivative gain (N·m·s/rad) on `(e_k − e_{k−1}) / pid_dt`.
    pub kd: f64,
    /// The PID's own step (s) for its integral and derivative: 0.001 in the reference, which calls it
    /// every 0.002 s.
    pub pid_dt: f64,
    /// A reset ends at the first step on which its timer (summed differences of the step times) exceeds
    /// this (s).
    pub reset_length: f64,
    /// Symmetric limit (N·m) on both joints during a reset: of the PID output, and of the applied torque.
    pub torque_limit: f64,
}

impl Default for ResetParams {
    fn default() -> Self {
        ResetParams { kp: 10.0, ki: 0.1, kd: 1.0, pid_dt: 0.001, reset_length: 0.2, torque_limit: 6.0 }
    }
}

/// What a run with resets needs: its schedule, the reset controller's parameters, and the model whose
/// gravity the controller compensates (the nominal model).
#[derive(Debug, Clone, PartialEq)]
pub struct Resets {
    /// Start times and target positions of the run's resets.
    pub schedule: ResetSchedule,
    /// Gains, timing and torque limit of the reset controller.
    pub params: ResetParams,
    /// The model whose gravity torque the reset controller cancels: the nominal one, not the simulated
    /// model with its parameter errors.
    pub gravity_model: ModelParams,
}

/// The per-run state of the resets. Allocates its error history once, in [`ResetState::new`].
pub(super) struct ResetState<'a> {
    resets: &'a Resets,
    /// Gravity of the compensation model, with `B = I` (only `G` is used).
    gravity: Plant,
    /// The plant driven during a reset: the simulated model with both joints actuated.
    pub(super) full_plant: Plant,
    next: usize,
    active: bool,
    timer: f64,
    last_t: f64,
    /// Position errors of every PID call of the run, never cleared (the reference's lists).
    errors: [Vec<f64>; 2],
    /// `(start, end)` of each finished reset (s).
    pub(super) intervals: Vec<(f64, f64)>,
    started_at: f64,
    /// The first controller step after a reset has not happened yet.
    pub(super) after_reset: bool,
}

impl<'a> ResetState<'a> {
    pub(super) fn new(resets: &'a Resets, simulated: &ModelParams, steps: usize) -> Self {
        let per_reset = (resets.params.reset_length / 0.001).ceil() as usize + 4;
        let capacity = (resets.schedule.len() * per_reset).min(steps + 1);
        ResetState {
            resets,
            gravity: Plant::new(resets.gravity_model, Matrix2::identity()),
            full_plant: Plant::new(*simulated, Matrix2::identity()),
            next: 0,
            active: false,
            timer: 0.0,
            last_t: 0.0,
            errors: [Vec::with_capacity(capacity), Vec::with_capacity(capacity)],
            intervals: Vec::with_capacity(resets.schedule.len()),
            started_at: 0.0,
            after_reset: false,
        }
    }

    /// The reference wrapper's decision at a controller call (time `t`, measured state `x`), in its
    /// order: start a due reset, end one whose timer exceeds the reset length, then, if in a reset, the
    /// reset controller's torque (`Some`) and the timer advanced by `t − last_t`; `None` when the wrapped
    /// controller is to be asked. Limit checks are left out: the simulation's limits are infinite.
    pub(super) fn torque(&mut self, t: f64, x: &State) -> Option<Torque> {
        let schedule = self.resets.schedule.resets();
        if !self.active && self.next < schedule.len() && t >= schedule[self.next].t_start {
            self.active = true;
            self.timer = 0.0;
            self.started_at = t;
            self.next += 1;
        }
        if self.active && self.timer > self.resets.params.reset_length {
            self.active = false;
            self.intervals.push((self.started_at, t));
            self.after_reset = true;
        }
        let u = if self.active {
            let target = schedule[self.next - 1].target;
            let u = self.pid(target, x) + self.gravity_compensation(x);
            self.timer += t - self.last_t;
            Some(u)
        } else {
            None
        };
        self.last_t = t;
        u
    }

    /// The reference's PID: `e = target − q` (not wrapped), `P = kp·e`, `I = ki·Σe·dt` over every call of
    /// the run (NumPy's summation order), `D = kd·(e_k − e_{k−1})/dt` once more than two errors are
    /// stored; `clip(P + I + D, ±limit)` per joint.
    fn pid(&mut self, target: [f64; 2], x: &State) -> Torque {
        let p = &self.resets.params;
        let mut u = Torque::zeros();
        for j in 0..2 {
            let e = target[j] - x[j];
            let errors = &mut self.errors[j];
            errors.push(e);
            let n = errors.len();
            let pt = p.kp * e;
            let it = p.ki * numpy_sum(errors) * p.pid_dt;
            let dt = if n > 2 { p.kd * (errors[n - 1] - errors[n - 2]) / p.pid_dt } else { 0.0 };
            u[j] = (pt + it + dt).clamp(-p.torque_limit, p.torque_limit);
        }
        u
    }

    /// `u_g = −G(x)` of the compensation model (`B = I`).
    fn gravity_compensation(&self, x: &State) -> Torque {
        -self.gravity.gravity(x)
    }

    /// True while a reset drives the joints (after the last [`ResetState::torque`] call).
    pub(super) fn active(&self) -> bool {
        self.active
    }
}

/// `np.sum` of a contiguous float64 vector, in NumPy's order: the reduction starts from the identity 0
/// and adds the pairwise sum of the whole vector (blocks of up to 128 summed with 8 accumulators, halves
/// otherwise). Checked bit for bit against numpy 2.3.5 and 2.4.6 (`tests/fixtures/numpy_bits/sum.csv`).
pub fn numpy_sum(a: &[f64]) -> f64 {
    0.0 + pairwise_sum(a)
}

fn pairwise_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut res = 0.0;
        for v in a {
            res += v;
        }
        res
    } else if n <= 128 {
        let mut r = [0.0; 8];
        r.copy_from_slice(&a[..8]);
        let mut i = 8;
        while i < n - n % 8 {
            for j in 0..8 {
                r[j] += a[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for v in &a[i..] {
            res += v;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        pairwise_sum(&a[..n2]) + pairwise_sum(&a[n2..])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numpy_sum_is_sequential_below_eight_and_blocked_above() {
        assert_eq!(numpy_sum(&[]), 0.0);
        assert_eq!(numpy_sum(&[1.0, 2.0, 3.0]), 6.0);
        // 1e16 + 1 + 1 … sequentially loses the ones; the 8-accumulator block keeps some of them
        let mut v = vec![1e16];
        v.extend(std::iter::repeat_n(1.0, 16));
        let sequential = v.iter().fold(0.0, |s, x| s + x);
        assert_eq!(sequential, 1e16);
        assert_eq!(numpy_sum(&v), 1e16 + 16.0, "the ones are summed in accumulators before meeting 1e16");
        assert_eq!(numpy_sum(&[-0.0]).to_bits(), 0.0f64.to_bits(), "np.sum([-0.0]) is +0.0");
    }

    /// Bit for bit what `np.sum` gives for `a_i = 3 sin(0.37 i + n)`, n = 0 … 299 and eight longer vectors
    /// (`tests/fixtures/numpy_bits/sum.csv`, numpy 2.3.5 and 2.4.6 alike). Adding the first element to the
    /// pairwise sum of the rest, which this function once did, fails on 199 of them.
    #[test]
    fn numpy_sum_has_the_bits_of_np_sum() {
        let csv = include_str!("../../tests/fixtures/numpy_bits/sum.csv");
        let mut first_plus_rest_differs = 0;
        for line in csv.lines().skip(1) {
            let (n, want) = line.split_once(',').unwrap();
            let (n, want) = (n.parse::<usize>().unwrap(), want.parse::<f64>().unwrap());
            let a: Vec<f64> = (0..n).map(|i| 3.0 * (0.37 * i as f64 + n as f64).sin()).collect();
            assert_eq!(numpy_sum(&a).to_bits(), want.to_bits(), "n = {n}: {} vs numpy {want}", numpy_sum(&a));
            if let Some((first, rest)) = a.split_first() {
                first_plus_rest_differs += usize::from(first + pairwise_sum(rest) != want);
            }
        }
        assert!(first_plus_rest_differs > 100, "the fixture tells the orders apart ({first_plus_rest_differs})");
    }
}
