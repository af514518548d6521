//! TOML readers of the classical controller types: `lqr`, `tvlqr`, `combined`. Every key is
//! documented in `docs/controllers.md`; errors name the file and the key.

use std::path::Path;
use std::sync::Arc;

use nalgebra::{Matrix2, Matrix4};

use super::combined::{CombinedSpec, Condition, ErrorWrap, Region};
use super::context::{BuiltSpec, ControllerTypes, DesignContext};
use super::error::ControllerError;
use super::lqr::{LqrSpec, LqrWeights, DEFAULT_COST_TO_GO_CUT, UPRIGHT};
use super::trajectory::Trajectory;
use super::tvlqr::{TvlqrSpec, TvlqrWeights, NUM_BREAK};
use super::ControllerSpec;
use crate::model::ModelParams;
use crate::toml_reader::TableReader;
use crate::State;

/// The nominal model: the file named by `model` (relative to the controller file) or the
/// scenario's.
pub(super) fn design_model(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
) -> Result<ModelParams, ControllerError> {
    match r.opt_str("model")? {
        None => Ok(ctx.model),
        Some(m) => ModelParams::load(&dir.join(m)).map_err(|e| r.error("model", e.to_string()).into()),
    }
}

/// `key = [a, b, c, d]`: four numbers ≥ 0 (a diagonal weight matrix).
pub(super) fn read_diagonal(r: &mut TableReader<'_>, key: &str) -> Result<Option<[f64; 4]>, ControllerError> {
    let Some(v) = r.opt_f64_array(key, Some(4))? else { return Ok(None) };
    if v.iter().any(|x| *x < 0.0) {
        return Err(r.error(key, format!("expected 4 numbers >= 0 (the diagonal), found {v:?}")).into());
    }
    Ok(Some([v[0], v[1], v[2], v[3]]))
}

/// `key = r`: a number > 0 (the weight `R = r·I₂`).
#[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
pub(super) fn read_r(r: &mut TableReader<'_>, key: &str) -> Result<f64, ControllerError> {
    let v = r.f64(key)?;
    if !(v > 0.0) {
        return Err(r.error(key, format!("expected a number > 0, found {v}")).into());
    }
    Ok(v)
}

/// `key = [q1, q2, dq1, dq2]` (default: upright).
fn read_goal(r: &mut TableReader<'_>) -> Result<State, ControllerError> {
    Ok(r.opt_f64_array("goal", Some(4))?.map_or(UPRIGHT, |g| State::new(g[0], g[1], g[2], g[3])))
}

/// LQR weights: `Q` (4 numbers, required), `R` (required), `cost_to_go_cut` (default 15),
/// `failure_value` (default NaN, the reference's).
pub(super) fn read_lqr_weights(r: &mut TableReader<'_>) -> Result<LqrWeights, ControllerError> {
    let q = read_diagonal(r, "Q")?.ok_or_else(|| r.error("Q", "missing (expected 4 numbers, the diagonal of Q)"))?;
    let rr = read_r(r, "R")?;
    let cut = r.opt_f64("cost_to_go_cut")?.unwrap_or(DEFAULT_COST_TO_GO_CUT);
    let failure = r.opt_f64("failure_value")?.unwrap_or(f64::NAN);
    Ok(LqrWeights::diagonal(q, rr, cut, failure))
}

/// `type = "lqr"`: keys `model`, `goal`, `Q`, `R`, `cost_to_go_cut`, `failure_value`.
pub(super) fn read_lqr(r: &mut TableReader<'_>, dir: &Path, ctx: &DesignContext) -> Result<LqrSpec, ControllerError> {
    let params = design_model(r, dir, ctx)?;
    let goal = read_goal(r)?;
    let w = read_lqr_weights(r)?;
    LqrSpec::design(&params, ctx.robot, goal, &w).map_err(|e| r.error("Q", format!("LQR design failed: {e}")).into())
}

