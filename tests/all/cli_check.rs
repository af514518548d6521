//! `dpbench check`: the CI gate on score regressions.

use crate::common;

use common::models::{self, PENDUBOT_V1};
use common::{dpbench, root, tempdir};

#[test]
fn check_fails_on_a_lowered_or_missing_score_and_passes_otherwise() {
    let dir = tempdir();
    let out = dir.path().join("out");
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "version = \"v1\"\nseed = 3\n[simulation]\nx0 = [3.191592653589793, -0.05, 0.0, 0.0]\n[success]\ncheck = \"final_state\"\n\
             [criteria.u_responsiveness]\nvalues = [0.5, 1.0, 1.5]\n[[robots]]\nrobot = \"pendubot\"\nmodel = \"{}\"\ncontrollers = [\"{}\"]\n",
            models::path(PENDUBOT_V1).display(),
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
