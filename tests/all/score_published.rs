//! End-to-end scoring of hand-built run tables against published leaderboard rows
//! (the scoring rules of docs/scores.md): run table → `score_runs` → `leaderboard.md`.

use crate::common;

use common::runs::run_row;
use dpbench::report::{leaderboard_markdown, ControllerInfos};
use dpbench::score::{nominal_runs, runs_dataframe, score_runs, Metrics, RunRow, ScoreTable, Weights};

fn metrics(swingup: bool) -> Metrics {
    Metrics {
        swingup_success: swingup,
        swingup_time_s: if swingup { 4.046 } else { 9.998 },
        energy_j: 10.433,
        max_torque_nm: 5.0,
        integrated_torque_nms: 7.0,
        torque_cost: 1.869,
        torque_smoothness_nm: 0.01554,
        velocity_cost: 105.83,
        cost: 1.0,
    }
}

struct Table {
    version: &'static str,
    rows: Vec<RunRow>,
}

impl Table {
    fn push(&mut self, criterion: &str, parameter: &str, value_index: u32, repetition: u32, success: bool) {
        self.rows.push(RunRow {
            criterion: criterion.into(),
            parameter: parameter.into(),
            value: if criterion == "perturbation" { f64::NAN } else { value_index as f64 },
            value_index,
            repetition,
            success,
            ..run_row("published", self.version, "acrobot", "tvlqr", metrics(true))
        });
    }

    /// A noise criterion: `passing` levels with 6/10 successes, the others 5/10 (the majority
    /// rule's boundary on both sides).
    fn noise(&mut self, criterion: &str, passing: u32) {
        for level in 0..21 {
            let wins = if level < passing { 6 } else { 5 };
            for rep in 0..10 {
                self.push(criterion, criterion, level, rep, rep < wins);
            }
        }
    }

    fn single(&mut self, criterion: &str, successes: u32, n: u32) {
        for i in 0..n {
            self.push(criterion, criterion, i, 0, i < successes);
        }
    }

    fn model(&mut self, successes: u32) {
        let parameters = ["Ir", "m1r1", "I1", "b1", "cf1", "m2r2", "m2", "I2", "b2", "cf2"];
        for (k, p) in parameters.iter().enumerate() {
            for i in 0..21u32 {
                self.push("model", p, i, 0, (k as u32 * 21 + i) < successes);
            }
        }
    }
}

/// The tvlqr row of the robustness table.
fn robustness_row(md: &str) -> &str {
    md.lines().find(|l| l.starts_with("| 1 | tvlqr |  | ")).unwrap_or_else(|| panic!("{md}"))
}

/// A table row with every ` [lo, hi]` interval removed.
fn without_intervals(row: &str) -> String {
    let mut out = String::new();
    let mut rest = row;
    while let Some(at) = rest.find(" [") {
        out.push_str(&rest[..at]);
        rest = &rest[at + rest[at..].find(']').expect("closing bracket") + 1..];
    }
    out + rest
}

#[test]
fn acrobot_v2_tvlqr_scores_yml_gives_the_published_row() {
    // scores.yml: delay 5/21, measurement_noise 4/21, model 101/210, perturbation 39/50,
    // u_noise 21/21, u_responsiveness 20/21 → R = 0.6070, "48.1, 19.0, 100.0, 95.2, 23.8, 78.0"
    let mut t = Table { version: "v2", rows: vec![] };
    t.push("nominal", "nominal", 0, 0, true);
    t.model(101);
    t.noise("measurement_noise", 4);
    t.noise("u_noise", 21);
    t.single("u_responsiveness", 20, 21);
    t.single("delay", 5, 21);
    t.single("perturbation", 39, 50);
    assert_eq!(t.rows.len(), 722 + 1);
    let runs = runs_dataframe(&t.rows).unwrap();
    let scores = score_runs(&runs, &Weights::v2()).unwrap();
    let table = ScoreTable::from_frame(&scores).unwrap();
    let get = |k| table.get("acrobot", "tvlqr", k).unwrap();
    // exact fractions, as in the published scores.yml (to the last bit for these)
    assert_eq!(get("delay"), 0.23809523809523808);
    assert_eq!(get("measurement_noise"), 0.19047619047619047);
    assert_eq!(get("model"), 0.48095238095238096);
    assert_eq!(get("perturbation"), 0.78);
    assert_eq!(get("u_noise"), 1.0);
    assert_eq!(get("u_responsiveness"), 0.9523809523809523);
    assert!((get("robustness") - 0.606984126984127).abs() < 1e-15, "{}", get("robustness"));
    // RealAI v2 of the published TVLQR nominal metrics (0.50423 published; inputs rounded → 6e-5)
    assert!((get("realai") - 0.50423).abs() < 6e-5);
    assert!((get("combined") - 0.5 * (get("realai") + get("robustness"))).abs() < 1e-15);

    let md = leaderboard_markdown(&table, &nominal_runs(&runs).unwrap(), &Weights::v2(), &ControllerInfos::new());
    // the published numbers, each sampled score followed by its interval: the noise levels sit on the
    // majority rule's boundary (6/10 and 5/10), so velocity noise has a wide one
    let row = robustness_row(&md);
    assert_eq!(
        without_intervals(row),
        "| 1 | tvlqr |  | 48.1 | 19.0 | 100.0 | 95.2 | 23.8 | 78.0 | 0.607 |  |",
        "{md}"
    );
    assert!(row.contains("| 48.1 | 19.0 [") && row.contains("| 23.8 | 78.0 [") && row.contains("| 0.607 ["), "{row}");
    assert!(md.contains("| 1 | tvlqr |  | 1/1 | 4.05 | 10.43 | 1.87 | 0.016 | 105.83 | 0.504 |  |"), "{md}");
}

#[test]
fn acrobot_v1_tvlqr_published_row() {
    // "59.0, 95.2, 100.0, 100.0, 76.2" → 0.861: model 124/210, noise 20/21 levels, 21/21, 21/21, 16/21
    let mut t = Table { version: "v1", rows: vec![] };
    t.push("nominal", "nominal", 0, 0, true);
    t.model(124);
    t.noise("measurement_noise", 20);
    t.noise("u_noise", 21);
    t.single("u_responsiveness", 21, 21);
    t.single("delay", 16, 21);
    assert_eq!(t.rows.len(), 672 + 1);
    let runs = runs_dataframe(&t.rows).unwrap();
    let table = ScoreTable::from_frame(&score_runs(&runs, &Weights::v1()).unwrap()).unwrap();
    let md = leaderboard_markdown(&table, &nominal_runs(&runs).unwrap(), &Weights::v1(), &ControllerInfos::new());
    let row = robustness_row(&md);
    assert_eq!(without_intervals(row), "| 1 | tvlqr |  | 59.0 | 95.2 | 100.0 | 100.0 | 76.2 | 0.861 |  |", "{md}");
    assert!(row.contains("| 59.0 | 95.2 [") && row.contains("| 76.2 | 0.861 ["), "{row}");
    assert!(!md.contains("Perturbations"));
}
