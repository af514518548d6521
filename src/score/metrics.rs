//! The seven performance metrics of one run, computed while it runs (an observer), `docs/scores.md`.

use crate::model::end_effector_height;
use crate::sim::Observer;
use crate::{State, Torque};

/// The seven performance metrics of the leaderboards, plus the height-based swing-up success and
/// the reference's (plot-only) free cost. Computed like the reference from the trace without its
/// final row: rows `k = 0 … N−1` of `(T_k, x_k, u_k)`, `Δt_k = T_{k+1} − T_k`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// Height-based swing-up success: the swing-up time is before the last row's time.
    pub swingup_success: bool,
    /// Start of the final uninterrupted "up" stretch (rows 1 … N−2), `T_{N−1}` if not up at row
    /// N−2, `+∞` if `T_{N−1} < 0.99·t_final`.
    pub swingup_time_s: f64,
    /// `Σ_{k ≤ N−2} |Δq1 u1| + |Δq2 u2|`.
    pub energy_j: f64,
    /// `max |u|` over all rows and joints.
    pub max_torque_nm: f64,
    /// `Σ_{k ≤ N−2} (|u1| + |u2|) Δt`.
    pub integrated_torque_nms: f64,
    /// `Σ_{k ≤ N−2} (u1² + u2²) Δt`.
    pub torque_cost: f64,
    /// `std(Δu1) + std(Δu2)` over the N−1 differences (population std).
    pub torque_smoothness_nm: f64,
    /// `Σ_{k ≤ N−2} (q̇1² + q̇2²) Δt`.
    pub velocity_cost: f64,
    /// `J = (1/N) Σ (x−g)ᵀQ(x−g) + (1/N) Σ uᵀRu + (x_N−g)ᵀQf(x_N−g)` on unwrapped states,
    /// `Q = diag(1, 1, 0.01, 0.01)`, `R = I`, `Qf = diag(100, 100, 10, 10)`.
    pub cost: f64,
}

const Q: [f64; 4] = [1.0, 1.0, 0.01, 0.01];
const QF: [f64; 4] = [100.0, 100.0, 10.0, 10.0];

/// Running mean and M2 of one variable (Welford).
#[derive(Debug, Clone, Copy, Default)]
struct Welford {
    n: f64,
    mean: f64,
    m2: f64,
}

impl Welford {
    fn push(&mut self, v: f64) {
        self.n += 1.0;
        let d = v - self.mean;
        self.mean += d / self.n;
        self.m2 += d * (v - self.mean);
    }
    fn std(&self) -> f64 {
        if self.n > 0.0 {
            (self.m2 / self.n).sqrt()
        } else {
            0.0
        }
    }
}

/// Observer that computes [`Metrics`] online, without storing the trace: each row's sums are
/// completed when the next row arrives, so the final row (no torque) and the last torque row's
/// `Δt` are treated exactly as the reference's truncated trace.
#[derive(Debug, Clone)]
pub struct MetricsTracker {
    l1: f64,
    l2: f64,
    t_final: f64,
    goal: State,
    rows: usize,
    prev: Option<(f64, State, Torque)>,
    /// Time (s) of the start of the current "up" stretch among rows examined so far.
    up_since: Option<f64>,
    energy: f64,
    max_torque: f64,
    integrated: f64,
    torque_cost: f64,
    velocity_cost: f64,
    du: [Welford; 2],
    state_cost: f64,
    input_cost: f64,
    x_end: State,
}

impl MetricsTracker {
    /// For link lengths `l1`, `l2` (m) of the scoring model, `t_final` (s) of the swing-up-time rule
    /// and the `goal` state of the free cost.
    pub fn new(l1: f64, l2: f64, t_final: f64, goal: State) -> Self {
        MetricsTracker {
            l1,
            l2,
            t_final,
            goal,
            rows: 0,
            prev: None,
            up_since: None,
            energy: 0.0,
            max_torque: 0.0,
            integrated: 0.0,
            torque_cost: 0.0,
            velocity_cost: 0.0,
            du: [Welford::default(); 2],
            state_cost: 0.0,
            input_cost: 0.0,
            x_end: State::zeros(),
        }
    }

    fn is_up(&self, x: &State) -> bool {
        end_effector_height(self.l1, self.l2, x[0], x[1]) > 0.9 * (self.l1 + self.l2)
    }

    /// The metrics of the rows seen so far (call after the run).
    pub fn metrics(&self) -> Metrics {
        let n = self.rows as f64;
        let swingup_time_s = match self.prev {
            None => f64::INFINITY,
            Some((t_last, _, _)) if t_last < 0.99 * self.t_final => f64::INFINITY,
            // `up_since` covers rows 1 … N−2: it is still open iff row N−2 was up
            Some((t_last, _, _)) => self.up_since.unwrap_or(t_last),
        };
        let t_last = self.prev.map_or(f64::NAN, |p| p.0);
        let e = self.x_end - self.goal;
        let terminal: f64 = (0..4).map(|i| QF[i] * e[i] * e[i]).sum();
        Metrics {
            swingup_success: swingup_time_s < t_last,
            swingup_time_s,
            energy_j: self.energy,
            max_torque_nm: self.max_torque,
            integrated_torque_nms: self.integrated,
            torque_cost: self.torque_cost,
            torque_smoothness_nm: self.du[0].std() + self.du[1].std(),
            velocity_cost: self.velocity_cost,
            cost: if self.rows > 0 { self.state_cost / n + self.input_cost / n + terminal } else { f64::NAN },
        }
    }
}

