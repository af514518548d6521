//! The Markdown renderer of the [`Leaderboard`]: `leaderboard.md` (`docs/formats.md`), tables in
//! the columns and rounding of the published leaderboards.

use std::fmt::Write;

use super::model::{Align, Cell, Gallery, Leaderboard, Section, Table};
use super::notes::note_source;
use super::Renderer;

/// Renders `leaderboard.md`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Markdown;

/// Markdown-safe table cell.
fn escape(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// A relative markdown link target (spaces escaped).
fn target(file: &str) -> String {
    file.replace(' ', "%20")
}

fn cell(c: &Cell) -> String {
    match c {
        Cell::Rank(r) => r.to_string(),
        Cell::RankNotSignificant(r) => format!("{r} ≈"),
        Cell::Text(t) => escape(t),
        Cell::Number(n) => match n.interval {
            None => format!("{:.*}", n.decimals, n.value),
            Some((lo, hi)) => format!("{:.*} [{:.*}, {:.*}]", n.decimals, n.value, n.decimals, lo, n.decimals, hi),
        },
        Cell::Count { successes, runs } => format!("{successes}/{runs}"),
        Cell::Link(l) => format!("[{}]({})", l.text, target(&l.target)),
        Cell::Missing => "—".into(),
    }
}

fn table(out: &mut String, t: &Table) {
    let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
    out.push_str(&format!("### {}\n\n", t.kind.title()));
    out.push_str(&line(t.columns.iter().map(|c| c.label.clone()).collect()));
    out.push_str(&line(
        t.columns.iter().map(|c| if c.align == Align::Right { "---:".into() } else { "---".into() }).collect(),
    ));
    for row in &t.rows {
        out.push_str(&line(row.iter().map(cell).collect()));
    }
    for n in &t.notes {
        out.push('\n');
        out.push_str(&note_source(n, escape));
        out.push('\n');
    }
    out.push('\n');
}

fn gallery(out: &mut String, g: &Gallery) {
    if let Some(image) = &g.image {
        out.push_str(&format!("![{}]({})\n\n", image.text, target(&image.target)));
    }
    if !g.links.is_empty() {
        let links: Vec<String> = g.links.iter().map(|l| format!("[{}]({})", l.text, target(&l.target))).collect();
        out.push_str(&format!("Success against the varied value: {}.\n\n", links.join(" · ")));
    }
    if let Some(m) = &g.margins {
        out.push_str(&format!("Safety margins (`dpbench margins`): [{}]({}).\n\n", m.text, target(&m.target)));
    }
}

impl Renderer for Markdown {
    fn render(&self, board: &Leaderboard) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "# Leaderboard: {} (score version {})\n", escape(&board.scenario), board.version);
        for robot in &board.robots {
            let _ = writeln!(out, "## {}\n", robot.title);
            for section in &robot.sections {
                match section {
                    Section::Table(t) => table(&mut out, t),
                    Section::Gallery(g) => gallery(&mut out, g),
                }
            }
        }
        while out.ends_with("\n\n") {
            out.pop();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::leaderboard::model::{Column, Link, Note, RobotBoard, TableKind};

    #[test]
    fn renders_a_hand_built_leaderboard() {
        let col = |key: &str, label: &str, align| Column { key: key.into(), label: label.into(), align };
        let board = Leaderboard {
            scenario: "demo|1".into(),
            version: "v2".into(),
            robots: vec![RobotBoard {
                robot: "acrobot".into(),
                title: "Acrobot".into(),
                sections: vec![
                    Section::Table(Table {
                        kind: TableKind::Robustness,
                        controllers: vec!["a|b".into(), "c".into()],
                        columns: vec![
                            col("rank", "Rank", Align::Right),
                            col("controller", "Controller", Align::Left),
                            col("delay", "Time delay [%]", Align::Right),
                            col("model", "Model [%]", Align::Right),
                        ],
                        rows: vec![
                            vec![
                                Cell::Rank(1),
                                Cell::Text("a|b".into()),
                                Cell::number(Some(90.48), 1, "%"),
                                Cell::Missing,
                            ],
                            vec![
                                Cell::Rank(1),
                                Cell::Text("c".into()),
                                Cell::number(Some(f64::NAN), 1, "%"),
                                Cell::Missing,
                            ],
                        ],
                        notes: vec![Note::CriteriaNotRun(vec!["model".into()])],
                    }),
                    Section::Gallery(Gallery {
                        image: Some(Link {
                            text: "Acrobot robustness".into(),
                            target: "robustness_acrobot.svg".into(),
                        }),
                        links: vec![Link { text: "time delay".into(), target: "criterion acrobot.svg".into() }],
                        margins: None,
                    }),
                    Section::Table(Table {
                        kind: TableKind::Performance,
                        controllers: vec!["c".into()],
                        columns: vec![
                            col("swingup_success", "Swingup Success", Align::Right),
                            col("data", "Data", Align::Left),
                        ],
                        rows: vec![vec![
                            Cell::Count { successes: 0, runs: 1 },
                            Cell::Link(Link { text: "time series".into(), target: "t.svg".into() }),
                        ]],
                        notes: vec![
                            Note::Failed { controller: "c".into(), reason: "x | y\nz".into() },
                            Note::StartsUp { controller: "a|b".into(), swingup_time_s: 0.002 },
                        ],
                    }),
                    Section::Table(Table {
                        kind: TableKind::Combined,
                        controllers: vec!["c".into()],
                        columns: vec![col("combined", "Combined Score", Align::Right)],
                        rows: vec![vec![Cell::number(Some(0.5), 3, "")]],
                        notes: vec![Note::CombinedRule],
                    }),
                ],
            }],
        };
        let want = "# Leaderboard: demo\\|1 (score version v2)

## Acrobot

### Robustness

| Rank | Controller | Time delay [%] | Model [%] |
| ---: | --- | ---: | ---: |
| 1 | a\\|b | 90.5 | — |
| 1 | c | — | — |

\"—\": criterion not run in this scenario (model); the overall score is the weighted mean of the criteria that ran.

![Acrobot robustness](robustness_acrobot.svg)

Success against the varied value: [time delay](criterion%20acrobot.svg).

### Performance

| Swingup Success | Data |
| ---: | --- |
| 0/1 | [time series](t.svg) |

`c` failed (x \\| y z); its RealAI score is 0.

`a|b` is up from the start (swing-up time 0.002 s): the run starts in the upright region, so its swing-up metrics and RealAI score measure holding the pendulum up, not swinging it up.

### Combined

| Combined Score |
| ---: |
| 0.500 |

Combined = ½ (RealAI + overall robustness), the rule inferred from the seed paper's numbers.
";
        assert_eq!(Markdown.render(&board), want);
    }
}
