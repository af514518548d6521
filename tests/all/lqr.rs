//! The shipped LQR controllers on the v1 models: they hold both robots at the top, their files
//! load strictly, and a combined controller built from TOML switches as specified.

use std::f64::consts::PI;

use crate::common;

use common::models::{v1 as v1_model, v1_ctx as ctx};
use common::{root, tempdir};
use dpbench::control::{load_controller, load_lqr};
use dpbench::model::Robot;
use dpbench::sim::{simulate, SimConfig, System};
use dpbench::State;

/// ε of issue item 9: the final state (t = 10 s) within (0.1, 0.1, 0.5, 0.5) of the top.
fn final_error_ok(x: &State) -> bool {
    let e = dpbench::control::ErrorWrap::Lqr.error(x, &State::new(PI, 0.0, 0.0, 0.0));
    e[0].abs() < 0.1 && e[1].abs() < 0.1 && e[2].abs() < 0.5 && e[3].abs() < 0.5
}

#[test]
fn lqr_holds_both_robots_from_a_small_offset() {
    for robot in Robot::ALL {
        let file = root().join(format!("controllers/{robot}/lqr.toml"));
        let loaded = load_controller(&file, &ctx(robot)).unwrap();
        let system = System::for_robot(v1_model(robot), robot);
        let cfg = SimConfig { x0: State::new(PI + 0.05, -0.05, 0.0, 0.0), ..SimConfig::leaderboard() };
        let out = simulate(&system, &cfg, loaded.spec.build(0).as_mut(), 0, &mut ());
        assert!(out.divergence.is_none());
        assert!(final_error_ok(&out.x_end), "{robot}: final state {:?}", out.x_end);
        // and it converges, not merely stays in the box
        assert!((out.x_end - State::new(PI, 0.0, 0.0, 0.0)).norm() < 1e-6, "{robot}: {:?}", out.x_end);
    }
}

#[test]
fn lqr_design_is_exposed_and_other_types_are_refused() {
    let (loaded, lqr) = load_lqr(&root().join("controllers/pendubot/lqr.toml"), &ctx(Robot::Pendubot)).unwrap();
    assert_eq!(loaded.kind, "lqr");
    assert!((lqr.s[(0, 0)] - 78.57934201124567).abs() < 1e-6);
    assert_eq!(lqr.cost_to_go_cut, 100.0);
    let err = load_lqr(&root().join("controllers/common/zero.toml"), &ctx(Robot::Pendubot)).unwrap_err().to_string();
    assert!(err.contains("key `type`: expected an `lqr` controller"), "{err}");
}

fn load_err(text: &str, robot: Robot) -> String {
    let dir = tempdir();
    let f = dir.path().join("c.toml");
    std::fs::write(&f, text).unwrap();
    load_controller(&f, &ctx(robot)).unwrap_err().to_string()
}

#[test]
fn bad_lqr_files_name_the_key() {
    let e = load_err("type = \"lqr\"\nR = 0.1\n", Robot::Acrobot);
    assert!(e.ends_with("key `Q`: missing (expected 4 numbers, the diagonal of Q)"), "{e}");
    let e = load_err("type = \"lqr\"\nQ = [1, 1, 1]\nR = 0.1\n", Robot::Acrobot);
    assert!(e.contains("key `Q`: expected 4 numbers, found 3"), "{e}");
    let e = load_err("type = \"lqr\"\nQ = [1, -1, 1, 1]\nR = 0.1\n", Robot::Acrobot);
    assert!(e.contains("key `Q`: expected 4 numbers >= 0"), "{e}");
    let e = load_err("type = \"lqr\"\nQ = [1, 1, 1, 1]\nR = 0\n", Robot::Acrobot);
    assert!(e.contains("key `R`: expected a number > 0"), "{e}");
    let e = load_err("type = \"lqr\"\nQ = [1, 1, 1, 1]\nR = 1\nrho = 3\n", Robot::Acrobot);
    assert!(e.contains("key `rho`: unknown key"), "{e}");
    let e = load_err("type = \"lqr\"\nQ = [1, 1, 1, 1]\nR = 1\nmodel = \"nope.toml\"\n", Robot::Acrobot);
    assert!(e.contains("key `model`:") && e.contains("nope.toml"), "{e}");
    // Q = 0 on an unstable plant still has a stabilising solution; linearising at the bottom
    // with Q = 0 leaves the undamped pendulum modes on the imaginary axis: no solution.
    let e = load_err("type = \"lqr\"\nQ = [0, 0, 0, 0]\nR = 1\ngoal = [0, 0, 0, 0]\n", Robot::Acrobot);
    assert!(e.contains("key `Q`: LQR design failed: no stabilising solution"), "{e}");
    assert_eq!(e.lines().count(), 1);
}

