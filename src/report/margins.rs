//! The outputs of `dpbench margins` (`docs/formats.md`): `margins.parquet`, one row per robot,
//! controller, quantity and direction, and `margins_<robot>.svg`, a horizontal bar per quantity —
//! down to the left, up to the right, one bar per controller — its length the margin as a fraction
//! of the scenario's range in that direction, labelled with the limit value ("≥"/"≤" when nothing
//! failed out to the range end).

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use polars::prelude::*;

use super::labels::{criterion_short, robot_title};
use super::leaderboard::margins_file;
use super::svg::{font, legend, legend_width, render, series_color, text_width, Mark};
use super::{write_svgs, ReportError};
use crate::schema::Direction;

type Result<T> = std::result::Result<T, ReportError>;

/// One margin as the outputs hold it.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginRow {
    /// Scenario of the runs.
    pub scenario: String,
    /// Robot of the search.
    pub robot: String,
    /// Controller of the search.
    pub controller: String,
    /// Criterion key (`model`, `measurement_noise`, `u_noise`, `u_responsiveness`, `delay`).
    pub criterion: String,
    /// Model parameter for `model`, else the criterion key.
    pub parameter: String,
    /// Whether the quantity is lowered or raised from nominal.
    pub direction: Direction,
    /// The nominal value (the model parameter; σ 0; delay 0 s; response factor 1).
    pub nominal: f64,
    /// The end of the scenario's range in this direction.
    pub range_end: f64,
    /// The largest deviation from nominal (absolute units) with every level up to it succeeding.
    pub margin: f64,
    /// Nothing failed out to the range end: the margin is at least `margin`.
    pub at_least: bool,
    /// Deviation of the failing level that bounds the margin (NaN when `at_least`).
    pub first_failure: f64,
    /// Whether the nominal run succeeded (else the margin is 0).
    pub nominal_success: bool,
    /// Runs of the search and their summed wall time (s).
    pub runs: u32,
    /// Summed wall time of the search's runs (s; timing-dependent).
    pub run_time_s: f64,
}

impl MarginRow {
    /// The margin as a fraction of the range in its direction (0 … 1).
    pub fn fraction(&self) -> f64 {
        let span = (self.range_end - self.nominal).abs();
        if span > 0.0 {
            (self.margin / span).min(1.0)
        } else {
            0.0
        }
    }

    /// The margin relative to |nominal| (NaN for a nominal value of 0, searched in absolute units).
    pub fn relative(&self) -> f64 {
        if self.nominal != 0.0 {
            self.margin / self.nominal.abs()
        } else {
            f64::NAN
        }
    }

    /// The value at the margin (nominal ± margin).
    pub fn limit(&self) -> f64 {
        self.nominal + self.direction.sign() * self.margin
    }

    fn label(&self) -> String {
        if !self.nominal_success {
            return "nominal fails".into();
        }
        let v = self.limit();
        let value = if self.criterion == "delay" { format!("{:.2} ms", 1e3 * v) } else { sig3(v) };
        let bound = match (self.at_least, self.direction) {
            (true, Direction::Down) => "≤ ",
            (true, Direction::Up) => "≥ ",
            (false, _) => "",
        };
        let rel = self.relative();
        if rel.is_finite() && self.criterion == "model" {
            let sign = match (self.margin > 0.0, self.direction) {
                (false, _) => "",
                (true, Direction::Down) => "−",
                (true, Direction::Up) => "+",
            };
            format!("{bound}{value} ({sign}{:.1} %)", 100.0 * rel)
        } else {
            format!("{bound}{value}")
        }
    }
}

/// `v` with 3 significant digits.
fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{v:.digits$}")
}

