//! The keys of a `type = "external"` controller file (`docs/controller-protocol.md`), read
//! strictly: the program is resolved and the folder checked when the file is loaded, so a typo
//! stops dpbench before any run starts.

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::toml_reader::{KeyError, TableReader};

/// How to start a submission and how long to wait for it.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct ProcessConfig {
    /// The resolved program (absolute, or relative to the current directory as given).
    pub program: PathBuf,
    /// `command` as written in the file, for messages.
    pub command: String,
    pub args: Vec<String>,
    pub workdir: PathBuf,
    /// The child's whole environment.
    pub env: Vec<(String, String)>,
    pub timeouts: Timeouts,
    /// Run the process on its sweep worker's CPU (see `affinity`).
    pub pin_cpu: bool,
    /// The protocol version the program speaks, 1 or 2.
    pub protocol: u64,
    /// Protocol 2: the most runs in one lockstep batch.
    pub batch: usize,
}

/// Runs per lockstep batch when a protocol-2 file gives no `batch`.
pub(super) const DEFAULT_BATCH: usize = 64;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Timeouts {
    /// For each reset's `ready`, start-up of a fresh process included.
    pub reset: Duration,
    /// For each step's reply.
    pub step: Duration,
    /// Total wait in one run.
    pub run: Duration,
}

impl Timeouts {
    pub(super) const DEFAULT: Timeouts =
        Timeouts { reset: Duration::from_secs(30), step: Duration::from_secs(1), run: Duration::from_secs(120) };
}

/// The longest timeout a controller file may give (s).
pub(super) const MAX_TIMEOUT_S: f64 = 1e6;

/// Read the type-specific keys; `dir` is the controller file's folder.
pub(super) fn read(r: &mut TableReader<'_>, dir: &Path) -> Result<ProcessConfig, KeyError> {
    let command = r.str("command")?.to_string();
    let program =
        resolve_program(&command, dir, std::env::var_os("PATH")).map_err(|e| r.error("command", e.to_string()))?;
    let args = r.opt_str_array("args")?.unwrap_or_default().into_iter().map(String::from).collect();
    let workdir = dir.join(r.opt_str("workdir")?.unwrap_or("."));
    if !workdir.is_dir() {
        return Err(r.error("workdir", format!("`{}` is not a folder", workdir.display())));
    }
    let mut env = Vec::new();
    for name in r.opt_str_array("inherit_env")?.unwrap_or_default() {
        if let Ok(value) = std::env::var(name) {
            env.push((name.to_string(), value));
        }
    }
    if let Some(t) = r.opt_table("env")? {
        for (key, value) in t.table() {
            let toml::Value::String(v) = value else {
                return Err(t.error(key, format!("expected a string, found {value}")));
            };
            env.push((key.clone(), v.clone()));
        }
    }
    let mut timeout = |key: &str, default: Duration| -> Result<Duration, KeyError> {
        match r.opt_f64(key)? {
            None => Ok(default),
            // at most 10⁶ s (11.6 days): a deadline must stay representable
            Some(s) if s > 0.0 && s <= MAX_TIMEOUT_S => Ok(Duration::from_secs_f64(s)),
            Some(s) => {
                Err(r.error(key, format!("expected a number of seconds > 0 and <= {MAX_TIMEOUT_S:e}, found {s}")))
            }
        }
    };
    let d = Timeouts::DEFAULT;
    let timeouts = Timeouts {
        reset: timeout("reset_timeout", d.reset)?,
        step: timeout("step_timeout", d.step)?,
        run: timeout("run_timeout", d.run)?,
    };
    let pin_cpu = r.opt_bool("pin_cpu")?.unwrap_or(true);
    let protocol = r.opt_u64("protocol")?.unwrap_or(1);
    if !(1..=2).contains(&protocol) {
        return Err(r.error("protocol", format!("expected 1 or 2, found {protocol}")));
    }
    let batch = match r.opt_u64("batch")? {
        None => DEFAULT_BATCH,
        Some(_) if protocol == 1 => return Err(r.error("batch", "only with `protocol = 2`")),
        Some(n) if (1..=65536).contains(&n) => n as usize,
        Some(n) => return Err(r.error("batch", format!("expected 1 to 65536 runs, found {n}"))),
    };
    Ok(ProcessConfig { program, command, args, workdir, env, timeouts, pin_cpu, protocol, batch })
}

/// Why a controller's `command` does not name a program to run (the text is the problem reported
/// on key `command`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProgramError {
    /// `command` is the empty string.
    #[error("empty command")]
    Empty,
    /// A path (the command has a `/`), joined to the controller file's folder.
    #[error("`{}` is not an executable file", .0.display())]
    NotExecutable(PathBuf),
    /// A bare name (no `/`) and no `PATH` to look it up on.
    #[error("`{0}`: PATH is not set, so the command cannot be found")]
    NoPath(String),
    /// A bare name that is an executable file in none of the `PATH` folders.
    #[error("`{0}` not found on PATH")]
    NotFound(String),
}

/// A bare program name looked up on dpbench's `PATH`.
pub fn find_on_path(command: &str) -> Result<PathBuf, ProgramError> {
    resolve_program(command, Path::new("."), std::env::var_os("PATH"))
}

/// `command` with a `/` is a path relative to `dir`; a bare name is looked up on `path` (dpbench's
/// own `PATH`), as a shell would, but without one.
pub fn resolve_program(command: &str, dir: &Path, path: Option<std::ffi::OsString>) -> Result<PathBuf, ProgramError> {
    if command.is_empty() {
        return Err(ProgramError::Empty);
    }
    if command.contains('/') {
        let p = dir.join(command);
        return if is_executable(&p) { Ok(p) } else { Err(ProgramError::NotExecutable(p)) };
    }
    let path = path.ok_or_else(|| ProgramError::NoPath(command.to_string()))?;
    std::env::split_paths(&path)
        .map(|d| d.join(command))
        .find(|p| is_executable(p))
        .ok_or_else(|| ProgramError::NotFound(command.to_string()))
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_bare_names_on_path_and_paths_relative_to_the_folder() {
        let sh = resolve_program("sh", Path::new("/nowhere"), Some("/nonexistent:/bin:/usr/bin".into())).unwrap();
        assert!(sh.ends_with("sh") && sh.is_absolute());
        assert!(resolve_program("sh", Path::new("."), Some("/nonexistent".into()))
            .unwrap_err()
            .to_string()
            .contains("not found on PATH"));
        assert!(resolve_program("sh", Path::new("."), None).unwrap_err().to_string().contains("PATH is not set"));
        assert_eq!(resolve_program("sh", Path::new("/bin"), None).ok(), None);
        assert_eq!(resolve_program("./sh", Path::new("/bin"), None), Ok(PathBuf::from("/bin/./sh")));
        let err = resolve_program("./missing.py", Path::new("/tmp"), None).unwrap_err().to_string();
        assert!(err.contains("/tmp/./missing.py") && err.contains("not an executable"), "{err}");
        assert!(resolve_program("", Path::new("."), None).is_err());
    }
}
