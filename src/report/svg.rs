//! Shared pieces of the SVG plots: rendering into a string with plotters' SVG backend (text is
//! emitted as SVG `<text>`, so no system fonts are needed), the colour palettes, and a legend
//! drawn in its own area so it never covers data.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::svg_groups::group_shapes;
use super::ReportError;
use crate::schema::ScoreDef;

type Result<T> = std::result::Result<T, ReportError>;

/// The drawing area plots draw into.
pub(super) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Font family of all text.
pub(super) const FONT: &str = "sans-serif";

/// A font of `px` pixels (plotters' SVG backend writes `font-size = size / 1.24`).
pub(super) fn font(px: f64) -> FontDesc<'static> {
    (FONT, px * 1.24).into_font()
}

/// Render a `width × height` px SVG with `draw` and return its text (same-styled shapes grouped,
/// [`group_shapes`]).
pub(super) fn render(width: u32, height: u32, draw: impl FnOnce(&Area) -> Result<()>) -> Result<String> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(group_shapes(&text))
}

/// Colour of a score's bar ([`ScoreDef::color`]: the criteria's, the overall score dark grey);
/// dark grey for an unknown key.
pub(super) fn criterion_color(score: &str) -> RGBColor {
    let [r, g, b] = ScoreDef::of(score).map_or([64, 64, 64], |d| d.color);
    RGBColor(r, g, b)
}

/// Colour of the `i`-th controller (a 10-colour categorical palette, repeating).
pub(super) fn series_color(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    PALETTE[i % PALETTE.len()]
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy)]
pub(super) enum Mark {
    /// A filled square (bars).
    Box,
    /// A line with a hollow circle (curves).
    Line,
    /// A dashed grey line (guides).
    Dashed,
}

/// Approximate width in px of `text` at `size` px (sans-serif averages about 0.55 em per glyph).
pub(super) fn text_width(text: &str, size: u32) -> u32 {
    (text.chars().count() as f64 * 0.55 * size as f64).ceil() as u32
}

/// Draw a legend (optional title, then one entry per line) starting at the top left of `area`.
pub(super) fn legend(area: &Area, title: Option<&str>, entries: &[(String, RGBColor, Mark)]) -> Result<()> {
    let font = font(13.0);
    let mut y = 40;
    if let Some(t) = title {
        area.draw(&Text::new(t.to_string(), (8, y - 6), font.clone().style(FontStyle::Bold)))?;
        y += 20;
    }
    for (label, color, mark) in entries {
        match mark {
            Mark::Box => area.draw(&Rectangle::new([(8, y - 6), (20, y + 6)], color.filled()))?,
            Mark::Line => {
                area.draw(&PathElement::new(vec![(4, y), (28, y)], color.stroke_width(2)))?;
                area.draw(&Circle::new((16, y), 4, color.stroke_width(2)))?;
            }
            Mark::Dashed => {
                for x in [4, 13, 22] {
                    area.draw(&PathElement::new(vec![(x, y), (x + 6, y)], color.stroke_width(2)))?;
                }
            }
        }
        area.draw(&Text::new(label.clone(), (34, y - 7), font.clone()))?;
        y += 22;
    }
    Ok(())
}

/// Width in px a legend with these labels needs.
pub(super) fn legend_width(title: Option<&str>, labels: impl IntoIterator<Item = String>) -> u32 {
    let entries = labels.into_iter().map(|l| text_width(&l, 13) + 46).max().unwrap_or(0);
    entries.max(title.map_or(0, |t| text_width(t, 13) + 20)).max(120)
}

/// The contents of the `<text>` elements of an SVG, trimmed (for tests).
#[cfg(test)]
pub(super) fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| Some(t.split_once('>')?.1.split_once("</text>")?.0.trim().to_string()))
        .collect()
}
