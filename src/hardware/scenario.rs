//! A hardware scenario file (`docs/hardware.md`): the score version, a `[hardware]` table naming
//! the stage, and per robot the logs folder in place of controllers, so that `dpbench run` scores
//! logs into a report like any scenario's. Unknown keys are rejected; every error names the file
//! and the key.

use std::path::{Path, PathBuf};

use crate::model::Robot;
use crate::schema::{HardwareStage, ScoreVersion};
use crate::score::Weights;
use crate::toml_reader::{read_table, KeyError, TableReader};

/// A loaded hardware scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareScenario {
    /// The scenario file, as given.
    pub path: PathBuf,
    /// The real-robot stage (`[hardware] stage`), whose weights and normalisations score the logs.
    pub stage: HardwareStage,
    /// Seed of the intervals' bootstrap (default 0).
    pub seed: u64,
    /// `[statistics] resamples` (default: the bootstrap's).
    pub resamples: Option<usize>,
    /// `(robot, logs folder)` in file order, the folder relative to the scenario file's.
    pub robots: Vec<(Robot, PathBuf)>,
}

impl HardwareScenario {
    /// Whether a scenario file has a `[hardware]` table (an unreadable file is left to the loader).
    pub fn is_hardware(path: &Path) -> bool {
        read_table(path).is_ok_and(|t| t.contains_key("hardware"))
    }

    /// The stage's weights with the scenario's bootstrap seed and resamples.
    pub fn weights(&self) -> Weights {
        let mut w = Weights::hardware(self.stage);
        w.bootstrap.seed = self.seed;
        w.bootstrap.resamples = self.resamples.unwrap_or(w.bootstrap.resamples);
        w
    }

    /// Load and check a hardware scenario: `version` must be the stage's, each robot listed once with
    /// an existing `logs` folder and no `controllers`; unknown keys are errors naming the file and key.
    pub fn load(path: &Path) -> Result<HardwareScenario, KeyError> {
        let table = read_table(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut r = TableReader::new(path.display().to_string(), &table);
        let version = r.str("version")?;
        let version = ScoreVersion::parse(version).map_err(|e| r.error("version", e.to_string()))?;
        let seed = r.opt_u64("seed")?.unwrap_or(0);
        let mut h = r.opt_table("hardware")?.ok_or_else(|| r.error("hardware", "missing"))?;
        let stage = HardwareStage::parse(h.str("stage")?).map_err(|e| h.error("stage", e.to_string()))?;
        h.finish()?;
        if stage.version() != version {
            return Err(r.error(
                "version",
                format!("stage `{stage}` scores with {}, the file says {version}", stage.version()),
            ));
        }
        let mut resamples = None;
        if let Some(mut s) = r.opt_table("statistics")? {
            match s.opt_u64("resamples")? {
                Some(0) => return Err(s.error("resamples", "expected an integer >= 1")),
                n => resamples = n.map(|n| n as usize),
            }
            s.finish()?;
        }
        let Some(toml::Value::Array(items)) = r.raw("robots") else {
            return Err(r.error("robots", "missing (expected [[robots]] tables with `robot` and `logs`)"));
        };
        let mut robots: Vec<(Robot, PathBuf)> = Vec::new();
        for (i, item) in items.iter().enumerate() {
            let key = format!("robots[{i}]");
            let toml::Value::Table(t) = item else { return Err(r.error(&key, "expected a table")) };
            let mut t = TableReader::new(r.file.clone(), t);
            t.prefix = key;
            let robot: Robot = t.str("robot")?.parse().map_err(|e: crate::model::UnknownRobot| t.error("robot", e))?;
            if robots.iter().any(|(o, _)| *o == robot) {
                return Err(t.error("robot", format!("{robot} listed twice")));
            }
            if t.has("controllers") {
                return Err(t.error("controllers", "a hardware scenario names `logs` (a folder), not controllers"));
            }
            let logs = dir.join(t.str("logs")?);
            if !logs.is_dir() {
                return Err(t.error("logs", format!("`{}` is not a folder", logs.display())));
            }
            t.finish()?;
            robots.push((robot, logs));
        }
        r.finish()?;
        Ok(HardwareScenario { path: path.to_path_buf(), stage, seed, resamples, robots })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_and_rejects_with_file_and_key() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("logs")).unwrap();
        let p = dir.path().join("hw.toml");
        let write = |s: &str| std::fs::write(&p, s).unwrap();
        write("version = \"v2\"\n[hardware]\nstage = \"real_hardware_v2\"\n[[robots]]\nrobot = \"acrobot\"\nlogs = \"logs\"\n");
        assert!(HardwareScenario::is_hardware(&p));
        let s = HardwareScenario::load(&p).unwrap();
        assert_eq!((s.stage, s.seed, s.robots.len()), (HardwareStage::V2, 0, 1));
        let err = |text: &str| {
            write(text);
            HardwareScenario::load(&p).unwrap_err().to_string()
        };
        let e = err("version = \"v1\"\n[hardware]\nstage = \"real_hardware_v2\"\n[[robots]]\nrobot = \"acrobot\"\nlogs = \"logs\"\n");
        assert!(e.contains("key `version`") && e.contains("scores with v2"), "{e}");
        let e = err("version = \"v2\"\n[hardware]\nstage = \"real_hardware_v2\"\n[[robots]]\nrobot = \"acrobot\"\nlogs = \"nope\"\n");
        assert!(e.contains("robots[0].logs") && e.contains("is not a folder"), "{e}");
        let e = err("version = \"v2\"\n[hardware]\nstage = \"real\"\n");
        assert!(e.contains("hardware.stage") && e.contains("unknown hardware stage"), "{e}");
        let e = err("version = \"v2\"\n[hardware]\nstage = \"real_hardware_v2\"\n[[robots]]\nrobot = \"acrobot\"\nlogs = \"logs\"\ncontrollers = []\n");
        assert!(e.contains("robots[0].controllers"), "{e}");
    }
}
