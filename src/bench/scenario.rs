//! Scenario files: data only, validated strictly (docs/formats.md).

use std::path::{Path, PathBuf};

use super::criterion::{NoiseMode, PulseSettings};
use super::resets::ScenarioResets;
use super::{variation, Criterion, CriterionKind, Grid};
use crate::control::{load_controller, DesignContext, LoadedController};
use crate::model::{ModelParams, Robot};
use crate::score::{bootstrap, Bootstrap, ScoreVersion, Weights};
use crate::sim::success::{Check, SuccessTest};
use crate::sim::{DelayMode, Integrator, PassiveJoint, ResetSchedule, ResetSource, SimConfig};
use crate::toml_reader::{read_table, KeyError, TableReader};
use crate::State;

/// One robot of a scenario: its nominal model and its controllers (built on that model).
#[derive(Debug, Clone)]
pub struct RobotEntry {
    /// Acrobot or pendubot (`robot`).
    pub robot: Robot,
    /// The model file (`model`), resolved against the scenario's folder.
    pub model_path: PathBuf,
    /// The nominal model, which every controller designs on and criteria other than `model` simulate.
    pub model: ModelParams,
    /// The controllers of `controllers` and `optional_controllers`, in the order listed (the matches
    /// of a glob pattern sorted by path), each with a name unique for this robot.
    pub controllers: Vec<LoadedController>,
    /// The robot's own fixed reset schedule (`resets_source`), overriding `[resets] source`.
    pub reset_source: Option<(ResetSource, ResetSchedule)>,
}

/// A loaded, validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// File stem.
    pub name: String,
    /// The scenario file, as given.
    pub path: PathBuf,
    /// The score version (`version`): what is run and how it is scored.
    pub version: ScoreVersion,
    /// The scenario seed (`seed`), from which every run seed is derived ([`crate::bench::run_seed`]).
    pub seed: u64,
    /// Simulation settings (no imperfection).
    pub sim: SimConfig,
    /// `[simulation] passive_joint`: what happens to torque on the passive joint outside resets.
    pub passive_joint: PassiveJoint,
    /// The success test (`[success]` over the version's default; v3 uses only its goal).
    pub success: SuccessTest,
    /// The `[[robots]]` tables in file order, each robot at most once.
    pub robots: Vec<RobotEntry>,
    /// The `[criteria]` tables present, in the fixed order model, measurement noise, torque noise,
    /// responsiveness, delay, perturbation (empty in v3).
    pub criteria: Vec<Criterion>,
    /// The top-level `repetitions` (default 10): of the noise criteria, and v3's number of reset
    /// schedules per robot and controller.
    pub repetitions: usize,
    /// `[resets]`: applied to every run (required in v3).
    pub resets: Option<ScenarioResets>,
    /// Score weights: the version's, with the robustness weights of `[scores] weights` if given,
    /// and the bootstrap of `[statistics]` seeded with the scenario seed.
    pub weights: Weights,
}

/// Error loading a scenario: one line naming the file and the key.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file (or a controller file's `robots`, read to match glob patterns) is unreadable,
    /// not TOML, or has a missing, mistyped, invalid or unknown key.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// A robot's model file could not be loaded.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// A controller file could not be loaded: a bad key (a design that fails on the model included) or a
    /// `replay` controller's unreadable torque table.
    #[error(transparent)]
    Controller(#[from] crate::control::ControllerError),
}

