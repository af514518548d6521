//! Building the [`Leaderboard`] from the scores: which tables and columns a robot gets, the
//! ranking, the cells and the notes (`docs/scores.md`).
//!
//! Rounding: criteria as `100 × score` with one decimal, overall robustness 3 decimals; metrics 2
//! decimals (smoothness 3), RealAI 3, v3 uptime 3 and swing-ups 2 (all from [`crate::schema`]);
//! intervals with the value's decimals. A failed swing-up has no
//! swing-up time (the metric is the last time stamp or +∞ there, not a swing-up time), a
//! non-finite metric (diverged run) no value, and a note says why. Ties keep the controllers'
//! name order.

use std::collections::BTreeMap;

use super::model::{Align, Cell, Column, Gallery, Leaderboard, Link, Note, RobotBoard, Section, Table, TableKind};
use super::Figures;
use crate::report::labels::robot_title;
use crate::schema::{
    CriterionKind, PerformanceMetric, ScoreDef, COMBINED, EXPERIMENTS, REALAI, REALAI_AVERAGE, REALAI_BEST, ROBUSTNESS,
    SWINGUPS, SWINGUP_SUCCESSES, UPTIME_S,
};
use crate::score::{compare_on, NominalRun, RealAiWeights, RunOutcomes, ScoreTable, SeedSpread, Weights, CRITERIA};

/// Who submitted a controller and what it is (the leaderboards' Username and Short Controller
/// Description columns).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ControllerInfo {
    /// The Username column: who submitted the controller.
    pub username: String,
    /// The Short Controller Description column.
    pub description: String,
    /// Logged controllers: the description files missing from its folder (a note says so).
    pub missing: Vec<String>,
}

/// Controller name → its info; a key `robot/name` holds the info of that robot's controller of that
/// name and takes precedence (one name can be two files with different descriptions, e.g.
/// `energy_lqr`). A controller without an entry gets empty cells.
pub type ControllerInfos = BTreeMap<String, ControllerInfo>;

/// A swing-up time at or below this (s) means the pendulum was up from the first examined rows: the
/// run started upright (e.g. a stabilisation scenario), which the performance table must say.
const STARTS_UP_S: f64 = 0.01;

/// File names of the figures the leaderboard shows or links (`docs/formats.md`).
pub(crate) fn bar_chart_file(robot: &str) -> String {
    format!("robustness_{robot}.svg")
}

pub(crate) fn criterion_plot_file(robot: &str, criterion: &str) -> String {
    format!("criterion_{robot}_{criterion}.svg")
}

pub(crate) fn timeseries_file(robot: &str, controller: &str) -> String {
    format!("timeseries_{robot}_{controller}.svg")
}

/// The safety-margin chart of `dpbench margins` (`docs/formats.md`).
pub fn margins_file(robot: &str) -> String {
    format!("margins_{robot}.svg")
}

fn column(key: &str, label: &str, align: Align) -> Column {
    Column { key: key.to_string(), label: label.to_string(), align }
}

fn rank_column() -> Column {
    column("rank", "Rank", Align::Right)
}

fn controller_column() -> Column {
    column("controller", "Controller", Align::Left)
}

fn description_column() -> Column {
    column("description", "Short Controller Description", Align::Left)
}

fn username_column() -> Column {
    column("username", "Username", Align::Left)
}

fn score_column(d: &ScoreDef) -> Column {
    column(d.key, &d.header(), Align::Right)
}

/// Controllers sorted by a score, descending (missing last), ties by name; with competition ranks.
fn ranked<'a>(controllers: &[&'a str], score: impl Fn(&str) -> Option<f64>) -> Vec<(usize, &'a str)> {
    let mut c: Vec<(&str, Option<f64>)> = controllers.iter().map(|c| (*c, score(c))).collect();
    c.sort_by(|a, b| match (a.1, b.1) {
        (Some(x), Some(y)) => y.total_cmp(&x).then(a.0.cmp(b.0)),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => a.0.cmp(b.0),
    });
    let mut out = Vec::with_capacity(c.len());
    for (i, (name, s)) in c.iter().enumerate() {
        let rank = if i > 0 && c[i - 1].1 == *s { out.last().map_or(1, |(r, _)| *r) } else { i + 1 };
        out.push((rank, *name));
    }
    out
}

