//! A `src_data`-style folder of logs (`docs/hardware.md`): one subfolder per controller, holding
//! `experimentNN/trajectory.csv` and optionally `name.txt`, `username.txt` and
//! `short_description.txt`. Controllers and experiments are taken in sorted name order (the
//! reference sorts the experiments' paths).

use std::path::{Path, PathBuf};

/// The files describing a controller, besides its experiments.
pub const INFO_FILES: [&str; 3] = ["name.txt", "username.txt", "short_description.txt"];

/// One controller's logs.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerLogs {
    /// The subfolder's name.
    pub folder: String,
    /// `name.txt`'s text (line breaks removed), or the folder name.
    pub name: String,
    /// `username.txt`'s text (line breaks removed), or empty.
    pub username: String,
    /// `short_description.txt`'s text (line breaks removed), or empty.
    pub description: String,
    /// Those of [`INFO_FILES`] that are missing.
    pub missing: Vec<String>,
    /// `(experiment folder name, path of its trajectory.csv)`, sorted by name.
    pub experiments: Vec<(String, PathBuf)>,
}

/// A logs folder that cannot be listed, or holds no experiment.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FolderError {
    /// The logs folder, or one of its controller folders, could not be listed.
    #[error("{dir}: cannot list: {why}")]
    List {
        /// The folder.
        dir: String,
        /// Why it could not be listed.
        why: String,
    },
    /// No subfolder of the logs folder has an `experiment*` subfolder.
    #[error("{dir}: no controller folder with an `experiment*/trajectory.csv` (expected DIR/<controller>/experimentNN/trajectory.csv)")]
    NoExperiments {
        /// The logs folder.
        dir: String,
    },
    /// Two controller folders give the same name (from `name.txt`, else the folder name).
    #[error("{dir}: controllers `{a}` and `{b}` have the same name `{name}` (name.txt)")]
    SameName {
        /// The logs folder.
        dir: String,
        /// The first controller folder with the name.
        a: String,
        /// The second.
        b: String,
        /// The name they share.
        name: String,
    },
    /// An info file ([`INFO_FILES`]) exists but could not be read (not a regular file, not UTF-8).
    #[error("{file}: cannot read: {why}")]
    Info {
        /// The info file.
        file: String,
        /// Why it could not be read.
        why: String,
    },
}

/// Sorted subfolder names of `dir` (file names that are not UTF-8 are skipped).
fn subfolders(dir: &Path) -> Result<Vec<String>, FolderError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| FolderError::List { dir: dir.display().to_string(), why: e.to_string() })?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .filter_map(|e| e.file_name().into_string().ok())
        .collect();
    names.sort();
    Ok(names)
}

/// An info file's text with line breaks removed and surrounding blanks trimmed, `None` if absent.
fn info(path: &Path) -> Result<Option<String>, FolderError> {
    if !path.exists() {
        return Ok(None);
    }
    let text = crate::io::read_input_to_string(path)
        .map_err(|e| FolderError::Info { file: path.display().to_string(), why: e.to_string() })?;
    Ok(Some(text.replace(['\n', '\r'], "").trim().to_string()))
}

/// The controllers of a logs folder, sorted by folder name; a controller folder without any
/// `experiment*` subfolder is skipped. An experiment folder without `trajectory.csv` is kept (its
/// reading fails, naming the missing file).
pub fn scan(dir: &Path) -> Result<Vec<ControllerLogs>, FolderError> {
    let mut out: Vec<ControllerLogs> = Vec::new();
    for folder in subfolders(dir)? {
        let root = dir.join(&folder);
        let experiments: Vec<(String, PathBuf)> = subfolders(&root)?
            .into_iter()
            .filter(|e| e.starts_with("experiment"))
            .map(|e| {
                let path = root.join(&e).join("trajectory.csv");
                (e, path)
            })
            .collect();
        if experiments.is_empty() {
            continue;
        }
        let [name, username, description] = INFO_FILES.map(|f| info(&root.join(f)));
        let (name, username, description) = (name?, username?, description?);
        let missing = INFO_FILES
            .iter()
            .zip([&name, &username, &description])
            .filter(|(_, v)| v.is_none())
            .map(|(f, _)| f.to_string())
            .collect();
        let c = ControllerLogs {
            name: name.filter(|n| !n.is_empty()).unwrap_or_else(|| folder.clone()),
            folder,
            username: username.unwrap_or_default(),
            description: description.unwrap_or_default(),
            missing,
            experiments,
        };
        if let Some(o) = out.iter().find(|o| o.name == c.name) {
            return Err(FolderError::SameName {
                dir: dir.display().to_string(),
                a: o.folder.clone(),
                b: c.folder,
                name: c.name,
            });
        }
        out.push(c);
    }
    if out.is_empty() {
        return Err(FolderError::NoExperiments { dir: dir.display().to_string() });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controllers_and_experiments_in_sorted_order_with_missing_files_named() {
        let dir = tempfile::tempdir().unwrap();
        for p in ["b/experiment02", "b/experiment01", "a/experiment01", "a/notes", "empty/x"] {
            std::fs::create_dir_all(dir.path().join(p)).unwrap();
        }
        std::fs::write(dir.path().join("b/name.txt"), "B-Ctrl\n").unwrap();
        std::fs::write(dir.path().join("b/username.txt"), "me\n").unwrap();
        std::fs::write(dir.path().join("b/short_description.txt"), "does it\n").unwrap();
        let c = scan(dir.path()).unwrap();
        assert_eq!(c.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["a", "B-Ctrl"]);
        assert_eq!(c[0].missing, INFO_FILES);
        assert!(c[1].missing.is_empty());
        assert_eq!((c[1].username.as_str(), c[1].description.as_str()), ("me", "does it"));
        let e: Vec<&str> = c[1].experiments.iter().map(|(e, _)| e.as_str()).collect();
        assert_eq!(e, ["experiment01", "experiment02"]);
        assert!(c[0].experiments[0].1.ends_with("a/experiment01/trajectory.csv"));
        let empty = tempfile::tempdir().unwrap();
        assert!(scan(empty.path()).unwrap_err().to_string().contains("no controller folder"));
        std::fs::write(dir.path().join("a/name.txt"), "B-Ctrl").unwrap();
        assert!(scan(dir.path()).unwrap_err().to_string().contains("the same name `B-Ctrl`"));
    }
}