/// `type = "combined"`: `[first]`, `[second]` (controller tables), `[to_second]` (required) and
/// `[to_first]` (optional; absent: one-way), `compute_both` (default false). The children are
/// read through `types`.
pub(super) fn read_combined(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
    types: &ControllerTypes,
) -> Result<CombinedSpec, ControllerError> {
    let first = types.read_child(r, "first", dir, ctx)?;
    let second = types.read_child(r, "second", dir, ctx)?;
    let children = [&first, &second];
    let to_second = match r.opt_table("to_second")? {
        None => return Err(r.error("to_second", "missing (expected a condition table)").into()),
        Some(mut c) => {
            let cond = read_condition(&mut c, children)?;
            c.finish()?;
            cond
        }
    };
    let to_first = match r.opt_table("to_first")? {
        None => Condition::Never,
        Some(mut c) => {
            let cond = read_condition(&mut c, children)?;
            c.finish()?;
            cond
        }
    };
    let compute_both = r.opt_bool("compute_both")?.unwrap_or(false);
    Ok(CombinedSpec { first: first.spec.clone(), second: second.spec.clone(), to_second, to_first, compute_both })
}

/// A switching condition table: `condition = "cost_to_go_below" | "cost_to_go_above" | "in_box" |
/// "outside_box" | "time_after"`, with `level` (cost-to-go), `eps` (box), `time` (s), `wrap`
/// (`top`, `diff`, `diff_of_state`, `lqr`; required for region conditions), `goal` (default
/// upright) and `s_from = "first" | "second"` (whose LQR `S` the cost-to-go uses; default: the
/// LQR child).
pub(super) fn read_condition(c: &mut TableReader<'_>, children: [&BuiltSpec; 2]) -> Result<Condition, ControllerError> {
    let kind = c.str("condition")?;
    let wrap = |c: &mut TableReader<'_>| -> Result<ErrorWrap, ControllerError> {
        let w = c.str("wrap")?;
        w.parse::<ErrorWrap>().map_err(|e| c.error("wrap", e).into())
    };
    Ok(match kind {
        "cost_to_go_below" | "cost_to_go_above" => {
            let level = c.f64("level")?;
            let wrap = wrap(c)?;
            let goal = read_goal(c)?;
            let lqr = match c.opt_str("s_from")? {
                Some("first") => children[0].lqr,
                Some("second") => children[1].lqr,
                Some(other) => return Err(c.error("s_from", format!("expected `first` or `second`, found `{other}`")).into()),
                None => match (children[0].lqr, children[1].lqr) {
                    (Some(_), Some(_)) => {
                        return Err(c.error("s_from", "both children are LQRs: say whose S the cost-to-go uses").into())
                    }
                    (a, b) => a.or(b),
                },
            };
            let lqr = lqr.ok_or_else(|| c.error("condition", "a cost-to-go condition needs an `lqr` child (its S)"))?;
            let region = Region::CostToGo { s: lqr.s, goal, level, wrap };
            if kind == "cost_to_go_below" {
                Condition::Inside(region)
            } else {
                Condition::Outside(region)
            }
        }
        "in_box" | "outside_box" => {
            let eps = read_diagonal(c, "eps")?.ok_or_else(|| c.error("eps", "missing (expected 4 numbers >= 0)"))?;
            let wrap = wrap(c)?;
            let goal = read_goal(c)?;
            let region = Region::Box { goal, eps, wrap };
            if kind == "in_box" {
                Condition::Inside(region)
            } else {
                Condition::Outside(region)
            }
        }
        "time_after" => Condition::After(c.f64("time")?),
        other => {
            return Err(c
                .error(
                    "condition",
                    format!("unknown condition `{other}`; expected cost_to_go_below, cost_to_go_above, in_box, outside_box or time_after"),
                )
                .into())
        }
    })
}

