//! `robustness_<robot>.svg`: the robustness scores of one robot as grouped bars — one group per
//! controller (ranked by overall robustness, as the leaderboard), one bar per criterion that ran
//! in the reference's colours, and a dark bar with its value for the overall score. y ∈ [0, 1].

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use polars::prelude::DataFrame;

use super::labels::{criterion_short, robot_title};
use super::leaderboard::bar_chart_file;
use super::svg::{criterion_color, font, legend, legend_width, render, text_width, Mark};
use super::{write_svgs, ReportError};
use crate::schema::ROBUSTNESS;
use crate::score::{ScoreTable, CRITERIA};

type Result<T> = std::result::Result<T, ReportError>;

const BAR_PX: u32 = 14;

/// Controllers of a robot ranked by overall robustness (descending, missing last), ties by name.
fn ranked_controllers<'a>(scores: &'a ScoreTable, robot: &str) -> Vec<&'a str> {
    let mut c = scores.controllers(robot);
    c.sort_by(|a, b| {
        let (x, y) = (scores.get(robot, a, ROBUSTNESS.key), scores.get(robot, b, ROBUSTNESS.key));
        y.unwrap_or(f64::NEG_INFINITY).total_cmp(&x.unwrap_or(f64::NEG_INFINITY)).then(a.cmp(b))
    });
    c
}

/// The bar chart of one robot as SVG text; `None` when no controller of the robot has a
/// per-criterion robustness score.
pub fn robustness_bar_chart_svg(scores: &ScoreTable, robot: &str) -> Result<Option<String>> {
    let controllers = ranked_controllers(scores, robot);
    let criteria: Vec<&str> =
        CRITERIA.iter().copied().filter(|c| controllers.iter().any(|k| scores.get(robot, k, c).is_some())).collect();
    if criteria.is_empty() {
        return Ok(None);
    }
    let mut bars: Vec<&str> = criteria.clone();
    bars.push(ROBUSTNESS.key);
    let entries: Vec<(String, RGBColor, Mark)> = bars
        .iter()
        .map(|b| {
            (
                if *b == ROBUSTNESS.key { ROBUSTNESS.short.to_string() } else { criterion_short(b).to_string() },
                criterion_color(b),
                Mark::Box,
            )
        })
        .collect();
    let longest = controllers.iter().map(|c| text_width(c, 13)).max().unwrap_or(0);
    let group_px = (bars.len() as u32 * BAR_PX + 30).max(longest + 16);
    let legend_px = legend_width(Some("criterion"), entries.iter().map(|e| e.0.clone()));
    let plot_px = group_px * controllers.len() as u32;
    let width = (plot_px + 90 + legend_px).max(560);
    let caption = format!("{} robustness — {} ({})", robot_title(robot), scores.scenario, scores.version);
    let svg = render(width, 440, |root| {
        let (left, right) = root.split_horizontally(width - legend_px);
        let mut chart = ChartBuilder::on(&left)
            .caption(&caption, font(17.0))
            .margin(12)
            .x_label_area_size(34)
            .y_label_area_size(56)
            .build_cartesian_2d(0f64..controllers.len() as f64, 0f64..1.05f64)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_labels(6)
            .y_label_formatter(&|v| format!("{v:.1}"))
            .y_desc("success score")
            .label_style(font(13.0))
            .axis_desc_style(font(14.0))
            .draw()?;
        let slot = 0.8 / bars.len() as f64;
        for (i, k) in controllers.iter().enumerate() {
            for (j, b) in bars.iter().enumerate() {
                let Some(v) = scores.get(robot, k, b) else { continue };
                let x0 = i as f64 + 0.1 + j as f64 * slot;
                let color = criterion_color(b);
                chart
                    .draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x0 + slot * 0.92, v)], color.filled())))?;
                if *b == ROBUSTNESS.key {
                    let (px, py) = chart.backend_coord(&(x0 + slot * 0.46, v));
                    let style = TextStyle::from(font(11.0)).pos(Pos::new(HPos::Center, VPos::Bottom));
                    left.draw(&Text::new(format!("{v:.2}"), (px, py - 2), style))?;
                }
            }
            let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
            let style = TextStyle::from(font(13.0)).pos(Pos::new(HPos::Center, VPos::Top));
            left.draw(&Text::new(k.to_string(), (px, py + 8), style))?;
        }
        legend(&right, Some("criterion"), &entries)
    })?;
    Ok(Some(svg))
}

/// Write `robustness_<robot>.svg` into `dir` for every robot with robustness scores (atomically);
/// returns the paths written.
pub fn write_robustness_bar_charts(dir: &Path, scores: &DataFrame) -> Result<Vec<PathBuf>> {
    let table = ScoreTable::from_frame(scores)?;
    write_svgs(
        dir,
        table.scores.keys().map(|robot| Ok((bar_chart_file(robot), robustness_bar_chart_svg(&table, robot)?))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::svg::texts;
    use crate::score::testing::{run, runs};
    use crate::score::{score_runs, Weights};

    #[test]
    fn one_chart_per_robot_with_bars_labels_and_legend() {
        let mut rows = vec![];
        for (k, wins) in [("tvlqr", 18u32), ("lqr", 3)] {
            rows.push(run(k, "nominal", "nominal", 0, 0, true));
            for i in 0..21u32 {
                rows.push(run(k, "delay", "delay", i, 0, i < wins));
                rows.push(run(k, "model", "m2", i, 0, i < wins / 2));
            }
        }
        let scores = score_runs(&runs(rows), &Weights::v1()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let written = write_robustness_bar_charts(dir.path(), &scores).unwrap();
        assert_eq!(written, vec![dir.path().join("robustness_acrobot.svg")]);
        let svg = std::fs::read_to_string(&written[0]).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        let texts = texts(&svg);
        for text in [
            "Acrobot robustness — test (v1)",
            "success score",
            "tvlqr",
            "lqr",
            "model",
            "time delay",
            "overall",
            "0.64",
            "0.10",
        ] {
            assert!(texts.iter().any(|t| t == text), "missing {text} in {texts:?}");
        }
        // background + 2 controllers × (2 criteria + overall) bars + 3 legend boxes
        assert_eq!(svg.matches("<rect").count(), 1 + 6 + 3);
        // tvlqr (higher overall) comes first: its label is left of lqr's
        assert!(texts.iter().position(|t| t == "tvlqr") < texts.iter().position(|t| t == "lqr"));
    }

    #[test]
    fn no_chart_without_criteria() {
        let scores = score_runs(&runs(vec![run("lqr", "nominal", "nominal", 0, 0, true)]), &Weights::v1()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        assert!(write_robustness_bar_charts(dir.path(), &scores).unwrap().is_empty());
    }
}
