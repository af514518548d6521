//! Temporary files that a crashed writer left behind: every atomic write names its temporary file
//! `.NAME.tmp-PID-HOST` (the writer's process id and host name, see [`temp_name`]); a command that
//! writes into an output folder first removes those of its folder and subfolders whose writer is gone.
//!
//! When a writer counts as alive (the file is then never touched): its host is another host (its
//! processes cannot be seen from here, e.g. a shard on another node of a shared file system), or its PID
//! is this process, or a process with that PID exists, is not a zombie and started no later than the
//! file was last modified (+ [`START_SLACK`]). The start time settles PID reuse: a process that started
//! after the file was last written cannot have written it, so a dead writer's PID taken by a later
//! process (a dpbench or anything else) does not keep the file. Anything that cannot be read (no
//! `/proc`, an unreadable `stat`) counts as alive. Names without a host (`.NAME.tmp-PID`, from earlier
//! versions) are taken as this host's.

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// How much later than the file's modification time a process may appear to have started and still
/// count as its writer: the boot time in `/proc/stat` has whole seconds, and clocks are adjusted.
pub(super) const START_SLACK: Duration = Duration::from_secs(2);

/// The temporary file of an atomic write of `name` by this process.
pub(super) fn temp_name(name: &str) -> String {
    format!(".{name}.tmp-{}-{}", std::process::id(), host())
}

/// This host's name, as put into temporary file names (`-` for none: never a real host name, so such
/// files are never removed by a host that has a name).
fn host() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let mut buf = [0u8; 256];
        #[cfg(unix)]
        // SAFETY: gethostname(2) writes at most `buf.len()` bytes into the buffer it is given.
        let ok = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) } == 0;
        #[cfg(not(unix))]
        let ok = false;
        let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
        let name: String = String::from_utf8_lossy(&buf[..end])
            .chars()
            .filter(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '.')
            .collect();
        if ok && !name.is_empty() {
            name
        } else {
            "-".to_string()
        }
    })
}

/// The writer a file name says it has: `.NAME.tmp-PID-HOST` or `.NAME.tmp-PID`.
fn writer_of(file_name: &str) -> Option<(u32, Option<&str>)> {
    if !file_name.starts_with('.') {
        return None;
    }
    let (_, tail) = file_name.rsplit_once(".tmp-")?;
    let (pid, host) = match tail.split_once('-') {
        Some((pid, host)) => (pid, Some(host)),
        None => (tail, None),
    };
    if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((pid.parse().ok()?, host))
}

/// What [`remove_stale_temps`] did.
#[derive(Debug, Default)]
pub struct StaleTemps {
    /// The files removed.
    pub removed: Vec<PathBuf>,
    /// Files that should have gone but could not be removed, with the error.
    pub failed: Vec<(PathBuf, std::io::Error)>,
}

impl StaleTemps {
    /// What to tell the user about clearing `place`: a line for the files removed (if any) and one per
    /// file that could not be removed.
    pub fn lines(&self, place: &Path) -> Vec<String> {
        let removed = (!self.removed.is_empty()).then(|| {
            format!("removed {} temporary file(s) of crashed writers under {}", self.removed.len(), place.display())
        });
        let failed = self
            .failed
            .iter()
            .map(|(path, e)| format!("warning: could not remove the stale temporary file {}: {e}", path.display()));
        removed.into_iter().chain(failed).collect()
    }
}

/// Remove the temporary files that crashed writers left in the output folders `dirs` and their
/// subfolders (each folder once; `docs/robustness-of-inputs.md`); the lines saying so.
pub fn remove_stale_temps_in(dirs: &[&Path]) -> Vec<String> {
    let mut seen: Vec<&Path> = Vec::new();
    let mut lines = Vec::new();
    for &d in dirs {
        if seen.contains(&d) {
            continue;
        }
        seen.push(d);
        lines.extend(remove_stale_temps(d).lines(d));
    }
    lines
}

