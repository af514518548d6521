//! `type = "sac_lqr"`: the seed paper's controller as run by the reference's v1 leaderboards
//! (`con_sac_lqr.py`; `docs/controllers.md`, `type = "sac_lqr"`) — an SB3 SAC policy swings up, an
//! LQR balances, switched by the combined controller on the LQR's cost-to-go `V = eᵀ S e`, `S` from the
//! LQR stage:
//!
//! * acrobot: one-way into LQR when `V < 1.5 ρ` with `e = wrap_top(x) − x*`;
//! * pendubot: into LQR when `V < ρ`, back to SAC when `V > 1.1 ρ` (hysteresis), with
//!   `e = wrap_diff(x − x*)`.
//!
//! `ρ` is the region-of-attraction level; by default the reference's hard-coded SOS value, which
//! holds only for the reference's LQR design, so the default is refused when the LQR stage's `S`
//! is another one. The policy runs every call of the SAC phase (500 Hz at the leaderboard's dt).

use std::path::Path;
use std::sync::Arc;

use nalgebra::Matrix4;

use super::combined::{Combined, CombinedSpec, Condition, ErrorWrap, Region};
use super::context::DesignContext;
use super::error::ControllerError;
use super::load_classical::read_lqr;
use super::lqr::LqrSpec;
use super::policy::SacPolicySpec;
use super::{Controller, ControllerSpec};
use crate::model::Robot;
use crate::toml_reader::TableReader;

/// The reference's SOS region-of-attraction level of the pendubot (A.0/2.0, Q diag(1.92, 1.92,
/// 0.3, 0.3), R 0.82), hard-coded in `leaderboard/pendubot/*_v1/con_sac_lqr.py`.
#[allow(clippy::excessive_precision, reason = "the digits as the reference's source writes them")]
pub const REFERENCE_RHO_PENDUBOT: f64 = 0.169_067_382_909_118_657_5;
/// The acrobot's (C.0/3.0, Q diag(0.97, 0.93, 0.39, 0.26), R 0.11), hard-coded in
/// `leaderboard/acrobot/*_v1/con_sac_lqr.py` (no stored RoA file has it; `docs/controllers.md`).
#[allow(clippy::excessive_precision, reason = "the digits as the reference's source writes them")]
pub const REFERENCE_RHO_ACROBOT: f64 = 0.234_985_351_657_800_323_2;

/// The `S` those levels belong to (upper triangles, rows listed; `docs/controllers.md`, reference
/// solutions under `type = "lqr"`).
const REFERENCE_S_PENDUBOT: [[f64; 4]; 4] = [
    [78.57934201124567, 56.53751913776947, 17.89996146741197, 8.073612858295814],
    [0.0, 43.62786774581156, 13.06971194928728, 6.041705515910111],
    [0.0, 0.0, 4.125964000971944, 1.864116086667296],
    [0.0, 0.0, 0.0, 0.8609202333737846],
];
const REFERENCE_S_ACROBOT: [[f64; 4]; 4] = [
    [977.0536750948697, 441.2387317512778, 199.0562043567418, 101.8948893750672],
    [0.0, 199.9223464452055, 89.9590046922645, 46.0528032453164],
    [0.0, 0.0, 40.5938111396686, 20.7791243002144],
    [0.0, 0.0, 0.0, 10.6379394779002],
];

/// The recorded source of the default level.
pub const REFERENCE_RHO_SOURCE: &str =
    "reference SOS estimate hard-coded in the v1 leaderboard con_sac_lqr.py (docs/controllers.md, type = \"sac_lqr\")";

/// The reference's default `ρ` for `robot` and the `S` it was computed for.
pub(crate) fn reference_rho(robot: Robot) -> (f64, Matrix4<f64>) {
    let (rho, s) = match robot {
        Robot::Pendubot => (REFERENCE_RHO_PENDUBOT, REFERENCE_S_PENDUBOT),
        Robot::Acrobot => (REFERENCE_RHO_ACROBOT, REFERENCE_S_ACROBOT),
    };
    (rho, Matrix4::from_fn(|i, j| s[i.min(j)][i.max(j)]))
}

/// The reference's switching rule of each robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Switching {
    /// Into LQR when `V < enter·ρ`; never back.
    OneWay {
        /// Entry level as a multiple of `ρ`.
        enter: f64,
        /// How the error `e` of `V = eᵀ S e` is formed.
        wrap: ErrorWrap,
    },
    /// Into LQR when `V < enter·ρ`, back to SAC when `V > leave·ρ`.
    Hysteresis {
        /// Entry level as a multiple of `ρ`.
        enter: f64,
        /// Exit level as a multiple of `ρ` (above `enter`: the hysteresis band).
        leave: f64,
        /// How the error `e` of `V = eᵀ S e` is formed.
        wrap: ErrorWrap,
    },
}

