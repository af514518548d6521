//! The leaderboard as data: per robot, its sections (ranked tables of typed cells with their
//! notes, and the figures), built once from the scores by [`super::build`] and turned into text by
//! the renderers, which see nothing else.

/// A scenario's leaderboard.
#[derive(Debug, Clone, PartialEq)]
pub struct Leaderboard {
    /// Scenario name (of the scores table).
    pub scenario: String,
    /// Score version name (`v1`, `v2`, `v3`).
    pub version: String,
    /// One board per robot, sorted by name.
    pub robots: Vec<RobotBoard>,
}

/// The sections of one robot, in display order.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotBoard {
    /// Robot key (`acrobot`).
    pub robot: String,
    /// Display name (`Acrobot`).
    pub title: String,
    /// Its tables and figures, in display order.
    pub sections: Vec<Section>,
}

impl RobotBoard {
    /// The robot's controllers: those of its tables in display order, each where it first appears
    /// (the first table's rank order, then any the later tables add).
    pub fn controllers(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for s in &self.sections {
            if let Section::Table(t) = s {
                for k in &t.controllers {
                    if !out.contains(k) {
                        out.push(k.clone());
                    }
                }
            }
        }
        out
    }
}

/// One block of a robot's board.
#[derive(Debug, Clone, PartialEq)]
pub enum Section {
    /// A ranked table and its notes.
    Table(Table),
    /// The robot's figures.
    Gallery(Gallery),
}

/// Which table a [`Table`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableKind {
    /// Per-criterion robustness scores (%) and the overall robustness score, ranked by the overall score.
    Robustness,
    /// The nominal run's swing-up success, metrics and RealAI score, ranked by RealAI.
    Performance,
    /// RealAI, overall robustness and their mean (the combined score), ranked by the combined score.
    Combined,
    /// v3: uptime and swing-ups over random resets.
    Uptime,
    /// Mean, standard deviation, minimum and maximum of every score across scenario seeds
    /// (`dpbench run --seeds N`).
    SeedSpread,
    /// Logged real-robot experiments: successes, the best experiment's metrics, best and average RealAI.
    Hardware,
}

impl TableKind {
    /// Section title.
    pub fn title(self) -> &'static str {
        match self {
            TableKind::Robustness => "Robustness",
            TableKind::Performance => "Performance",
            TableKind::Combined => "Combined",
            TableKind::Uptime => "Uptime with random resets",
            TableKind::SeedSpread => "Seed spread",
            TableKind::Hardware => "Real-robot experiments",
        }
    }
}

/// A ranked table: every row has one cell per column; notes follow the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Which table this is (its title and layout).
    pub kind: TableKind,
    /// The table's controllers in rank order, each once (a seed-spread table has a row per score of
    /// each).
    pub controllers: Vec<String>,
    /// The header row, in display order.
    pub columns: Vec<Column>,
    /// In rank order.
    pub rows: Vec<Vec<Cell>>,
    /// Notes shown under the table, in order.
    pub notes: Vec<Note>,
}

/// A column of a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Machine name: a score key, a metric column, or `rank`, `controller`, `description`,
    /// `username`, `swingup_success`, `data`.
    pub key: String,
    /// Header as the published leaderboards write it.
    pub label: String,
    /// Horizontal alignment of the column's cells.
    pub align: Align,
}

/// Horizontal alignment of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Flush left (names and text).
    Left,
    /// Flush right (ranks and numbers).
    Right,
}

/// One table cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Competition rank (ties share the better rank).
    Rank(usize),
    /// A rank whose lead over the next-ranked row is not significant ([`Note::NotSignificant`]).
    RankNotSignificant(usize),
    /// Plain text (names, descriptions); may be empty.
    Text(String),
    /// A number with its display rounding, unit and interval.
    Number(Number),
    /// `successes` of `runs`.
    Count {
        /// Experiments or runs that succeeded.
        successes: u32,
        /// Experiments or runs in all.
        runs: u32,
    },
    /// A link to a file next to the leaderboard.
    Link(Link),
    /// No value (criterion not run, failed swing-up, diverged run): "—".
    Missing,
}

/// A finite number, shown with `decimals` decimals.
#[derive(Debug, Clone, PartialEq)]
pub struct Number {
    /// The value in display units (already scaled, e.g. `100 × score` for a criterion in %).
    pub value: f64,
    /// Decimals shown (the interval's bounds use the same).
    pub decimals: usize,
    /// Unit of `value` (`%`, `s`, …; empty for scores).
    pub unit: &'static str,
    /// Confidence interval of `value`, when computed.
    pub interval: Option<(f64, f64)>,
}

