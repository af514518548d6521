//! Controller-side measurement filters (`docs/controllers.md`, `[filter]`). Each controller
//! owns its filter, as in the reference; the leaderboard controllers use the identity.

use crate::{State, Torque};

/// Filter settings from a controller's `[filter]` table.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) enum FilterSpec {
    /// `y = x̃`.
    #[default]
    Identity,
    /// Exponential smoothing `y_k = (1 − α)⊙y_{k−1} + α⊙x̃_k`, `y_{−1} = x0`.
    Lowpass { alpha: [f64; 4], x0: [f64; 4] },
    /// Component-wise mean of the last `window` (velocity-cut) measurements, positions included.
    RunningMean { window: usize },
}

/// Per-run filter state. Every filter first applies the optional velocity cut: measured
/// velocities with `|q̇_i| < velocity_cut` become 0 (disabled when the cut is 0).
#[derive(Debug, Clone)]
pub(crate) struct Filter {
    spec: FilterSpec,
    velocity_cut: f64,
    last: State,
    window: Vec<State>,
    count: usize,
}

impl Filter {
    /// Fresh state (the ring buffer of the running mean is allocated here, not per call).
    pub(crate) fn new(spec: FilterSpec, velocity_cut: f64) -> Self {
        let (last, window) = match &spec {
            FilterSpec::Lowpass { x0, .. } => (State::from(*x0), Vec::new()),
            FilterSpec::RunningMean { window } => (State::zeros(), vec![State::zeros(); *window]),
            FilterSpec::Identity => (State::zeros(), Vec::new()),
        };
        Filter { spec, velocity_cut, last, window, count: 0 }
    }

    /// Filtered state for the raw measurement `x`; `_u_prev` is the controller's previous output
    /// (unused by these filters, kept for the reference's interface).
    pub(crate) fn apply(&mut self, x: &State, _u_prev: &Torque) -> State {
        let mut xc = *x;
        if self.velocity_cut > 0.0 {
            for i in 2..4 {
                if xc[i].abs() < self.velocity_cut {
                    xc[i] = 0.0;
                }
            }
        }
        match &self.spec {
            FilterSpec::Identity => xc,
            FilterSpec::Lowpass { alpha, .. } => {
                for i in 0..4 {
                    self.last[i] = (1.0 - alpha[i]) * self.last[i] + alpha[i] * xc[i];
                }
                self.last
            }
            FilterSpec::RunningMean { window } => {
                self.window[self.count % window] = xc;
                self.count += 1;
                let n = self.count.min(*window);
                self.window[..n].iter().sum::<State>() / n as f64
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lowpass_spec_case_32() {
        let mut f = Filter::new(FilterSpec::Lowpass { alpha: [1.0, 1.0, 0.3, 0.3], x0: [0.0; 4] }, 0.0);
        let x = State::new(1.0, 1.0, 1.0, 1.0);
        let expect = [0.3, 0.51, 0.657];
        for e in expect {
            let y = f.apply(&x, &Torque::zeros());
            assert!((y[2] - e).abs() < 1e-15 && y[0] == 1.0);
        }
    }

    #[test]
    fn running_mean_and_velocity_cut() {
        let mut f = Filter::new(FilterSpec::RunningMean { window: 2 }, 0.5);
        let y = f.apply(&State::new(1.0, 0.0, 0.4, 2.0), &Torque::zeros());
        assert_eq!(y, State::new(1.0, 0.0, 0.0, 2.0));
        let y = f.apply(&State::new(3.0, 0.0, 1.0, 0.0), &Torque::zeros());
        assert_eq!(y, State::new(2.0, 0.0, 0.5, 1.0));
        let y = f.apply(&State::new(5.0, 0.0, 1.0, 0.0), &Torque::zeros());
        assert_eq!(y, State::new(4.0, 0.0, 1.0, 0.0));
        let mut id = Filter::new(FilterSpec::Identity, 0.0);
        assert_eq!(id.apply(&State::new(1.0, 2.0, 0.01, 3.0), &Torque::zeros()), State::new(1.0, 2.0, 0.01, 3.0));
    }
}