/// Remove the temporary files of dead writers in `dir` and its subfolders (symbolic links are not
/// followed; a missing `dir` has none). Never fails: what cannot be read is skipped, what cannot be
/// removed is listed in `failed`.
pub fn remove_stale_temps(dir: &Path) -> StaleTemps {
    let mut done = StaleTemps::default();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for entry in entries.flatten() {
            let Ok(kind) = entry.file_type() else { continue };
            if kind.is_dir() {
                stack.push(entry.path());
            } else if kind.is_file() {
                remove_if_stale(&entry.path(), &mut done);
            }
        }
    }
    done
}

/// Remove the temporary files of dead writers of the one file `target` (those beside it), for
/// commands whose output is a single file.
pub fn remove_stale_temps_of(target: &Path) -> StaleTemps {
    let mut done = StaleTemps::default();
    let (Some(name), dir) = (target.file_name(), target.parent().filter(|p| !p.as_os_str().is_empty())) else {
        return done;
    };
    let prefix = format!(".{}.tmp-", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(dir.unwrap_or(Path::new("."))) else { return done };
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().to_string();
        if file_name.starts_with(&prefix) && entry.file_type().is_ok_and(|k| k.is_file()) {
            remove_if_stale(&entry.path(), &mut done);
        }
    }
    done
}

fn remove_if_stale(path: &Path, done: &mut StaleTemps) {
    let Some((pid, file_host)) = path.file_name().and_then(|n| n.to_str()).and_then(writer_of) else { return };
    if file_host.is_some_and(|h| h != host()) {
        return;
    }
    let Ok(modified) = std::fs::symlink_metadata(path).and_then(|m| m.modified()) else { return };
    if writer_alive(pid, modified) {
        return;
    }
    match std::fs::remove_file(path) {
        Ok(()) => done.removed.push(path.to_path_buf()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => done.failed.push((path.to_path_buf(), e)),
    }
}

/// Whether process `pid` of this host may be the writer of a file last modified at `modified`.
fn writer_alive(pid: u32, modified: SystemTime) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(target_os = "linux")]
    return linux::alive(pid, modified);
    #[cfg(all(unix, not(target_os = "linux")))]
    {
        let _ = modified;
        // SAFETY: kill(2) with signal 0 sends nothing; it only checks that the process exists.
        let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
        return r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH);
    }
    #[cfg(not(unix))]
    {
        let _ = modified;
        true
    }
}

#[cfg(target_os = "linux")]
mod linux {
    use std::time::{Duration, SystemTime};

