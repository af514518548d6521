//! The HTML renderer of the [`Leaderboard`]: a board page (`index.html` of a report directory,
//! `docs/site.md`) with every table of `leaderboard.md` as a sortable `<table>`, the figures as
//! images, links to the controller pages and a rules section. Self-contained: the style and the
//! sorting script are inline, every link is relative.

use std::collections::BTreeSet;
use std::fmt::Write;

use super::model::{Align, Cell, Gallery, Leaderboard, Note, Section, Table};
use super::notes::note_source;
use super::Renderer;

/// The inline style of every page of the site.
pub(crate) const STYLE: &str = include_str!("site.css");
/// The inline script of every page: table sorting and the run animation.
pub(crate) const SCRIPT: &str = include_str!("site.js");
/// Where `dpbench site` puts the link back to the index of all boards.
pub const SITE_NAV: &str = "<!-- site-nav -->";

/// Renders a board page.
#[derive(Debug, Clone, Default)]
pub struct Html {
    /// `(name, text)` of the rules section, in order.
    pub rules: Vec<(String, String)>,
    /// `(robot, controller)` pairs whose page exists ([`controller_page_file`]); their names link.
    pub controller_pages: BTreeSet<(String, String)>,
    /// Downloads of the whole report: `(text, file)`.
    pub downloads: Vec<(String, String)>,
}

/// File name of a controller's page in the report directory.
pub fn controller_page_file(robot: &str, controller: &str) -> String {
    format!("controller_{robot}_{}.html", file_safe(controller))
}

/// A controller name as a file-name part (characters other than letters, digits, `-`, `_`, `.` become `_`).
pub fn file_safe(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') { c } else { '_' }).collect()
}

/// Text escaped for HTML content and attribute values.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A relative link target with spaces and other unsafe characters percent-encoded.
pub fn href(file: &str) -> String {
    let mut out = String::new();
    for b in file.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~/#".contains(&b) {
            out.push(b as char);
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// One `<figure>`: the image `target` with its alt text, `attrs` (raw, e.g. ` loading="lazy"`) on the
/// `<img>`, and the caption, `caption_html` (raw) after it.
fn figure(out: &mut String, target: &str, alt: &str, attrs: &str, caption: &str, caption_html: &str) {
    let _ = writeln!(
        out,
        "<figure><img src=\"{}\" alt=\"{}\"{attrs}><figcaption>{}{caption_html}</figcaption></figure>",
        esc(&href(target)),
        esc(alt),
        esc(caption)
    );
}

/// The opening of a page: doctype, head with the inline style, and the site navigation slot.
pub(crate) fn page_start(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n<link rel=\"icon\" href=\"data:,\">\n<style>\n{STYLE}</style>\n</head>\n<body>\n{SITE_NAV}\n",
        esc(title)
    )
}

/// The end of a page, with the inline script.
pub(crate) fn page_end() -> String {
    format!(
        "<footer><p>Written by dpbench {}. Sorting and animation need JavaScript; everything else reads without.</p></footer>\n<script>\n{SCRIPT}</script>\n</body>\n</html>\n",
        env!("CARGO_PKG_VERSION")
    )
}

/// The sort value of a cell: `None` for a missing value (sorts last both ways).
fn sort_value(c: &Cell) -> Option<String> {
    match c {
        Cell::Rank(r) | Cell::RankNotSignificant(r) => Some(r.to_string()),
        Cell::Number(n) => Some(format!("{}", n.value)),
        Cell::Count { successes, runs } => {
            Some(format!("{}", if *runs == 0 { 0.0 } else { *successes as f64 / *runs as f64 }))
        }
        Cell::Text(t) => Some(t.clone()),
        Cell::Link(l) => Some(l.text.clone()),
        Cell::Missing => None,
    }
}

