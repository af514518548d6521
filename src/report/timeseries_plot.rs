//! The standard time-series plot of one run (like the reference's `plot_timeseries`): joint
//! positions, velocities and torques against time in three stacked panels, the goal drawn as
//! dashed lines and the swing-up time as a dashed vertical line; the reset intervals of a run with
//! resets (v3) shaded. SVG only (plotters' SVG backend
//! writes text as `<text>` elements, so no font files are needed).

use std::path::Path;

use plotters::prelude::*;

use super::polyline::chart_runs;
use super::svg::{render, Area};
use super::{write_file, ReportError};
use crate::sim::Trace;
use crate::{State, Torque};

/// What to mark on the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeseriesOptions {
    /// Plot title, drawn above the panels.
    pub title: String,
    /// Goal state (dashed lines in the position and velocity panels).
    pub goal: State,
    /// Swing-up time (s) and what it means (legend text), if any.
    pub swingup: Option<(f64, String)>,
    /// Torque limits (dashed lines in the torque panel), if any.
    pub torque_limit: Option<Torque>,
    /// SVG width (px).
    pub width: u32,
    /// SVG height (px).
    pub height: u32,
}

impl Default for TimeseriesOptions {
    fn default() -> Self {
        TimeseriesOptions {
            title: String::new(),
            goal: State::new(std::f64::consts::PI, 0.0, 0.0, 0.0),
            swingup: None,
            torque_limit: None,
            width: 1000,
            height: 900,
        }
    }
}

/// A drawing error as a report error.
fn plot(e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot(format!("plot: {e}"))
}

fn range_of(series: &[&[f64]], extra: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in series.iter().flat_map(|s| s.iter()).chain(extra) {
        if v.is_finite() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-3);
    (lo - pad, hi + pad)
}

const C1: RGBColor = RGBColor(31, 119, 180);
const C2: RGBColor = RGBColor(214, 39, 40);
const GOAL: RGBColor = RGBColor(90, 90, 90);
const SWINGUP: RGBColor = RGBColor(44, 160, 44);
const RESET: RGBColor = RGBColor(255, 190, 120);

/// The reset intervals of a trace with resets: per run of consecutive rows whose torque came from
/// the reset controller, `(t of its first row, t of the row after its last)`.
pub fn reset_intervals(trace: &Trace) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (k, &r) in trace.reset.iter().enumerate() {
        match (r, start) {
            (true, None) => start = Some(trace.t[k]),
            (false, Some(s)) => {
                out.push((s, trace.t[k]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, trace.t[trace.reset.len().min(trace.t.len() - 1)]));
    }
    out
}

/// One panel: two series (joint 1, joint 2) with dashed reference levels and the swing-up line.
#[allow(clippy::too_many_arguments)]
pub(super) fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    t: &[f64],
    t_range: (f64, f64),
    ys: [&[f64]; 2],
    labels: [&str; 2],
    y_label: &str,
    levels: &[(f64, &str)],
    swingup: Option<&(f64, String)>,
    x_label: Option<&str>,
    shaded: &[(f64, f64)],
) -> Result<(), ReportError>
where
    DB::ErrorType: 'static,
{
    let level_values: Vec<f64> = levels.iter().map(|l| l.0).collect();
    let (lo, hi) = range_of(&ys, &level_values);
    let (w, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
    let mut legend: Vec<(String, RGBColor, bool)> = Vec::new();
    let mut chart = ChartBuilder::on(&plot_area)
        .margin_left(10)
        .margin_right(25)
        .margin_top(8)
        .margin_bottom(4)
        .x_label_area_size(if x_label.is_some() { 45 } else { 25 })
        .y_label_area_size(70)
        .build_cartesian_2d(t_range.0..t_range.1, lo..hi)
        .map_err(plot)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(WHITE.mix(0.0));
    if let Some(x) = x_label {
        mesh.x_desc(x);
    }
    mesh.draw().map_err(plot)?;
    if !shaded.is_empty() {
        chart
            .draw_series(shaded.iter().map(|(a, b)| Rectangle::new([(*a, lo), (*b, hi)], RESET.mix(0.45).filled())))
            .map_err(plot)?;
        legend.push(("reset".to_string(), RESET, false));
    }
    for (i, (&y, label)) in ys.iter().zip(labels).enumerate() {
        let color = if i == 0 { C1 } else { C2 };
        for run in chart_runs(&chart, t.iter().zip(y.iter()).map(|(a, b)| (*a, *b))) {
            chart.draw_series(LineSeries::new(run, color.stroke_width(2))).map_err(plot)?;
        }
        legend.push((label.to_string(), color, false));
    }
    for (level, label) in levels {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(t_range.0, *level), (t_range.1, *level)],
                6,
                5,
                GOAL.stroke_width(1),
            ))
            .map_err(plot)?;
        if !label.is_empty() {
            legend.push((label.to_string(), GOAL, true));
        }
    }
    if let Some((ts, label)) = swingup {
        chart
            .draw_series(DashedLineSeries::new(vec![(*ts, lo), (*ts, hi)], 6, 5, SWINGUP.stroke_width(2)))
            .map_err(plot)?;
        legend.push((label.clone(), SWINGUP, true));
    }
    draw_legend(&legend_area, &legend)
}