    /// Alive: `/proc/PID` exists, the process is no zombie, and it started no later than `modified`
    /// (+ slack). Only a missing `/proc/PID` or a later start proves the writer gone.
    pub(super) fn alive(pid: u32, modified: SystemTime) -> bool {
        let stat = match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
            Ok(s) => s,
            Err(e) => return e.kind() != std::io::ErrorKind::NotFound,
        };
        // after the command name in parentheses: state (field 3) … starttime (field 22)
        let Some((_, rest)) = stat.rsplit_once(')') else { return true };
        let fields: Vec<&str> = rest.split_whitespace().collect();
        if fields.first() == Some(&"Z") {
            return false;
        }
        let Some(start) = fields.get(19).and_then(|t| t.parse::<u64>().ok()).and_then(started_at) else {
            return true;
        };
        start <= modified + super::START_SLACK
    }

    /// The wall-clock time of `ticks` clock ticks after boot.
    fn started_at(ticks: u64) -> Option<SystemTime> {
        let stat = std::fs::read_to_string("/proc/stat").ok()?;
        let btime: u64 = stat.lines().find_map(|l| l.strip_prefix("btime "))?.trim().parse().ok()?;
        // SAFETY: sysconf(3) only reads a configuration value.
        let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
        if hz <= 0 {
            return None;
        }
        let since_boot = Duration::from_secs_f64(ticks as f64 / hz as f64);
        Some(SystemTime::UNIX_EPOCH + Duration::from_secs(btime) + since_boot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_writer_from_the_name() {
        assert_eq!(writer_of(".runs.parquet.tmp-123-node-7.lan"), Some((123, Some("node-7.lan"))));
        assert_eq!(writer_of(".a.tmp-1.tmp-42"), Some((42, None)));
        assert_eq!(writer_of(".runs.parquet.tmp-"), None);
        assert_eq!(writer_of(".runs.parquet.tmp-x1"), None);
        assert_eq!(writer_of("runs.parquet.tmp-12"), None);
        assert_eq!(writer_of(".runs.parquet"), None);
        let mine = temp_name("a.svg");
        assert_eq!(writer_of(&mine), Some((std::process::id(), Some(host()))));
    }

    /// A process that has exited and been reaped: its PID names no process (until reused).
    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    #[test]
    fn removes_dead_writers_files_only() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("data/deeper");
        std::fs::create_dir_all(&sub).unwrap();
        let dead = dead_pid();
        let h = host();
        let stale = [dir.path().join(format!(".runs.parquet.tmp-{dead}-{h}")), sub.join(format!(".a.svg.tmp-{dead}"))];
        let kept = [
            // this process, alive
            dir.path().join(format!(".b.svg.tmp-{}-{h}", std::process::id())),
            // another host's writer is never judged from here
            dir.path().join(format!(".c.svg.tmp-{dead}-elsewhere.example")),
            // not temporary files
            dir.path().join("runs.parquet"),
            sub.join(format!("x.tmp-{dead}")),
        ];
        for p in stale.iter().chain(&kept) {
            std::fs::write(p, b"x").unwrap();
        }
        let done = remove_stale_temps(dir.path());
        assert!(done.failed.is_empty());
        let mut removed = done.removed.clone();
        removed.sort();
        let mut want = stale.to_vec();
        want.sort();
        assert_eq!(removed, want);
        assert!(stale.iter().all(|p| !p.exists()) && kept.iter().all(|p| p.exists()));
        assert_eq!(remove_stale_temps(&dir.path().join("missing")).removed.len(), 0);
    }

    #[test]
    fn a_reused_pid_does_not_keep_an_older_file_and_a_live_writer_keeps_its_own() {
        let dir = tempfile::tempdir().unwrap();
        let mut live = std::process::Command::new("sleep").arg("30").spawn().unwrap();
        let old = dir.path().join(format!(".old.toml.tmp-{}-{}", live.id(), host()));
        let fresh = dir.path().join(format!(".new.toml.tmp-{}-{}", live.id(), host()));
        std::fs::write(&old, b"x").unwrap();
        std::fs::write(&fresh, b"x").unwrap();
        // `old` was last written a minute before the process with its PID started: not its writer
        let minute_ago = SystemTime::now() - Duration::from_secs(60);
        std::fs::File::options().write(true).open(&old).unwrap().set_modified(minute_ago).unwrap();
        let done = remove_stale_temps(dir.path());
        live.kill().unwrap();
        live.wait().unwrap();
        #[cfg(target_os = "linux")]
        assert_eq!(done.removed, vec![old.clone()]);
        assert!(fresh.exists(), "the live writer's file is kept");
    }

    #[test]
    fn a_single_file_target_clears_only_its_own_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let dead = dead_pid();
        let mine = dir.path().join(format!(".roa.toml.tmp-{dead}-{}", host()));
        let other = dir.path().join(format!(".other.toml.tmp-{dead}-{}", host()));
        std::fs::write(&mine, b"x").unwrap();
        std::fs::write(&other, b"x").unwrap();
        let done = remove_stale_temps_of(&dir.path().join("roa.toml"));
        assert_eq!(done.removed, vec![mine]);
        assert!(other.exists());
    }
}
