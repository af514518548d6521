//! The reference project's data (`../shared/reference-data`, beside the repository, never committed):
//! tests that compare against it skip visibly when it is absent.

use std::path::{Path, PathBuf};

/// The reference-data folder, or `None` with a visible skip message naming `test`.
pub(crate) fn reference_data(test: &str) -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference-data");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("SKIPPED {test}: {} not found (the reference's policies live there)", dir.display());
        None
    }
}

/// `<reference-data>/<name>`, or `None` with a visible skip message when it does not exist.
pub(crate) fn reference_file(name: &str) -> Option<PathBuf> {
    let p = super::root().join("../shared/reference-data").join(name);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("SKIPPED: {} not found (reference data absent)", p.display());
        None
    }
}