impl Observer for MetricsTracker {
    #[inline]
    fn step(&mut self, t: f64, _: &State, x: &State, _: &Torque, u: &Torque) {
        if let Some((tp, xp, up)) = self.prev {
            let dt = t - tp;
            self.energy += ((x[0] - xp[0]) * up[0]).abs() + ((x[1] - xp[1]) * up[1]).abs();
            self.integrated += (up[0].abs() + up[1].abs()) * dt;
            self.torque_cost += (up[0] * up[0] + up[1] * up[1]) * dt;
            self.velocity_cost += (xp[2] * xp[2] + xp[3] * xp[3]) * dt;
            self.du[0].push(u[0] - up[0]);
            self.du[1].push(u[1] - up[1]);
            // the previous row is examined for "up" only if it is not row 0 and not the last row,
            // which is known once this row exists
            if self.rows >= 2 {
                if self.is_up(&xp) {
                    self.up_since.get_or_insert(tp);
                } else {
                    self.up_since = None;
                }
            }
        }
        self.max_torque = self.max_torque.max(u[0].abs()).max(u[1].abs());
        let e = x - self.goal;
        self.state_cost += (0..4).map(|i| Q[i] * e[i] * e[i]).sum::<f64>();
        self.input_cost += u[0] * u[0] + u[1] * u[1];
        self.prev = Some((t, *x, *u));
        self.rows += 1;
    }

    fn finish(&mut self, _: f64, x: &State) {
        self.x_end = *x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::success::swingup_time;
    use std::f64::consts::PI;

    /// Direct (batch) evaluation of the formulas (`docs/scores.md`) for comparison.
    #[allow(
        clippy::needless_range_loop,
        reason = "index loops follow the matrix formulas (several arrays share the index)"
    )]
    fn batch(t: &[f64], x: &[State], u: &[Torque]) -> [f64; 6] {
        let n = t.len();
        let mut e = [0.0; 6];
        for k in 0..n - 1 {
            let dt = t[k + 1] - t[k];
            e[0] += ((x[k + 1][0] - x[k][0]) * u[k][0]).abs() + ((x[k + 1][1] - x[k][1]) * u[k][1]).abs();
            e[2] += (u[k][0].abs() + u[k][1].abs()) * dt;
            e[3] += (u[k][0].powi(2) + u[k][1].powi(2)) * dt;
            e[5] += (x[k][2].powi(2) + x[k][3].powi(2)) * dt;
        }
        e[1] = u.iter().map(|v| v.amax()).fold(0.0, f64::max);
        for j in 0..2 {
            let d: Vec<f64> = (0..n - 1).map(|k| u[k + 1][j] - u[k][j]).collect();
            let m = d.iter().sum::<f64>() / d.len() as f64;
            e[4] += (d.iter().map(|v| (v - m).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        }
        e
    }

    #[test]
    fn online_metrics_equal_the_batch_formulas() {
        let n = 400;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.025).collect();
        let x: Vec<State> = (0..n)
            .map(|k| {
                let s = k as f64 / n as f64;
                State::new(PI * (3.0 * s).min(1.0), 0.3 * (7.0 * s).sin(), (5.0 * s).cos(), -(2.0 * s).sin())
            })
            .collect();
        let u: Vec<Torque> = (0..n).map(|k| Torque::new(0.0, 3.0 * (0.1 * k as f64).sin())).collect();
        let mut m = MetricsTracker::new(0.2, 0.3, 10.0, State::new(PI, 0.0, 0.0, 0.0));
        for k in 0..n {
            m.step(t[k], &x[k], &x[k], &u[k], &u[k]);
        }
        m.finish(10.0, &x[n - 1]);
        let got = m.metrics();
        let want = batch(&t, &x, &u);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * b.abs().max(1.0);
        assert!(close(got.energy_j, want[0]) && close(got.max_torque_nm, want[1]));
        assert!(close(got.integrated_torque_nms, want[2]) && close(got.torque_cost, want[3]));
        assert!(close(got.torque_smoothness_nm, want[4]) && close(got.velocity_cost, want[5]));
        assert_eq!(got.swingup_time_s, swingup_time(&t, &x, 0.2, 0.3, 10.0));
    }

    #[test]
    fn swingup_time_matches_the_batch_function_on_patterns() {
        let goal = State::new(PI, 0.0, 0.0, 0.0);
        let up = goal;
        let down = State::zeros();
        let patterns: [&[u8]; 5] = [b"0011011110", b"0000000011", b"1111111111", b"0000000000", b"0101010101"];
        for p in patterns {
            let x: Vec<State> = p.iter().map(|&c| if c == b'1' { up } else { down }).collect();
            let t: Vec<f64> = (0..x.len()).map(|k| k as f64).collect();
            let mut m = MetricsTracker::new(0.2, 0.3, 9.0, goal);
            for k in 0..x.len() {
                m.step(t[k], &x[k], &x[k], &Torque::zeros(), &Torque::zeros());
            }
            m.finish(9.0, &down);
            let want = swingup_time(&t, &x, 0.2, 0.3, 9.0);
            assert_eq!(m.metrics().swingup_time_s, want, "{}", String::from_utf8_lossy(p));
            assert_eq!(m.metrics().swingup_success, want < 9.0);
        }
    }
}
