//! The reference site's CSV renderer of the [`Leaderboard`]: `leaderboard_<robot>.csv` in the
//! column names and order of the published RealAIGym leaderboard CSVs (mapping in
//! `docs/formats.md`): the robustness board's columns when the robot has a robustness table, else
//! the hardware board's or the simulation (performance) board's; no Rank column; a Data column of
//! relative Markdown links.

use std::collections::BTreeMap;

use super::model::{Cell, Leaderboard, Section, Table, TableKind};
use super::Renderer;
use crate::schema::PerformanceMetric;

/// Renders one robot's board as the reference site's CSV.
#[derive(Debug, Clone, Default)]
pub struct ReferenceCsv {
    /// The robot whose board is rendered.
    pub robot: String,
    /// Controller → its page (the Controller column links to it), when written.
    pub pages: BTreeMap<String, String>,
    /// Controller → `(text, target)` links of its Data cell, relative to the CSV.
    pub data: BTreeMap<String, Vec<(String, String)>>,
}

/// File name of a robot's reference CSV.
pub fn reference_csv_file(robot: &str) -> String {
    format!("leaderboard_{robot}.csv")
}

/// The published header of a column, where it differs from `leaderboard.md`'s.
fn reference_label(kind: TableKind, key: &str, label: &str) -> String {
    // the published simulation board writes no space before the unit
    if matches!(kind, TableKind::Performance | TableKind::Hardware) && key == PerformanceMetric::TorqueCost.column() {
        return "Torque Cost[N²m²]".to_string();
    }
    label.to_string()
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn value(c: &Cell) -> String {
    match c {
        Cell::Rank(r) | Cell::RankNotSignificant(r) => r.to_string(),
        Cell::Text(t) => t.clone(),
        Cell::Number(n) => format!("{:.*}", n.decimals, n.value),
        Cell::Count { successes, runs } => format!("{successes}/{runs}"),
        Cell::Link(l) => format!("[{}]({})", l.text, l.target.replace(' ', "%20")),
        Cell::Missing => String::new(),
    }
}

impl ReferenceCsv {
    /// The table the reference CSV shows: the robustness table if any, else the performance table.
    fn table<'a>(&self, board: &'a Leaderboard) -> Option<&'a Table> {
        let robot = board.robots.iter().find(|r| r.robot == self.robot)?;
        let tables: Vec<&Table> = robot
            .sections
            .iter()
            .filter_map(|s| match s {
                Section::Table(t) => Some(t),
                Section::Gallery(_) => None,
            })
            .collect();
        tables
            .iter()
            .find(|t| t.kind == TableKind::Robustness)
            .or_else(|| tables.iter().find(|t| t.kind == TableKind::Hardware))
            .or_else(|| tables.iter().find(|t| t.kind == TableKind::Performance))
            .copied()
    }
}

impl Renderer for ReferenceCsv {
    fn render(&self, board: &Leaderboard) -> String {
        let Some(t) = self.table(board) else {
            return String::new();
        };
        let keep: Vec<usize> =
            (0..t.columns.len()).filter(|i| !matches!(t.columns[*i].key.as_str(), "rank" | "data")).collect();
        let controller_at = t.columns.iter().position(|c| c.key == "controller");
        let mut header: Vec<String> =
            keep.iter().map(|i| field(&reference_label(t.kind, &t.columns[*i].key, &t.columns[*i].label))).collect();
        header.push("Data".into());
        let mut out = header.join(",") + "\n";
        for row in &t.rows {
            let name = controller_at.and_then(|i| match &row[i] {
                Cell::Text(name) => Some(name.as_str()),
                _ => None,
            });
            let mut cells: Vec<String> = keep
                .iter()
                .map(|i| match (Some(*i) == controller_at, name.and_then(|n| self.pages.get(n))) {
                    (true, Some(page)) => format!("[{}]({})", name.unwrap_or_default(), page),
                    _ => value(&row[*i]),
                })
                .map(|s| field(&s))
                .collect();
            let links = name.and_then(|n| self.data.get(n)).map(|l| {
                l.iter().map(|(text, target)| format!("[{text}]({})", target.replace(' ', "%20"))).collect::<Vec<_>>()
            });
            cells.push(field(&links.unwrap_or_default().join(" ")));
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::leaderboard::model::{Align, Column, Number, RobotBoard};

    #[test]
    fn performance_board_in_the_published_columns() {
        let col = |key: &str, label: &str| Column { key: key.into(), label: label.into(), align: Align::Right };
        let board = Leaderboard {
            scenario: "p".into(),
            version: "v2".into(),
            robots: vec![RobotBoard {
                robot: "acrobot".into(),
                title: "Acrobot".into(),
                sections: vec![Section::Table(Table {
                    kind: TableKind::Performance,
                    controllers: vec!["tvlqr".into()],
                    columns: vec![
                        col("rank", "Rank"),
                        col("controller", "Controller"),
                        col("description", "Short Controller Description"),
                        col(PerformanceMetric::TorqueCost.column(), "Torque Cost [N²m²]"),
                        col("realai", "RealAI Score"),
                    ],
                    rows: vec![vec![
                        Cell::Rank(1),
                        Cell::Text("tvlqr".into()),
                        Cell::Text("iLQR, then TVLQR".into()),
                        Cell::Number(Number { value: 1.866, decimals: 2, unit: "", interval: None }),
                        Cell::Missing,
                    ]],
                    notes: vec![],
                })],
            }],
        };
        let mut csv = ReferenceCsv { robot: "acrobot".into(), ..Default::default() };
        csv.pages.insert("tvlqr".into(), "controller_acrobot_tvlqr.html".into());
        csv.data.insert("tvlqr".into(), vec![("data".into(), "data/a b.csv".into())]);
        assert_eq!(
            csv.render(&board),
            "Controller,Short Controller Description,Torque Cost[N²m²],RealAI Score,Data\n\
             [tvlqr](controller_acrobot_tvlqr.html),\"iLQR, then TVLQR\",1.87,,[data](data/a%20b.csv)\n"
        );
    }
}
