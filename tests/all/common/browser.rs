//! The one check of tests that need a browser: headless Chromium (`CHROMIUM`, else `/usr/bin/chromium`
//! or `chromium` on `PATH`), Node.js and the test script's packages (`tests/browser/node_modules`,
//! from `npm ci`). Under CI (`CI=true`, which `.ci/run` exports) anything missing fails the test;
//! elsewhere the test says visibly that it skips.

use std::path::PathBuf;
use std::process::{Command, Stdio};

use super::python::in_ci;

fn runs(program: &str, arg: &str) -> bool {
    Command::new(program)
        .arg(arg)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Path of the Chromium binary, when one runs.
pub(crate) fn chromium() -> Option<PathBuf> {
    let candidates: Vec<PathBuf> = std::env::var_os("CHROMIUM")
        .map(PathBuf::from)
        .into_iter()
        .chain(["/usr/bin/chromium", "/usr/bin/chromium-browser"].map(PathBuf::from))
        .collect();
    candidates.into_iter().find(|p| p.is_file() && runs(&p.to_string_lossy(), "--version"))
}

/// What is missing for the browser tests, if anything.
fn missing() -> Option<String> {
    if chromium().is_none() {
        return Some("no Chromium found (CHROMIUM, /usr/bin/chromium; `apt-get install chromium`)".into());
    }
    if !runs("node", "--version") {
        return Some("node is not on PATH".into());
    }
    if !super::root().join("tests/browser/node_modules/playwright-core").is_dir() {
        return Some("tests/browser/node_modules is missing (run `npm ci` in tests/browser)".into());
    }
    None
}

/// Whether `test` can run in the browser. With something missing: under CI a panic (the test
/// fails); elsewhere `false` after printing `skipped: <test>: …` on stderr, and the caller returns.
pub(crate) fn browser_or_skip(test: &str) -> bool {
    let Some(why) = missing() else { return true };
    assert!(!in_ci(), "{test}: {why} (CI is set, so this fails instead of skipping)");
    eprintln!("skipped: {test}: {why}");
    false
}
