//! Baselines for the CI gate (`baselines/<scenario>.csv`, `docs/formats.md`): reading, writing
//! and comparing with a scores table.
//!
//! A score regresses when it is more than the tolerance below its baseline
//! (`current < baseline − tolerance`) or when a baseline row is missing from the scores.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use polars::prelude::DataFrame;

use super::{write_file, ReportError};
use crate::schema::SCORE_KEYS;
use crate::score::ScoreTable;

type Result<T> = std::result::Result<T, ReportError>;

/// The header of a baseline file.
pub const BASELINE_HEADER: [&str; 4] = ["robot", "controller", "score", "value"];

/// One row of a baseline: a score a change must not lower.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineRow {
    /// Robot of the score.
    pub robot: String,
    /// Controller of the score.
    pub controller: String,
    /// Score key (one of `SCORE_KEYS`).
    pub score: String,
    /// The baseline value of the score.
    pub value: f64,
}

/// Read a baseline CSV. Errors name the file, the line and the column: a wrong header, an unknown
/// score key, a value that is not a finite number, a duplicate row, or no rows at all.
pub fn read_baseline(path: &Path) -> Result<Vec<BaselineRow>> {
    let p = path.display().to_string();
    crate::io::ensure_regular_file(path).map_err(|source| ReportError::OpenBaseline { path: p.clone(), source })?;
    let file = std::fs::File::open(path).map_err(|source| ReportError::OpenBaseline { path: p.clone(), source })?;
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(file);
    let bad = |problem: String| ReportError::Baseline { path: p.clone(), problem };
    let header = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
    if header.iter().collect::<Vec<_>>() != BASELINE_HEADER {
        return Err(bad(format!(
            "line 1: header is `{}`; expected `{}`",
            header.iter().collect::<Vec<_>>().join(","),
            BASELINE_HEADER.join(",")
        )));
    }
    let mut rows: Vec<BaselineRow> = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let line = i + 2;
        let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
        let field = |k: usize| record.get(k).unwrap_or("").trim().to_string();
        let (robot, controller, score, value) = (field(0), field(1), field(2), field(3));
        if robot.is_empty() || controller.is_empty() {
            return Err(bad(format!("line {line}: columns `robot` and `controller` must not be empty")));
        }
        if !SCORE_KEYS.contains(&score.as_str()) {
            return Err(bad(format!(
                "line {line}: column `score`: unknown score `{score}`; expected one of {}",
                SCORE_KEYS.join(", ")
            )));
        }
        let value: f64 = match value.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            _ => return Err(bad(format!("line {line}: column `value`: `{value}` is not a finite number"))),
        };
        if rows.iter().any(|r| (&r.robot, &r.controller, &r.score) == (&robot, &controller, &score)) {
            return Err(bad(format!("line {line}: `{robot},{controller},{score}` appears twice")));
        }
        rows.push(BaselineRow { robot, controller, score, value });
    }
    if rows.is_empty() {
        return Err(bad(format!(
            "the baseline has no rows; expected at least one `{}` line",
            BASELINE_HEADER.join(",")
        )));
    }
    Ok(rows)
}

/// The baseline rows of a scores table, sorted by robot, controller and canonical score order.
pub fn baseline_rows(scores: &ScoreTable) -> Vec<BaselineRow> {
    let mut rows = Vec::new();
    for (robot, controllers) in &scores.scores {
        for (controller, values) in controllers {
            for key in SCORE_KEYS {
                if let Some(v) = values.get(key) {
                    rows.push(BaselineRow {
                        robot: robot.clone(),
                        controller: controller.clone(),
                        score: key.into(),
                        value: *v,
                    });
                }
            }
        }
    }
    rows
}

/// Write the scores of a scores frame as a baseline CSV (atomically; values round-trip exactly).
pub fn write_baseline(path: &Path, scores: &DataFrame) -> Result<()> {
    let table = ScoreTable::from_frame(scores)?;
    let mut text = BASELINE_HEADER.join(",") + "\n";
    for r in baseline_rows(&table) {
        writeln!(text, "{},{},{},{:?}", r.robot, r.controller, r.score, r.value)?;
    }
    write_file(path, text.as_bytes())
}

/// How one score compares with its baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// More than the tolerance below the baseline.
    Regression,
    /// In the baseline, absent from the scores.
    Missing,
    /// More than the tolerance above the baseline.
    Improved,
    /// In the scores, absent from the baseline.
    New,
    /// Within the tolerance.
    Unchanged,
}

