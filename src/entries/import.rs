//! `import-entries`: a folder of reference entries (`con_*.py`) → one submission folder per entry,
//! `OUT/<simple_name or name>/` with a `controller.toml` and the entry's readme (`docs/icra2025.md`).

use std::path::{Component, Path, PathBuf};

use super::config::{read_configs, EntryConfig, EntryRead, HelperError};
use crate::control::external::{resolve_program, ProgramError};
use crate::io::{write_atomic, AtomicWriteError};
use crate::model::Robot;

/// What to import and how the imported entries are run.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// The entries' folder (`DIR`).
    pub dir: PathBuf,
    /// Where the submission folders go (`FOLDER`).
    pub out: PathBuf,
    /// The robot, if not taken from a `leaderboard/<robot>/` part of `dir`.
    pub robot: Option<Robot>,
    /// The interpreter, as given (`python3`, or a path such as a venv's `bin/python`).
    pub python: String,
    /// The reference's root; by default the nearest folder above `dir` holding `src/python/double_pendulum`.
    pub reference: Option<PathBuf>,
    /// dpbench's own `python/` folder (the `dpbench_client` package).
    pub client: PathBuf,
}

/// One imported entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The controller's (and its folder's) name.
    pub name: String,
    /// The `con_*.py` file name.
    pub file: String,
    /// The submission folder written, `OUT/<name>/`.
    pub folder: PathBuf,
    /// The readme copied into the folder, if any.
    pub readme: Option<PathBuf>,
}

/// What an import did: the entries imported, and one line per entry skipped or imported with a warning.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportReport {
    /// The robot the entries were imported for (given, or from the path).
    pub robot: Robot,
    /// The reference root whose `src/python` is on the entries' `PYTHONPATH` (`None`: none found).
    pub reference: Option<PathBuf>,
    /// The entries imported, in file-name order.
    pub imported: Vec<Imported>,
    /// The `skipped …`, `warning …` and `note …` lines, in the order they arose.
    pub lines: Vec<String>,
}

/// Why nothing could be imported.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The entries' folder could not be made absolute or listed.
    #[error("{}: cannot read the folder: {source}", dir.display())]
    Dir {
        /// The entries' folder.
        dir: PathBuf,
        /// Why it could not be read.
        source: std::io::Error,
    },
    /// The entries' folder holds no `con_*.py` file.
    #[error("{}: no con_*.py file (expected a reference leaderboard folder such as leaderboard/acrobot/simulation_v3)", .0.display())]
    NoEntries(PathBuf),
    /// No robot was given and the folder's path has no `leaderboard/<robot>` part.
    #[error("{}: the robot is not in the path (no leaderboard/acrobot/ or leaderboard/pendubot/ part): give --robot", .0.display())]
    NoRobot(PathBuf),
    /// The reference root given has no `src/python/double_pendulum` folder.
    #[error("--reference {}: no src/python/double_pendulum in it", .0.display())]
    BadReference(PathBuf),
    /// The interpreter given is empty, not found on `PATH`, or (a path) not an executable file.
    #[error("--python {python}: {source}")]
    Python {
        /// The interpreter, as given.
        python: String,
        /// Why it cannot be run.
        source: ProgramError,
    },
    /// dpbench's `python/` folder given has no `dpbench_client` package folder.
    #[error("dpbench's python/ folder {} has no dpbench_client package", .0.display())]
    NoClient(PathBuf),
    /// The config-reading helper could not be run or gave no usable answer.
    #[error(transparent)]
    Helper(#[from] HelperError),
    /// An entry's readme exists but could not be read.
    #[error("{}: cannot read the readme: {source}", path.display())]
    Readme {
        /// The readme file.
        path: PathBuf,
        /// Why it could not be read.
        source: std::io::Error,
    },
    /// A `controller.toml` or readme could not be written into the submission folder.
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
}

