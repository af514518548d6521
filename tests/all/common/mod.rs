//! Helpers shared by the integration tests: paths into the repository, running the `dpbench` binary,
//! temporary directories, the shipped models (`models`), hand-built run-table rows (`runs`), the Python
//! check (`python`), the browser check (`browser`), the reference-data check (`reference`), SB3
//! policy files (`sb3_files`) and the counting allocator of the no-allocation tests (`alloc_count`).
//!
//! The test modules of `tests/all` use them as `crate::common`.

pub(crate) mod alloc_count;
pub(crate) mod browser;
pub(crate) mod import_graph;
pub(crate) mod models;
pub(crate) mod python;
pub(crate) mod reference;
pub(crate) mod runs;
pub(crate) mod sb3_files;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository (the crate's manifest directory).
pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `root()/tests/fixtures/<rel>`.
pub(crate) fn fixture(rel: impl AsRef<Path>) -> PathBuf {
    root().join("tests/fixtures").join(rel)
}

/// The `dpbench` binary as a command, in the caller's working directory.
pub(crate) fn dpbench_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dpbench"))
}

/// Runs `dpbench ARGS` in the repository and returns its output.
pub(crate) fn dpbench(args: &[&str]) -> Output {
    dpbench_command().args(args).current_dir(root()).output().unwrap()
}

/// The stdout of a command that must have succeeded (else the test fails, showing its stderr).
pub(crate) fn ok(o: &Output) -> String {
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// A fresh temporary directory, removed when dropped.
pub(crate) fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}