impl Scenario {
    /// Load a scenario; external controllers log their stderr to dpbench's own.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        Self::load_with_logs(path, None)
    }

    /// Load a scenario whose external controllers log their stderr into `log_dir`.
    pub fn load_with_logs(path: &Path, log_dir: Option<&Path>) -> Result<Scenario, ScenarioError> {
        let table = read_table(path)?;
        let file = path.display().to_string();
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut r = TableReader::new(file.clone(), &table);
        let version_key = r.str("version")?;
        let version = ScoreVersion::parse(version_key).map_err(|e| r.error("version", e.to_string()))?;
        let seed = r.opt_u64("seed")?.ok_or_else(|| r.error("seed", "missing (expected a non-negative integer)"))?;
        let repetitions = r.opt_u64("repetitions")?.unwrap_or(10) as usize;
        if repetitions == 0 {
            return Err(r.error("repetitions", "expected an integer >= 1").into());
        }
        let (sim, passive_joint) = read_simulation(&mut r)?;
        let success = read_success(&mut r, version)?;
        let criteria = match r.opt_table("criteria")? {
            None => Vec::new(),
            Some(c) => read_criteria(c, repetitions)?,
        };
        let resets = match r.opt_table("resets")? {
            None => None,
            Some(t) => Some(ScenarioResets::read(t, dir, sim.t_final)?),
        };
        let v3 = version == ScoreVersion::V3;
        if v3 {
            if !criteria.is_empty() {
                return Err(r
                    .error(
                        "criteria",
                        "a v3 scenario has no robustness criteria (it scores uptime over reset schedules)",
                    )
                    .into());
            }
            match &resets {
                None => return Err(r.error("resets", "missing (a v3 scenario needs a [resets] table)").into()),
                Some(ScenarioResets { fixed: Some((source, _)), .. }) if repetitions > 1 => {
                    return Err(r
                        .error(
                            "resets.source",
                            format!(
                                "`{source}` gives the same schedule for every repetition; set repetitions = 1 \
                                 (or leave `source` out for a seeded draw per repetition)"
                            ),
                        )
                        .into())
                }
                Some(_) => {}
            }
        }
        let mut weights = Weights::for_version(version);
        if let Some(mut s) = r.opt_table("scores")? {
            if let Some(w) = s.opt_table("weights")? {
                if v3 {
                    return Err(s.error("weights", "v3 has no robustness criteria to weight").into());
                }
                weights = read_weights(w, weights)?;
            }
            s.finish()?;
        }
        weights.bootstrap = Bootstrap { resamples: bootstrap::DEFAULT_RESAMPLES, seed };
        if let Some(mut s) = r.opt_table("statistics")? {
            match s.opt_u64("resamples")? {
                None => {}
                Some(0) => return Err(s.error("resamples", "expected an integer >= 1").into()),
                Some(n) => weights.bootstrap.resamples = n as usize,
            }
            s.finish()?;
        }
        let robots = read_robots(&mut r, dir, &sim, log_dir, resets.as_ref(), repetitions)?;
        r.finish()?;
        for c in &criteria {
            if let Criterion::Model { parameters } = c {
                for (name, grid) in parameters {
                    for entry in &robots {
                        let nominal = variation::nominal(&entry.model, name);
                        grid.values(nominal).map_err(|e| {
                            let problem = format!("{e} ({} model {})", entry.robot, entry.model_path.display());
                            KeyError::new(file.clone(), format!("criteria.model.grids.{name}"), problem)
                        })?;
                    }
                }
            }
        }
        let name = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        Ok(Scenario {
            name,
            path: path.to_path_buf(),
            version,
            seed,
            sim,
            passive_joint,
            success,
            robots,
            criteria,
            repetitions,
            resets,
            weights,
        })
    }
}

