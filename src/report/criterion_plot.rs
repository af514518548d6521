//! `criterion_<robot>_<criterion>.svg`: success against the varied value, one line per
//! controller.
//!
//! * Criteria with repetitions (the noise criteria) plot the success fraction over the
//!   repetitions of each value, with the majority threshold 0.5 dashed: a value counts for the
//!   score only strictly above it.
//! * Single-run criteria plot the success (0 or 1) of each value.
//! * `model` is one figure with a small panel per parameter (in the run table's order, two
//!   columns filled top to bottom like the reference's 5 × 2 grid), sharing one legend.
//! * `perturbation` has no value axis (its draws are random pulse sets), so it gets no curve — the
//!   bar chart shows it; the reference has no plot for it either.
//!
//! Overlapping controllers stay visible: the markers are hollow circles whose radius shrinks with
//! the controller's index, so coinciding points nest. Colours follow the controllers' name order
//! per robot, the same in every figure.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use polars::prelude::*;

use super::labels::{criterion_axis, criterion_title, robot_title};
use super::leaderboard::criterion_plot_file;
use super::svg::{font, legend, legend_width, render, series_color, Area, Mark};
use super::{write_svgs, ReportError};
use crate::schema::{run, CriterionKind, KEY_COLUMNS};
use crate::score::{check_runs, rows_where, strings, CRITERIA};

type Result<T> = std::result::Result<T, ReportError>;

/// One controller's points `(value, success fraction, repetitions)` for one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The controller.
    pub controller: String,
    /// One point per level of its grid, sorted by value.
    pub points: Vec<(f64, f64, u32)>,
}

/// The curves of one robot and criterion, per parameter in run-table order:
/// `(parameter, curves)`, controllers sorted by name within each.
pub fn criterion_curves(runs: &DataFrame, robot: &str, criterion: &str) -> Result<Vec<(String, Vec<Curve>)>> {
    check_runs(runs)?;
    let selected = rows_where(runs, &[(run::ROBOT, robot), (run::CRITERION, criterion)])?;
    let (controller, parameter) = (strings(&selected, run::CONTROLLER)?, strings(&selected, run::PARAMETER)?);
    let value = selected.column(run::VALUE)?.f64()?;
    let value_index = selected.column(run::VALUE_INDEX)?.u32()?;
    let success = selected.column(run::SUCCESS)?.bool()?;
    let mut parameters: Vec<String> = Vec::new();
    for p in &parameter {
        if !parameters.contains(p) {
            parameters.push(p.clone());
        }
    }
    // (controller, parameter, value_index) → (the first row's value, successes, runs)
    let mut levels: BTreeMap<(&str, &str, u32), (f64, u32, u32)> = BTreeMap::new();
    for i in 0..selected.height() {
        let key = (controller[i].as_str(), parameter[i].as_str(), value_index.get(i).unwrap_or(0));
        let level = levels.entry(key).or_insert((value.get(i).unwrap_or(f64::NAN), 0, 0));
        level.1 += u32::from(success.get(i).unwrap_or(false));
        level.2 += 1;
    }
    let mut out: Vec<(String, Vec<Curve>)> = parameters.into_iter().map(|p| (p, Vec::new())).collect();
    for ((k, p, _), (v, successes, n)) in levels {
        if !v.is_finite() {
            return Err(ReportError::NonFiniteValue {
                robot: robot.to_string(),
                criterion: criterion.to_string(),
                parameter: p.to_string(),
                value: v,
            });
        }
        let curves = &mut out.iter_mut().find(|(q, _)| q == p).expect("parameters come from the same rows").1;
        if curves.last().is_none_or(|c| c.controller != k) {
            curves.push(Curve { controller: k.to_string(), points: Vec::new() });
        }
        let curve = curves.last_mut().expect("pushed above");
        curve.points.push((v, f64::from(successes) / f64::from(n), n));
    }
    for (_, curves) in &mut out {
        for c in curves.iter_mut() {
            c.points.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
    }
    Ok(out)
}

/// Tick label for `v` on an axis spanning `span`: plain decimals sized to the span, or
/// scientific notation for tiny spans.
fn tick(v: f64, span: f64) -> String {
    if v.abs() <= 1e-9 * span {
        return "0".into();
    }
    if span < 1e-2 {
        return format!("{v:.1e}");
    }
    let decimals = (1.0 - span.log10().floor()).clamp(0.0, 4.0) as usize;
    format!("{v:.decimals$}")
}

struct Panel<'a> {
    title: Option<&'a str>,
    x_desc: &'a str,
    y_desc: &'a str,
    curves: &'a [Curve],
    /// Index of each curve's controller in the robot's colour order.
    colors: Vec<usize>,
    majority: bool,
    small: bool,
}