/// The controllers of a ranking, in its order.
fn names(order: &[(usize, &str)]) -> Vec<String> {
    order.iter().map(|(_, k)| k.to_string()).collect()
}

/// `(description, username)` of a controller, empty when unknown.
fn info(infos: &ControllerInfos, robot: &str, controller: &str) -> (Cell, Cell) {
    let i = infos.get(&format!("{robot}/{controller}")).or_else(|| infos.get(controller)).cloned().unwrap_or_default();
    (Cell::Text(i.description), Cell::Text(i.username))
}

/// A score of the table as a cell, shown as its [`ScoreDef`] says, with its interval if it has one
/// of non-zero width (a zero-width interval is said once, in [`Note::Intervals`]).
fn score_cell(scores: &ScoreTable, robot: &str, controller: &str, d: &ScoreDef) -> Cell {
    let mut cell = Cell::number(scores.get(robot, controller, d.key).map(|v| d.scale * v), d.decimals, d.unit);
    if let (Cell::Number(n), Some((lo, hi))) = (&mut cell, scores.interval(robot, controller, d.key)) {
        if hi > lo {
            n.interval = Some((d.scale * lo, d.scale * hi));
        }
    }
    cell
}

/// Whether the overall-robustness lead of `a` over `b` (the next rank) is significant: the 95 %
/// paired-bootstrap interval of the difference excludes 0 ([`compare_on`]). `None` when it cannot
/// be tested (no run table, runs not paired, no weighted criterion in common).
fn lead_significant(
    outcomes: Option<&RunOutcomes>,
    scores: &ScoreTable,
    robot: &str,
    a: &str,
    b: &str,
    weights: &Weights,
) -> Option<bool> {
    let c = compare_on(outcomes?, &scores.scenario, robot, a, b, weights).ok()?;
    c.overall.map(|o| o.significant())
}

/// The robustness bar chart as an image and links to the criterion plots, for those that exist
/// and belong to criteria with scores (a stale file of an earlier run is not linked).
/// The metrics a performance board shows (all seven where the version shows unweighted metrics, else
/// those `realai` weighs) and its first columns: rank, controller, description, swing-up success, then
/// one per metric.
fn performance_columns(weights: &Weights, realai: &RealAiWeights) -> (Vec<PerformanceMetric>, Vec<Column>) {
    let metrics = if weights.version.def().shows_unweighted_metrics {
        PerformanceMetric::ALL.to_vec()
    } else {
        realai.weighted_metrics()
    };
    let mut columns = vec![
        rank_column(),
        controller_column(),
        description_column(),
        column("swingup_success", "Swingup Success", Align::Right),
    ];
    columns.extend(metrics.iter().map(|m| column(m.column(), &m.header(), Align::Right)));
    (metrics, columns)
}

/// The link to `controller`'s time-series figure on `robot`, labelled `text`, or an empty cell when
/// there is no figure (a run that failed on its first step).
fn series_cell(figures: &Figures, robot: &str, controller: &str, text: &str) -> Cell {
    let series = timeseries_file(robot, controller);
    if figures.contains(&series) {
        Cell::Link(Link { text: text.into(), target: series })
    } else {
        Cell::Text(String::new())
    }
}

fn gallery(robot: &str, scores: &ScoreTable, figures: &Figures) -> Option<Gallery> {
    let controllers = scores.controllers(robot);
    let ran = |c: &str| controllers.iter().any(|k| scores.get(robot, k, c).is_some());
    let chart = bar_chart_file(robot);
    let image = (figures.contains(&chart) && CRITERIA.iter().any(|c| ran(c)))
        .then(|| Link { text: format!("{} robustness", robot_title(robot)), target: chart });
    let links: Vec<Link> = CriterionKind::ROBUSTNESS
        .iter()
        .filter(|c| ran(c.key()))
        .filter_map(|c| {
            let f = criterion_plot_file(robot, c.key());
            figures.contains(&f).then(|| Link { text: c.def().short.to_string(), target: f })
        })
        .collect();
    let margins = margins_file(robot);
    let margins = figures
        .contains(&margins)
        .then(|| Link { text: format!("{} safety margins", robot_title(robot)), target: margins });
    (image.is_some() || !links.is_empty() || margins.is_some()).then_some(Gallery { image, links, margins })
}