fn read_simulation(r: &mut TableReader<'_>) -> Result<(SimConfig, PassiveJoint), KeyError> {
    let mut sim = SimConfig::leaderboard();
    let mut passive_joint = PassiveJoint::default();
    if let Some(mut s) = r.opt_table("simulation")? {
        if let Some(name) = s.opt_str("passive_joint")? {
            passive_joint = name.parse::<PassiveJoint>().map_err(|e| s.error("passive_joint", e.to_string()))?;
        }
        if let Some(name) = s.opt_str("integrator")? {
            sim.integrator = name.parse::<Integrator>().map_err(|e| s.error("integrator", e))?;
        }
        if let Some(dt) = s.opt_f64("dt")? {
            if dt <= 0.0 {
                return Err(s.error("dt", format!("expected a number > 0, found {dt}")));
            }
            sim.dt = dt;
        }
        if let Some(tf) = s.opt_f64("t_final")? {
            if tf <= 0.0 {
                return Err(s.error("t_final", format!("expected a number > 0, found {tf}")));
            }
            sim.t_final = tf;
        }
        let steps = sim.steps_estimate();
        if steps > super::cost::MAX_STEPS_PER_RUN {
            let key = if s.has("t_final") { "t_final" } else { "dt" };
            return Err(s.error(
                key,
                format!(
                    "t_final {} s at dt {} s is {steps:.3e} steps per run, more than the {:.0e} a run may take",
                    sim.t_final,
                    sim.dt,
                    super::cost::MAX_STEPS_PER_RUN
                ),
            ));
        }
        if let Some(x0) = s.opt_f64_array("x0", Some(4))? {
            sim.x0 = State::from_column_slice(&x0);
        }
        s.finish()?;
    }
    Ok((sim, passive_joint))
}

fn read_success(r: &mut TableReader<'_>, version: ScoreVersion) -> Result<SuccessTest, KeyError> {
    let mut test = match version {
        // v3's success is a counted swing-up (the runner's); the test only supplies the goal
        ScoreVersion::V1 | ScoreVersion::V3 => SuccessTest::v1(),
        ScoreVersion::V2 => SuccessTest::v2(),
    };
    if let Some(mut s) = r.opt_table("success")? {
        if version == ScoreVersion::V3 {
            for key in ["check", "eps"] {
                if s.has(key) {
                    return Err(
                        s.error(key, "not used in v3 (success = at least one counted swing-up); only `goal` is")
                    );
                }
            }
        }
        match s.opt_str("check")? {
            None => {}
            Some("any_state") => test.check = Check::AnyState,
            Some("final_state") => test.check = Check::FinalState,
            Some(other) => {
                return Err(s.error("check", format!("expected \"any_state\" or \"final_state\", found \"{other}\"")))
            }
        }
        if let Some(eps) = s.opt_f64_array("eps", Some(4))? {
            if eps.iter().any(|e| *e <= 0.0) {
                return Err(s.error("eps", "expected numbers > 0"));
            }
            test.eps = [eps[0], eps[1], eps[2], eps[3]];
        }
        if let Some(goal) = s.opt_f64_array("goal", Some(4))? {
            test.goal = State::from_column_slice(&goal);
        }
        s.finish()?;
    }
    Ok(test)
}

fn read_reps(t: &mut TableReader<'_>, default: usize) -> Result<usize, KeyError> {
    match t.opt_u64("repetitions")? {
        None => Ok(default),
        Some(0) => Err(t.error("repetitions", "expected an integer >= 1")),
        Some(n) => Ok(n as usize),
    }
}