fn draw_panel(area: &Area, panel: &Panel) -> Result<()> {
    let xs = panel.curves.iter().flat_map(|c| c.points.iter().map(|p| p.0));
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let (lo, hi) = if lo < hi { (lo, hi) } else { (lo - 0.5, lo + 0.5) };
    let pad = 0.04 * (hi - lo);
    let span = hi - lo;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(8)
        .margin_right(16)
        .x_label_area_size(if panel.small { 36 } else { 44 })
        .y_label_area_size(if panel.small { 44 } else { 60 });
    if let Some(t) = panel.title {
        builder.caption(t, font(14.0));
    }
    let mut chart = builder.build_cartesian_2d(lo - pad..hi + pad, -0.05f64..1.05f64)?;
    chart
        .configure_mesh()
        .x_labels(if panel.small { 5 } else { 8 })
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v, span))
        .y_label_formatter(&|v| format!("{v:.1}"))
        .x_desc(panel.x_desc)
        .y_desc(panel.y_desc)
        .label_style(font(if panel.small { 11.0 } else { 13.0 }))
        .axis_desc_style(font(if panel.small { 12.0 } else { 14.0 }))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    if panel.majority {
        let guide = ShapeStyle::from(RGBColor(120, 120, 120)).stroke_width(1);
        chart.draw_series(DashedLineSeries::new([(lo - pad, 0.5), (hi + pad, 0.5)], 6, 4, guide))?;
    }
    let n = panel.curves.len();
    let (base, step) = if panel.small { (2, 1) } else { (3, 2) };
    for (j, c) in panel.curves.iter().enumerate() {
        let color = series_color(panel.colors[j]);
        let radius = (base + step * (n - 1 - j) as i32).min(if panel.small { 7 } else { 11 });
        let width = if panel.small { 1 } else { 2 };
        chart.draw_series(LineSeries::new(c.points.iter().map(|p| (p.0, p.1)), color.stroke_width(width)))?;
        chart.draw_series(c.points.iter().map(|p| Circle::new((p.0, p.1), radius, color.stroke_width(width + 1))))?;
    }
    Ok(())
}

/// The figure of one robot and criterion as SVG text; `None` for criteria without a value axis
/// (`perturbation`) and for criteria without runs. `colors` lists the robot's controllers in
/// colour order.
pub fn criterion_plot_svg(
    runs: &DataFrame,
    robot: &str,
    criterion: &str,
    caption: &str,
    colors: &[String],
) -> Result<Option<String>> {
    if CriterionKind::robustness(criterion).is_some_and(|c| !c.def().plotted) {
        return Ok(None);
    }
    let panels = criterion_curves(runs, robot, criterion)?;
    if panels.is_empty() {
        return Ok(None);
    }
    let controllers: Vec<&str> = colors
        .iter()
        .map(String::as_str)
        .filter(|k| panels.iter().any(|(_, cs)| cs.iter().any(|c| c.controller == *k)))
        .collect();
    let color_of = |k: &str| colors.iter().position(|c| c == k).unwrap_or(0);
    let max_reps =
        panels.iter().flat_map(|(_, cs)| cs.iter().flat_map(|c| c.points.iter().map(|p| p.2))).max().unwrap_or(1);
    let mut entries: Vec<(String, RGBColor, Mark)> =
        controllers.iter().map(|k| (k.to_string(), series_color(color_of(k)), Mark::Line)).collect();
    if max_reps > 1 {
        entries.push(("majority threshold".into(), RGBColor(120, 120, 120), Mark::Dashed));
    }
    let legend_px = legend_width(Some("controller"), entries.iter().map(|e| e.0.clone()));
    let y_desc =
        if max_reps > 1 { format!("success fraction ({max_reps} repetitions)") } else { "success".to_string() };
    let model = criterion == CriterionKind::Model.key();
    let cols = if model && panels.len() > 1 { 2 } else { 1 };
    let rows = panels.len().div_ceil(cols);
    let (panel_w, panel_h) = if model { (400, 200) } else { (640, 400) };
    let width = cols as u32 * panel_w + legend_px;
    let height = rows as u32 * panel_h + 40;
    let svg = render(width, height, |root| {
        let area = root.titled(caption, font(17.0))?;
        let (plots, side) = area.split_horizontally(width - legend_px);
        let cells = plots.split_evenly((rows, cols));
        for (i, (parameter, curves)) in panels.iter().enumerate() {
            let cell = &cells[(i % rows) * cols + i / rows];
            let panel = Panel {
                title: None,
                x_desc: if model { parameter } else { criterion_axis(criterion) },
                y_desc: &y_desc,
                curves,
                colors: curves.iter().map(|c| color_of(&c.controller)).collect(),
                majority: max_reps > 1,
                small: model,
            };
            draw_panel(cell, &panel)?;
        }
        legend(&side, Some("controller"), &entries)
    })?;
    Ok(Some(svg))
}

