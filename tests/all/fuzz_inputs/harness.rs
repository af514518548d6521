//! Running one fuzz case: a mirror of the repository with the mutated file in a temp dir, the
//! `dpbench` binary under a memory limit and a timeout, and the verdict on its exit (0, 1 for
//! `check`, or 2 with one error line naming a file — anything else is a failure, reported with the
//! seed that reproduces it).

use std::collections::BTreeSet;
use std::ffi::OsString;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::mutate::{mutate, FileFate, Mutation};
use crate::common::root;

/// Address-space limit of every case (the binary maps ~100 MB; a case needing more is a failure).
pub(super) const MEMORY_LIMIT_BYTES: u64 = 3 << 30;
/// Wall-clock limit of every case (valid cases take well under a second): `DPBENCH_FUZZ_TIMEOUT_S`,
/// default 30 s. A case reported as a hang on a starved machine (a long run at `nice -n 19` beside
/// builds) is confirmed by rerunning its seed.
pub(super) fn timeout() -> Duration {
    let s = std::env::var("DPBENCH_FUZZ_TIMEOUT_S").ok().and_then(|v| v.parse().ok()).unwrap_or(30.0);
    Duration::from_secs_f64(s)
}

/// Cases per kind: `DPBENCH_FUZZ_CASES` (default 200, the CI run).
pub(super) fn cases() -> u64 {
    std::env::var("DPBENCH_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(200)
}

/// First seed: `DPBENCH_FUZZ_SEED` (default 0); case i has seed `first + i`.
pub(super) fn first_seed() -> u64 {
    std::env::var("DPBENCH_FUZZ_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(0)
}

/// The binary under test: `DPBENCH_FUZZ_BIN` (a copy, so a long run survives rebuilds), else cargo's.
pub(super) fn binary() -> PathBuf {
    std::env::var_os("DPBENCH_FUZZ_BIN").map(PathBuf::from).unwrap_or_else(|| env!("CARGO_BIN_EXE_dpbench").into())
}

/// Build `dest` as a mirror of the repository: the ancestors of every target are real folders whose
/// other entries are symbolic links into the repository, and the targets are copies (to be mutated).
pub(super) fn mirror(dest: &Path, targets: &[&str]) {
    let root = root();
    let mut real: BTreeSet<PathBuf> = BTreeSet::new();
    for t in targets {
        let mut p = Path::new(t).parent();
        while let Some(d) = p {
            real.insert(d.to_path_buf());
            p = d.parent();
        }
    }
    let targets: BTreeSet<PathBuf> = targets.iter().map(PathBuf::from).collect();
    for d in &real {
        std::fs::create_dir_all(dest.join(d)).unwrap();
        for e in std::fs::read_dir(root.join(d)).unwrap() {
            let rel = d.join(e.unwrap().file_name());
            if real.contains(&rel) || targets.contains(&rel) || rel == Path::new("target") {
                continue;
            }
            std::os::unix::fs::symlink(root.join(&rel), dest.join(&rel)).unwrap();
        }
    }
    for t in &targets {
        std::fs::copy(root.join(t), dest.join(t)).unwrap();
    }
}

/// Write the mutation over `path` (deleting it, or replacing it by a folder or a link to /dev/zero).
pub(super) fn apply(path: &Path, m: &Mutation) {
    let _ = std::fs::remove_file(path);
    match m.fate {
        FileFate::Edited => std::fs::write(path, &m.bytes).unwrap(),
        FileFate::Missing => {}
        FileFate::Directory => std::fs::create_dir(path).unwrap(),
        FileFate::DevZero => std::os::unix::fs::symlink("/dev/zero", path).unwrap(),
    }
}

/// Mutate the file `path` (already a copy of its base) by `seed`; returns the mutation.
pub(super) fn mutate_file(path: &Path, seed: u64) -> Mutation {
    let base = std::fs::read(path).unwrap();
    let m = mutate(&base, seed);
    apply(path, &m);
    m
}

/// How a case ended.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Verdict {
    /// Exit 0 (or 1 from `check`): the mutated input was accepted.
    Accepted,
    /// Exit 2 with one error line from a reader (TOML, CSV, JSON, Parquet, safetensors, the file itself).
    RejectedByReader,
    /// Exit 2 with one error line from validation (the input parsed, a value was refused).
    RejectedByValidation,
    /// A panic, a crash, a hang, an exit code outside the contract, or an error naming no file.
    Failure(String),
}

/// Words of a reader's error (the input did not get past its parser).
const READER_WORDS: &[&str] = &[
    "not valid TOML",
    "not valid UTF-8",
    "cannot read",
    "cannot open",
    "could not read",
    "regular file",
    "is a directory",
    "No such file",
    "CSV error",
    "Parquet",
    "safetensors",
    "JSON",
];

/// Run `dpbench ARGS` in `dir` with `env` and judge it. `exit_ok`: the accepted exit codes besides 2.
pub(super) fn run_case(
    dir: &Path,
    target: &str,
    args: &[OsString],
    env: &[(&str, String)],
    exit_ok: &[i32],
) -> (Verdict, String) {
    run_program(&binary(), dir, target, args, env, exit_ok, timeout())
}

/// [`run_case`] for any program and timeout (the harness's own tests use `sh`).
pub(super) fn run_program(
    program: &Path,
    dir: &Path,
    target: &str,
    args: &[OsString],
    env: &[(&str, String)],
    exit_ok: &[i32],
    timeout: Duration,
) -> (Verdict, String) {
    let out = dir.join(".stdout");
    let err = dir.join(".stderr");
    let mut cmd = Command::new(program);
    cmd.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap());
    for (k, v) in env {
        cmd.env(k, v);
    }
    // SAFETY: only async-signal-safe calls (setpgid, setrlimit) between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            libc::setpgid(0, 0);
            let mem = libc::rlimit { rlim_cur: MEMORY_LIMIT_BYTES, rlim_max: MEMORY_LIMIT_BYTES };
            libc::setrlimit(libc::RLIMIT_AS, &mem);
            let none = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
            libc::setrlimit(libc::RLIMIT_CORE, &none);
            Ok(())
        });
    }
    let start = Instant::now();
    let mut child = cmd.spawn().unwrap();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > timeout {
            // the whole process group: dpbench and any controller it started
            unsafe { libc::kill(-(child.id() as i32), libc::SIGKILL) };
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    unsafe { libc::kill(-(child.id() as i32), libc::SIGKILL) };
    let stderr = std::fs::read_to_string(&err).map(|s| s.to_string()).unwrap_or_default();
    let tail: String =
        stderr.lines().rev().take(6).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join("\n");
    let tail = tail.chars().take(1500).collect::<String>();
    let Some(status) = status else {
        return (Verdict::Failure(format!("hang: no exit after {timeout:?}")), tail);
    };
    let verdict = match status.code() {
        _ if stderr.contains("panicked") => Verdict::Failure("panic".into()),
        None => {
            use std::os::unix::process::ExitStatusExt;
            Verdict::Failure(format!("killed by signal {}", status.signal().unwrap_or(0)))
        }
        Some(2) => {
            let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
            if errors.len() != 1 {
                Verdict::Failure(format!("exit 2 with {} error lines", errors.len()))
            } else if !names_a_file(errors[0], target) {
                Verdict::Failure("the error line names no file".into())
            } else if READER_WORDS.iter().any(|w| without_paths(errors[0]).contains(w)) {
                Verdict::RejectedByReader
            } else {
                Verdict::RejectedByValidation
            }
        }
        Some(c) if exit_ok.contains(&c) => Verdict::Accepted,
        Some(c) => Verdict::Failure(format!("exit code {c}")),
    };
    (verdict, tail)
}