fn read_criteria(mut c: TableReader<'_>, default_reps: usize) -> Result<Vec<Criterion>, KeyError> {
    let mut out = Vec::new();
    let keys: Vec<String> = c.table().keys().cloned().collect();
    for key in &keys {
        if CriterionKind::robustness(key).is_none() {
            let expected = crate::schema::one_of(&CriterionKind::robustness_keys());
            return Err(c.error(key, format!("unknown criterion; expected {expected}")));
        }
    }
    for kind in CriterionKind::ROBUSTNESS {
        let Some(mut t) = c.opt_table(kind.key())? else { continue };
        let criterion = match kind {
            CriterionKind::Model => {
                let names = t
                    .opt_str_array("parameters")?
                    .ok_or_else(|| t.error("parameters", "missing (expected an array of parameter names)"))?;
                if names.is_empty() {
                    return Err(t.error("parameters", "empty list"));
                }
                let mut grids = t
                    .opt_table("grids")?
                    .ok_or_else(|| t.error("grids", "missing (expected a table of grids, one per parameter)"))?;
                let mut parameters = Vec::new();
                for name in names {
                    if !variation::is_variable(name) {
                        return Err(t.error("parameters", format!("unknown model parameter `{name}`")));
                    }
                    parameters.push((name.to_string(), Grid::read(&mut grids, name)?));
                }
                grids.finish()?;
                Criterion::Model { parameters }
            }
            CriterionKind::MeasurementNoise => {
                let values = Grid::read(&mut t, "values")?;
                let mode = match t.opt_str("mode")?.unwrap_or("vel") {
                    "vel" => NoiseMode::Vel,
                    "posvel" => NoiseMode::Posvel,
                    other => return Err(t.error("mode", format!("expected \"vel\" or \"posvel\", found \"{other}\""))),
                };
                Criterion::MeasurementNoise { values, mode, repetitions: read_reps(&mut t, default_reps)? }
            }
            CriterionKind::UNoise => Criterion::UNoise {
                values: Grid::read(&mut t, "values")?,
                repetitions: read_reps(&mut t, default_reps)?,
            },
            CriterionKind::UResponsiveness => Criterion::UResponsiveness { values: Grid::read(&mut t, "values")? },
            CriterionKind::Delay => {
                let values = Grid::read(&mut t, "values")?;
                let mode = match t.opt_str("mode")?.unwrap_or("posvel") {
                    "posvel" => DelayMode::Posvel,
                    "vel" => DelayMode::Vel,
                    other => return Err(t.error("mode", format!("expected \"posvel\" or \"vel\", found \"{other}\""))),
                };
                Criterion::Delay { values, mode }
            }
            CriterionKind::Perturbation => {
                let pair = |t: &mut TableReader<'_>, key: &str, default: [f64; 2]| -> Result<[f64; 2], KeyError> {
                    let v = t.opt_f64_array(key, Some(2))?.map_or(default, |v| [v[0], v[1]]);
                    if !(0.0 < v[0] && v[0] <= v[1]) {
                        return Err(t.error(key, "expected [min, max] with 0 < min <= max"));
                    }
                    Ok(v)
                };
                let pulses = PulseSettings {
                    per_joint: t.opt_u64("per_joint")?.unwrap_or(3) as usize,
                    min_t_dist: t.opt_f64("min_t_dist")?.unwrap_or(1.0),
                    sigma: pair(&mut t, "sigma", [0.05, 0.1])?,
                    amplitude: pair(&mut t, "amplitude", [0.5, 5.0])?,
                };
                if pulses.per_joint == 0 || pulses.min_t_dist < 0.0 {
                    return Err(t.error("per_joint", "expected per_joint >= 1 and min_t_dist >= 0"));
                }
                Criterion::Perturbation { repetitions: read_reps(&mut t, 50)?, pulses }
            }
            CriterionKind::Nominal | CriterionKind::Resets | CriterionKind::Hardware => {
                unreachable!("not in ROBUSTNESS")
            }
        };
        t.finish()?;
        out.push(criterion);
    }
    c.finish()?;
    Ok(out)
}

fn read_weights(w: TableReader<'_>, base: Weights) -> Result<Weights, KeyError> {
    let mut pairs = Vec::new();
    for (key, value) in w.table() {
        let v = match value {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => return Err(w.error(key, format!("expected a number >= 0, found {other}"))),
        };
        pairs.push((key.as_str(), v));
    }
    base.with_robustness(pairs).map_err(|e| w.error("", e.to_string()))
}