/// The seed-spread table of a robot: per controller (ranked by mean overall robustness, else by
/// the first score) and score (in [`crate::schema::SCORE_KEYS`] order), the mean, standard
/// deviation, minimum and maximum across seeds, shown as the score is (the standard deviation with
/// one more decimal).
fn seed_spread_table(robot: &str, spread: &SeedSpread) -> Option<Table> {
    let mut controllers: Vec<&str> =
        spread.spreads.keys().filter(|(r, _, _)| r == robot).map(|(_, c, _)| c.as_str()).collect();
    controllers.dedup();
    if controllers.is_empty() {
        return None;
    }
    let keys: Vec<ScoreDef> = crate::schema::SCORE_KEYS
        .iter()
        .filter(|k| controllers.iter().any(|c| spread.get(robot, c, k).is_some()))
        .filter_map(|k| ScoreDef::of(k))
        .collect();
    let rank_by = if keys.iter().any(|d| d.key == ROBUSTNESS.key) { ROBUSTNESS.key } else { keys.first()?.key };
    let columns = vec![
        rank_column(),
        controller_column(),
        column("score", "Score", Align::Left),
        column("mean", "Mean", Align::Right),
        column("sd", "SD", Align::Right),
        column("min", "Min", Align::Right),
        column("max", "Max", Align::Right),
        column("seeds", "Seeds", Align::Right),
    ];
    let mut rows = Vec::new();
    let order = ranked(&controllers, |k| spread.get(robot, k, rank_by).map(|s| s.mean));
    for &(rank, k) in &order {
        for d in &keys {
            let Some(s) = spread.get(robot, k, d.key) else { continue };
            let n = |v: f64, extra: usize| Cell::number(Some(d.scale * v), d.decimals + extra, d.unit);
            rows.push(vec![
                Cell::Rank(rank),
                Cell::Text(k.to_string()),
                Cell::Text(d.header()),
                n(s.mean, 0),
                n(s.sd, 1),
                n(s.min, 0),
                n(s.max, 0),
                Cell::number(Some(s.seeds as f64), 0, ""),
            ]);
        }
    }
    let notes = vec![Note::SeedSpread { seeds: spread.seeds() }];
    Some(Table { kind: TableKind::SeedSpread, controllers: names(&order), columns, rows, notes })
}

fn robustness_table(
    robot: &str,
    scores: &ScoreTable,
    weights: &Weights,
    infos: &ControllerInfos,
    outcomes: Option<&RunOutcomes>,
) -> Option<Table> {
    let controllers = scores.controllers(robot);
    let criteria: Vec<ScoreDef> = CRITERIA
        .iter()
        .copied()
        .filter(|c| weights.robustness_weight(c) > 0.0 || controllers.iter().any(|k| scores.get(robot, k, c).is_some()))
        .filter_map(ScoreDef::of)
        .collect();
    if !controllers.iter().any(|k| criteria.iter().any(|c| scores.get(robot, k, c.key).is_some())) {
        return None;
    }
    let mut columns = vec![rank_column(), controller_column(), description_column()];
    columns.extend(criteria.iter().map(score_column));
    columns.extend([score_column(&ROBUSTNESS), username_column()]);
    let mut rows = Vec::new();
    let order = ranked(&controllers, |k| scores.get(robot, k, ROBUSTNESS.key));
    let mut tested = false;
    for (i, (rank, k)) in order.iter().enumerate() {
        let (description, username) = info(infos, robot, k);
        let next = order.get(i + 1).filter(|(_, n)| {
            scores.get(robot, k, ROBUSTNESS.key).is_some() && scores.get(robot, n, ROBUSTNESS.key).is_some()
        });
        let significant = next.and_then(|(_, n)| lead_significant(outcomes, scores, robot, k, n, weights));
        tested |= significant.is_some();
        let rank = if significant == Some(false) { Cell::RankNotSignificant(*rank) } else { Cell::Rank(*rank) };
        let mut row = vec![rank, Cell::Text(k.to_string()), description];
        row.extend(criteria.iter().map(|c| score_cell(scores, robot, k, c)));
        row.extend([score_cell(scores, robot, k, &ROBUSTNESS), username]);
        rows.push(row);
    }
    let missing: Vec<String> = criteria
        .iter()
        .filter(|c| controllers.iter().all(|k| scores.get(robot, k, c.key).is_none()))
        .map(|c| c.key.to_string())
        .collect();
    let mut notes = if missing.is_empty() { vec![] } else { vec![Note::CriteriaNotRun(missing)] };
    let mut keys = criteria.iter().map(|c| c.key).chain([ROBUSTNESS.key]);
    if keys.any(|key| controllers.iter().any(|k| scores.interval(robot, k, key).is_some())) {
        notes.push(Note::Intervals { resamples: weights.bootstrap.resamples });
    }
    if tested {
        notes.push(Note::NotSignificant { resamples: weights.bootstrap.resamples });
    }
    Some(Table { kind: TableKind::Robustness, controllers: names(&order), columns, rows, notes })
}