/// The rows as the `margins.parquet` frame (columns in `docs/formats.md` order, with `fraction` and
/// `relative` derived).
pub fn margins_dataframe(rows: &[MarginRow]) -> Result<DataFrame> {
    let s = |f: fn(&MarginRow) -> &str| rows.iter().map(f).collect::<Vec<&str>>();
    let x = |f: fn(&MarginRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let columns = vec![
        Column::new("scenario".into(), s(|r| &r.scenario)),
        Column::new("robot".into(), s(|r| &r.robot)),
        Column::new("controller".into(), s(|r| &r.controller)),
        Column::new("criterion".into(), s(|r| &r.criterion)),
        Column::new("parameter".into(), s(|r| &r.parameter)),
        Column::new("direction".into(), s(|r| r.direction.name())),
        Column::new("nominal".into(), x(|r| r.nominal)),
        Column::new("range_end".into(), x(|r| r.range_end)),
        Column::new("margin".into(), x(|r| r.margin)),
        Column::new("fraction".into(), x(MarginRow::fraction)),
        Column::new(
            "relative".into(),
            rows.iter().map(|r| Some(r.relative()).filter(|v| v.is_finite())).collect::<Vec<_>>(),
        ),
        Column::new("at_least".into(), rows.iter().map(|r| r.at_least).collect::<Vec<bool>>()),
        Column::new(
            "first_failure".into(),
            rows.iter().map(|r| Some(r.first_failure).filter(|v| v.is_finite())).collect::<Vec<_>>(),
        ),
        Column::new("nominal_success".into(), rows.iter().map(|r| r.nominal_success).collect::<Vec<bool>>()),
        Column::new("runs".into(), rows.iter().map(|r| r.runs).collect::<Vec<u32>>()),
        Column::new("run_time_s".into(), x(|r| r.run_time_s)),
    ];
    Ok(DataFrame::new(rows.len(), columns)?)
}

/// The margins as a Markdown table (what `dpbench margins` prints): one row per robot, controller
/// and quantity, the limit value down and up ("≤"/"≥": nothing failed out to the range end;
/// "—": the range does not extend that way), the runs of both searches and their summed run time.
pub fn margins_markdown(rows: &[MarginRow]) -> String {
    let mut out = String::from("| Robot | Controller | Quantity | Nominal | Down to | Up to | Runs | Run time [s] |\n");
    out.push_str("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |\n");
    let mut seen: Vec<(&str, &str, &str, &str)> = Vec::new();
    for r in rows {
        let key = (r.robot.as_str(), r.controller.as_str(), r.criterion.as_str(), r.parameter.as_str());
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let both: Vec<&MarginRow> = rows
            .iter()
            .filter(|x| (x.robot.as_str(), x.controller.as_str(), x.criterion.as_str(), x.parameter.as_str()) == key)
            .collect();
        let side = |d: Direction| both.iter().find(|x| x.direction == d).map_or("—".to_string(), |x| x.label());
        let nominal = if r.criterion == "delay" { format!("{:.2} ms", 1e3 * r.nominal) } else { sig3(r.nominal) };
        out.push_str(&format!(
            "| {} | {} | {} | {nominal} | {} | {} | {} | {:.2} |\n",
            r.robot,
            r.controller,
            quantity_label(&r.criterion, &r.parameter),
            side(Direction::Down),
            side(Direction::Up),
            both.iter().map(|x| x.runs).sum::<u32>(),
            both.iter().map(|x| x.run_time_s).sum::<f64>()
        ));
    }
    out
}

/// Row label of a quantity.
fn quantity_label(criterion: &str, parameter: &str) -> String {
    if criterion == "model" {
        parameter.to_string()
    } else {
        criterion_short(criterion).to_string()
    }
}

const ROW_PX: u32 = 16;

/// The margin chart of one robot as SVG text; `None` when the rows hold nothing of the robot.
pub fn margins_chart_svg(rows: &[MarginRow], robot: &str) -> Result<Option<String>> {
    let rows: Vec<&MarginRow> = rows.iter().filter(|r| r.robot == robot).collect();
    let Some(first) = rows.first() else { return Ok(None) };
    let mut controllers: Vec<&str> = Vec::new();
    let mut quantities: Vec<(&str, &str)> = Vec::new();
    for r in &rows {
        if !controllers.contains(&r.controller.as_str()) {
            controllers.push(&r.controller);
        }
        if !quantities.contains(&(r.criterion.as_str(), r.parameter.as_str())) {
            quantities.push((&r.criterion, &r.parameter));
        }
    }
    let entries: Vec<(String, RGBColor, Mark)> =
        controllers.iter().enumerate().map(|(i, c)| (c.to_string(), series_color(i), Mark::Box)).collect();
    let legend_px = legend_width(Some("controller"), controllers.iter().map(|c| c.to_string()));
    let label_px = quantities.iter().map(|(c, p)| text_width(&quantity_label(c, p), 13)).max().unwrap_or(0) + 16;
    let group_px = ROW_PX * controllers.len() as u32 + 10;
    let height = group_px * quantities.len() as u32 + 110;
    let width = 900 + legend_px;
    let caption = format!("{} safety margins — {}", robot_title(robot), first.scenario);
    let svg = render(width, height, |root| {
        let (left, right) = root.split_horizontally(width - legend_px);
        let mut chart = ChartBuilder::on(&left)
            .caption(&caption, font(17.0))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(label_px)
            .build_cartesian_2d(-1.45f64..1.45f64, 0f64..quantities.len() as f64)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_labels(9)
            .x_label_formatter(&|v| format!("{:.0} %", 100.0 * v.abs()))
            .x_desc("margin as a share of the scenario's range (← down · up →)")
            .label_style(font(12.0))
            .axis_desc_style(font(13.0))
            .draw()?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (0.0, quantities.len() as f64)],
            BLACK.stroke_width(1),
        )))?;
        let n = controllers.len() as f64;
        for (qi, (criterion, parameter)) in quantities.iter().enumerate() {
            // the first quantity on top
            let top = quantities.len() as f64 - qi as f64;
            let (px, py) = chart.backend_coord(&(-1.45, top - 0.5));
            let style = TextStyle::from(font(13.0)).pos(Pos::new(HPos::Right, VPos::Center));
            left.draw(&Text::new(quantity_label(criterion, parameter), (px - 6, py), style))?;
            for (ki, k) in controllers.iter().enumerate() {
                let y1 = top - 0.08 - ki as f64 * 0.84 / n;
                let y0 = y1 - 0.84 / n * 0.85;
                for r in
                    rows.iter().filter(|r| r.controller == *k && r.criterion == *criterion && r.parameter == *parameter)
                {
                    let sign = r.direction.sign();
                    let f = sign * r.fraction();
                    let color = series_color(ki);
                    let style = if r.at_least { color.mix(0.45).filled() } else { color.filled() };
                    chart.draw_series(std::iter::once(Rectangle::new([(0.0, y0), (f, y1)], style)))?;
                    let (tx, ty) = chart.backend_coord(&(f, 0.5 * (y0 + y1)));
                    let (h, dx) = if sign < 0.0 { (HPos::Right, -4) } else { (HPos::Left, 4) };
                    let style = TextStyle::from(font(10.0)).pos(Pos::new(h, VPos::Center));
                    left.draw(&Text::new(r.label(), (tx + dx, ty), style))?;
                }
            }
        }
        legend(&right, Some("controller"), &entries)?;
        let style = TextStyle::from(font(11.0));
        right.draw(&Text::new("pale: nothing failed", (8, 60 + 22 * entries.len() as i32), style.clone()))?;
        right.draw(&Text::new("out to the range end", (8, 74 + 22 * entries.len() as i32), style))?;
        Ok(())
    })?;
    Ok(Some(svg))
}