/// Write `criterion_<robot>_<criterion>.svg` into `dir` for every robot and criterion with runs
/// (atomically, except perturbation: see the module doc); returns the paths written.
pub fn write_criterion_plots(dir: &Path, runs: &DataFrame) -> Result<Vec<PathBuf>> {
    check_runs(runs)?;
    let [scenario, version, robot, controller] = KEY_COLUMNS.map(|c| strings(runs, c));
    let (scenario, version, robot, controller) = (scenario?, version?, robot?, controller?);
    let criterion = strings(runs, run::CRITERION)?;
    let mut robots = robot.clone();
    robots.sort();
    robots.dedup();
    let mut plots = Vec::new();
    for r in &robots {
        let rows: Vec<usize> = (0..runs.height()).filter(|i| &robot[*i] == r).collect();
        let mut colors: Vec<String> = rows.iter().map(|i| controller[*i].clone()).collect();
        colors.sort();
        colors.dedup();
        // the robot's first row's scenario and version (a run table is one scenario's)
        let label = rows.first().map(|i| format!("{} ({})", scenario[*i], version[*i])).unwrap_or_default();
        for c in CRITERIA {
            if !rows.iter().any(|i| criterion[*i] == c) {
                continue;
            }
            let caption = format!("{} — {}, {label}", robot_title(r), criterion_title(c));
            plots.push(Ok((criterion_plot_file(r, c), criterion_plot_svg(runs, r, c, &caption, &colors)?)));
        }
    }
    write_svgs(dir, plots)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::svg::texts;
    use crate::score::testing::{run, runs};

    fn fixture() -> DataFrame {
        let mut rows = Vec::new();
        for k in ["tvlqr", "lqr"] {
            rows.push(run(k, "nominal", "nominal", 0, 0, true));
            for i in 0..5u32 {
                for rep in 0..4u32 {
                    rows.push(run(k, "u_noise", "u_noise", i, rep, rep < 4 - i.min(4)));
                }
                for p in ["m2", "I2", "b1"] {
                    rows.push(run(k, "model", p, i, 0, i < 3));
                }
                rows.push(run(k, "delay", "delay", i, 0, k == "tvlqr" || i == 0));
            }
            rows.push(run(k, "perturbation", "perturbation", 0, 0, true));
        }
        runs(rows)
    }

    #[test]
    fn curves_hold_success_fractions_per_value() {
        let df = fixture();
        let noise = criterion_curves(&df, "acrobot", "u_noise").unwrap();
        assert_eq!(noise.len(), 1);
        let (p, curves) = &noise[0];
        assert_eq!(p, "u_noise");
        assert_eq!(curves.iter().map(|c| c.controller.as_str()).collect::<Vec<_>>(), ["lqr", "tvlqr"]);
        let fr: Vec<f64> = curves[0].points.iter().map(|p| p.1).collect();
        assert_eq!(fr, [1.0, 0.75, 0.5, 0.25, 0.0]);
        assert!(curves[0].points.iter().all(|p| p.2 == 4));
        assert!((curves[0].points[2].0 - 0.2).abs() < 1e-12);
        let model = criterion_curves(&df, "acrobot", "model").unwrap();
        assert_eq!(model.iter().map(|(p, _)| p.as_str()).collect::<Vec<_>>(), ["m2", "I2", "b1"], "run-table order");
        assert!(criterion_curves(&df, "pendubot", "model").unwrap().is_empty());
    }

    #[test]
    fn figures_per_criterion_with_labels_and_no_perturbation_figure() {
        let dir = tempfile::tempdir().unwrap();
        let written = write_criterion_plots(dir.path(), &fixture()).unwrap();
        let names: Vec<String> = written.iter().map(|p| p.file_name().unwrap().to_string_lossy().to_string()).collect();
        assert_eq!(
            names,
            ["criterion_acrobot_model.svg", "criterion_acrobot_u_noise.svg", "criterion_acrobot_delay.svg"]
        );
        let noise = texts(&std::fs::read_to_string(&written[1]).unwrap());
        for t in [
            "Acrobot — Torque Noise Robustness, test (v1)",
            "torque noise σ [Nm]",
            "success fraction (4 repetitions)",
            "majority threshold",
            "lqr",
            "tvlqr",
        ] {
            assert!(noise.iter().any(|x| x == t), "missing {t} in {noise:?}");
        }
        let model = texts(&std::fs::read_to_string(&written[0]).unwrap());
        for t in ["m2", "I2", "b1", "success"] {
            assert!(model.iter().any(|x| x == t), "missing {t}");
        }
        assert!(!model.iter().any(|x| x == "majority threshold"));
    }

    #[test]
    fn non_finite_values_are_an_error_and_ticks_fit_the_span() {
        let mut rows = vec![run("lqr", "delay", "delay", 0, 0, true)];
        rows[0].value = f64::NAN;
        let e = criterion_curves(&runs(rows), "acrobot", "delay").unwrap_err().to_string();
        assert!(e.contains("column `value` is NaN"), "{e}");
        assert_eq!(tick(5e-5, 1e-4), "5.0e-5");
        assert_eq!(tick(0.25, 0.5), "0.25");
        assert_eq!(tick(0.14, 0.09), "0.140");
        assert_eq!(tick(1.5, 1.9), "1.5");
        assert_eq!(tick(0.0, 1.0), "0");
        assert_eq!(tick(-1e-17, 0.2), "0");
    }
}
