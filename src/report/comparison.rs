//! The outputs of `dpbench compare` (`docs/formats.md`, "Comparison table"): the plain-text table
//! on stdout and the comparison table as Parquet or CSV, chosen by the file's extension.

use std::fmt::Write;
use std::path::Path;

use polars::prelude::*;

use super::{write_file, write_parquet, ReportError};
use crate::schema::ROBUSTNESS;
use crate::score::Comparison;

/// Column names of the comparison table, in order.
pub const COMPARISON_COLUMNS: [&str; 15] = [
    "scenario",
    "robot",
    "a",
    "b",
    "score",
    "sampled",
    "score_a",
    "score_b",
    "difference",
    "ci_low",
    "ci_high",
    "a_only",
    "b_only",
    "pairs",
    "p_value",
];

/// One output row: a criterion, or the overall robustness (no counts, no test).
struct Row<'a> {
    c: &'a Comparison,
    score: &'static str,
    sampled: bool,
    values: [f64; 3],
    interval: (f64, f64),
    counts: Option<[u32; 3]>,
    p_value: Option<f64>,
}

fn rows(comparisons: &[Comparison]) -> Vec<Row<'_>> {
    let mut out = Vec::new();
    for c in comparisons {
        for k in &c.criteria {
            out.push(Row {
                c,
                score: k.criterion.key(),
                sampled: k.sampled,
                values: [k.score_a, k.score_b, k.difference],
                interval: k.interval,
                counts: Some([k.a_only, k.b_only, k.pairs]),
                p_value: k.p_value,
            });
        }
        if let Some(o) = &c.overall {
            out.push(Row {
                c,
                score: ROBUSTNESS.key,
                sampled: c.criteria.iter().any(|k| k.sampled),
                values: [o.score_a, o.score_b, o.difference],
                interval: o.interval,
                counts: None,
                p_value: None,
            });
        }
    }
    out
}

/// The comparison table: one row per criterion and one `robustness` row per robot.
pub fn comparison_dataframe(comparisons: &[Comparison]) -> PolarsResult<DataFrame> {
    let r = rows(comparisons);
    let s = |f: for<'b> fn(&'b Row<'b>) -> &'b str| r.iter().map(f).collect::<Vec<&str>>();
    let v = |i: usize| r.iter().map(|x| x.values[i]).collect::<Vec<f64>>();
    let n = |i: usize| r.iter().map(|x| x.counts.map(|c| c[i])).collect::<Vec<Option<u32>>>();
    let columns = vec![
        Column::new(COMPARISON_COLUMNS[0].into(), s(|x| &x.c.scenario)),
        Column::new(COMPARISON_COLUMNS[1].into(), s(|x| &x.c.robot)),
        Column::new(COMPARISON_COLUMNS[2].into(), s(|x| &x.c.a)),
        Column::new(COMPARISON_COLUMNS[3].into(), s(|x| &x.c.b)),
        Column::new(COMPARISON_COLUMNS[4].into(), s(|x| x.score)),
        Column::new(COMPARISON_COLUMNS[5].into(), r.iter().map(|x| x.sampled).collect::<Vec<bool>>()),
        Column::new(COMPARISON_COLUMNS[6].into(), v(0)),
        Column::new(COMPARISON_COLUMNS[7].into(), v(1)),
        Column::new(COMPARISON_COLUMNS[8].into(), v(2)),
        Column::new(COMPARISON_COLUMNS[9].into(), r.iter().map(|x| x.interval.0).collect::<Vec<f64>>()),
        Column::new(COMPARISON_COLUMNS[10].into(), r.iter().map(|x| x.interval.1).collect::<Vec<f64>>()),
        Column::new(COMPARISON_COLUMNS[11].into(), n(0)),
        Column::new(COMPARISON_COLUMNS[12].into(), n(1)),
        Column::new(COMPARISON_COLUMNS[13].into(), n(2)),
        Column::new(COMPARISON_COLUMNS[14].into(), r.iter().map(|x| x.p_value).collect::<Vec<Option<f64>>>()),
    ];
    DataFrame::new(r.len(), columns)
}

/// The comparison table as CSV (header [`COMPARISON_COLUMNS`]; empty fields for nulls; numbers
/// in shortest round-trip form).
pub fn comparison_csv(comparisons: &[Comparison]) -> String {
    let mut out = COMPARISON_COLUMNS.join(",") + "\n";
    let opt = |v: Option<String>| v.unwrap_or_default();
    for x in rows(comparisons) {
        let c = x.counts;
        let fields = [
            x.c.scenario.clone(),
            x.c.robot.clone(),
            x.c.a.clone(),
            x.c.b.clone(),
            x.score.to_string(),
            x.sampled.to_string(),
            x.values[0].to_string(),
            x.values[1].to_string(),
            x.values[2].to_string(),
            x.interval.0.to_string(),
            x.interval.1.to_string(),
            opt(c.map(|c| c[0].to_string())),
            opt(c.map(|c| c[1].to_string())),
            opt(c.map(|c| c[2].to_string())),
            opt(x.p_value.map(|p| p.to_string())),
        ];
        let quoted: Vec<String> = fields
            .iter()
            .map(|f| if f.contains([',', '"', '\n']) { format!("\"{}\"", f.replace('"', "\"\"")) } else { f.clone() })
            .collect();
        out.push_str(&quoted.join(","));
        out.push('\n');
    }
    out
}