fn performance_table(
    robot: &str,
    nominal: &[&NominalRun],
    scores: &ScoreTable,
    weights: &Weights,
    infos: &ControllerInfos,
    figures: &Figures,
) -> Option<Table> {
    if nominal.is_empty() {
        return None;
    }
    let (metrics, mut columns) = performance_columns(weights, &weights.realai);
    columns.extend([score_column(&REALAI), username_column()]);
    let linked = nominal.iter().any(|n| figures.contains(&timeseries_file(robot, &n.controller)));
    if linked {
        columns.push(column("data", "Data", Align::Left));
    }
    let nominal_names: Vec<&str> = nominal.iter().map(|n| n.controller.as_str()).collect();
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    let order = ranked(&nominal_names, |k| scores.get(robot, k, REALAI.key));
    for &(rank, k) in &order {
        let n = nominal.iter().find(|n| n.controller == k).expect("ranked names come from the nominal runs");
        let p = &n.performance;
        let (description, username) = info(infos, robot, k);
        let mut row = vec![
            Cell::Rank(rank),
            Cell::Text(k.to_string()),
            description,
            Cell::Count { successes: p.swingup_success as u32, runs: 1 },
        ];
        for m in &metrics {
            let v = p.get(*m);
            let shown = if *m == PerformanceMetric::SwingupTime && !p.swingup_success { None } else { Some(v) };
            row.push(Cell::number(shown, m.decimals(), m.def().unit));
        }
        row.extend([score_cell(scores, robot, k, &REALAI), username]);
        if linked {
            row.push(series_cell(figures, robot, k, "time series"));
        }
        rows.push(row);
        let controller = k.to_string();
        match (&n.failure_reason, p.swingup_success) {
            (Some(reason), _) => notes.push(Note::Failed { controller, reason: reason.clone() }),
            (None, false) => notes.push(Note::NoSwingUp { controller }),
            (None, true) if p.get(PerformanceMetric::SwingupTime) <= STARTS_UP_S => {
                notes.push(Note::StartsUp { controller, swingup_time_s: p.get(PerformanceMetric::SwingupTime) })
            }
            (None, true) => {}
        }
    }
    Some(Table { kind: TableKind::Performance, controllers: names(&order), columns, rows, notes })
}