/// `type = "tvlqr"`: `trajectory` (reference-format CSV, required), `model`, `Q` (default
/// (4, 4, 0.1, 0.1)), `R` (default 2), `Qf` (4 numbers, or `"lqr"`: the `S` of the LQR stage;
/// default `Q`), `num_break` (default 40), and the optional `[lqr]` stage (`Q`, `R`,
/// `cost_to_go_cut`, `failure_value`, `goal`, and `switch_box`, required: switch once to the LQR
/// when `max_i(|wrap_top(x)_i − x*_i| − ε_i) ≤ 0`). Without `[lqr]` the TVLQR holds its final
/// reference and gains after the trajectory.
pub(super) fn read_tvlqr(
    r: &mut TableReader<'_>,
    dir: &Path,
    ctx: &DesignContext,
) -> Result<Arc<dyn ControllerSpec>, ControllerError> {
    let params = design_model(r, dir, ctx)?;
    let traj_path = dir.join(r.str("trajectory")?);
    let traj = Trajectory::load(&traj_path).map_err(|e| r.error("trajectory", e))?;
    let q = read_diagonal(r, "Q")?.unwrap_or([4.0, 4.0, 0.1, 0.1]);
    let rr = if r.has("R") { read_r(r, "R")? } else { 2.0 };
    let num_break = match r.opt_u64("num_break")? {
        None => NUM_BREAK,
        Some(0) => return Err(r.error("num_break", "expected an integer >= 1").into()),
        Some(n) => n as usize,
    };
    let lqr = match r.opt_table("lqr")? {
        None => None,
        Some(mut l) => {
            let goal = read_goal(&mut l)?;
            let w = read_lqr_weights(&mut l)?;
            let eps = read_diagonal(&mut l, "switch_box")?.ok_or_else(|| {
                l.error("switch_box", "missing (expected 4 numbers: the box around the top that starts the LQR)")
            })?;
            let spec = LqrSpec::design(&params, ctx.robot, goal, &w)
                .map_err(|e| l.error("Q", format!("LQR design failed: {e}")))?;
            l.finish()?;
            Some((spec, eps))
        }
    };
    let qf = match r.table().get("Qf") {
        Some(toml::Value::String(_)) => match r.str("Qf")? {
            "lqr" => match &lqr {
                Some((l, _)) => l.s,
                None => return Err(r.error("Qf", "`lqr` needs an [lqr] stage").into()),
            },
            other => return Err(r.error("Qf", format!("expected 4 numbers or \"lqr\", found \"{other}\"")).into()),
        },
        _ => Matrix4::from_diagonal(&State::from(read_diagonal(r, "Qf")?.unwrap_or(q))),
    };
    let w = TvlqrWeights { q: Matrix4::from_diagonal(&State::from(q)), r: Matrix2::identity() * rr, qf };
    let tvlqr = TvlqrSpec::design(&params, ctx.robot, &traj, &w, num_break).map_err(|e| r.error("trajectory", e))?;
    Ok(match lqr {
        None => Arc::new(tvlqr),
        Some((l, eps)) => Arc::new(switch_to_lqr_in_box(Arc::new(tvlqr), l, eps)),
    })
}

/// A one-way switch to an LQR stage inside a box around its goal `x*` (the stage's stored goal),
/// as the reference's TVLQR+LQR controllers do: `max_i(|wrap_top(x)_i − x*_i| − ε_i) ≤ 0`.
pub(super) fn switch_to_lqr_in_box(first: Arc<dyn ControllerSpec>, lqr: LqrSpec, eps: [f64; 4]) -> CombinedSpec {
    let region = Region::Box { goal: lqr.goal, eps, wrap: ErrorWrap::Top };
    CombinedSpec::one_way(first, Arc::new(lqr), Condition::Inside(region))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelParams, Robot};
    use crate::sim::Controller;

    /// The switch box is centred on the LQR stage's goal, not on the upright state.
    #[test]
    fn switch_box_is_centred_on_the_lqr_goal() {
        let params = ModelParams::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/models/design_C.1_model_1.0_leaderboard.toml"),
        )
        .unwrap();
        let w = LqrWeights::diagonal([1.0; 4], 1.0, 1e9, 0.0);
        let design = |goal| LqrSpec::design(&params, Robot::Acrobot, goal, &w).unwrap();
        let eps = [0.05, 0.05, 0.1, 0.1];
        let near = |g: State| State::new(g[0] + 0.01, g[1] - 0.01, 0.05, -0.05);
        for goal in [State::new(0.0, 0.0, 0.0, 0.0), State::new(2.0, 0.5, 0.0, 0.0), UPRIGHT] {
            let spec = switch_to_lqr_in_box(Arc::new(design(UPRIGHT)), design(goal), eps);
            let mut c = spec.instance(0);
            c.control(0.0, &near(goal));
            assert_eq!(c.active(), 1, "switches near the goal {goal:?}");
            if goal != UPRIGHT {
                let mut c = spec.instance(0);
                c.control(0.0, &near(UPRIGHT));
                assert_eq!(c.active(), 0, "does not switch near the top for the goal {goal:?}");
            }
        }
    }
}
