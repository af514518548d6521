//! The overlay plot of simulation against reality (`docs/hardware.md`): a logged experiment's
//! measured q1, q2 and actuated torque against a simulation of it, in three stacked panels sharing
//! the log's time axis (measured blue, simulated red). SVG only.

use std::path::Path;

use super::timeseries_plot::{panel, stacked_panels};
use super::{write_file, ReportError};

/// The three quantities of an overlay, each measured and simulated at the log's time stamps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overlay {
    /// Plot title, drawn above the panels.
    pub title: String,
    /// Time stamps of the log (s).
    pub t: Vec<f64>,
    /// `[q1, q2, actuated torque]` as logged.
    pub measured: [Vec<f64>; 3],
    /// The same quantities simulated (NaN where the simulation has no value).
    pub simulated: [Vec<f64>; 3],
    /// The actuated joint (1 or 2), for the torque panel's label.
    pub actuated_joint: usize,
}

/// Draw `o` into an SVG at `path` (written atomically).
pub fn plot_overlay(o: &Overlay, path: &Path) -> Result<(), ReportError> {
    if o.t.len() < 2 {
        return Err(ReportError::Plot("plot: the log has fewer than 2 rows".into()));
    }
    let tau = format!("u{} [N·m]", o.actuated_joint);
    let names = ["q1 [rad]", "q2 [rad]", tau.as_str()];
    let t_range = (o.t[0], o.t[o.t.len() - 1]);
    let svg = stacked_panels(1000, 900, Some(&o.title), |panels| {
        for (i, area) in panels.iter().enumerate() {
            let x_label = (i == 2).then_some("time [s]");
            let series = [o.measured[i].as_slice(), o.simulated[i].as_slice()];
            panel(area, &o.t, t_range, series, ["measured", "simulated"], names[i], &[], None, x_label, &[])?;
        }
        Ok(())
    })?;
    write_file(path, svg.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_both_series_in_three_panels() {
        let n = 200;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.05).collect();
        let s: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        let c: Vec<f64> = t.iter().map(|x| x.cos()).collect();
        let o = Overlay {
            title: "overlay".into(),
            t,
            measured: [s.clone(), s.clone(), s],
            simulated: [c.clone(), c.clone(), c],
            actuated_joint: 2,
        };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("o.svg");
        plot_overlay(&o, &p).unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        let texts = crate::report::svg::texts(&svg);
        assert!(texts.iter().any(|t| t == "u2 [N·m]"), "{texts:?}");
        assert_eq!(texts.iter().filter(|t| *t == "simulated").count(), 3);
        assert!(svg.matches("<polyline").count() >= 6);
    }
}
