//! `report.toml`: what a report directory holds, for `dpbench site` (`docs/site.md`): the scenario,
//! score version, the rules the board page shows, per robot the geometry the animation draws and
//! the board's size and leader, and every file dpbench wrote there.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::score::Weights;

/// File name of the report description.
pub const REPORT_TOML: &str = "report.toml";

/// The contents of `report.toml`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ReportMeta {
    /// Scenario name (the report's folder on the site).
    pub scenario: String,
    /// Score version name (`v1`, `v2`, `v3`); the site's index groups boards by it.
    pub version: String,
    /// Scenario file the report was measured with; empty when unknown (`dpbench score` without one).
    #[serde(default)]
    pub source: String,
    /// `[name, text]` lines of the rules section, in order.
    #[serde(default)]
    pub rules: Vec<[String; 2]>,
    /// One entry per robot on the board.
    #[serde(default)]
    pub robots: Vec<RobotMeta>,
    /// Every file dpbench wrote into the report directory (relative, `/`-separated).
    #[serde(default)]
    pub files: Vec<String>,
}

/// What the site needs of one robot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RobotMeta {
    /// Robot key (`acrobot`).
    pub robot: String,
    /// Display name (`Acrobot`).
    #[serde(default)]
    pub title: String,
    /// Model file, empty when unknown.
    #[serde(default)]
    pub model: String,
    /// Link lengths (m); 0 when unknown (the animation then draws equal links).
    #[serde(default)]
    pub l1: f64,
    /// Link 2 length (m); 0 when unknown.
    #[serde(default)]
    pub l2: f64,
    /// Torque limit of the actuated joint (N·m); 0 when unknown.
    #[serde(default)]
    pub torque_limit: f64,
    /// The actuated joint, 1 (shoulder) or 2 (elbow).
    #[serde(default)]
    pub actuated_joint: usize,
    /// Controllers on the board, and the first-ranked one.
    #[serde(default)]
    pub controllers: usize,
    /// The first-ranked controller; empty when the board has none.
    #[serde(default)]
    pub leader: String,
}

/// Why `report.toml` could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MetaError {
    /// The file could not be read (not a regular file, unreadable).
    #[error("{path}: could not read ({source})")]
    Read {
        /// The `report.toml` path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not TOML of [`ReportMeta`]'s shape.
    #[error("{path}: not a dpbench report description: {message}")]
    Parse {
        /// The `report.toml` path.
        path: String,
        /// The TOML parser's message.
        message: String,
    },
}

impl ReportMeta {
    /// The rules a report without its scenario knows: that the rest is unknown.
    pub fn unknown_scenario_rules() -> Vec<[String; 2]> {
        vec![[
            "Scenario".to_string(),
            "unknown: this report was scored (`dpbench score`) without `--scenario`, so its models, simulation settings, start, criteria grids and success test are not known here".to_string(),
        ]]
    }

    /// Parse `dir/report.toml`.
    pub fn read(path: &Path) -> Result<ReportMeta, MetaError> {
        let p = path.display().to_string();
        let text =
            crate::io::read_input_to_string(path).map_err(|source| MetaError::Read { path: p.clone(), source })?;
        toml::from_str(&text).map_err(|e| MetaError::Parse { path: p, message: e.message().to_string() })
    }

    /// As TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// Rules lines for the score formulas and weights of `weights`.
pub fn score_rules(weights: &Weights) -> Vec<[String; 2]> {
    let mut rules = Vec::new();
    if let Some(stage) = weights.hardware {
        let formula = match stage.version().name() {
            "v1" => "1 − Σ weight · metric / norm",
            _ => "1 − mean of tanh(π · weight · metric / norm)",
        };
        for robot in ["acrobot", "pendubot"] {
            let r = weights.realai_for(robot);
            let terms: Vec<String> = r
                .weighted_metrics()
                .iter()
                .map(|m| format!("{} (weight {}, norm {})", m.header(), r.weights[m.index()], r.norms[m.index()]))
                .collect();
            rules.push([
                format!("RealAI score ({robot})"),
                format!("per experiment: {formula} over {}, 0 without a swing-up", terms.join("; ")),
            ]);
        }
        rules.push([
            "Swing-up".to_string(),
            "the end effector above 0.9 (l1 + l2) from the swing-up time to the end of the log, design C.1 / model 1.0 (l1 0.2 m, l2 0.3 m); a log ending before 9.9 s has none".to_string(),
        ]);
        return rules;
    }
    let robust: Vec<String> = weights.robustness_weights().iter().map(|(c, w)| format!("{c} {w}")).collect();
    rules.push([
        "Robustness score".to_string(),
        format!(
            "per criterion: the fraction of its runs that succeed; overall: the weighted mean of the criteria that ran, weights: {}",
            robust.join(", ")
        ),
    ]);
    let r = &weights.realai;
    let terms: Vec<String> = r
        .weighted_metrics()
        .iter()
        .map(|m| format!("{} (weight {}, norm {})", m.header(), r.weights[m.index()], r.norms[m.index()]))
        .collect();
    let formula = match weights.version.name() {
        "v1" => "RealAI = 1 − Σ weight · metric / norm over the metrics below, 0 without a swing-up",
        "v2" => "RealAI = 1 − mean of tanh(π · weight · metric / norm) over the metrics below, 0 without a swing-up",
        _ => "RealAI as docs/scores.md defines it for this version",
    };
    rules.push(["RealAI score".to_string(), format!("{formula}: {}", terms.join("; "))]);
    rules.push([
        "Combined score".to_string(),
        "½ (RealAI + overall robustness), the rule inferred from the seed paper's numbers".to_string(),
    ]);
    rules
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_toml() {
        let meta = ReportMeta {
            scenario: "smoke".into(),
            version: "v1".into(),
            source: "scenarios/smoke.toml".into(),
            rules: score_rules(&Weights::v1()),
            robots: vec![RobotMeta { robot: "acrobot".into(), l1: 0.2, l2: 0.3, ..Default::default() }],
            files: vec!["index.html".into()],
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(REPORT_TOML);
        std::fs::write(&path, meta.to_toml()).unwrap();
        assert_eq!(ReportMeta::read(&path).unwrap(), meta);
        assert!(meta.rules[1][1].starts_with("RealAI = 1 − Σ"));
        std::fs::write(&path, "scenario = 3").unwrap();
        assert!(ReportMeta::read(&path).unwrap_err().to_string().contains("not a dpbench report description"));
    }
}