/// The line without its paths (words with a `/` or a `.` inside), whose names would match the words.
fn without_paths(line: &str) -> String {
    line.split_whitespace()
        .filter(|w| !w.contains('/') && !w.trim_end_matches([':', '.', ',', ')']).contains('.'))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Whether an error line names a file: a path with an extension dpbench reads, a folder, an
/// option, or a component of the mutated file's path.
fn names_a_file(line: &str, target: &str) -> bool {
    [".toml", ".csv", ".parquet", ".safetensors", ".journal", ".json", ".py", "/", "--"]
        .iter()
        .any(|w| line.contains(w))
        || Path::new(target).iter().any(|c| line.contains(&*c.to_string_lossy()))
}

/// The tally of one kind's cases, and its failures.
#[derive(Debug, Default)]
pub(super) struct Tally {
    pub kind: String,
    pub cases: u64,
    pub accepted: u64,
    pub by_reader: u64,
    pub by_validation: u64,
    pub failures: Vec<String>,
}

impl Tally {
    pub(super) fn new(kind: &str) -> Self {
        Tally { kind: kind.into(), ..Default::default() }
    }

    pub(super) fn record(&mut self, seed: u64, what: &str, m: &Mutation, v: Verdict, tail: &str) {
        self.cases += 1;
        match v {
            Verdict::Accepted => self.accepted += 1,
            Verdict::RejectedByReader => self.by_reader += 1,
            Verdict::RejectedByValidation => self.by_validation += 1,
            Verdict::Failure(why) => self.failures.push(format!(
                "{kind} seed {seed} ({what}; {ops}): {why}\n  reproduce: DPBENCH_FUZZ_SEED={seed} DPBENCH_FUZZ_CASES=1 \
                 cargo test --release --test all -- --exact fuzz_inputs::{kind}\n  stderr: {tail}",
                kind = self.kind,
                ops = m.ops.join(", ")
            )),
        }
    }

    /// Print the counts (one line, also appended to `$DPBENCH_FUZZ_LOG` if set) and fail on any failure.
    pub(super) fn finish(self) {
        let past = self.accepted + self.by_validation;
        let line = format!(
            "fuzz {}: {} cases, {} accepted, {} rejected by validation, {} by the reader, {} failures; {:.0}% past the parser",
            self.kind,
            self.cases,
            self.accepted,
            self.by_validation,
            self.by_reader,
            self.failures.len(),
            100.0 * past as f64 / self.cases.max(1) as f64
        );
        eprintln!("{line}");
        if let Ok(log) = std::env::var("DPBENCH_FUZZ_LOG") {
            use std::io::Write;
            let mut f = std::fs::OpenOptions::new().create(true).append(true).open(log).unwrap();
            writeln!(f, "{line}").unwrap();
            for fail in &self.failures {
                writeln!(f, "{fail}").unwrap();
            }
        }
        assert!(
            self.failures.is_empty(),
            "{line}\n{}",
            self.failures.iter().take(10).cloned().collect::<Vec<_>>().join("\n")
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn judge(script: &str, target: &str, timeout_s: f64) -> Verdict {
        let dir = tempfile::tempdir().unwrap();
        let args = [OsString::from("-c"), OsString::from(script)];
        run_program(Path::new("/bin/sh"), dir.path(), target, &args, &[], &[0], Duration::from_secs_f64(timeout_s)).0
    }

    #[test]
    fn the_verdicts_catch_panics_crashes_hangs_memory_and_errors_naming_no_file() {
        assert_eq!(judge("exit 0", "a.toml", 10.0), Verdict::Accepted);
        assert_eq!(
            judge("echo 'error: a.toml: key `x`: bad' >&2; exit 2", "a.toml", 10.0),
            Verdict::RejectedByValidation
        );
        assert_eq!(
            judge("echo 'error: a.toml: not valid TOML' >&2; exit 2", "a.toml", 10.0),
            Verdict::RejectedByReader
        );
        assert_eq!(
            judge("echo 'thread main panicked at x' >&2; exit 101", "a.toml", 10.0),
            Verdict::Failure("panic".into())
        );
        assert_eq!(judge("exit 3", "a.toml", 10.0), Verdict::Failure("exit code 3".into()));
        assert_eq!(
            judge("echo 'error: bad' >&2; exit 2", "a.toml", 10.0),
            Verdict::Failure("the error line names no file".into())
        );
        assert_eq!(
            judge("echo 'error: a.toml' >&2; echo 'error: a.toml' >&2; exit 2", "a.toml", 10.0),
            Verdict::Failure("exit 2 with 2 error lines".into())
        );
        assert_eq!(judge("kill -ABRT $$", "a.toml", 10.0), Verdict::Failure("killed by signal 6".into()));
        let start = Instant::now();
        assert_eq!(judge("sleep 20", "a.toml", 0.3), Verdict::Failure("hang: no exit after 300ms".into()));
        assert!(start.elapsed() < Duration::from_secs(5), "the hang is killed at its timeout");
        // the address-space limit: 4 GiB cannot be had (dd's buffer is one allocation)
        let v = judge("dd if=/dev/zero of=/dev/null bs=4G count=1 2>/dev/null", "a.toml", 10.0);
        assert!(matches!(v, Verdict::Failure(ref why) if why.starts_with("exit code")), "{v:?}");
    }
}