/// The pendubot SAC+LQR switching rule written as a `combined` file with zero as the first
/// child: to LQR when V < ρ, back when V > 1.1ρ (wrap_diff of the difference).
#[test]
fn combined_from_toml_switches_two_way() {
    let dir = tempdir();
    let f = dir.path().join("c.toml");
    let lqr = root().join("controllers/pendubot/lqr.toml");
    let text = format!(
        "type = \"combined\"\n[first]\ntype = \"zero\"\n[second]\n{}\n[to_second]\ncondition = \"cost_to_go_below\"\n\
         level = 0.1690673829091186575\nwrap = \"diff\"\n[to_first]\ncondition = \"cost_to_go_above\"\nlevel = 0.18597412\nwrap = \"diff\"\n",
        std::fs::read_to_string(&lqr).unwrap().lines().filter(|l| !l.starts_with("robots") && !l.starts_with("description") && !l.starts_with("username")).collect::<Vec<_>>().join("\n")
    );
    std::fs::write(&f, text).unwrap();
    let loaded = load_controller(&f, &ctx(Robot::Pendubot)).unwrap();
    let mut c = loaded.spec.build(0);
    let near = State::new(PI + 0.01, 0.0, 0.0, 0.0);
    assert_eq!(c.control(0.0, &State::zeros())[0], 0.0, "zero child far from the top");
    assert!(c.control(0.0, &near)[0].abs() > 0.1, "LQR near the top");
    // V(0.047) ≈ 78.6·0.047² ≈ 0.174: above ρ but below 1.1ρ, so it stays with the LQR
    let mid = State::new(PI + 0.047, 0.0, 0.0, 0.0);
    assert!(c.control(0.0, &mid)[0].abs() > 0.1);
    assert_eq!(c.control(0.0, &State::new(PI + 0.3, 0.0, 0.0, 0.0))[0], 0.0, "back to the first child");
    let e = load_err("type = \"combined\"\n[first]\ntype = \"zero\"\n[second]\ntype = \"zero\"\n[to_second]\ncondition = \"cost_to_go_below\"\nlevel = 1\nwrap = \"diff\"\n", Robot::Pendubot);
    assert!(e.contains("key `to_second.condition`: a cost-to-go condition needs an `lqr` child"), "{e}");
    let e = load_err("type = \"combined\"\n[first]\ntype = \"zero\"\n[second]\ntype = \"zero\"\nextra = 1\n[to_second]\ncondition = \"time_after\"\ntime = 1\n", Robot::Pendubot);
    assert!(e.contains("key `second.extra`: unknown key"), "{e}");
}

/// Random starts inside the shipped simulation estimate of the region of attraction
/// (`controllers/<robot>/lqr/roa.toml`, uniform in the ellipsoid `x̄ᵀ S x̄ < ρ`) end at the top.
#[test]
fn lqr_holds_from_random_states_inside_the_estimated_roa() {
    use rand::{Rng, SeedableRng};
    for robot in Robot::ALL {
        let (_, lqr) = load_lqr(&root().join(format!("controllers/{robot}/lqr.toml")), &ctx(robot)).unwrap();
        let roa: toml::Table =
            std::fs::read_to_string(root().join(format!("controllers/{robot}/lqr/roa.toml"))).unwrap().parse().unwrap();
        let rho = roa["rho"].as_float().unwrap();
        let l_inv_t = lqr.s.cholesky().unwrap().l().try_inverse().unwrap().transpose();
        let system = System::for_robot(v1_model(robot), robot);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..40 {
            let g = State::from_fn(|_, _| rng.sample::<f64, _>(rand_distr::StandardNormal));
            // uniform in the 4-ball: radius ∝ U^(1/4)
            let level = rho * rng.random::<f64>().sqrt();
            let x0 = lqr.goal + l_inv_t * (g / g.norm()) * level.sqrt();
            assert!(lqr.cost_to_go(&x0) < rho);
            let cfg = SimConfig { x0, ..SimConfig::leaderboard() };
            let mut c = lqr;
            let out = simulate(&system, &cfg, &mut c, 0, &mut ());
            assert!(
                out.divergence.is_none() && final_error_ok(&out.x_end),
                "{robot}: from {x0:?} ended at {:?}",
                out.x_end
            );
        }
    }
}