/// Import every `con_*.py` of `opts.dir` that has a usable `leaderboard_config` (see the module doc). An
/// entry that cannot be read, has no config or no usable name, or repeats an earlier entry's name, gets a
/// line in the report and is skipped; a missing readme gets a line and the entry is imported.
pub fn import_entries(opts: &ImportOptions) -> Result<ImportReport, ImportError> {
    let dir = std::path::absolute(&opts.dir).map_err(|source| ImportError::Dir { dir: opts.dir.clone(), source })?;
    let files = entry_files(&dir)?;
    let robot = match opts.robot {
        Some(r) => r,
        None => robot_from_path(&dir).ok_or_else(|| ImportError::NoRobot(dir.clone()))?,
    };
    let reference = match &opts.reference {
        Some(root) => {
            let root = std::path::absolute(root).unwrap_or_else(|_| root.clone());
            if !is_reference_root(&root) {
                return Err(ImportError::BadReference(root));
            }
            Some(root)
        }
        None => dir.ancestors().skip(1).find(|a| is_reference_root(a)).map(Path::to_path_buf),
    };
    let client = std::path::absolute(&opts.client).unwrap_or_else(|_| opts.client.clone());
    if !client.join("dpbench_client").is_dir() {
        return Err(ImportError::NoClient(client));
    }
    let cwd = std::env::current_dir().unwrap_or_default();
    let program = resolve_program(&opts.python, &cwd, std::env::var_os("PATH"))
        .map_err(|source| ImportError::Python { python: opts.python.clone(), source })?;
    // a path is written absolute but not canonical: a venv's bin/python must stay the venv's
    let command = if opts.python.contains('/') { program.display().to_string() } else { opts.python.clone() };
    let reads = read_configs(&program, &files)?;
    let mut pythonpath = vec![client.display().to_string()];
    if let Some(root) = &reference {
        pythonpath.push(root.join("src/python").display().to_string());
    }
    pythonpath.push(dir.display().to_string());
    let run = RunSettings { robot, command, workdir: dir.clone(), pythonpath: pythonpath.join(":") };
    let mut report = ImportReport { robot, reference, imported: Vec::new(), lines: Vec::new() };
    if report.reference.is_none() {
        report.lines.push(format!(
            "warning: no folder above {} holds src/python/double_pendulum: the entries' PYTHONPATH has dpbench's \
             python/ and the folder only (give --reference ROOT for the reference's package)",
            dir.display()
        ));
    }
    for (path, read) in files.iter().zip(reads) {
        let file = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        let config = match read {
            EntryRead::Config(c) => c,
            EntryRead::Unusable(why) => {
                report.lines.push(format!("skipped {}: {why}", path.display()));
                continue;
            }
        };
        let name = match entry_name(&config) {
            Ok(n) => n,
            Err(why) => {
                report.lines.push(format!("skipped {}: leaderboard_config: {why}", path.display()));
                continue;
            }
        };
        if let Some(first) = report.imported.iter().find(|i| i.name == name) {
            report.lines.push(format!(
                "skipped {}: its name `{name}` is {}'s already (each robot is imported into its own folder)",
                path.display(),
                first.file
            ));
            continue;
        }
        for (key, why) in &config.unreadable {
            report.lines.push(format!("note {}: leaderboard_config key `{key}` not read: {why}", path.display()));
        }
        let folder = opts.out.join(&name);
        write_atomic(&folder.join("controller.toml"), controller_toml(&run, &file, &config).as_bytes())?;
        let readme = copy_readme(&dir, path, &config, &folder, &mut report.lines)?;
        report.imported.push(Imported { name, file, folder, readme });
    }
    Ok(report)
}

/// How every imported entry is run.
struct RunSettings {
    robot: Robot,
    command: String,
    workdir: PathBuf,
    pythonpath: String,
}

/// The `con_*.py` files of `dir`, sorted; an error when there is none.
fn entry_files(dir: &Path) -> Result<Vec<PathBuf>, ImportError> {
    let err = |source| ImportError::Dir { dir: dir.to_path_buf(), source };
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).map_err(err)? {
        let path = e.map_err(err)?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        if name.starts_with("con_") && name.ends_with(".py") && path.is_file() {
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(ImportError::NoEntries(dir.to_path_buf()));
    }
    files.sort();
    Ok(files)
}

/// The robot of the last `leaderboard/<robot>` pair of `dir`'s components.
pub fn robot_from_path(dir: &Path) -> Option<Robot> {
    let parts: Vec<&std::ffi::OsStr> = dir
        .components()
        .filter_map(|c| match c {
            Component::Normal(s) => Some(s),
            _ => None,
        })
        .collect();
    parts.windows(2).rev().find(|w| w[0] == "leaderboard").and_then(|w| w[1].to_str()?.parse().ok())
}

fn is_reference_root(dir: &Path) -> bool {
    dir.join("src/python/double_pendulum").is_dir()
}

/// `simple_name`, else `name`, checked to be usable as a folder name.
fn entry_name(c: &EntryConfig) -> Result<String, String> {
    let name = c.display_name().ok_or("neither `simple_name` nor `name` is a string known without running the file")?;
    let ok = !name.is_empty()
        && name != "."
        && name != ".."
        && !name.starts_with('.')
        && !name.contains(['/', '\\', '\0'])
        && !name.chars().any(char::is_control);
    if ok {
        Ok(name.to_string())
    } else {
        Err(format!("the name `{}` cannot be a folder's name", name.escape_debug()))
    }
}