/// Write the comparison table to `path`: `.parquet` or `.csv`; any other extension is an error
/// naming the file.
pub fn write_comparison(comparisons: &[Comparison], path: &Path) -> Result<(), ReportError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => write_parquet(&mut comparison_dataframe(comparisons)?, path),
        Some("csv") => write_file(path, comparison_csv(comparisons).as_bytes()),
        _ => Err(ReportError::ComparisonFormat { path: path.display().to_string() }),
    }
}

/// The comparison as an aligned plain-text table per robot, with a line saying how to read it.
pub fn render_comparison(comparisons: &[Comparison], resamples: usize) -> String {
    let mut out = String::new();
    for c in comparisons {
        let _ = writeln!(
            out,
            "{} / {}: {} − {} (paired over common seeds, {resamples} resamples)",
            c.scenario, c.robot, c.a, c.b
        );
        let header = [
            "score".to_string(),
            "kind".into(),
            c.a.clone(),
            c.b.clone(),
            "difference".into(),
            "95 % interval".into(),
            format!("{} only", c.a),
            format!("{} only", c.b),
            "pairs".into(),
            "McNemar p".into(),
        ];
        let mut table: Vec<[String; 10]> = vec![header];
        for x in rows(std::slice::from_ref(c)) {
            let kind = match (x.counts, x.sampled) {
                (None, _) => "overall",
                (Some(_), true) => "sampled",
                (Some(_), false) => "grid",
            };
            let count = |i: usize| x.counts.map_or("—".to_string(), |c| c[i].to_string());
            table.push([
                x.score.to_string(),
                kind.to_string(),
                format!("{:.3}", x.values[0]),
                format!("{:.3}", x.values[1]),
                format!("{:+.3}", x.values[2]),
                format!("[{:+.3}, {:+.3}]", x.interval.0, x.interval.1),
                count(0),
                count(1),
                count(2),
                x.p_value.map_or("—".to_string(), |p| format!("{p:.4}")),
            ]);
        }
        let widths: Vec<usize> =
            (0..10).map(|i| table.iter().map(|r| r[i].chars().count()).max().unwrap_or(0)).collect();
        for r in &table {
            let cells: Vec<String> = r
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let pad = " ".repeat(widths[i] - v.chars().count());
                    if i < 2 {
                        format!("{v}{pad}")
                    } else {
                        format!("{pad}{v}")
                    }
                })
                .collect();
            let _ = writeln!(out, "{}", cells.join("  ").trim_end());
        }
        if let Some(o) = &c.overall {
            let verdict = if o.significant() { "significant" } else { "not significant" };
            let _ = writeln!(
                out,
                "overall robustness difference {:+.3} [{:+.3}, {:+.3}]: {verdict} at the 5 % level (the 95 % interval {} 0)",
                o.difference,
                o.interval.0,
                o.interval.1,
                if o.significant() { "excludes" } else { "contains" }
            );
        }
        if !c.skipped.is_empty() {
            let skipped: Vec<&str> = c.skipped.iter().map(|k| k.key()).collect();
            let _ = writeln!(out, "not compared (run by only one of the two): {}", skipped.join(", "));
        }
        out.push('\n');
    }
    out.push_str("grid: one run per grid value, nothing sampled — the counts are exact and there is no test.\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::testing::{run, runs};
    use crate::score::{compare, RunOutcomes, Weights};

    fn comparisons() -> Vec<Comparison> {
        let mut rows = Vec::new();
        for (k, wins) in [("a", 3u32), ("b", 1)] {
            for i in 0..4u32 {
                rows.push(run(k, "delay", "delay", i, 0, i < wins));
            }
            for d in 0..6u32 {
                rows.push(run(k, "u_noise", "u_noise", 0, d, d < wins + 2));
            }
        }
        compare(&RunOutcomes::from_runs(&runs(rows)).unwrap(), None, "a", "b", &Weights::v1()).unwrap()
    }

    #[test]
    fn table_frame_and_csv_agree() {
        let c = comparisons();
        let df = comparison_dataframe(&c).unwrap();
        assert_eq!(df.get_column_names().iter().map(|c| c.as_str()).collect::<Vec<_>>(), COMPARISON_COLUMNS);
        assert_eq!(df.height(), 3);
        let csv = comparison_csv(&c);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], COMPARISON_COLUMNS.join(","));
        // delay: a 3/4, b 1/4, grid, 2 pairs where only a succeeds, no test
        assert!(lines[2].starts_with("test,acrobot,a,b,delay,false,0.75,0.25,0.5,0.5,0.5,2,0,4,"), "{csv}");
        assert!(lines[3].starts_with("test,acrobot,a,b,robustness,true,"), "{csv}");
        assert!(lines[3].ends_with(",,,,"), "{csv}");
        let text = render_comparison(&c, 2000);
        assert!(text.contains("test / acrobot: a − b"), "{text}");
        assert!(text.contains("McNemar p") && text.contains("grid"), "{text}");
    }

    #[test]
    fn written_by_extension_and_other_extensions_refused() {
        let dir = tempfile::tempdir().unwrap();
        let c = comparisons();
        write_comparison(&c, &dir.path().join("c.csv")).unwrap();
        write_comparison(&c, &dir.path().join("c.parquet")).unwrap();
        let back = ParquetReader::new(std::fs::File::open(dir.path().join("c.parquet")).unwrap()).finish().unwrap();
        assert!(back.equals_missing(&comparison_dataframe(&c).unwrap()));
        let e = write_comparison(&c, &dir.path().join("c.json")).unwrap_err().to_string();
        assert!(e.contains("c.json") && e.contains(".csv or .parquet"), "{e}");
    }
}
