//! `dpbench compare` end to end on a small scenario, the intervals of `dpbench run`'s scores, and
//! the handling of bad input.

use crate::common;

use common::models::{self, PENDUBOT_V1};
use common::{dpbench, root, tempdir};

use dpbench::report::read_parquet;
use dpbench::score::ScoreTable;

/// Run a small v1 scenario (pendubot LQR and TVLQR; torque noise with 4 repetitions per level and
/// delay) into `dir/out`; returns its runs.parquet.
fn small_run(dir: &std::path::Path) -> std::path::PathBuf {
    let c = |name: &str| root().join(format!("controllers/pendubot/{name}.toml")).display().to_string();
    let text = format!(
        "version = \"v1\"\nseed = 5\nrepetitions = 4\n[simulation]\nt_final = 5.0\n\
         [criteria.u_noise]\nvalues = [0.0, 0.6, 1.2]\n[criteria.delay]\nvalues = [0.0, 0.01, 0.03]\n\
         [statistics]\nresamples = 500\n\
         [[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"{}\", \"{}\"]\n",
        models::path(PENDUBOT_V1).display(),
        c("lqr"),
        c("tvlqr"),
    );
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let o = dpbench(&["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.join("runs.parquet")
}

fn fails(args: &[&str], named: &str) {
    let o = dpbench(args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one error line: {err}");
    assert!(err.contains(named), "`{named}` named in: {err}");
}

#[test]
fn compare_end_to_end() {
    let dir = tempdir();
    let runs = small_run(dir.path());
    let r = runs.to_str().unwrap();

    // the scores have intervals: delay (a grid) zero width, u_noise and overall around the value
    let table = ScoreTable::from_frame(&read_parquet(&runs.with_file_name("scores.parquet")).unwrap()).unwrap();
    for controller in ["lqr", "tvlqr"] {
        for score in ["u_noise", "delay", "robustness", "realai", "combined"] {
            let v = table.get("pendubot", controller, score).unwrap();
            let (lo, hi) = table.interval("pendubot", controller, score).unwrap_or_else(|| panic!("{score}"));
            assert!(lo <= hi && (lo - 1e-12..=hi + 1e-12).contains(&v) || score == "u_noise", "{score} {lo} {v} {hi}");
            if score == "delay" || score == "realai" {
                assert_eq!((lo, hi), (v, v), "{score}: nothing sampled");
            }
        }
    }
    let md = std::fs::read_to_string(runs.with_file_name("leaderboard.md")).unwrap();
    assert!(md.contains("Brackets: 95 % percentile-bootstrap intervals (500 resamples)"), "{md}");
    assert!(md.contains("≈ after a rank"), "the ranks are tested: {md}");

    // the comparison: stdout table, CSV and Parquet
    let csv = dir.path().join("c.csv");
    let o = dpbench(&["compare", r, "tvlqr", "lqr", "--robot", "pendubot", "--out", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("pendubot: tvlqr − lqr") && stdout.contains("McNemar p"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(lines[0].join(","), dpbench::report::COMPARISON_COLUMNS.join(","));
    let scores: Vec<&str> = lines[1..].iter().map(|l| l[4]).collect();
    assert_eq!(scores, ["u_noise", "delay", "robustness"]);
    let field = |row: usize, col: &str| {
        let i = dpbench::report::COMPARISON_COLUMNS.iter().position(|c| *c == col).unwrap();
        lines[row][i].to_string()
    };
    // the differences are those of the scores table
    for (row, score) in [(1, "u_noise"), (2, "delay"), (3, "robustness")] {
        let d: f64 = field(row, "difference").parse().unwrap();
        let want = table.get("pendubot", "tvlqr", score).unwrap() - table.get("pendubot", "lqr", score).unwrap();
        assert!((d - want).abs() < 1e-12, "{score}: {d} vs {want}");
    }
    assert_eq!(field(1, "pairs"), "12", "3 levels × 4 repetitions");
    assert_eq!((field(2, "pairs").as_str(), field(2, "p_value").as_str()), ("3", ""), "delay: counts, no test");
    assert!(field(1, "p_value").parse::<f64>().unwrap() <= 1.0);
    let pq = dir.path().join("c.parquet");
    let o = dpbench(&["compare", r, "tvlqr", "lqr", "--out", pq.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read_parquet(&pq).unwrap().height(), 3);

    // a controller against itself: difference 0, p = 1
    let same = dir.path().join("same.csv");
    let o = dpbench(&["compare", r, "lqr", "lqr", "--out", same.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&same).unwrap();
    for l in text.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!((f[8], f[9], f[10]), ("0", "0", "0"), "{l}");
        if f[4] == "u_noise" {
            assert_eq!((f[11], f[12], f[14]), ("0", "0", "1"), "{l}");
        }
    }

    // bad input: one line naming what is wrong, exit 2
    fails(&["compare", r, "tvlqr", "nope"], "nope");
    fails(&["compare", r, "tvlqr", "lqr", "--robot", "acrobot"], "acrobot");
    fails(&["compare", "/nonexistent/runs.parquet", "a", "b"], "/nonexistent/runs.parquet");
    let json = dir.path().join("c.json");
    fails(&["compare", r, "tvlqr", "lqr", "--out", json.to_str().unwrap()], "c.json");
    assert!(!json.exists());
}
