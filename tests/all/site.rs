//! The leaderboard website (docs/site.md): `dpbench run` writes the board page, controller pages,
//! downloads, reference CSVs and report.toml; `dpbench site` assembles reports and refuses bad input
//! with one clear error and exit 2; and, in headless Chromium (tests/browser/site.mjs), every page
//! loads without errors or outside requests, sorts, animates and links correctly, and is valid HTML
//! for the Nu Html Checker (when Java is there).

use std::path::Path;
use std::process::Command;

use crate::common;

use common::{dpbench, root, tempdir};

fn run_smoke(out: &Path) {
    let o = dpbench(&["run", "scenarios/smoke.toml", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn smoke_site_files_bad_input_and_browser() {
    if !common::python::python3_or_skip("smoke_site_files_bad_input_and_browser") {
        return;
    }
    let tmp = tempdir();
    let report = tmp.path().join("smoke");
    run_smoke(&report);
    for f in [
        "index.html",
        "report.toml",
        "leaderboard_acrobot.csv",
        "leaderboard_pendubot.csv",
        "controller_acrobot_tvlqr.html",
        "data/acrobot_tvlqr_runs.csv",
        "data/acrobot_tvlqr_runs.parquet",
        "data/acrobot_tvlqr_trajectory.csv",
    ] {
        assert!(report.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(report.join("leaderboard_acrobot.csv")).unwrap();
    assert!(csv.starts_with("Controller,Short Controller Description,Model [%],Velocity Noise [%],Torque Noise [%],Torque Step Response [%],Time delay [%],Perturbations [%],Overall Robustness Score,Username,Data\n"), "{csv}");
    let traj = std::fs::read_to_string(report.join("data/acrobot_tvlqr_trajectory.csv")).unwrap();
    assert!(traj.starts_with("time,pos1,pos2,vel1,vel2,tau1,tau2\n0,"));
    let index = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(index.contains("id=\"rules\"") && index.contains("rk4") && index.contains("Criterion delay"));
    assert!(!index.contains("http://") && !index.contains("https://") && !index.contains("//cdn"));

    // the site, and bad input: one clear error each, exit 2
    let site = tmp.path().join("site");
    let s = site.to_str().unwrap();
    let o = dpbench(&["site", report.to_str().unwrap(), "--out", s]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(site.join("index.html").is_file() && site.join("smoke/index.html").is_file());
    let again = dpbench(&["site", report.to_str().unwrap(), "--out", s]);
    assert!(again.status.success(), "its own files only: no --force needed: {}", stderr(&again));
    let bad = |args: &[&str], want: &str| {
        let o = dpbench(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(want) && e.lines().count() == 1, "{args:?}: {e}");
    };
    let other = tmp.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    bad(&["site", "nope", "--out", s], "nope: not a report directory (no such directory)");
    bad(&["site", other.to_str().unwrap(), "--out", s], "not a report directory: no report.toml");
    bad(&["site", report.to_str().unwrap(), report.to_str().unwrap(), "--out", s], "two reports of scenario `smoke`");
    bad(
        &["site", report.to_str().unwrap(), "--out", other.to_str().unwrap()],
        "holds files dpbench did not write (e.g. `notes.txt`)",
    );
    let broken = tmp.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    std::fs::copy(report.join("report.toml"), broken.join("report.toml")).unwrap();
    bad(&["site", broken.to_str().unwrap(), "--out", s], "which is missing");
    let forced = dpbench(&["site", report.to_str().unwrap(), "--out", other.to_str().unwrap(), "--force"]);
    assert!(forced.status.success() && other.join("notes.txt").is_file(), "{}", stderr(&forced));

    // `dpbench score` without a scenario says the rest is unknown
    let rescored = tmp.path().join("rescored");
    let o = dpbench(&["score", report.join("runs.parquet").to_str().unwrap(), "--out", rescored.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(rescored.join("index.html")).unwrap();
    assert!(page.contains("unknown: this report was scored"), "{page}");

    if !common::browser::browser_or_skip("smoke_site_files_bad_input_and_browser (browser part)") {
        return;
    }
    let chromium = common::browser::chromium().unwrap();
    let shots = std::env::var_os("DPBENCH_SCREENSHOTS");
    let mut node = Command::new("node");
    node.arg(root().join("tests/browser/site.mjs")).arg(&site).env("CHROMIUM", &chromium);
    if let Some(dir) = &shots {
        node.arg(dir);
    }
    let o = node.output().unwrap();
    assert!(
        o.status.success(),
        "browser test failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    eprintln!("{}", String::from_utf8_lossy(&o.stdout).trim());

    // the Nu Html Checker, where Java and the vnu-jar package are
    let vnu = root().join("tests/browser/node_modules/vnu-jar/build/dist/vnu.jar");
    let java = Command::new("java").arg("-version").output().is_ok_and(|o| o.status.success());
    if !(java && vnu.is_file()) {
        assert!(!common::python::in_ci(), "the Nu Html Checker needs java and tests/browser/node_modules/vnu-jar");
        eprintln!("skipped: Nu Html Checker: java or vnu-jar missing");
        return;
    }
    let mut pages = vec![site.join("index.html")];
    for e in std::fs::read_dir(site.join("smoke")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "html") {
            pages.push(p);
        }
    }
    let o = Command::new("java").arg("-jar").arg(&vnu).arg("--errors-only").args(&pages).output().unwrap();
    assert!(o.status.success(), "Nu Html Checker:\n{}", stderr(&o));
}
