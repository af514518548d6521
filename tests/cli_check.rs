//! `dpbench check`: the CI gate on score regressions.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn dpbench(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dpbench")).args(args).current_dir(root()).output().unwrap()
}

#[test]
fn check_fails_on_a_lowered_or_missing_score_and_passes_otherwise() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "version = \"v1\"\nseed = 3\n[simulation]\nx0 = [3.191592653589793, -0.05, 0.0, 0.0]\n[success]\ncheck = \"final_state\"\n\
             [criteria.u_responsiveness]\nvalues = [0.5, 1.0, 1.5]\n[[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"{}\"]\n",
            root().join("scenarios/models/design_A.0_model_2.0_leaderboard.toml").display(),
            root().join("controllers/pendubot/lqr.toml").display()
        ),
    )
    .unwrap();
    let o = dpbench(&["run", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scores = out.join("scores.parquet");
    let baseline = dir.path().join("baseline.csv");
    let o = dpbench(&["check", "--baseline", baseline.to_str().unwrap(), scores.to_str().unwrap(), "--update"]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&baseline).unwrap().trim_end().to_string() + "\n";
    assert!(text.starts_with("robot,controller,score,value\n"), "{text}");
    assert!(text.contains("pendubot,lqr,u_responsiveness,1"), "{text}");
    // unchanged: passes
    let o = dpbench(&["check", "--baseline", baseline.to_str().unwrap(), scores.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    // a baseline above the current score: regression, exit 1, shown in the table
    let raised = text.lines().filter(|l| !l.contains(",realai,")).collect::<Vec<_>>().join("\n");
    std::fs::write(&baseline, format!("{raised}\npendubot,lqr,realai,1.5\npendubot,retired,realai,0.5\n")).unwrap();
    let o = dpbench(&["check", "--baseline", baseline.to_str().unwrap(), scores.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("realai") && table.contains("regression"), "{table}");
    assert!(table.contains("retired") && table.contains("missing"), "{table}");
    // within tolerance: passes
    std::fs::write(&baseline, "robot,controller,score,value\npendubot,lqr,u_responsiveness,1.05\n").unwrap();
    let o =
        dpbench(&["check", "--baseline", baseline.to_str().unwrap(), scores.to_str().unwrap(), "--tolerance", "0.1"]);
    assert_eq!(o.status.code(), Some(0));
}