/// The legend in its own area right of the plot: one line per entry, a 24-px line sample
/// (dashed for reference lines) and the label (long labels wrap at a space).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[(String, RGBColor, bool)],
) -> Result<(), ReportError>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 14).into_font().color(&BLACK);
    let mut y = 18;
    for (label, color, dashed) in entries {
        let style = color.stroke_width(2);
        if *dashed {
            area.draw(&PathElement::new(vec![(0, y), (8, y)], style)).map_err(plot)?;
            area.draw(&PathElement::new(vec![(14, y), (22, y)], style)).map_err(plot)?;
        } else {
            area.draw(&PathElement::new(vec![(0, y), (22, y)], style)).map_err(plot)?;
        }
        for (k, line) in wrap_label(label, LEGEND_CHARS).iter().enumerate() {
            area.draw(&Text::new(line.clone(), (30, y - 7 + 17 * k as i32), font.clone())).map_err(plot)?;
            if k > 0 {
                y += 17;
            }
        }
        y += 24;
    }
    Ok(())
}

/// Split `s` at spaces into lines of at most `width` characters (a longer word stays whole).
fn wrap_label(s: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in s.split(' ') {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// Width of the legend column (px) and its characters per line.
const LEGEND_WIDTH: u32 = 170;
const LEGEND_CHARS: usize = 18;

/// Draw the time series of `trace` (true states and applied torques) into an SVG at `path`
/// (written atomically). A trace with resets gets its reset intervals shaded.
pub fn plot_timeseries(trace: &Trace, opts: &TimeseriesOptions, path: &Path) -> Result<(), ReportError> {
    if trace.t.len() < 2 {
        return Err(ReportError::Plot("plot: the trace has fewer than 2 rows".into()));
    }
    let title = (!opts.title.is_empty()).then_some(opts.title.as_str());
    let svg = stacked_panels(opts.width, opts.height, title, |panels| {
        let t = &trace.t;
        let t_range = (t[0], t[t.len() - 1]);
        let col = |i: usize| trace.x.iter().map(|x| x[i]).collect::<Vec<f64>>();
        let (q1, q2, v1, v2) = (col(0), col(1), col(2), col(3));
        let u1: Vec<f64> = trace.u.iter().map(|u| u[0]).collect();
        let u2: Vec<f64> = trace.u.iter().map(|u| u[1]).collect();
        let g = &opts.goal;
        let swingup = opts.swingup.as_ref();
        let shaded = reset_intervals(trace);
        let pos_levels = [(g[0], "goal"), (g[1], "")];
        let (pos, vel) = ("position [rad]", "velocity [rad/s]");
        panel(&panels[0], t, t_range, [&q1, &q2], ["q1", "q2"], pos, &pos_levels, swingup, None, &shaded)?;
        let vel_levels = [(g[2], "goal"), (g[3], "")];
        panel(&panels[1], t, t_range, [&v1, &v2], ["dq1", "dq2"], vel, &vel_levels, swingup, None, &shaded)?;
        let limits: Vec<(f64, &str)> = match opts.torque_limit {
            Some(l) => {
                let a = l.amax();
                vec![(a, "torque limit"), (-a, "")]
            }
            None => Vec::new(),
        };
        panel(
            &panels[2],
            &t[..u1.len()],
            t_range,
            [&u1, &u2],
            ["u1", "u2"],
            "torque [N·m]",
            &limits,
            swingup,
            Some("time [s]"),
            &shaded,
        )
    })?;
    write_file(path, svg.as_bytes())
}

/// A `width × height` px SVG of three stacked panels under `title` (if any), which `draw` fills (the
/// time series, the overlay of simulation against a log); same-styled shapes grouped.
pub(super) fn stacked_panels(
    width: u32,
    height: u32,
    title: Option<&str>,
    draw: impl FnOnce(&[Area]) -> Result<(), ReportError>,
) -> Result<String, ReportError> {
    render(width, height, |root| {
        let body = match title {
            Some(title) => root.titled(title, ("sans-serif", 22))?,
            None => root.clone(),
        };
        draw(&body.split_evenly((3, 1)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reset_intervals_come_from_the_reset_flags() {
        let mut tr = Trace {
            t: (0..7).map(|k| k as f64 * 0.5).collect(),
            reset: vec![false, true, true, false, false, true],
            ..Default::default()
        };
        assert_eq!(reset_intervals(&tr), vec![(0.5, 1.5), (2.5, 3.0)]);
        tr.reset.clear();
        assert!(reset_intervals(&tr).is_empty());
    }

    #[test]
    fn legend_labels_wrap_at_spaces() {
        assert_eq!(wrap_label("swing-up (height) 4.810 s", 18), vec!["swing-up (height)", "4.810 s"]);
        assert_eq!(wrap_label("q1", 18), vec!["q1"]);
    }

    /// The points of the `<polyline>`s drawn in `color` with width 2 left of the legend (the
    /// data series), also those in a group with that style.
    fn series(svg: &str, color: &str) -> Vec<Vec<(i32, i32)>> {
        let style = format!("stroke=\"{color}\" stroke-width=\"2\"");
        let mut in_group = false;
        let mut out = Vec::new();
        for l in svg.lines() {
            if l.starts_with("<g ") {
                in_group = l.contains(&style);
            } else if l == "</g>" {
                in_group = false;
            } else if l.starts_with("<polyline") && (in_group || l.contains(&style)) {
                let pts = l.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
                let pts: Vec<(i32, i32)> = pts
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect();
                if pts[0].0 < 1000 - LEGEND_WIDTH as i32 {
                    out.push(pts);
                }
            }
        }
        out
    }

    #[test]
    fn long_traces_are_drawn_at_pixel_resolution_with_their_spikes() {
        let n = 20_000;
        let mut tr = Trace {
            t: (0..n).map(|k| k as f64 * 0.001).collect(),
            x: (0..n).map(|k| State::new((k as f64 * 0.003).sin(), 0.0, 0.0, 0.0)).collect(),
            u: (0..n - 1).map(|_| Torque::new(0.0, 0.0)).collect(),
            ..Default::default()
        };
        tr.u[12_345][0] = 3.0; // one sample
        tr.x[777][1] = f64::NAN; // a gap in q2
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ts.svg");
        plot_timeseries(&tr, &TimeseriesOptions::default(), &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.len() < 60_000, "{} bytes", svg.len());
        let blue = series(&svg, "#1F77B4"); // q1, dq1, u1
        assert_eq!(blue.len(), 3);
        let width = 1000 - LEGEND_WIDTH as usize; // the plot's columns at most
        for line in &blue {
            assert!(line.len() <= 4 * width, "{} points", line.len());
        }
        assert!(blue[0].len() > 100, "the sine keeps its shape: {} points", blue[0].len());
        let ys: Vec<i32> = blue[2].iter().map(|p| p.1).collect();
        assert!(ys.iter().min() < ys.iter().max(), "the torque spike is drawn: {:?}", blue[2]);
        assert!(blue[1].len() <= 5, "a flat line is a few long segments: {:?}", blue[1]);
        let red = series(&svg, "#D62728"); // q2 split at its NaN, dq2, u2
        assert_eq!(red.len(), 4, "q2 is drawn in two runs around its gap");
    }
}
