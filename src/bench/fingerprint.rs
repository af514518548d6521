//! The plan fingerprint of a sweep (docs/scale.md): one hash per component — the expanded plan after
//! `--only`, the `--only` filters, dpbench's version and git commit, the scenario file, each model file,
//! each controller with every file it loads — so shards, journals and merges can tell whether they
//! belong to the same sweep and, if not, say what changed. Paths enter as paths relative to the
//! scenario's folder (lexically, symlinks kept), never absolute ones.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Component, Path, PathBuf};

use super::{Only, RunSpec, Scenario};

/// dpbench's crate version and the git commit it was built from (`unknown` outside git).
pub fn build_id() -> String {
    format!("dpbench {} (commit {})", env!("CARGO_PKG_VERSION"), env!("DPBENCH_GIT_COMMIT"))
}

/// Component name → value (a hash, or for `dpbench` and `only` the plain text).
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Fingerprint {
    /// `dpbench`, `only`, `plan`, `scenario NAME`, `model PATH`, `controller ROBOT/NAME` → hex FNV-1a-128
    /// hash (the first two as text), sorted by name.
    pub components: BTreeMap<String, String>,
}

/// A file the fingerprint could not read.
#[derive(Debug, thiserror::Error)]
#[error("fingerprint: cannot read {}: {source}", path.display())]
pub struct FingerprintError {
    /// The file or folder that could not be read.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: std::io::Error,
}

/// Folder and file names never hashed inside a submission's folder: logs and Python's byte-code
/// caches (written while the sweep runs).
fn skipped(name: &str) -> bool {
    name == "logs" || name == "__pycache__" || name.ends_with(".log") || name.ends_with(".pyc") || name == ".git"
}

impl Fingerprint {
    /// The fingerprint of `plan` (already `--only` filtered) of scenario `s`.
    pub fn of(s: &Scenario, plan: &[RunSpec], only: &[Only]) -> Result<Fingerprint, FingerprintError> {
        let mut c = BTreeMap::new();
        c.insert("dpbench".to_string(), build_id());
        let mut filters: Vec<String> = only.iter().map(|o| format!("{}={}", o.key, o.value)).collect();
        filters.sort();
        c.insert("only".to_string(), if filters.is_empty() { "none".into() } else { filters.join(", ") });
        c.insert("plan".to_string(), plan_hash(s, plan));
        let base = absolute(s.path.parent().unwrap_or(Path::new(".")));
        let name = s.path.file_name().map(PathBuf::from).unwrap_or_default();
        c.insert(format!("scenario {}", name.display()), files_hash(&base, &[absolute(&s.path)])?);
        for entry in &s.robots {
            let model = absolute(&entry.model_path);
            c.insert(format!("model {}", relative(&model, &base).display()), files_hash(&base, &[model])?);
            for controller in &entry.controllers {
                let files = controller_files(&absolute(&controller.path))?;
                c.insert(
                    format!("controller {}/{}", entry.robot.name(), controller.name),
                    files_hash(&base, &files.into_iter().collect::<Vec<_>>())?,
                );
            }
        }
        Ok(Fingerprint { components: c })
    }

    /// What differs from `other`, one phrase per component (empty when equal).
    pub fn differences(&self, other: &Fingerprint) -> Vec<String> {
        let mut out = Vec::new();
        for (k, v) in &self.components {
            match other.components.get(k) {
                None => out.push(format!("{k} only in one of them")),
                Some(w) if w != v => {
                    if k == "dpbench" || k == "only" {
                        out.push(format!("{k} changed ({v} vs {w})"))
                    } else {
                        out.push(format!("{k} changed"))
                    }
                }
                _ => {}
            }
        }
        for k in other.components.keys().filter(|k| !self.components.contains_key(*k)) {
            out.push(format!("{k} only in one of them"));
        }
        out
    }
}

/// FNV-1a with 128 bits (offset basis and prime of the FNV specification): stable across builds and
/// platforms, enough to notice a changed file (not meant to resist a forger).
struct Fnv128(u128);

impl Fnv128 {
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013B;
    fn new() -> Self {
        Fnv128(0x6c62_272e_07bb_0142_62b8_2175_6295_c58d)
    }
    fn update(&mut self, bytes: impl AsRef<[u8]>) {
        for &b in bytes.as_ref() {
            self.0 = (self.0 ^ b as u128).wrapping_mul(Self::PRIME);
        }
    }
    fn finalize(&self) -> String {
        format!("{:032x}", self.0)
    }
}

/// The expanded plan, run by run: robot, controller, criterion, parameter, value bits, value index,
/// repetition, seed.
fn plan_hash(s: &Scenario, plan: &[RunSpec]) -> String {
    let mut h = Fnv128::new();
    h.update((plan.len() as u64).to_le_bytes());
    for r in plan {
        let entry = &s.robots[r.robot];
        for text in [entry.robot.name(), entry.controllers[r.controller].name.as_str(), r.criterion.key(), &r.parameter]
        {
            h.update((text.len() as u64).to_le_bytes());
            h.update(text.as_bytes());
        }
        for v in [r.value.to_bits(), r.value_index as u64, r.repetition as u64, r.seed] {
            h.update(v.to_le_bytes());
        }
    }
    h.finalize()
}