/// A cell's content as HTML (without the `<td>`).
pub(crate) fn cell_html(c: &Cell) -> String {
    match c {
        Cell::Rank(r) => r.to_string(),
        Cell::RankNotSignificant(r) => {
            format!("{r} <span class=\"ns\" title=\"not significantly ahead of the next rank\">≈</span>")
        }
        Cell::Text(t) => esc(t),
        Cell::Number(n) => match n.interval {
            Some((lo, hi)) => format!(
                "{:.*} <span class=\"ci\">[{:.*}, {:.*}]</span>",
                n.decimals, n.value, n.decimals, lo, n.decimals, hi
            ),
            None => format!("{:.*}", n.decimals, n.value),
        },
        Cell::Count { successes, runs } => format!("{successes}/{runs}"),
        Cell::Link(l) => format!("<a href=\"{}\">{}</a>", esc(&href(&l.target)), esc(&l.text)),
        Cell::Missing => "—".into(),
    }
}

/// Already escaped text with each `` `…` `` pair as `<code>…</code>`.
fn code_spans(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for (i, part) in text.split('`').enumerate() {
        if i % 2 == 1 {
            out.push_str("<code>");
            out.push_str(part);
            out.push_str("</code>");
        } else {
            out.push_str(part);
        }
    }
    out
}

/// A note's text as HTML: the words of `leaderboard.md`, escaped, with its code spans as `<code>`.
pub(crate) fn note_html(n: &Note) -> String {
    code_spans(&esc(&note_source(n, str::to_string)))
}

