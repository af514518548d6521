//! A controller's page on a board (`controller_<robot>_<controller>.html`, `docs/site.md`): its
//! description, username, scores and ranks (its rows of the [`Leaderboard`]'s tables), the
//! animated nominal run, its time series, its own success-against-value plots and its downloads.

use std::fmt::Write;

use crate::report::leaderboard::{cell_html, esc, href, page_end, page_start, Leaderboard, Section};
use crate::report::Curve;

/// Everything a controller page shows besides the leaderboard rows.
#[derive(Debug, Clone, Default)]
pub struct ControllerPage {
    /// Robot key (`acrobot`).
    pub robot: String,
    /// Controller name.
    pub controller: String,
    /// Short Controller Description.
    pub description: String,
    /// Who submitted the controller.
    pub username: String,
    /// The animation's frames as JSON ([`super::data::Animation`]), when a trace exists.
    pub animation: Option<String>,
    /// Whether the animation's trace has a `reset` column.
    pub has_resets: bool,
    /// The animation's heading (default "Nominal run"; a logged controller's best experiment).
    pub animation_title: Option<String>,
    /// `timeseries_<robot>_<controller>.svg` when it exists.
    pub timeseries: Option<String>,
    /// `(criterion title, parameter, curve)` of this controller.
    pub curves: Vec<(String, String, Curve)>,
    /// `(text, file)` downloads.
    pub downloads: Vec<(String, String)>,
}

impl ControllerPage {
    /// What the animation and the time series show: [`ControllerPage::animation_title`], else "Nominal run".
    fn shown_run(&self) -> &str {
        self.animation_title.as_deref().unwrap_or("Nominal run")
    }
}

/// A small success-against-value plot of one curve as inline SVG.
fn curve_svg(title: &str, c: &Curve) -> String {
    let (w, h, l, r, t, b) = (300.0, 170.0, 40.0, 12.0, 12.0, 34.0);
    let xs: Vec<f64> = c.points.iter().map(|p| p.0).collect();
    let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
    let span = if hi > lo { hi - lo } else { 1.0 };
    let px = |x: f64| l + (w - l - r) * if hi > lo { (x - lo) / span } else { 0.5 };
    let py = |y: f64| t + (h - t - b) * (1.0 - y);
    let mut s = format!(
        "<svg viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" role=\"img\" aria-label=\"{}\">",
        esc(title)
    );
    let _ = write!(
        s,
        "<rect x=\"{l}\" y=\"{t}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999\"/>",
        w - l - r,
        h - t - b
    );
    for (y, label) in [(0.0, "0"), (0.5, "0.5"), (1.0, "1")] {
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{}\" font-size=\"10\" text-anchor=\"end\">{label}</text>",
            l - 4.0,
            py(y) + 3.0
        );
    }
    for x in [lo, hi] {
        if x.is_finite() {
            let _ = write!(
                s,
                "<text x=\"{:.1}\" y=\"{}\" font-size=\"10\" text-anchor=\"middle\">{}</text>",
                px(x),
                h - b + 13.0,
                fmt_value(x)
            );
        }
    }
    let _ = write!(
        s,
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
        (l + w - r) / 2.0,
        h - 4.0,
        esc(title)
    );
    let pts: Vec<String> = c.points.iter().map(|p| format!("{:.1},{:.1}", px(p.0), py(p.1))).collect();
    let _ = write!(s, "<polyline points=\"{}\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"2\"/>", pts.join(" "));
    for p in &c.points {
        let _ = write!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"#1f77b4\"><title>{}: {:.0} % of {}</title></circle>",
            px(p.0),
            py(p.1),
            fmt_value(p.0),
            p.1 * 100.0,
            p.2
        );
    }
    s.push_str("</svg>");
    s
}

