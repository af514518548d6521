//! `dpbench site`: report directories into one site (`docs/site.md`): each report's files under
//! `<scenario>/` (its pages get a link back to the index), an `index.html` of every board grouped
//! by score version (newest first), then scenario name, and a manifest of what was written, so a
//! second run may overwrite dpbench's own files but refuses a folder holding others.

use std::collections::BTreeSet;
use std::fmt::Write;
use std::path::{Path, PathBuf};

use super::meta::{MetaError, ReportMeta, REPORT_TOML};
use crate::report::leaderboard::{esc, href, page_end, page_start, SITE_NAV};

/// The list of files `dpbench site` wrote into its output folder.
pub const MANIFEST: &str = ".dpbench-site";

/// Why a site could not be built: one line each.
#[derive(Debug, thiserror::Error)]
pub enum SiteError {
    /// A report path given is not a directory (named).
    #[error("{0}: not a report directory (no such directory)")]
    NotADirectory(String),
    /// A report directory (named) has no `report.toml`.
    #[error("{0}: not a report directory: no report.toml (written by `dpbench run` and `dpbench score`)")]
    NoReportToml(String),
    /// A `report.toml` could not be read or parsed.
    #[error(transparent)]
    Meta(#[from] MetaError),
    /// A file `report.toml` lists is not in the report directory.
    #[error("{dir}: report.toml lists `{file}`, which is missing")]
    MissingFile {
        /// The report directory.
        dir: String,
        /// The listed file, relative to it.
        file: String,
    },
    /// A file `report.toml` lists is not a plain relative path inside the report (empty,
    /// absolute, with a backslash, or with an empty, `.` or `..` part).
    #[error("{dir}: report.toml lists `{file}`, which is not a relative path inside the report")]
    BadFile {
        /// The report directory.
        dir: String,
        /// The listed path.
        file: String,
    },
    /// The scenario name in `report.toml`, which becomes a folder of the site, is not one plain
    /// folder name (empty, `.`, `..`, or with a `/` or a backslash).
    #[error("{dir}: report.toml: scenario `{scenario}` cannot name a folder of the site (expected a plain name, without `/`, `\\`, `.` or `..`)")]
    BadScenario {
        /// The report directory.
        dir: String,
        /// The scenario name.
        scenario: String,
    },
    /// Two report directories are of the same scenario (they would share one folder).
    #[error("two reports of scenario `{scenario}`: {first} and {second}")]
    DuplicateScenario {
        /// The scenario name.
        scenario: String,
        /// The first report directory of it.
        first: String,
        /// The second report directory of it.
        second: String,
    },
    /// The output folder holds files an earlier `dpbench site` did not write, and `--force` is off.
    #[error("{out}: holds files dpbench did not write (e.g. `{file}`); pass --force to write into it anyway (nothing is deleted)")]
    ForeignFiles {
        /// The output folder.
        out: String,
        /// One such file, relative to it.
        file: String,
    },
    /// No report directory was given.
    #[error("no report directory given")]
    NoReports,
    /// Reading a report's file or writing a site file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// What [`build_site`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteSummary {
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
    /// Their total size, and that of the downloads among them (`data/`), in bytes.
    pub bytes: u64,
    /// Total size of the downloads (files under a report's `data/`), in bytes.
    pub download_bytes: u64,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SiteError + '_ {
    move |source| SiteError::Io { path: path.display().to_string(), source }
}

/// Every file under `dir`, relative, `/`-separated.
fn list_files(dir: &Path) -> Result<Vec<String>, SiteError> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        for e in std::fs::read_dir(dir.join(&rel)).map_err(io(dir))? {
            let e = e.map_err(io(dir))?;
            let r = rel.join(e.file_name());
            if e.file_type().map_err(io(dir))?.is_dir() {
                stack.push(r);
            } else {
                out.push(r.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    out.sort();
    Ok(out)
}

fn safe_relative(file: &str) -> bool {
    !file.is_empty()
        && !file.starts_with('/')
        && !file.contains('\\')
        && file.split('/').all(|p| !p.is_empty() && p != "." && p != "..")
}

/// A report directory, checked: its `report.toml` and every file it lists.
fn read_report(dir: &Path) -> Result<ReportMeta, SiteError> {
    let name = dir.display().to_string();
    if !dir.is_dir() {
        return Err(SiteError::NotADirectory(name));
    }
    let toml = dir.join(REPORT_TOML);
    if !toml.is_file() {
        return Err(SiteError::NoReportToml(name));
    }
    let meta = ReportMeta::read(&toml)?;
    for f in &meta.files {
        if !safe_relative(f) {
            return Err(SiteError::BadFile { dir: name, file: f.clone() });
        }
        if !dir.join(f).is_file() {
            return Err(SiteError::MissingFile { dir: name, file: f.clone() });
        }
    }
    Ok(meta)
}

/// Order of score versions on the index: newest (highest number) first, unknown names last.
fn version_rank(v: &str) -> (u8, i64) {
    match v.strip_prefix('v').and_then(|n| n.parse::<i64>().ok()) {
        Some(n) => (0, -n),
        None => (1, 0),
    }
}

/// The index page of every board.
fn index_html(reports: &[ReportMeta]) -> String {
    let mut out = page_start("dpbench leaderboards");
    out.push_str("<header><h1>dpbench leaderboards</h1>\n<p class=\"toc\">Every board: scenario × robot, grouped by score version. Click a board for its tables, figures, rules and controllers.</p></header>\n<main>\n");
    let mut versions: Vec<&str> = reports.iter().map(|r| r.version.as_str()).collect();
    versions.sort_by_key(|v| (version_rank(v), v.to_string()));
    versions.dedup();
    for v in versions {
        let _ = writeln!(out, "<section id=\"{}\">\n<h2>Score version {}</h2>", esc(&href(v)), esc(v));
        out.push_str("<table class=\"sortable\"><thead><tr><th data-type=\"text\" scope=\"col\">Scenario</th><th data-type=\"text\" scope=\"col\">Robot</th><th data-type=\"num\" scope=\"col\">Controllers</th><th data-type=\"text\" scope=\"col\">First</th></tr></thead>\n<tbody>\n");
        let mut in_version: Vec<&ReportMeta> = reports.iter().filter(|r| r.version == v).collect();
        in_version.sort_by(|a, b| a.scenario.cmp(&b.scenario));
        for r in in_version {
            for robot in &r.robots {
                let title = if robot.title.is_empty() { &robot.robot } else { &robot.title };
                let link = format!("{}/index.html#{}", r.scenario, robot.robot);
                let _ = writeln!(
                    out,
                    "<tr><td data-v=\"{s}\"><a href=\"{}\">{s}</a></td><td data-v=\"{t}\"><a href=\"{}\">{t}</a></td><td class=\"r\" data-v=\"{n}\">{n}</td><td data-v=\"{l}\">{l}</td></tr>",
                    esc(&href(&format!("{}/index.html", r.scenario))),
                    esc(&href(&link)),
                    s = esc(&r.scenario),
                    t = esc(title),
                    n = robot.controllers,
                    l = esc(&robot.leader),
                );
            }
        }
        out.push_str("</tbody></table>\n</section>\n");
    }
    out.push_str("</main>\n");
    out.push_str(&page_end());
    out
}

/// Build the site of `reports` in `out`. `out` may be missing, empty, or hold only files an
/// earlier `dpbench site` wrote (its manifest); anything else needs `force`. Nothing is deleted.
pub fn build_site(reports: &[PathBuf], out: &Path, force: bool) -> Result<SiteSummary, SiteError> {
    if reports.is_empty() {
        return Err(SiteError::NoReports);
    }
    let mut metas: Vec<(PathBuf, ReportMeta)> = Vec::new();
    for dir in reports {
        let meta = read_report(dir)?;
        if let Some((first, _)) = metas.iter().find(|(_, m)| m.scenario == meta.scenario) {
            return Err(SiteError::DuplicateScenario {
                scenario: meta.scenario,
                first: first.display().to_string(),
                second: dir.display().to_string(),
            });
        }
        if !safe_relative(&meta.scenario) || meta.scenario.contains('/') {
            return Err(SiteError::BadScenario { dir: dir.display().to_string(), scenario: meta.scenario });
        }
        metas.push((dir.clone(), meta));
    }
    if out.exists() && !force {
        let previous: BTreeSet<String> = std::fs::read_to_string(out.join(MANIFEST))
            .map(|s| s.lines().map(str::to_string).collect())
            .unwrap_or_default();
        if let Some(file) = list_files(out)?.into_iter().find(|f| f != MANIFEST && !previous.contains(f)) {
            return Err(SiteError::ForeignFiles { out: out.display().to_string(), file });
        }
    }
    let mut files = Vec::new();
    let (mut bytes, mut download_bytes) = (0u64, 0u64);
    let mut put = |rel: String, content: &[u8], files: &mut Vec<String>| -> Result<(), SiteError> {
        let path = out.join(&rel);
        crate::io::write_atomic(&path, content)
            .map_err(|e| SiteError::Io { path: path.display().to_string(), source: std::io::Error::other(e) })?;
        bytes += content.len() as u64;
        if rel.split('/').nth(1) == Some("data") {
            download_bytes += content.len() as u64;
        }
        files.push(rel);
        Ok(())
    };
    let nav = "<nav class=\"site\"><a href=\"../index.html\">← all boards</a></nav>";
    for (dir, meta) in &metas {
        for f in &meta.files {
            let src = dir.join(f);
            let content = crate::io::read_input(&src).map_err(io(&src))?;
            let content = if f.ends_with(".html") {
                String::from_utf8_lossy(&content).replacen(SITE_NAV, nav, 1).into_bytes()
            } else {
                content
            };
            put(format!("{}/{f}", meta.scenario), &content, &mut files)?;
        }
    }
    let all: Vec<ReportMeta> = metas.into_iter().map(|(_, m)| m).collect();
    put("index.html".to_string(), index_html(&all).as_bytes(), &mut files)?;
    files.sort();
    let manifest = files.join("\n") + "\n";
    crate::io::write_atomic(&out.join(MANIFEST), manifest.as_bytes()).map_err(|e| SiteError::Io {
        path: out.join(MANIFEST).display().to_string(),
        source: std::io::Error::other(e),
    })?;
    Ok(SiteSummary { files, bytes, download_bytes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_newest_first() {
        let mut v = vec!["v1", "v3", "x", "v2"];
        v.sort_by_key(|v| (version_rank(v), v.to_string()));
        assert_eq!(v, ["v3", "v2", "v1", "x"]);
    }

    #[test]
    fn bad_input_is_one_clear_error() {
        let tmp = tempfile::tempdir().unwrap();
        let missing = tmp.path().join("nope");
        let e = build_site(std::slice::from_ref(&missing), &tmp.path().join("out"), false).unwrap_err();
        assert!(e.to_string().ends_with("nope: not a report directory (no such directory)"), "{e}");
        let empty = tmp.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        let e = build_site(std::slice::from_ref(&empty), &tmp.path().join("out"), false).unwrap_err();
        assert!(e.to_string().contains("no report.toml"), "{e}");
        let a = tmp.path().join("a");
        std::fs::create_dir(&a).unwrap();
        let meta = ReportMeta {
            scenario: "s".into(),
            version: "v1".into(),
            files: vec!["index.html".into()],
            ..Default::default()
        };
        std::fs::write(a.join(REPORT_TOML), meta.to_toml()).unwrap();
        let e = build_site(std::slice::from_ref(&a), &tmp.path().join("out"), false).unwrap_err();
        assert!(e.to_string().contains("report.toml lists `index.html`, which is missing"), "{e}");
        std::fs::write(a.join("index.html"), format!("<p>{SITE_NAV}</p>")).unwrap();
        // a scenario name that is no plain folder name
        for scenario in ["../s", "s/t", "..", ""] {
            let bad = ReportMeta { scenario: scenario.into(), ..meta.clone() };
            std::fs::write(a.join(REPORT_TOML), bad.to_toml()).unwrap();
            let e = build_site(std::slice::from_ref(&a), &tmp.path().join("out"), false).unwrap_err().to_string();
            assert!(e.ends_with(&format!("a: report.toml: scenario `{scenario}` cannot name a folder of the site (expected a plain name, without `/`, `\\`, `.` or `..`)")), "{e}");
        }
        std::fs::write(a.join(REPORT_TOML), meta.to_toml()).unwrap();
        let b = tmp.path().join("b");
        std::fs::create_dir(&b).unwrap();
        std::fs::copy(a.join(REPORT_TOML), b.join(REPORT_TOML)).unwrap();
        std::fs::copy(a.join("index.html"), b.join("index.html")).unwrap();
        let e = build_site(&[a.clone(), b], &tmp.path().join("out"), false).unwrap_err();
        assert!(e.to_string().starts_with("two reports of scenario `s`:"), "{e}");
        // a folder with someone else's file: refused, then allowed with force, and the file stays
        let out = tmp.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("mine.txt"), "x").unwrap();
        let e = build_site(std::slice::from_ref(&a), &out, false).unwrap_err();
        assert!(e.to_string().contains("holds files dpbench did not write (e.g. `mine.txt`)"), "{e}");
        let s = build_site(std::slice::from_ref(&a), &out, true).unwrap();
        assert_eq!(s.files, ["index.html", "s/index.html"]);
        assert!(out.join("mine.txt").exists());
        assert!(std::fs::read_to_string(out.join("s/index.html")).unwrap().contains("../index.html"));
        // its own files only: a second run needs no force
        std::fs::remove_file(out.join("mine.txt")).unwrap();
        build_site(&[a], &out, false).unwrap();
    }
}
