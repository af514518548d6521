//! The gap between reality and simulation (`docs/hardware.md`): per metric the mean over a
//! controller's experiments of the measured value and of the simulated one (over the experiments
//! where both are finite), their difference, and the root-mean-square difference over time of q1,
//! q2 and the actuated joint's torque; as Markdown and CSV.

use std::fmt::Write;

use super::log::Log;
use super::simulate::Simulated;
use crate::model::Robot;
use crate::schema::{HardwareStage, PerformanceMetric};
use crate::score::{Metrics, Performance, Weights};

/// One row: a quantity's measured and simulated means over `pairs` experiments and their
/// difference (simulated − measured); the RMS rows have only the difference.
#[derive(Debug, Clone, PartialEq)]
pub struct GapRow {
    /// The quantity, as the table shows it (`Swingup Successes`, a metric's header, `RMS q1 [rad]`, …).
    pub label: String,
    /// Mean over the paired experiments of the logged value (a count for `Swingup Successes`; NaN in
    /// the RMS rows), in the quantity's unit.
    pub measured: f64,
    /// Mean of the simulated value over the same experiments (NaN in the RMS rows).
    pub simulated: f64,
    /// `simulated − measured`; in the RMS rows the mean over experiments of the RMS over time of
    /// measured − simulated (rad, N·m).
    pub difference: f64,
    /// Experiments both values are finite in.
    pub pairs: usize,
}

impl GapRow {
    fn means(label: String, (measured, simulated, pairs): (f64, f64, usize)) -> Self {
        GapRow { label, measured, simulated, difference: simulated - measured, pairs }
    }
}

/// The gap of one simulated controller against one logged controller.
#[derive(Debug, Clone, PartialEq)]
pub struct GapTable {
    /// The robot's name.
    pub robot: String,
    /// The name of the controller whose logs are compared.
    pub log_controller: String,
    /// The name of the controller simulated.
    pub sim_controller: String,
    /// Experiments (logs) compared.
    pub experiments: usize,
    /// Simulations that stopped early (`describe()` of their divergence).
    pub diverged: Vec<String>,
    /// Swing-up successes, the performance metrics, the mean RealAI score, then the RMS rows of q1,
    /// q2 and the actuated torque.
    pub rows: Vec<GapRow>,
}

/// Measured − simulated of one quantity at log row `k` (the last argument: the actuated joint).
type Difference = fn(&Log, &Simulated, usize, usize) -> f64;

/// Mean over the pairs where both are finite: `(measured, simulated, pairs)`.
fn paired_means(pairs: impl Iterator<Item = (f64, f64)>) -> (f64, f64, usize) {
    let (mut a, mut b, mut n) = (0.0, 0.0, 0usize);
    for (m, s) in pairs.filter(|(m, s)| m.is_finite() && s.is_finite()) {
        a += m;
        b += s;
        n += 1;
    }
    if n == 0 {
        (f64::NAN, f64::NAN, 0)
    } else {
        (a / n as f64, b / n as f64, n)
    }
}