fn fmt_value(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The animation block: the pendulum drawing and its controls.
fn animation_html(json: &str, resets: bool, title: &str) -> String {
    let mut s = format!("<section id=\"animation\">\n<h2>{}</h2>\n<div class=\"anim\">\n", esc(title));
    let _ = write!(
        s,
        "<svg id=\"pendulum\" viewBox=\"0 0 300 300\" role=\"img\" aria-label=\"the double pendulum: {}\">",
        esc(&title.to_lowercase())
    );
    s.push_str(concat!(
        "<circle cx=\"150\" cy=\"150\" r=\"130\" fill=\"none\" stroke=\"#eee\"/>",
        "<circle id=\"goal\" cx=\"150\" cy=\"20\" r=\"7\" fill=\"none\" stroke=\"#2ca02c\" stroke-width=\"2\" stroke-dasharray=\"3 2\"><title>goal: upright</title></circle>",
        "<line x1=\"150\" y1=\"150\" x2=\"150\" y2=\"20\" stroke=\"#2ca02c\" stroke-width=\"1\" stroke-dasharray=\"4 4\"/>",
        "<circle id=\"torque-scale\" cx=\"150\" cy=\"150\" r=\"24\" fill=\"none\" stroke=\"#f4c7c7\" stroke-width=\"1\"/>",
        "<path id=\"torque\" d=\"M 174 150\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"5\" stroke-linecap=\"round\"/>",
        "<line id=\"link1\" x1=\"150\" y1=\"150\" x2=\"150\" y2=\"210\" stroke=\"#333\" stroke-width=\"6\" stroke-linecap=\"round\"/>",
        "<line id=\"link2\" x1=\"150\" y1=\"210\" x2=\"150\" y2=\"280\" stroke=\"#1f77b4\" stroke-width=\"6\" stroke-linecap=\"round\"/>",
        "<circle cx=\"150\" cy=\"150\" r=\"5\" fill=\"#000\"/>",
        "<circle id=\"elbow\" cx=\"150\" cy=\"210\" r=\"4\" fill=\"#000\"/>",
        "<circle id=\"tip\" cx=\"150\" cy=\"280\" r=\"5\" fill=\"#1f77b4\"/>",
        "<text id=\"clock\" x=\"8\" y=\"292\" font-size=\"14\">t = 0.00 s</text>",
        "</svg>\n"
    ));
    s.push_str(concat!(
        "<div class=\"controls\">\n",
        "<button id=\"play\" type=\"button\">Play</button>\n",
        "<label>time <input id=\"scrub\" type=\"range\" min=\"0\" max=\"0\" value=\"0\" step=\"1\"></label>\n",
        "<label>speed <select id=\"speed\"><option value=\"0.25\">0.25×</option><option value=\"0.5\">0.5×</option>",
        "<option value=\"1\" selected>1×</option><option value=\"2\">2×</option><option value=\"4\">4×</option></select></label>\n",
        "<p id=\"readout\"></p>\n",
        "<p class=\"note\">Red arc on the actuated joint: the applied torque (counter-clockwise positive; half a turn = the torque limit). Dashed green: the goal, upright.",
    ));
    if resets {
        s.push_str(" A red background marks the time a reset moves the pendulum.");
    }
    s.push_str("</p>\n</div>\n</div>\n");
    let _ = writeln!(s, "<script type=\"application/json\" id=\"trace-data\">{json}</script>");
    s.push_str("<noscript><p>The animation needs JavaScript; the time series below shows the same run.</p></noscript>\n</section>\n");
    s
}

/// The page of one controller on `board`.
pub fn render_controller_page(board: &Leaderboard, page: &ControllerPage) -> String {
    let robot = board.robots.iter().find(|r| r.robot == page.robot);
    let robot_title = robot.map_or(page.robot.clone(), |r| r.title.clone());
    let title = format!("{} on the {} — {} ({})", page.controller, robot_title, board.scenario, board.version);
    let mut out = page_start(&title);
    let _ = writeln!(out, "<header><h1>{}</h1>", esc(&title));
    let _ = writeln!(
        out,
        "<p class=\"toc\"><a href=\"index.html#{}\">← {} board of {}</a></p></header>\n<main>",
        esc(&href(&page.robot)),
        esc(&robot_title),
        esc(&board.scenario)
    );
    let _ = writeln!(
        out,
        "<section id=\"about\"><h2>About</h2><dl><dt>Description</dt><dd>{}</dd><dt>Username</dt><dd>{}</dd></dl></section>",
        esc(if page.description.is_empty() { "—" } else { &page.description }),
        esc(if page.username.is_empty() { "—" } else { &page.username })
    );
    out.push_str("<section id=\"scores\">\n<h2>Scores and ranks</h2>\n");
    for section in robot.map(|r| r.sections.as_slice()).unwrap_or_default() {
        let Section::Table(t) = section else { continue };
        let at = t.columns.iter().position(|c| c.key == "controller");
        let Some(row) = t.rows.iter().find(|row| {
            at.is_some_and(|i| matches!(&row[i], crate::report::leaderboard::Cell::Text(n) if *n == page.controller))
        }) else {
            continue;
        };
        let _ = writeln!(out, "<h3>{}</h3>\n<table class=\"scores\"><tbody>", t.kind.title());
        for (c, cell) in t.columns.iter().zip(row) {
            if matches!(c.key.as_str(), "controller" | "description" | "username" | "data") {
                continue;
            }
            let _ = writeln!(
                out,
                "<tr><th scope=\"row\">{}</th><td class=\"r\">{}</td></tr>",
                esc(&c.label),
                cell_html(cell)
            );
        }
        let _ = writeln!(out, "</tbody></table>\n<p class=\"note\">of {} controllers.</p>", t.rows.len());
    }
    out.push_str("</section>\n");
    if let Some(json) = &page.animation {
        out.push_str(&animation_html(json, page.has_resets, page.shown_run()));
    }
    if let Some(ts) = &page.timeseries {
        let _ = writeln!(
            out,
            "<section id=\"timeseries\"><h2>Time series</h2><figure><img src=\"{}\" alt=\"time series: {}\"></figure></section>",
            esc(&href(ts)),
            esc(&page.shown_run().to_lowercase())
        );
    }
    if !page.curves.is_empty() {
        out.push_str("<section id=\"criteria\">\n<h2>Success against the varied value</h2>\n<div class=\"plots\">\n");
        for (criterion, parameter, curve) in &page.curves {
            let label = if parameter.is_empty() || parameter == criterion {
                criterion.clone()
            } else {
                format!("{criterion}: {parameter}")
            };
            let _ = writeln!(out, "<figure>{}</figure>", curve_svg(&label, curve));
        }
        out.push_str("</div>\n</section>\n");
    }
    if !page.downloads.is_empty() {
        out.push_str("<section id=\"downloads\">\n<h2>Downloads</h2>\n<ul>\n");
        for (text, file) in &page.downloads {
            let _ = writeln!(out, "<li><a href=\"{}\">{}</a></li>", esc(&href(file)), esc(text));
        }
        out.push_str("</ul>\n</section>\n");
    }
    out.push_str("</main>\n");
    out.push_str(&page_end());
    out
}