/// Write `margins_<robot>.svg` into `dir` for every robot of the rows; returns the paths written.
pub fn write_margins_charts(dir: &Path, rows: &[MarginRow]) -> Result<Vec<PathBuf>> {
    let mut robots: Vec<&str> = rows.iter().map(|r| r.robot.as_str()).collect();
    robots.sort();
    robots.dedup();
    write_svgs(dir, robots.into_iter().map(|robot| Ok((margins_file(robot), margins_chart_svg(rows, robot)?))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::svg::texts;

    fn row(controller: &str, parameter: &str, direction: Direction, margin: f64, at_least: bool) -> MarginRow {
        let (criterion, nominal, end) = match parameter {
            "delay" => ("delay", 0.0, 0.04),
            _ => ("model", 0.2, if direction == Direction::Up { 0.25 } else { 0.15 }),
        };
        MarginRow {
            scenario: "demo".into(),
            robot: "acrobot".into(),
            controller: controller.into(),
            criterion: criterion.into(),
            parameter: parameter.into(),
            direction,
            nominal,
            range_end: end,
            margin,
            at_least,
            first_failure: if at_least { f64::NAN } else { margin + 1e-4 },
            nominal_success: true,
            runs: 30,
            run_time_s: 0.5,
        }
    }

    #[test]
    fn chart_has_a_bar_per_controller_quantity_and_direction_with_limit_labels() {
        let rows = vec![
            row("tvlqr", "m2r2", Direction::Down, 0.01, false),
            row("tvlqr", "m2r2", Direction::Up, 0.05, true),
            row("tvlqr", "delay", Direction::Up, 0.031, false),
            row("lqr", "m2r2", Direction::Down, 0.0, false),
            row("lqr", "m2r2", Direction::Up, 0.02, false),
            row("lqr", "delay", Direction::Up, 0.0, false),
        ];
        let svg = margins_chart_svg(&rows, "acrobot").unwrap().unwrap();
        let t = texts(&svg);
        for want in [
            "Acrobot safety margins — demo",
            "m2r2",
            "time delay",
            "tvlqr",
            "lqr",
            "0.190 (−5.0 %)",
            "≥ 0.250 (+25.0 %)",
            "31.00 ms",
            "0.00 ms",
        ] {
            assert!(t.iter().any(|x| x == want), "missing {want} in {t:?}");
        }
        // background + 6 bars + 2 legend boxes
        assert_eq!(svg.matches("<rect").count(), 1 + 6 + 2);
        assert!(margins_chart_svg(&rows, "pendubot").unwrap().is_none());
        let df = margins_dataframe(&rows).unwrap();
        assert_eq!(df.height(), 6);
        let fraction: Vec<f64> = df.column("fraction").unwrap().f64().unwrap().into_no_null_iter().collect();
        assert!((fraction[0] - 0.2).abs() < 1e-12 && (fraction[1] - 1.0).abs() < 1e-12);
        // the delay's nominal is 0: no relative margin
        assert_eq!(df.column("relative").unwrap().null_count(), 2);
        assert_eq!(df.column("first_failure").unwrap().null_count(), 1);
        let md = margins_markdown(&rows);
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines.len(), 2 + 4);
        assert_eq!(lines[2], "| acrobot | tvlqr | m2r2 | 0.200 | 0.190 (−5.0 %) | ≥ 0.250 (+25.0 %) | 60 | 1.00 |");
        assert_eq!(lines[3], "| acrobot | tvlqr | time delay | 0.00 ms | — | 31.00 ms | 30 | 0.50 |");
    }
}