/// A TOML string literal.
fn quoted(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// The submission's `controller.toml`.
fn controller_toml(run: &RunSettings, file: &str, c: &EntryConfig) -> String {
    let from = run.workdir.join(file);
    format!(
        "# Imported by `dpbench import-entries` (docs/icra2025.md) from\n\
         # {from}\n\
         # The entry runs unchanged, served by dpbench_client.wrap with one fresh controller object per run.\n\
         # Re-run the import to update this file.\n\
         type = \"external\"\n\
         robots = [{robot}]\n\
         username = {username}\n\
         description = {description}\n\
         command = {command}\n\
         args = [\"-m\", \"dpbench_client.wrap\", {target}]\n\
         workdir = {workdir}\n\
         inherit_env = []\n\
         env = {{ PYTHONPATH = {pythonpath} }} # dpbench's python/, the reference's src/python, the entries' folder\n\
         # generous bounds: an entry may load a large package (torch, jax) and compile on its first step\n\
         reset_timeout = 300.0\n\
         step_timeout = 60.0\n\
         run_timeout = 3600.0\n",
        from = from.display().to_string().replace('\n', " "),
        robot = quoted(run.robot.name()),
        username = quoted(c.username.as_deref().unwrap_or("")),
        description = quoted(c.short_description.as_deref().unwrap_or("")),
        command = quoted(&run.command),
        target = quoted(&format!("{file}:controller")),
        workdir = quoted(&run.workdir.display().to_string()),
        pythonpath = quoted(&run.pythonpath),
    )
}

/// Copy the entry's `readme_path` (relative to `dir`) into `folder` as `README` plus its extension; a line
/// when there is none.
fn copy_readme(
    dir: &Path,
    entry: &Path,
    c: &EntryConfig,
    folder: &Path,
    lines: &mut Vec<String>,
) -> Result<Option<PathBuf>, ImportError> {
    let Some(rel) = &c.readme_path else {
        lines.push(format!(
            "warning {}: no `readme_path` in leaderboard_config: imported without a readme",
            entry.display()
        ));
        return Ok(None);
    };
    let src = dir.join(rel);
    if !src.is_file() {
        lines.push(format!(
            "warning {}: readme_path `{rel}` ({}) not found: imported without a readme",
            entry.display(),
            src.display()
        ));
        return Ok(None);
    }
    let bytes = std::fs::read(&src).map_err(|source| ImportError::Readme { path: src.clone(), source })?;
    let ext = src.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    let dest = folder.join(format!("README{ext}"));
    write_atomic(&dest, &bytes)?;
    Ok(Some(dest))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_robot_comes_from_the_last_leaderboard_part_of_the_path() {
        assert_eq!(robot_from_path(Path::new("/r/leaderboard/pendubot/simulation_v3")), Some(Robot::Pendubot));
        assert_eq!(
            robot_from_path(Path::new("/leaderboard/acrobot/x/leaderboard/pendubot/simulation_v3")),
            Some(Robot::Pendubot)
        );
        assert_eq!(robot_from_path(Path::new("/r/leaderboard/quadruped/simulation_v3")), None);
        assert_eq!(robot_from_path(Path::new("/r/acrobot/simulation_v3")), None);
    }

    #[test]
    fn names_must_be_folder_names_and_the_simple_name_comes_first() {
        let c = |simple: Option<&str>, name: Option<&str>| EntryConfig {
            simple_name: simple.map(String::from),
            name: name.map(String::from),
            ..Default::default()
        };
        assert_eq!(entry_name(&c(Some("AR-EAPO"), Some("ar_eapo"))).unwrap(), "AR-EAPO");
        assert_eq!(entry_name(&c(None, Some("mcpilco"))).unwrap(), "mcpilco");
        assert!(entry_name(&c(None, None)).unwrap_err().contains("neither"));
        for bad in ["", "..", "a/b", ".hidden", "a\nb"] {
            assert!(entry_name(&c(Some(bad), None)).unwrap_err().contains("cannot be a folder"), "{bad:?}");
        }
    }

    #[test]
    fn the_controller_file_quotes_what_the_entry_says() {
        let run = RunSettings {
            robot: Robot::Acrobot,
            command: "python3".into(),
            workdir: "/ref/leaderboard/acrobot/simulation_v3".into(),
            pythonpath: "/d/python:/ref/src/python:/ref/leaderboard/acrobot/simulation_v3".into(),
        };
        let c = EntryConfig {
            username: Some("a \"quoted\" user".into()),
            short_description: Some("line\nbreak".into()),
            ..Default::default()
        };
        let text = controller_toml(&run, "con_x.py", &c);
        let t: toml::Table = text.parse().unwrap();
        assert_eq!(t["username"].as_str(), Some("a \"quoted\" user"));
        assert_eq!(t["description"].as_str(), Some("line\nbreak"));
        assert_eq!(t["args"].as_array().unwrap()[2].as_str(), Some("con_x.py:controller"));
        assert_eq!(t["robots"].as_array().unwrap()[0].as_str(), Some("acrobot"));
        assert_eq!(t["env"]["PYTHONPATH"].as_str(), Some(run.pythonpath.as_str()));
        assert_eq!(t["workdir"].as_str(), Some("/ref/leaderboard/acrobot/simulation_v3"));
    }
}
