//! Before a command writes into its output folders: remove the temporary files that crashed writers
//! left there (`dpbench::io::remove_stale_temps`, docs/robustness-of-inputs.md), saying so on stderr.

use std::path::Path;

use dpbench::io::StaleTemps;

/// Clear the output folders `dirs` and their subfolders (each folder once).
pub fn clear_dirs(dirs: &[&Path]) {
    for line in dpbench::job::clear_stale_temps(dirs) {
        eprintln!("{line}");
    }
}

/// Clear the temporary files beside the single output files `files`.
pub fn clear_files(files: &[&Path]) {
    for &f in files {
        tell(f, dpbench::io::remove_stale_temps_of(f));
    }
}

fn tell(place: &Path, done: StaleTemps) {
    if !done.removed.is_empty() {
        eprintln!("removed {} temporary file(s) of crashed writers under {}", done.removed.len(), place.display());
    }
    for (path, e) in done.failed {
        eprintln!("warning: could not remove the stale temporary file {}: {e}", path.display());
    }
}