/// Hash of files: for each (sorted by relative path) its path relative to `base`, its length and
/// its bytes.
fn files_hash(base: &Path, files: &[PathBuf]) -> Result<String, FingerprintError> {
    let mut named: Vec<(String, &PathBuf)> =
        files.iter().map(|f| (relative(f, base).to_string_lossy().to_string(), f)).collect();
    named.sort();
    let mut h = Fnv128::new();
    for (rel, path) in named {
        let bytes = crate::io::read_input(path).map_err(|source| FingerprintError { path: path.clone(), source })?;
        h.update((rel.len() as u64).to_le_bytes());
        h.update(rel.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Ok(h.finalize())
}

/// Every file a controller file loads: the file; every string value naming a file beside it (nested
/// controller TOMLs followed); its artifact folder `<dir>/<stem>/`; for a submission (a
/// `controller.toml`, or `type = "external"`) every file of its folder except logs and byte-code
/// caches, and every folder or file its `env` puts on a path (`A:B:…`, relative to its `workdir`).
pub fn controller_files(path: &Path) -> Result<BTreeSet<PathBuf>, FingerprintError> {
    let mut out = BTreeSet::new();
    let mut todo = vec![path.to_path_buf()];
    while let Some(file) = todo.pop() {
        if !out.insert(file.clone()) {
            continue;
        }
        let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
        let text =
            crate::io::read_input_to_string(&file).map_err(|source| FingerprintError { path: file.clone(), source })?;
        let Ok(table) = text.parse::<toml::Table>() else { continue };
        let external = table.get("type").and_then(|v| v.as_str()) == Some("external");
        let stem = file.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        if external || stem == "controller" {
            walk(&dir, &mut out)?;
            let workdir = dir.join(table.get("workdir").and_then(|v| v.as_str()).unwrap_or("."));
            if let Some(env) = table.get("env").and_then(|v| v.as_table()) {
                for value in env.values().filter_map(|v| v.as_str()) {
                    for part in value.split(':').filter(|p| !p.is_empty()) {
                        let p = absolute(&workdir.join(part));
                        if p.is_dir() {
                            walk(&p, &mut out)?;
                        } else if p.is_file() {
                            out.insert(p);
                        }
                    }
                }
            }
        } else {
            let artifacts = dir.join(&stem);
            if artifacts.is_dir() {
                walk(&artifacts, &mut out)?;
            }
        }
        let mut strings = Vec::new();
        let value = toml::Value::Table(table);
        collect_strings(&value, &mut strings);
        for s in strings {
            let p = absolute(&dir.join(s));
            if p.is_file() {
                if p.extension().is_some_and(|e| e == "toml") {
                    todo.push(p);
                } else {
                    out.insert(p);
                }
            }
        }
    }
    Ok(out)
}

fn collect_strings<'a>(v: &'a toml::Value, out: &mut Vec<&'a str>) {
    match v {
        toml::Value::String(s) => out.push(s),
        toml::Value::Array(a) => a.iter().for_each(|v| collect_strings(v, out)),
        toml::Value::Table(t) => t.values().for_each(|v| collect_strings(v, out)),
        _ => {}
    }
}

/// Every file under `dir` (recursively, symlinks followed), names in [`skipped`] left out.
fn walk(dir: &Path, out: &mut BTreeSet<PathBuf>) -> Result<(), FingerprintError> {
    let err = |source| FingerprintError { path: dir.to_path_buf(), source };
    for entry in std::fs::read_dir(dir).map_err(err)? {
        let entry = entry.map_err(err)?;
        let name = entry.file_name().to_string_lossy().to_string();
        if skipped(&name) {
            continue;
        }
        let p = dir.join(&name);
        if p.is_dir() {
            walk(&p, out)?;
        } else if p.is_file() {
            out.insert(p);
        }
    }
    Ok(())
}

/// `p` made absolute (joined to the current folder) and cleaned lexically (`.` and `..` resolved
/// without following symlinks).
fn absolute(p: &Path) -> PathBuf {
    let joined = if p.is_absolute() { p.to_path_buf() } else { std::env::current_dir().unwrap_or_default().join(p) };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// `p` relative to `base` (both absolute and clean), with `..` where needed.
fn relative(p: &Path, base: &Path) -> PathBuf {
    let pc: Vec<_> = p.components().collect();
    let bc: Vec<_> = base.components().collect();
    let common = pc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..bc.len() {
        out.push("..");
    }
    for c in &pc[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv128_reference_value() {
        let mut h = Fnv128::new();
        h.update(b"a");
        assert_eq!(h.finalize(), "d228cb696f1a8caf78912b704e4a8964");
    }

    #[test]
    fn relative_paths_are_lexical() {
        assert_eq!(relative(Path::new("/a/b/c.toml"), Path::new("/a/d")), PathBuf::from("../b/c.toml"));
        assert_eq!(absolute(Path::new("/a/./b/../c")), PathBuf::from("/a/c"));
    }

    #[test]
    fn differences_name_the_components() {
        let a = Fingerprint { components: [("x".into(), "1".into()), ("y".into(), "2".into())].into() };
        let mut b = a.clone();
        assert!(a.differences(&b).is_empty());
        b.components.insert("y".into(), "3".into());
        b.components.insert("z".into(), "4".into());
        assert_eq!(a.differences(&b), vec!["y changed", "z only in one of them"]);
    }
}