impl Status {
    /// The status as the check prints it: the failing ones in capitals (`REGRESSION`, `MISSING`).
    pub fn name(self) -> &'static str {
        match self {
            Status::Regression => "REGRESSION",
            Status::Missing => "MISSING",
            Status::Improved => "improved",
            Status::New => "new",
            Status::Unchanged => "unchanged",
        }
    }

    /// Whether this status fails the check.
    pub fn fails(self) -> bool {
        matches!(self, Status::Regression | Status::Missing)
    }
}

/// One compared score.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// Robot of the score.
    pub robot: String,
    /// Controller of the score.
    pub controller: String,
    /// Score key.
    pub score: String,
    /// The baseline's value; `None` for a score the baseline lacks.
    pub baseline: Option<f64>,
    /// The scores table's value; `None` for a score missing from it.
    pub current: Option<f64>,
    /// How the two compare.
    pub status: Status,
}

impl Difference {
    /// `current − baseline`, when both exist.
    pub fn delta(&self) -> Option<f64> {
        Some(self.current? - self.baseline?)
    }
}

/// Compare a scores frame with a baseline: one [`Difference`] per baseline row (in baseline
/// order), then the scores that the baseline lacks (status `New`). The tolerance must be finite
/// and ≥ 0.
pub fn compare_with_baseline(baseline: &[BaselineRow], scores: &DataFrame, tolerance: f64) -> Result<Vec<Difference>> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(ReportError::Tolerance(tolerance));
    }
    let table = ScoreTable::from_frame(scores)?;
    let mut out = Vec::new();
    for b in baseline {
        let current = table.get(&b.robot, &b.controller, &b.score);
        let status = match current {
            None => Status::Missing,
            Some(c) if c < b.value - tolerance => Status::Regression,
            Some(c) if c > b.value + tolerance => Status::Improved,
            Some(_) => Status::Unchanged,
        };
        out.push(Difference {
            robot: b.robot.clone(),
            controller: b.controller.clone(),
            score: b.score.clone(),
            baseline: Some(b.value),
            current,
            status,
        });
    }
    let known: BTreeMap<(&str, &str, &str), ()> =
        baseline.iter().map(|b| ((b.robot.as_str(), b.controller.as_str(), b.score.as_str()), ())).collect();
    for r in baseline_rows(&table) {
        if !known.contains_key(&(r.robot.as_str(), r.controller.as_str(), r.score.as_str())) {
            out.push(Difference {
                robot: r.robot,
                controller: r.controller,
                score: r.score,
                baseline: None,
                current: Some(r.value),
                status: Status::New,
            });
        }
    }
    Ok(out)
}

/// Whether any difference fails the check (a regression or a missing score).
pub fn has_regression(differences: &[Difference]) -> bool {
    differences.iter().any(|d| d.status.fails())
}