impl Html {
    fn table(&self, out: &mut String, robot: &str, t: &Table) {
        // an id has no whitespace ("Seed spread" → `acrobot-seed-spread`)
        let id = format!("{robot}-{}", t.kind.title().to_ascii_lowercase().replace(' ', "-"));
        let _ = writeln!(out, "<h3 id=\"{id}\">{}</h3>", t.kind.title());
        let _ = writeln!(out, "<div class=\"scroll\"><table class=\"sortable\" id=\"t-{id}\">\n<thead><tr>");
        for c in &t.columns {
            let kind = if c.align == Align::Right { "num" } else { "text" };
            let _ = write!(
                out,
                "<th data-key=\"{}\" data-type=\"{kind}\" scope=\"col\">{}</th>",
                esc(&c.key),
                esc(&c.label)
            );
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for row in &t.rows {
            out.push_str("<tr>");
            for (c, col) in row.iter().zip(&t.columns) {
                let class = if col.align == Align::Right { " class=\"r\"" } else { "" };
                let v = match sort_value(c) {
                    Some(v) => format!(" data-v=\"{}\"", esc(&v)),
                    None => " data-missing=\"1\"".to_string(),
                };
                let content = match (col.key.as_str(), c) {
                    ("controller", Cell::Text(name))
                        if self.controller_pages.contains(&(robot.to_string(), name.clone())) =>
                    {
                        format!("<a href=\"{}\">{}</a>", esc(&href(&controller_page_file(robot, name))), esc(name))
                    }
                    _ => cell_html(c),
                };
                let _ = write!(out, "<td{class}{v}>{content}</td>");
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table></div>\n");
        for n in &t.notes {
            let _ = writeln!(out, "<p class=\"note\">{}</p>", note_html(n));
        }
    }

    fn gallery(out: &mut String, g: &Gallery) {
        if let Some(image) = &g.image {
            figure(out, &image.target, &image.text, "", &image.text, "");
        }
        if !g.links.is_empty() {
            out.push_str("<details><summary>Success against the varied value</summary>\n");
            for l in &g.links {
                figure(out, &l.target, &format!("success against {}", l.text), " loading=\"lazy\"", &l.text, "");
            }
            out.push_str("</details>\n");
        }
        if let Some(m) = &g.margins {
            figure(out, &m.target, &m.text, " loading=\"lazy\"", &m.text, " (<code>dpbench margins</code>)");
        }
    }
}

impl Renderer for Html {
    fn render(&self, board: &Leaderboard) -> String {
        let title = format!("Leaderboard: {} (score version {})", board.scenario, board.version);
        let mut out = page_start(&title);
        let _ = writeln!(out, "<header><h1>{}</h1>", esc(&title));
        out.push_str("<p class=\"toc\">");
        let links: Vec<String> = board
            .robots
            .iter()
            .map(|r| format!("<a href=\"#{}\">{}</a>", esc(&href(&r.robot)), esc(&r.title)))
            .chain(std::iter::once("<a href=\"#rules\">Rules</a>".to_string()))
            .collect();
        out.push_str(&links.join(" · "));
        out.push_str("</p></header>\n<main>\n");
        for robot in &board.robots {
            let _ = writeln!(out, "<section id=\"{}\">\n<h2>{}</h2>", esc(&robot.robot), esc(&robot.title));
            for section in &robot.sections {
                match section {
                    Section::Table(t) => self.table(&mut out, &robot.robot, t),
                    Section::Gallery(g) => Self::gallery(&mut out, g),
                }
            }
            out.push_str("</section>\n");
        }
        if !self.downloads.is_empty() {
            out.push_str("<section id=\"downloads\">\n<h2>Downloads</h2>\n<ul>\n");
            for (text, file) in &self.downloads {
                let _ = writeln!(out, "<li><a href=\"{}\">{}</a></li>", esc(&href(file)), esc(text));
            }
            out.push_str("</ul>\n</section>\n");
        }
        out.push_str("<section id=\"rules\">\n<h2>Rules: how this board was measured</h2>\n<dl>\n");
        for (name, text) in &self.rules {
            let _ = writeln!(out, "<dt>{}</dt><dd>{}</dd>", esc(name), esc(text));
        }
        out.push_str("</dl>\n</section>\n</main>\n");
        out.push_str(&page_end());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::leaderboard::model::{Column, Number, RobotBoard, TableKind};

    #[test]
    fn tables_carry_sort_values_and_escape_text() {
        let col = |key: &str, label: &str, align| Column { key: key.into(), label: label.into(), align };
        let board = Leaderboard {
            scenario: "demo<1>".into(),
            version: "v3".into(),
            robots: vec![RobotBoard {
                robot: "acrobot".into(),
                title: "Acrobot".into(),
                sections: vec![Section::Table(Table {
                    kind: TableKind::Performance,
                    controllers: vec!["a&b".into(), "c".into()],
                    columns: vec![
                        col("rank", "Rank", Align::Right),
                        col("controller", "Controller", Align::Left),
                        col("realai", "RealAI Score", Align::Right),
                    ],
                    rows: vec![
                        vec![
                            Cell::RankNotSignificant(1),
                            Cell::Text("a&b".into()),
                            Cell::Number(Number { value: 0.5, decimals: 3, unit: "", interval: Some((0.4, 0.6)) }),
                        ],
                        vec![Cell::Rank(2), Cell::Text("c".into()), Cell::Missing],
                    ],
                    notes: vec![Note::NoSwingUp { controller: "c".into() }, Note::NotSignificant { resamples: 500 }],
                })],
            }],
        };
        let mut html = Html::default();
        html.controller_pages.insert(("acrobot".into(), "a&b".into()));
        let page = html.render(&board);
        assert!(page.starts_with("<!DOCTYPE html>"));
        assert!(page.contains("<title>Leaderboard: demo&lt;1&gt; (score version v3)</title>"));
        assert!(page.contains("<td class=\"r\" data-v=\"0.5\">0.500 <span class=\"ci\">[0.400, 0.600]</span></td>"));
        assert!(page.contains("<td class=\"r\" data-missing=\"1\">—</td>"));
        // a lead that is not significant: marked, sorted by the rank, the rule in a note
        assert!(page.contains("<td class=\"r\" data-v=\"1\">1 <span class=\"ns\""), "{page}");
        assert!(page.contains("(500 resamples over the runs the two share a seed with; <code>dpbench compare</code>)"));
        assert!(page.contains("<a href=\"controller_acrobot_a_b.html\">a&amp;b</a>"), "{page}");
        assert!(page.contains("<td data-v=\"c\">c</td>"));
        assert!(!page.contains("http://") && !page.contains("https://"));
    }

    #[test]
    fn hrefs_are_percent_encoded() {
        assert_eq!(href("criterion acrobot.svg"), "criterion%20acrobot.svg");
        assert_eq!(file_safe("pid|x"), "pid_x");
    }
}