fn read_robots(
    r: &mut TableReader<'_>,
    dir: &Path,
    sim: &SimConfig,
    log_dir: Option<&Path>,
    resets: Option<&ScenarioResets>,
    repetitions: usize,
) -> Result<Vec<RobotEntry>, ScenarioError> {
    let Some(toml::Value::Array(items)) = r.raw("robots") else {
        return Err(r.error("robots", "missing (expected [[robots]] tables)").into());
    };
    let mut out: Vec<RobotEntry> = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let key = format!("robots[{i}]");
        let toml::Value::Table(t) = item else { return Err(r.error(&key, "expected a table").into()) };
        let mut t = TableReader::new(r.file.clone(), t);
        t.prefix = key.clone();
        let name = t.str("robot")?;
        let robot: Robot = name.parse().map_err(|e: crate::model::UnknownRobot| t.error("robot", e))?;
        if out.iter().any(|e| e.robot == robot) {
            return Err(t.error("robot", format!("{robot} listed twice")).into());
        }
        let model_path = dir.join(t.str("model")?);
        let model = ModelParams::load(&model_path)?;
        let reset_source = match (t.opt_str("resets_source")?, resets) {
            (None, _) => None,
            (Some(_), None) => {
                return Err(t
                    .error("resets_source", "a robot's reset source needs the scenario's [resets] table")
                    .into())
            }
            (Some(text), Some(resets)) => {
                if repetitions > 1 {
                    return Err(t
                        .error(
                            "resets_source",
                            format!(
                                "`{text}` gives the same schedule for every repetition; set repetitions = 1 (or \
                                 leave `resets_source` out)"
                            ),
                        )
                        .into());
                }
                Some(resets.robot_source(&t, "resets_source", text, dir)?)
            }
        };
        let patterns = t
            .opt_str_array("controllers")?
            .ok_or_else(|| t.error("controllers", "missing (expected an array of controller files)"))?;
        // `optional_controllers`: glob patterns that may match nothing (a folder `import-entries` fills)
        let optional = t.opt_str_array("optional_controllers")?.unwrap_or_default();
        let mut files = Vec::new();
        let listed =
            patterns.iter().map(|p| (*p, "controllers")).chain(optional.iter().map(|p| (*p, "optional_controllers")));
        for (pattern, key) in listed {
            let full = dir.join(pattern);
            if key == "optional_controllers" && !is_glob(&full) {
                return Err(t
                    .error(key, format!("`{pattern}` is not a glob pattern (name a file under `controllers`)"))
                    .into());
            }
            let matches = expand_glob(&full).map_err(|e| t.error(key, e))?;
            if matches.is_empty() && key == "controllers" {
                return Err(t.error(key, format!("no controller file matches `{}`", full.display())).into());
            }
            if is_glob(&full) {
                // a pattern takes the controllers that support this robot (a named file must support it)
                for f in matches {
                    if supports(&f, robot)? {
                        files.push(f);
                    }
                }
            } else {
                files.extend(matches);
            }
        }
        let ctx = DesignContext { model, robot, sim: sim.clone(), log_dir: log_dir.map(Path::to_path_buf) };
        let mut controllers: Vec<LoadedController> = Vec::new();
        for f in files {
            let c = load_controller(&f, &ctx)?;
            if controllers.iter().any(|o| o.name == c.name) {
                return Err(t
                    .error("controllers", format!("two controllers named `{}` for the {robot}", c.name))
                    .into());
            }
            controllers.push(c);
        }
        t.finish()?;
        out.push(RobotEntry { robot, model_path, model, controllers, reset_source });
    }
    Ok(out)
}

fn is_glob(path: &Path) -> bool {
    path.to_string_lossy().contains(['*', '?', '['])
}

/// Whether the controller file's `robots` (if any) lists `robot`; a misspelt robot is an error
/// here, not a submission silently left out. The other keys are checked when the file is loaded.
fn supports(path: &Path, robot: Robot) -> Result<bool, KeyError> {
    let table = read_table(path)?;
    let mut r = TableReader::new(path.display().to_string(), &table);
    let Some(names) = r.opt_str_array("robots")? else { return Ok(true) };
    for name in &names {
        name.parse::<Robot>().map_err(|e| r.error("robots", e))?;
    }
    Ok(names.contains(&robot.name()))
}

/// Files matching `path`; a path without glob characters must exist as given.
fn expand_glob(path: &Path) -> Result<Vec<PathBuf>, String> {
    let s = path.to_string_lossy();
    if !is_glob(path) {
        return if path.is_file() { Ok(vec![path.to_path_buf()]) } else { Err(format!("file `{s}` not found")) };
    }
    let mut v: Vec<PathBuf> =
        glob::glob(&s).map_err(|e| format!("bad pattern `{s}`: {e}"))?.filter_map(Result::ok).collect();
    v.sort();
    Ok(v)
}