impl Switching {
    /// Acrobot: one-way at 1.5ρ on `wrap_top(x) − x*`; pendubot: ρ / 1.1ρ on `wrap_diff(x − x*)`.
    pub fn for_robot(robot: Robot) -> Self {
        match robot {
            Robot::Acrobot => Switching::OneWay { enter: 1.5, wrap: ErrorWrap::Top },
            Robot::Pendubot => Switching::Hysteresis { enter: 1.0, leave: 1.1, wrap: ErrorWrap::Diff },
        }
    }
}

/// A loaded SAC+LQR controller.
#[derive(Debug, Clone)]
pub struct SacLqrSpec {
    /// The swing-up policy (child 0, active at the start).
    pub policy: SacPolicySpec,
    /// The balancing LQR (child 1); its `S` and goal define `V`.
    pub lqr: LqrSpec,
    /// The region-of-attraction level `ρ` the switching levels are multiples of.
    pub rho: f64,
    /// Where `rho` comes from (recorded with the controller).
    pub rho_source: String,
    /// The robot's switching rule ([`Switching::for_robot`] of the policy's robot).
    pub switching: Switching,
    combined: CombinedSpec,
}

impl SacLqrSpec {
    /// SAC first, LQR second, switched by the robot's rule on the LQR's `S` and goal.
    pub fn new(policy: SacPolicySpec, lqr: LqrSpec, rho: f64, rho_source: String) -> Self {
        let switching = Switching::for_robot(policy.robot);
        let region = |level: f64, wrap: ErrorWrap| Region::CostToGo { s: lqr.s, goal: lqr.goal, level, wrap };
        let (sac, stage): (Arc<dyn ControllerSpec>, Arc<dyn ControllerSpec>) =
            (Arc::new(policy.clone()), Arc::new(lqr));
        let combined = match switching {
            Switching::OneWay { enter, wrap } => {
                CombinedSpec::one_way(sac, stage, Condition::Inside(region(enter * rho, wrap)))
            }
            Switching::Hysteresis { enter, leave, wrap } => CombinedSpec::two_way(
                sac,
                stage,
                Condition::Inside(region(enter * rho, wrap)),
                Condition::Outside(region(leave * rho, wrap)),
            ),
        };
        SacLqrSpec { policy, lqr, rho, rho_source, switching, combined }
    }

    /// A fresh instance (child 0 SAC, child 1 LQR), with its switch state inspectable.
    pub fn instance(&self, seed: u64) -> Combined {
        self.combined.instance(seed)
    }
}

impl ControllerSpec for SacLqrSpec {
    fn build(&self, seed: u64) -> Box<dyn Controller> {
        Box::new(self.instance(seed))
    }
    fn draws_from_seed(&self) -> bool {
        self.policy.draws_from_seed()
    }
}

/// Keys: the policy keys of `type = "sac"` (`policy`, `actions`, `torque_scale`,
/// `velocity_scale`), `[lqr]` (the keys of `type = "lqr"` without `type`), and the level, one of:
/// `rho` with `rho_source`; `rho_file` (a `dpbench roa` output, whose `S` must be the LQR stage's);
/// or nothing (the reference's value, allowed only when the LQR stage's `S` is the reference's).
#[allow(clippy::neg_cmp_op_on_partial_ord, reason = "written so that NaN fails the test too")]
pub fn read_sac_lqr(r: &mut TableReader<'_>, dir: &Path, ctx: &DesignContext) -> Result<SacLqrSpec, ControllerError> {
    let policy = SacPolicySpec::from_toml(r, dir, ctx.robot, ctx.sim.dt)?;
    let mut t = r
        .opt_table("lqr")?
        .ok_or_else(|| r.error("lqr", "missing (expected the LQR stage: Q, R, cost_to_go_cut, ...)"))?;
    let lqr = read_lqr(&mut t, dir, ctx)?;
    t.finish()?;
    let rho = r.opt_f64("rho")?;
    let source = r.opt_str("rho_source")?;
    let file = r.opt_str("rho_file")?;
    let (rho, source) = match (rho, source, file) {
        (None, None, Some(f)) => read_rho_file(&dir.join(f), &lqr.s).map_err(|e| r.error("rho_file", e))?,
        (_, _, Some(_)) => {
            return Err(r.error("rho_file", "give either `rho_file` or `rho` with `rho_source`, not both").into());
        }
        (Some(rho), Some(source), None) => {
            if !(rho > 0.0) {
                return Err(r.error("rho", format!("expected a number > 0, found {rho}")).into());
            }
            if source.trim().is_empty() {
                return Err(r
                    .error(
                        "rho_source",
                        "expected where rho comes from (e.g. the `dpbench roa` command), found an empty string",
                    )
                    .into());
            }
            (rho, source.to_string())
        }
        (Some(_), None, None) => return Err(r.error("rho_source", "missing: say where `rho` comes from").into()),
        (None, Some(_), None) => return Err(r.error("rho", "missing: `rho_source` is given without `rho`").into()),
        (None, None, None) => {
            let (rho, s_ref) = reference_rho(ctx.robot);
            if !same_s(&lqr.s, &s_ref) {
                return Err(r
                    .error(
                        "rho",
                        format!(
                            "missing; the default (the reference's {} value {rho}) belongs to the reference's LQR design, \
                             and this [lqr] stage has another S (S11 = {:.6}, the reference's {:.6}): give `rho` and `rho_source`, or `rho_file`",
                            ctx.robot,
                            lqr.s[(0, 0)],
                            s_ref[(0, 0)]
                        ),
                    )
                    .into());
            }
            (rho, REFERENCE_RHO_SOURCE.to_string())
        }
    };
    Ok(SacLqrSpec::new(policy, lqr, rho, source))
}

