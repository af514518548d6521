//! Before a command writes into its output folders: remove the temporary files that crashed writers
//! left there (`dpbench::io::remove_stale_temps`, docs/robustness-of-inputs.md), saying so on stderr.

use std::path::Path;

/// Clear the output folders `dirs` and their subfolders (each folder once).
pub(super) fn clear_dirs(dirs: &[&Path]) {
    for line in dpbench::io::remove_stale_temps_in(dirs) {
        eprintln!("{line}");
    }
}

/// Clear the temporary files beside the single output files `files`.
pub(super) fn clear_files(files: &[&Path]) {
    for &f in files {
        for line in dpbench::io::remove_stale_temps_of(f).lines(f) {
            eprintln!("{line}");
        }
    }
}
