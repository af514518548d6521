//! The two robots, [`Robot::Acrobot`] (only the elbow actuated) and [`Robot::Pendubot`] (only
//! the shoulder), and their names.

use std::fmt;
use std::str::FromStr;

use nalgebra::Matrix2;

/// Which joint is actuated. The robot, not the parameter file, decides the passive joint: it gets
/// no torque and a torque limit of 0 whatever the file says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Robot {
    /// Only joint 2 (elbow) actuated.
    Acrobot,
    /// Only joint 1 (shoulder) actuated.
    Pendubot,
}

impl Robot {
    /// Both robots, acrobot first.
    pub const ALL: [Robot; 2] = [Robot::Acrobot, Robot::Pendubot];

    /// Index (0 or 1) of the actuated joint.
    pub fn actuated_joint(self) -> usize {
        match self {
            Robot::Acrobot => 1,
            Robot::Pendubot => 0,
        }
    }

    /// The reduced actuation matrix `B`: `diag(0, 1)` acrobot, `diag(1, 0)` pendubot.
    pub fn actuation(self) -> Matrix2<f64> {
        match self {
            Robot::Acrobot => Matrix2::new(0.0, 0.0, 0.0, 1.0),
            Robot::Pendubot => Matrix2::new(1.0, 0.0, 0.0, 0.0),
        }
    }

    /// The lower-case name used in files, columns and on the command line: `acrobot` or
    /// `pendubot` (what [`FromStr`] accepts and `Display` prints).
    pub fn name(self) -> &'static str {
        match self {
            Robot::Acrobot => "acrobot",
            Robot::Pendubot => "pendubot",
        }
    }
}

impl fmt::Display for Robot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A robot name that is neither `acrobot` nor `pendubot`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown robot `{0}`: expected `acrobot` or `pendubot`")]
pub struct UnknownRobot(pub String);

/// For readers that report a key's problem as text.
impl From<UnknownRobot> for String {
    fn from(e: UnknownRobot) -> String {
        e.to_string()
    }
}

impl FromStr for Robot {
    type Err = UnknownRobot;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "acrobot" => Ok(Robot::Acrobot),
            "pendubot" => Ok(Robot::Pendubot),
            other => Err(UnknownRobot(other.to_string())),
        }
    }
}