/// The differences as a plain-text table (every row that is not `unchanged`, failing rows first),
/// followed by a one-line summary.
pub fn render_differences(differences: &[Difference], tolerance: f64) -> String {
    let mut shown: Vec<&Difference> = differences.iter().filter(|d| d.status != Status::Unchanged).collect();
    shown.sort_by_key(|d| d.status);
    let num = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.6}"));
    let mut rows: Vec<[String; 7]> =
        vec![["robot", "controller", "score", "baseline", "current", "delta", "status"].map(String::from)];
    for d in &shown {
        rows.push([
            d.robot.clone(),
            d.controller.clone(),
            d.score.clone(),
            num(d.baseline),
            num(d.current),
            d.delta()
                .map_or("—".to_string(), |v| if v.abs() >= 1e-4 { format!("{v:+.6}") } else { format!("{v:+.3e}") }),
            d.status.name().to_string(),
        ]);
    }
    let mut out = String::new();
    if !shown.is_empty() {
        let widths: Vec<usize> = (0..7).map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0)).collect();
        for row in &rows {
            let cells: Vec<String> = row
                .iter()
                .enumerate()
                .map(|(c, s)| {
                    let pad = " ".repeat(widths[c] - s.chars().count());
                    if (3..6).contains(&c) {
                        format!("{pad}{s}")
                    } else {
                        format!("{s}{pad}")
                    }
                })
                .collect();
            out.push_str(cells.join("  ").trim_end());
            out.push('\n');
        }
    }
    let count = |s: Status| differences.iter().filter(|d| d.status == s).count();
    let verdict = if has_regression(differences) { "FAILED" } else { "ok" };
    writeln!(
        out,
        "{verdict}: {} scores compared (tolerance {tolerance:e}): {} regressions, {} missing, {} improved, {} new, {} unchanged",
        differences.len(),
        count(Status::Regression),
        count(Status::Missing),
        count(Status::Improved),
        count(Status::New),
        count(Status::Unchanged)
    )
    .unwrap();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{run, runs};
    use crate::score::{score_runs, Weights};

    fn scores() -> DataFrame {
        let mut rows = vec![run("lqr", "nominal", "nominal", 0, 0, true)];
        for i in 0..4u32 {
            rows.push(run("lqr", "delay", "delay", i, 0, i < 3));
        }
        score_runs(&runs(rows), &Weights::v1()).unwrap()
    }

    fn write(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.csv");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    #[test]
    fn a_written_baseline_reads_back_and_compares_unchanged() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("baselines/smoke.csv");
        let s = scores();
        write_baseline(&path, &s).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("robot,controller,score,value\nacrobot,lqr,delay,0.75\nacrobot,lqr,robustness,"),
            "{text}"
        );
        let rows = read_baseline(&path).unwrap();
        assert_eq!(rows.len(), 4);
        let diffs = compare_with_baseline(&rows, &s, 0.0).unwrap();
        assert!(diffs.iter().all(|d| d.status == Status::Unchanged) && !has_regression(&diffs));
        assert!(render_differences(&diffs, 1e-9).starts_with("ok: 4 scores compared (tolerance 1e-9): 0 regressions"));
    }

    #[test]
    fn regressions_missing_rows_improvements_and_new_scores() {
        let (_d, path) = write(
            "robot,controller,score,value\nacrobot,lqr,delay,0.80\nacrobot,lqr,realai,0.0\nacrobot,tvlqr,delay,0.5\nacrobot,lqr,robustness,0.7500000001\n",
        );
        let diffs = compare_with_baseline(&read_baseline(&path).unwrap(), &scores(), 1e-9).unwrap();
        let status: Vec<(&str, &str, Status)> =
            diffs.iter().map(|d| (d.controller.as_str(), d.score.as_str(), d.status)).collect();
        assert_eq!(
            status,
            vec![
                ("lqr", "delay", Status::Regression),
                ("lqr", "realai", Status::Improved),
                ("tvlqr", "delay", Status::Missing),
                ("lqr", "robustness", Status::Unchanged),
                ("lqr", "combined", Status::New),
            ]
        );
        assert!(has_regression(&diffs));
        assert!((diffs[0].delta().unwrap() + 0.05).abs() < 1e-12);
        let text = render_differences(&diffs, 1e-9);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0].split_whitespace().collect::<Vec<_>>(),
            ["robot", "controller", "score", "baseline", "current", "delta", "status"]
        );
        assert!(
            lines[1].contains("0.800000") && lines[1].contains("0.750000") && lines[1].contains("-0.050000"),
            "{text}"
        );
        assert!(lines[1].ends_with("REGRESSION"), "{text}");
        assert!(lines[2].contains("tvlqr") && lines[2].ends_with("MISSING"));
        assert!(lines.last().unwrap().starts_with("FAILED: 5 scores compared"));
        // a looser tolerance forgives the 0.05 drop, not the missing row
        let loose = compare_with_baseline(&read_baseline(&path).unwrap(), &scores(), 0.1).unwrap();
        assert_eq!(loose[0].status, Status::Unchanged);
        assert!(has_regression(&loose));
        assert!(compare_with_baseline(&[], &scores(), f64::NAN).is_err());
    }

    #[test]
    fn bad_baselines_name_file_line_and_column() {
        let cases = [
            (
                "robot,controller,value\n",
                "line 1: header is `robot,controller,value`; expected `robot,controller,score,value`",
            ),
            (
                "robot,controller,score,value\nacrobot,lqr,delay,abc\n",
                "line 2: column `value`: `abc` is not a finite number",
            ),
            (
                "robot,controller,score,value\nacrobot,lqr,delay,inf\n",
                "line 2: column `value`: `inf` is not a finite number",
            ),
            ("robot,controller,score,value\nacrobot,lqr,dealy,1\n", "line 2: column `score`: unknown score `dealy`"),
            (
                "robot,controller,score,value\nacrobot,lqr,delay,1\nacrobot,lqr,delay,1\n",
                "line 3: `acrobot,lqr,delay` appears twice",
            ),
            ("robot,controller,score,value\n", "has no rows"),
            ("robot,controller,score,value\nacrobot,lqr,delay\n", "line 2"),
        ];
        for (text, want) in cases {
            let (_d, path) = write(text);
            let e = read_baseline(&path).unwrap_err().to_string();
            assert!(e.starts_with(&path.display().to_string()) && e.contains(want), "{e} / {want}");
        }
        let e = read_baseline(Path::new("/nonexistent/b.csv")).unwrap_err().to_string();
        assert!(e.contains("/nonexistent/b.csv"));
    }
}