/// Hardware stages: the reference's hardware board (Controller, Short Controller Description,
/// Swingup Success k/n, the weighted metrics of the best experiment — all seven in v1 —, Best and
/// Average RealAI Score, Username) with Rank first, ranked by the average; `best` holds each
/// controller's best experiment.
fn hardware_table(
    robot: &str,
    best: &[&NominalRun],
    scores: &ScoreTable,
    weights: &Weights,
    infos: &ControllerInfos,
    figures: &Figures,
) -> Option<Table> {
    if best.is_empty() || weights.hardware.is_none() {
        return None;
    }
    let (metrics, mut columns) = performance_columns(weights, &weights.realai_for(robot));
    columns.extend([score_column(&REALAI_BEST), score_column(&REALAI_AVERAGE), username_column()]);
    let linked = best.iter().any(|n| figures.contains(&timeseries_file(robot, &n.controller)));
    if linked {
        columns.push(column("data", "Data", Align::Left));
    }
    let best_names: Vec<&str> = best.iter().map(|n| n.controller.as_str()).collect();
    let mut rows = Vec::new();
    let mut notes = vec![Note::HardwareRule];
    let order = ranked(&best_names, |k| scores.get(robot, k, REALAI_AVERAGE.key));
    for &(rank, k) in &order {
        let n = best.iter().find(|n| n.controller == k).expect("ranked names come from the best runs");
        let p = &n.performance;
        let (description, username) = info(infos, robot, k);
        let count = |key: &str| scores.get(robot, k, key).unwrap_or(0.0) as u32;
        let mut row = vec![
            Cell::Rank(rank),
            Cell::Text(k.to_string()),
            description,
            Cell::Count { successes: count(SWINGUP_SUCCESSES.key), runs: count(EXPERIMENTS.key) },
        ];
        for m in &metrics {
            let shown = if *m == PerformanceMetric::SwingupTime && !p.swingup_success { None } else { Some(p.get(*m)) };
            row.push(Cell::number(shown, m.decimals(), m.def().unit));
        }
        row.extend([
            score_cell(scores, robot, k, &REALAI_BEST),
            score_cell(scores, robot, k, &REALAI_AVERAGE),
            username,
        ]);
        if linked {
            row.push(series_cell(figures, robot, k, "best experiment"));
        }
        rows.push(row);
        if let Some(reason) = &n.failure_reason {
            notes.push(Note::Failed { controller: k.to_string(), reason: reason.clone() });
        }
        let i = infos.get(&format!("{robot}/{k}")).or_else(|| infos.get(k));
        if let Some(i) = i.filter(|i| !i.missing.is_empty()) {
            notes.push(Note::InfoMissing { controller: k.to_string(), files: i.missing.clone() });
        }
    }
    Some(Table { kind: TableKind::Hardware, controllers: names(&order), columns, rows, notes })
}

fn combined_table(robot: &str, scores: &ScoreTable, infos: &ControllerInfos) -> Option<Table> {
    let controllers: Vec<&str> =
        scores.controllers(robot).into_iter().filter(|k| scores.get(robot, k, COMBINED.key).is_some()).collect();
    if controllers.is_empty() {
        return None;
    }
    let columns = vec![
        rank_column(),
        controller_column(),
        score_column(&REALAI),
        score_column(&ROBUSTNESS),
        score_column(&COMBINED),
        username_column(),
    ];
    let mut rows = Vec::new();
    let order = ranked(&controllers, |k| scores.get(robot, k, COMBINED.key));
    for &(rank, k) in &order {
        let s = |d: &ScoreDef| score_cell(scores, robot, k, d);
        rows.push(vec![
            Cell::Rank(rank),
            Cell::Text(k.to_string()),
            s(&REALAI),
            s(&ROBUSTNESS),
            s(&COMBINED),
            info(infos, robot, k).1,
        ]);
    }
    Some(Table {
        kind: TableKind::Combined,
        controllers: names(&order),
        columns,
        rows,
        notes: vec![Note::CombinedRule],
    })
}

/// v3: the competition's table (Controller, Short Controller Description, #swingups, Uptime [s],
/// RealAI Score, Username) with Rank first and the intervals, ranked by RealAI; a link to the time
/// series of the first schedule when it exists.
fn uptime_table(
    robot: &str,
    scores: &ScoreTable,
    weights: &Weights,
    infos: &ControllerInfos,
    figures: &Figures,
) -> Option<Table> {
    let controllers: Vec<&str> =
        scores.controllers(robot).into_iter().filter(|k| scores.get(robot, k, UPTIME_S.key).is_some()).collect();
    if controllers.is_empty() {
        return None;
    }
    let mut columns = vec![
        rank_column(),
        controller_column(),
        description_column(),
        score_column(&SWINGUPS),
        score_column(&UPTIME_S),
        score_column(&REALAI),
        username_column(),
    ];
    let linked = controllers.iter().any(|k| figures.contains(&timeseries_file(robot, k)));
    if linked {
        columns.push(column("data", "Data", Align::Left));
    }
    let mut rows = Vec::new();
    let order = ranked(&controllers, |k| scores.get(robot, k, REALAI.key));
    for &(rank, k) in &order {
        let (description, username) = info(infos, robot, k);
        let s = |d: &ScoreDef| score_cell(scores, robot, k, d);
        let mut row = vec![
            Cell::Rank(rank),
            Cell::Text(k.to_string()),
            description,
            s(&SWINGUPS),
            s(&UPTIME_S),
            s(&REALAI),
            username,
        ];
        if linked {
            row.push(series_cell(figures, robot, k, "time series"));
        }
        rows.push(row);
    }
    let notes = vec![Note::ScheduleMeans { resamples: weights.bootstrap.resamples }];
    Some(Table { kind: TableKind::Uptime, controllers: names(&order), columns, rows, notes })
}