impl Cell {
    /// A number cell, or [`Cell::Missing`] for no value or a non-finite one.
    pub fn number(value: Option<f64>, decimals: usize, unit: &'static str) -> Cell {
        match value {
            Some(value) if value.is_finite() => Cell::Number(Number { value, decimals, unit, interval: None }),
            _ => Cell::Missing,
        }
    }
}

/// A link to a file next to the leaderboard (name relative to it).
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Text of the link.
    pub text: String,
    /// File name relative to the leaderboard.
    pub target: String,
}

/// The figures of a robot: the robustness bar chart shown as an image, links to the
/// per-criterion plots, and the safety-margin chart of `dpbench margins` when it is there.
#[derive(Debug, Clone, PartialEq)]
pub struct Gallery {
    /// The robustness bar chart (`robustness_<robot>.svg`), shown as an image.
    pub image: Option<Link>,
    /// Links to the per-criterion plots (`criterion_<robot>_<criterion>.svg`) present.
    pub links: Vec<Link>,
    /// The safety-margin chart (`margins_<robot>.svg`) of `dpbench margins`, when present.
    pub margins: Option<Link>,
}

/// A note under a table.
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    /// Criteria with a column but no score (keys): not run in this scenario.
    CriteriaNotRun(Vec<String>),
    /// The nominal run failed; its RealAI score is 0.
    Failed {
        /// The controller.
        controller: String,
        /// The run's `failure_reason` (e.g. `diverged at t = … s: …`).
        reason: String,
    },
    /// The nominal run did not swing up; its RealAI score is 0.
    NoSwingUp {
        /// The controller.
        controller: String,
    },
    /// The nominal run started in the upright region.
    StartsUp {
        /// The controller.
        controller: String,
        /// Its swing-up time (s), at most 0.01 s.
        swingup_time_s: f64,
    },
    /// How the combined score is computed.
    CombinedRule,
    /// v3: the values are means over reset schedules with percentile-bootstrap intervals.
    ScheduleMeans {
        /// Bootstrap resamples of the intervals.
        resamples: usize,
    },
    /// What the brackets of the robustness scores are, and why some scores have none.
    Intervals {
        /// Bootstrap resamples of the intervals.
        resamples: usize,
    },
    /// The rule of [`Cell::RankNotSignificant`]: the paired-bootstrap interval of the difference
    /// in overall robustness to the next rank contains 0.
    NotSignificant {
        /// Bootstrap resamples of the paired test.
        resamples: usize,
    },
    /// The seed-spread table: how many scenario seeds, and which criteria were rerun per seed.
    SeedSpread {
        /// The most seeds any score was computed under.
        seeds: u32,
    },
    /// A controller asked torque of the passive joint (`passive_impulse_nms` non-zero in some run).
    PassiveJoint(PassiveUse),
    /// Hardware: how the row is computed from the experiments.
    HardwareRule,
    /// Hardware: a controller folder lacks some of its description files (`name.txt`, …).
    InfoMissing {
        /// The controller.
        controller: String,
        /// The missing files (`name.txt`, `username.txt`, `short_description.txt`).
        files: Vec<String>,
    },
}

/// What a controller asked of the passive joint over its runs on one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveUse {
    /// The controller.
    pub controller: String,
    /// Σ over the runs of `passive_impulse_nms` (N·m·s).
    pub total_nms: f64,
    /// The largest of one run (N·m·s).
    pub max_nms: f64,
    /// Runs with a non-zero value, of `runs`.
    pub nonzero: usize,
    /// The controller's runs on the robot.
    pub runs: usize,
    /// The rules those runs ran under (`clip`, `reference-v3`), sorted, each once.
    pub rules: Vec<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(kind: TableKind, controllers: &[&str]) -> Section {
        let controllers = controllers.iter().map(|c| c.to_string()).collect();
        Section::Table(Table { kind, controllers, columns: vec![], rows: vec![], notes: vec![] })
    }

    #[test]
    fn a_robots_controllers_are_its_tables_in_display_order_each_once() {
        let board = RobotBoard {
            robot: "acrobot".into(),
            title: "Acrobot".into(),
            sections: vec![
                table(TableKind::Robustness, &["tvlqr", "lqr"]),
                Section::Gallery(Gallery { image: None, links: vec![], margins: None }),
                table(TableKind::Performance, &["lqr", "zero", "tvlqr"]),
                table(TableKind::Combined, &["zero"]),
            ],
        };
        assert_eq!(board.controllers(), ["tvlqr", "lqr", "zero"]);
        assert!(RobotBoard { sections: vec![], ..board }.controllers().is_empty());
    }
}
