//! The one check of tests that need Python (`python3` on `PATH`): under CI (`CI=true`, which `.ci/run`
//! exports) a missing `python3` fails the test; elsewhere the test says visibly that it skips.

use std::process::{Command, Stdio};

/// Whether `python3 --version` runs.
fn python3_runs() -> bool {
    Command::new("python3")
        .arg("--version")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Whether the environment says it is CI: `CI` set to anything but empty, `0` or `false`.
pub(crate) fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !matches!(v.trim().to_ascii_lowercase().as_str(), "" | "0" | "false"))
}

/// Whether `test` can run its Python part. With `python3` missing: under CI a panic (the test fails);
/// elsewhere `false` after printing `skipped: <test>: …` on stderr, and the caller returns.
pub(crate) fn python3_or_skip(test: &str) -> bool {
    if python3_runs() {
        return true;
    }
    assert!(!in_ci(), "{test}: python3 is not on PATH (CI is set, so this fails instead of skipping)");
    eprintln!("skipped: {test}: python3 is not on PATH");
    false
}
