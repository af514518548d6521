//! An entry's `leaderboard_config`, read without importing the entry: the stdlib-only script
//! `python/dpbench_client/entry_config.py` (built into dpbench) parses each file with Python's own `ast`
//! and evaluates the literals, f-strings, `+` of strings and module-level names the config is made of;
//! this module runs it and turns its JSON answer into [`EntryRead`]s.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The helper script, run with `python -I -c`.
const HELPER: &str = include_str!("../../python/dpbench_client/entry_config.py");

/// What one `con_*.py` file gave.
#[derive(Debug, Clone, PartialEq)]
pub enum EntryRead {
    /// The file's `leaderboard_config`, as far as it could be worked out without running the file.
    Config(EntryConfig),
    /// The file cannot be read, does not parse, or has no `leaderboard_config` dict: why.
    Unusable(String),
}

/// The keys of a `leaderboard_config` that dpbench uses. A key is `None` when it is absent, is not a
/// string, or its value could not be worked out from the source (`unreadable` says why).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EntryConfig {
    /// `name`: the entry's identifier in the reference's leaderboard.
    pub name: Option<String>,
    /// `simple_name`: the display name, preferred over `name` for the submission's folder.
    pub simple_name: Option<String>,
    /// `username`: the leaderboard's "Username" column.
    pub username: Option<String>,
    /// `short_description`: the leaderboard's "Short Controller Description" column.
    pub short_description: Option<String>,
    /// `readme_path`: the entry's readme, relative to the entries' folder.
    pub readme_path: Option<String>,
    /// Keys whose value could not be worked out, with the reason.
    pub unreadable: Vec<(String, String)>,
}

impl EntryConfig {
    /// `simple_name`, else `name`.
    pub fn display_name(&self) -> Option<&str> {
        self.simple_name.as_deref().or(self.name.as_deref())
    }
}

/// The helper could not be run or answered something else than its JSON.
#[derive(Debug, thiserror::Error)]
pub enum HelperError {
    /// The interpreter could not be started (not found, not executable).
    #[error("cannot run `{python}` to read the entries' configs: {source}")]
    Start {
        /// The interpreter, as resolved.
        python: String,
        /// Why it could not be started.
        source: std::io::Error,
    },
    /// The helper ran but exited with a failure status (e.g. under an interpreter older than the
    /// Python 3.8 it needs).
    #[error("`{python}` failed to read the entries' configs ({status}): {stderr}")]
    Failed {
        /// The interpreter, as resolved.
        python: String,
        /// Its exit status.
        status: String,
        /// The last non-blank line of its stderr.
        stderr: String,
    },
    /// The helper's stdout is not a JSON list with one object per file given.
    #[error("`{python}` answered the config reader with something that is not its JSON: {why}")]
    Answer {
        /// The interpreter, as resolved.
        python: String,
        /// What is wrong with the answer.
        why: String,
    },
}

#[derive(serde::Deserialize)]
struct Answer {
    config: Option<serde_json::Map<String, serde_json::Value>>,
    #[serde(default)]
    unreadable: serde_json::Map<String, serde_json::Value>,
    error: Option<String>,
}

/// Read the configs of `files` with the interpreter `python` (`-I`: isolated, standard library only).
pub fn read_configs(python: &Path, files: &[PathBuf]) -> Result<Vec<EntryRead>, HelperError> {
    let shown = python.display().to_string();
    let out = Command::new(python)
        .arg("-I")
        .arg("-c")
        .arg(HELPER)
        .args(files)
        .stdin(Stdio::null())
        .output()
        .map_err(|source| HelperError::Start { python: shown.clone(), source })?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let last = stderr.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("").trim().to_string();
        return Err(HelperError::Failed { python: shown, status: out.status.to_string(), stderr: last });
    }
    parse_answer(&out.stdout, files.len()).map_err(|why| HelperError::Answer { python: shown, why })
}

/// The helper's JSON list, one object per file.
fn parse_answer(stdout: &[u8], n: usize) -> Result<Vec<EntryRead>, String> {
    let answers: Vec<Answer> = serde_json::from_slice(stdout).map_err(|e| e.to_string())?;
    if answers.len() != n {
        return Err(format!("{} results for {n} files", answers.len()));
    }
    Ok(answers.into_iter().map(entry_read).collect())
}

fn entry_read(a: Answer) -> EntryRead {
    let Some(config) = a.config else {
        return EntryRead::Unusable(a.error.unwrap_or_else(|| "no result".into()));
    };
    let mut unreadable: Vec<(String, String)> =
        a.unreadable.into_iter().map(|(k, v)| (k, v.as_str().unwrap_or("").to_string())).collect();
    let mut text = |key: &str| match config.get(key) {
        None => None,
        Some(serde_json::Value::String(s)) => Some(s.clone()),
        Some(other) => {
            unreadable.push((key.to_string(), format!("not a string: {other}")));
            None
        }
    };
    let (name, simple_name, username, short_description, readme_path) =
        (text("name"), text("simple_name"), text("username"), text("short_description"), text("readme_path"));
    unreadable.sort();
    EntryRead::Config(EntryConfig { name, simple_name, username, short_description, readme_path, unreadable })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_become_configs_or_reasons() {
        let json = br#"[
            {"file": "a.py", "config": {"name": "mcpilco", "simple_name": "MC-PILCO", "username": "u",
             "short_description": "d", "readme_path": "readmes/mcpilco.md", "csv_path": "x"}, "unreadable": {}},
            {"file": "b.py", "config": {"name": 3, "username": "v"}, "unreadable": {"readme_path": "uses `f`"}},
            {"file": "c.py", "error": "no module-level `leaderboard_config = {...}`"}
        ]"#;
        let reads = parse_answer(json, 3).unwrap();
        let EntryRead::Config(a) = &reads[0] else { panic!("{reads:?}") };
        assert_eq!(a.display_name(), Some("MC-PILCO"));
        assert_eq!(a.readme_path.as_deref(), Some("readmes/mcpilco.md"));
        assert!(a.unreadable.is_empty());
        let EntryRead::Config(b) = &reads[1] else { panic!("{reads:?}") };
        assert_eq!(b.display_name(), None);
        assert_eq!(
            b.unreadable,
            vec![("name".to_string(), "not a string: 3".to_string()), ("readme_path".into(), "uses `f`".into())]
        );
        assert_eq!(reads[2], EntryRead::Unusable("no module-level `leaderboard_config = {...}`".into()));
        assert!(parse_answer(json, 2).unwrap_err().contains("3 results for 2 files"));
        assert!(parse_answer(b"Traceback", 1).is_err());
    }
}