/// Equal to 1e-6 relative per entry.
fn same_s(a: &Matrix4<f64>, b: &Matrix4<f64>) -> bool {
    (0..16).all(|k| (a[k] - b[k]).abs() <= 1e-6 * b[k].abs())
}

/// A `rho_file` that cannot give the level; names the file and the key.
#[derive(Debug, thiserror::Error)]
pub enum RhoFileError {
    /// The file cannot be read or is not valid TOML.
    #[error(transparent)]
    Read(#[from] crate::toml_reader::KeyError),
    /// No `rho` key, or one that is not a number (an integer such as `1` is taken as a float).
    #[error("{file}: key `rho`: missing or not a number")]
    MissingRho {
        /// The `rho_file`, as given.
        file: String,
    },
    /// `rho` is not a finite number > 0.
    #[error("{file}: key `rho`: expected a number > 0, found {rho}")]
    BadRho {
        /// The `rho_file`, as given.
        file: String,
        /// The value read.
        rho: f64,
    },
    /// No `command` string (the command that produced the file, recorded as the level's source).
    #[error("{file}: key `command`: missing (expected a string)")]
    MissingCommand {
        /// The `rho_file`, as given.
        file: String,
    },
    /// `S` is missing or not 4 arrays of 4 numbers.
    #[error("{file}: key `S`: missing or not 4 rows of 4 numbers")]
    BadS {
        /// The `rho_file`, as given.
        file: String,
    },
    /// The file's `S` differs from the `[lqr]` stage's by more than 1e-6 relative in some entry.
    #[error("{file}: its S (S11 = {file_s11:.6}) is not the [lqr] stage's (S11 = {s11:.6}): the level belongs to another LQR design")]
    OtherS {
        /// The `rho_file`, as given.
        file: String,
        /// `S11` of the file's `S`.
        file_s11: f64,
        /// `S11` of the `[lqr]` stage's `S`.
        s11: f64,
    },
}

impl From<RhoFileError> for String {
    fn from(e: RhoFileError) -> String {
        e.to_string()
    }
}

/// `rho`, `S` (4 rows of 4) and `command` of a `dpbench roa` output file; its `S` must be `s`.
/// The recorded source names the file and the command.
fn read_rho_file(path: &Path, s: &Matrix4<f64>) -> Result<(f64, String), RhoFileError> {
    let name = path.display();
    let file = || name.to_string();
    let table = crate::toml_reader::read_table(path)?;
    let rho = table
        .get("rho")
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|k| k as f64)))
        .ok_or_else(|| RhoFileError::MissingRho { file: file() })?;
    if !(rho > 0.0 && rho.is_finite()) {
        return Err(RhoFileError::BadRho { file: file(), rho });
    }
    let command =
        table.get("command").and_then(|v| v.as_str()).ok_or_else(|| RhoFileError::MissingCommand { file: file() })?;
    let rows = table.get("S").and_then(|v| v.as_array()).filter(|a| a.len() == 4);
    let file_s = rows.and_then(|rows| {
        let mut m = Matrix4::zeros();
        for (i, row) in rows.iter().enumerate() {
            let row = row.as_array().filter(|r| r.len() == 4)?;
            for (j, v) in row.iter().enumerate() {
                m[(i, j)] = v.as_float().or_else(|| v.as_integer().map(|k| k as f64))?;
            }
        }
        Some(m)
    });
    let file_s = file_s.ok_or_else(|| RhoFileError::BadS { file: file() })?;
    if !same_s(s, &file_s) {
        return Err(RhoFileError::OtherS { file: file(), file_s11: file_s[(0, 0)], s11: s[(0, 0)] });
    }
    Ok((rho, format!("dpbench roa output {name} ({command})")))
}