impl Leaderboard {
    /// The leaderboard of a scores table and its nominal runs: a board per robot (sorted by name),
    /// each with the v3 uptime table, the robustness table, the figures among `figures` (file names next to the
    /// leaderboard), the performance table and the combined table, those that have data. No rank
    /// is tested for significance ([`Leaderboard::build_tested`] does).
    pub fn build(
        scores: &ScoreTable,
        nominal: &[NominalRun],
        weights: &Weights,
        infos: &ControllerInfos,
        figures: &Figures,
    ) -> Leaderboard {
        Self::build_tested(scores, nominal, weights, infos, figures, None)
    }

    /// [`Leaderboard::build`], and with the run outcomes the robustness ranks are tested: a rank
    /// whose lead in overall robustness over the next rank is not significant is marked
    /// ([`Cell::RankNotSignificant`], `docs/scores.md`).
    pub fn build_tested(
        scores: &ScoreTable,
        nominal: &[NominalRun],
        weights: &Weights,
        infos: &ControllerInfos,
        figures: &Figures,
        outcomes: Option<&RunOutcomes>,
    ) -> Leaderboard {
        let mut robots: Vec<&str> = scores.scores.keys().map(String::as_str).collect();
        robots.extend(nominal.iter().map(|n| n.robot.as_str()));
        robots.sort();
        robots.dedup();
        let boards = robots
            .into_iter()
            .map(|robot| {
                let nominal: Vec<&NominalRun> = nominal.iter().filter(|n| n.robot == robot).collect();
                let sections = [
                    uptime_table(robot, scores, weights, infos, figures).map(Section::Table),
                    robustness_table(robot, scores, weights, infos, outcomes).map(Section::Table),
                    gallery(robot, scores, figures).map(Section::Gallery),
                    hardware_table(robot, &nominal, scores, weights, infos, figures).map(Section::Table),
                    if weights.hardware.is_some() {
                        None
                    } else {
                        performance_table(robot, &nominal, scores, weights, infos, figures).map(Section::Table)
                    },
                    combined_table(robot, scores, infos).map(Section::Table),
                ];
                RobotBoard {
                    robot: robot.to_string(),
                    title: robot_title(robot),
                    sections: sections.into_iter().flatten().collect(),
                }
            })
            .collect();
        Leaderboard { scenario: scores.scenario.clone(), version: weights.version.name().to_string(), robots: boards }
    }

    /// The board with a seed-spread table per robot that has spreads, after its robustness (or
    /// else uptime) table and figures.
    pub fn with_seed_spread(mut self, spread: &SeedSpread) -> Leaderboard {
        for board in &mut self.robots {
            let Some(table) = seed_spread_table(&board.robot, spread) else { continue };
            let after = board
                .sections
                .iter()
                .rposition(|s| match s {
                    Section::Table(t) => matches!(t.kind, TableKind::Robustness | TableKind::Uptime),
                    Section::Gallery(_) => true,
                })
                .map_or(0, |i| i + 1);
            board.sections.insert(after, Section::Table(table));
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_share_the_better_rank() {
        let got = ranked(&["a", "b", "c", "d"], |k| match k {
            "a" => Some(0.5),
            "b" => Some(0.9),
            "c" => Some(0.5),
            _ => None,
        });
        assert_eq!(got, vec![(1, "b"), (2, "a"), (2, "c"), (4, "d")]);
    }
}
