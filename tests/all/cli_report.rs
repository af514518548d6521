//! `dpbench run` and `dpbench score` write the report: leaderboard.md (showing the bar chart and
//! linking the criterion plots) and well-formed SVGs with the names of docs/formats.md.

use std::path::Path;

use crate::common;

use common::{dpbench, tempdir};

fn svgs(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    names.sort();
    names
}

#[test]
fn smoke_run_writes_leaderboard_and_plots_and_score_rewrites_them() {
    // the smoke scenario takes every submission, the Python example among them
    if !common::python::python3_or_skip("smoke_run_writes_leaderboard_and_plots_and_score_rewrites_them") {
        return;
    }
    let dir = tempdir();
    let out = dir.path().join("smoke");
    let o = dpbench(&["run", "scenarios/smoke.toml", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names = svgs(&out);
    for robot in ["acrobot", "pendubot"] {
        assert!(names.contains(&format!("robustness_{robot}.svg")), "{names:?}");
        assert!(names.contains(&format!("criterion_{robot}_model.svg")), "{names:?}");
    }
    assert!(!names.iter().any(|n| n.contains("perturbation")), "no curve for perturbation: {names:?}");
    for n in &names {
        let svg = std::fs::read_to_string(out.join(n)).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{n} is not a complete SVG");
    }
    let md = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(md.contains("![Acrobot robustness](robustness_acrobot.svg)"), "{md}");
    assert!(md.contains("[model](criterion_pendubot_model.svg)"), "{md}");
    // the nominal time series are written before the leaderboard, which links them
    assert!(names.contains(&"timeseries_acrobot_tvlqr.svg".to_string()), "{names:?}");
    assert!(md.contains("| [time series](timeseries_acrobot_tvlqr.svg) |"), "{md}");

    // `dpbench score` recomputes the same report from runs.parquet alone
    let rescored = dir.path().join("rescored");
    let o = dpbench(&["score", out.join("runs.parquet").to_str().unwrap(), "--out", rescored.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(svgs(&rescored), names);
    for n in &names {
        assert_eq!(
            std::fs::read(rescored.join(n)).unwrap(),
            std::fs::read(out.join(n)).unwrap(),
            "{n} differs after rescoring"
        );
    }
    assert!(rescored.join("leaderboard.md").exists());
}
