//! TOML readers of the classical controller types: `lqr`, `combined` (and `tvlqr`). Every key is
//! documented in `docs/controllers.md`; errors name the file and the key.

use std::path::Path;

use super::combined::{CombinedSpec, Condition, ErrorWrap, Region};
use super::load::{read_child, BuiltSpec, ControllerError, DesignContext};
use super::lqr::{LqrSpec, LqrWeights, DEFAULT_COST_TO_GO_CUT, UPRIGHT};
use crate::model::ModelParams;
use crate::toml_reader::TableReader;
use crate::State;

/// The nominal model: the file named by `model` (relative to the controller file) or the
/// scenario's.
pub fn design_model(r: &mut TableReader<'_>, dir: &Path, ctx: &DesignContext) -> Result<ModelParams, ControllerError> {
    match r.opt_str("model")? {
        None => Ok(ctx.model),
        Some(m) => ModelParams::load(&dir.join(m)).map_err(|e| r.error("model", e.to_string()).into()),
    }
}

/// `key = [a, b, c, d]`: four numbers ≥ 0 (a diagonal weight matrix).
pub fn read_diagonal(r: &mut TableReader<'_>, key: &str) -> Result<Option<[f64; 4]>, ControllerError> {
    let Some(v) = r.opt_f64_array(key, Some(4))? else { return Ok(None) };
    if v.iter().any(|x| *x < 0.0) {
        return Err(r.error(key, format!("expected 4 numbers >= 0 (the diagonal), found {v:?}")).into());
    }
    Ok(Some([v[0], v[1], v[2], v[3]]))
}

/// `key = r`: a number > 0 (the weight `R = r·I₂`).
pub fn read_r(r: &mut TableReader<'_>, key: &str) -> Result<f64, ControllerError> {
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
pub fn read_lqr_weights(r: &mut TableReader<'_>) -> Result<LqrWeights, ControllerError> {
    let q = read_diagonal(r, "Q")?.ok_or_else(|| r.error("Q", "missing (expected 4 numbers, the diagonal of Q)"))?;
    let rr = read_r(r, "R")?;
    let cut = r.opt_f64("cost_to_go_cut")?.unwrap_or(DEFAULT_COST_TO_GO_CUT);
    let failure = r.opt_f64("failure_value")?.unwrap_or(f64::NAN);
    Ok(LqrWeights::diagonal(q, rr, cut, failure))
}

/// `type = "lqr"`: keys `model`, `goal`, `Q`, `R`, `cost_to_go_cut`, `failure_value`.
pub fn read_lqr(r: &mut TableReader<'_>, dir: &Path, ctx: &DesignContext) -> Result<LqrSpec, ControllerError> {
    let params = design_model(r, dir, ctx)?;
    let goal = read_goal(r)?;
    let w = read_lqr_weights(r)?;
    LqrSpec::design(&params, ctx.robot, goal, &w).map_err(|e| r.error("Q", format!("LQR design failed: {e}")).into())
}

/// `type = "combined"`: `[first]`, `[second]` (controller tables), `[to_second]` (required) and
/// `[to_first]` (optional; absent: one-way), `compute_both` (default false).
pub fn read_combined(r: &mut TableReader<'_>, dir: &Path, ctx: &DesignContext) -> Result<CombinedSpec, ControllerError> {
    let first = read_child(r, "first", dir, ctx)?;
    let second = read_child(r, "second", dir, ctx)?;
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
pub fn read_condition(c: &mut TableReader<'_>, children: [&BuiltSpec; 2]) -> Result<Condition, ControllerError> {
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
