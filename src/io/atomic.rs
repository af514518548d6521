//! Atomic file writes: content goes to a temporary file beside the target, which is then renamed
//! over it, so an interrupted run never leaves a partial file. A crash may leave the temporary file;
//! `super::stale` removes those of dead writers.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::test_hooks::CRASH_AT;

/// What a fill function may fail with: any error (its chain is kept as the cause).
pub type FillError = Box<dyn std::error::Error + Send + Sync>;

/// An atomic write that failed; the message names the file, the cause follows.
#[derive(Debug, thiserror::Error)]
pub enum AtomicWriteError {
    /// The target's folder could not be created.
    #[error("could not create {}", dir.display())]
    CreateDir {
        /// The folder.
        dir: PathBuf,
        /// Why it could not be created.
        #[source]
        source: std::io::Error,
    },
    /// Creating, filling, syncing or renaming the temporary file failed.
    #[error("could not write {}", path.display())]
    Write {
        /// The target file (not the temporary one).
        path: PathBuf,
        /// The I/O error, or the fill function's own error.
        #[source]
        source: FillError,
    },
}

/// The steps of an atomic write at which the test hook [`CRASH_AT`] aborts the process, as a crash there
/// would, so tests can prove no output is ever torn.
#[derive(Debug, Clone, Copy)]
enum Stage {
    /// The temporary file exists with part of its content (a byte buffer: its first half).
    TempIncomplete,
    /// The content is written, not yet synced.
    TempWritten,
    /// The temporary file is complete and synced; the rename is next.
    BeforeRename,
    /// The rename is done.
    AfterRename,
}

fn crash_point(stage: Stage, path: &Path) {
    static AT: std::sync::OnceLock<Option<usize>> = std::sync::OnceLock::new();
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let Some(at) = *AT.get_or_init(crate::test_hooks::crash_at) else {
        return;
    };
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
    if n == at {
        eprintln!("{CRASH_AT}: aborting at write step {n} ({stage:?}) of {}", path.display());
        std::process::abort();
    }
}

/// Write a file atomically: `fill` writes the content into a temporary file in the same
/// directory, which is then renamed over `path`. On failure the temporary file is removed.
pub fn write_atomic_with<F>(path: &Path, fill: F) -> Result<(), AtomicWriteError>
where
    F: FnOnce(&mut std::fs::File) -> Result<(), FillError>,
{
    write_staged(path, |file| {
        crash_point(Stage::TempIncomplete, path);
        fill(file)
    })
}

fn write_staged<F>(path: &Path, fill: F) -> Result<(), AtomicWriteError>
where
    F: FnOnce(&mut std::fs::File) -> Result<(), FillError>,
{
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|source| AtomicWriteError::CreateDir { dir: dir.to_path_buf(), source })?;
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let tmp = dir.join(super::stale::temp_name(&name));
    let result = (|| -> Result<(), FillError> {
        let mut file = std::fs::File::create(&tmp)?;
        fill(&mut file)?;
        crash_point(Stage::TempWritten, path);
        file.flush()?;
        file.sync_all()?;
        Ok(())
    })();
    if let Err(source) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(AtomicWriteError::Write { path: path.to_path_buf(), source });
    }
    crash_point(Stage::BeforeRename, path);
    std::fs::rename(&tmp, path)
        .map_err(|e| AtomicWriteError::Write { path: path.to_path_buf(), source: Box::new(e) })?;
    crash_point(Stage::AfterRename, path);
    Ok(())
}

/// [`write_atomic_with`] for a byte buffer.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), AtomicWriteError> {
    write_staged(path, |f| {
        let half = bytes.len() / 2;
        f.write_all(&bytes[..half])?;
        crash_point(Stage::TempIncomplete, path);
        Ok(f.write_all(&bytes[half..])?)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_replaces_and_names_the_file_on_failure() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub/a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let e = write_atomic_with(&p, |_| Err("no".into())).unwrap_err();
        assert_eq!(e.to_string(), format!("could not write {}", p.display()));
        assert_eq!(std::error::Error::source(&e).unwrap().to_string(), "no");
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(p.parent().unwrap()).unwrap().count(), 1);
    }
}