/// Root-mean-square of the finite differences (NaN if there is none).
fn rms(differences: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for d in differences.filter(|d| d.is_finite()) {
        sum += d * d;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

/// The gap table of `sims[i]` against the experiments `(measured[i], logs[i])` of one controller.
pub fn gap_table(
    robot: Robot,
    stage: HardwareStage,
    names: (&str, &str),
    experiments: &[(&Metrics, &Log, &Simulated)],
) -> GapTable {
    let weights = Weights::hardware(stage).realai_for(robot.name());
    let mut rows = Vec::new();
    let count = |f: &dyn Fn(&Metrics) -> bool, sim: bool| {
        experiments.iter().filter(|(m, _, s)| f(if sim { &s.metrics } else { m })).count() as f64
    };
    let swung = |m: &Metrics| m.swingup_success;
    rows.push(GapRow::means(
        "Swingup Successes".into(),
        (count(&swung, false), count(&swung, true), experiments.len()),
    ));
    for pm in PerformanceMetric::ALL {
        let means = paired_means(experiments.iter().map(|(m, _, s)| {
            let (a, b) = (Performance::from(*m), Performance::from(&s.metrics));
            let shown = |p: &Performance| {
                if pm == PerformanceMetric::SwingupTime && !p.swingup_success {
                    f64::NAN
                } else {
                    p.get(pm)
                }
            };
            (shown(&a), shown(&b))
        }));
        rows.push(GapRow::means(pm.header(), means));
    }
    let means = paired_means(
        experiments.iter().map(|(m, _, s)| (weights.score(&(*m).into()), weights.score(&(&s.metrics).into()))),
    );
    rows.push(GapRow::means("RealAI Score (mean)".into(), means));
    let a = robot.actuated_joint();
    let trajectory: [(&str, Difference); 3] = [
        ("RMS q1 [rad]", |l, s, k, _| l.x[k][0] - s.x_at_log[k][0]),
        ("RMS q2 [rad]", |l, s, k, _| l.x[k][1] - s.x_at_log[k][1]),
        ("RMS actuated torque [Nm]", |l, s, k, a| l.u[k][a] - s.u_at_log[k][a]),
    ];
    for (label, f) in trajectory {
        let (_, difference, pairs) =
            paired_means(experiments.iter().map(|(_, l, s)| (0.0, rms((0..l.t.len()).map(|k| f(l, s, k, a))))));
        rows.push(GapRow { label: label.to_string(), measured: f64::NAN, simulated: f64::NAN, difference, pairs });
    }
    GapTable {
        robot: robot.name().to_string(),
        log_controller: names.0.to_string(),
        sim_controller: names.1.to_string(),
        experiments: experiments.len(),
        diverged: experiments.iter().filter_map(|(_, _, s)| s.divergence.clone()).collect(),
        rows,
    }
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "—".into()
    }
}

/// The gap tables as Markdown, one section each; `model` says what was simulated on.
pub fn gap_markdown(stage: HardwareStage, model: &str, tables: &[GapTable]) -> String {
    let mut s = format!("# Simulation against reality: {stage}\n\n");
    s.push_str(&format!(
        "Each logged experiment is simulated from its first measured state for its duration on {model} (RK4, \
         dt 0.002 s, no imperfection; `docs/hardware.md`). Values are means over the experiments where both the measured and the simulated \
         value exist; differences are simulated − measured. The RMS rows give in the difference column the \
         root-mean-square over the log's time stamps of measured − simulated, averaged over the experiments.\n"
    ));
    for t in tables {
        let _ = write!(
            s,
            "\n## {}: logs of `{}`, simulated `{}` ({} experiments)\n\n| Quantity | Measured | Simulated | Difference | Experiments |\n|---|---:|---:|---:|---:|\n",
            t.robot,
            t.log_controller,
            t.sim_controller,
            t.experiments
        );
        for r in &t.rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                r.label,
                num(r.measured),
                num(r.simulated),
                num(r.difference),
                r.pairs
            );
        }
        if !t.diverged.is_empty() {
            let _ = writeln!(s, "\n{} simulation(s) stopped early: {}.", t.diverged.len(), t.diverged.join("; "));
        }
    }
    s
}

/// The gap tables as CSV (`robot,log_controller,simulated_controller,quantity,measured,simulated,difference,experiments`).
pub fn gap_csv(tables: &[GapTable]) -> String {
    let mut s =
        String::from("robot,log_controller,simulated_controller,quantity,measured,simulated,difference,experiments\n");
    for t in tables {
        for r in &t.rows {
            let _ = writeln!(
                s,
                "{},{},{},\"{}\",{},{},{},{}",
                t.robot,
                t.log_controller.replace(',', " "),
                t.sim_controller.replace(',', " "),
                r.label.replace('"', "'"),
                r.measured,
                r.simulated,
                r.difference,
                r.pairs
            );
        }
    }
    s
}
