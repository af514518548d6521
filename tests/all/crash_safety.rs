//! Crash safety of `dpbench run`'s outputs (`docs/robustness-of-inputs.md`): the run is aborted at
//! every step of every atomic write (`DPBENCH_TEST_CRASH_AT`: temporary file incomplete, written,
//! synced before the rename, after the rename) and SIGKILLed at random times, over the outputs of an
//! earlier run with another seed. After each crash every output file present must be byte-equal to
//! the old run's or the new run's (`timings.parquet`, whose wall times differ from run to run, must
//! read back as a table of either's shape), and the next run must succeed, give the new outputs and
//! remove the temporary files the crash left — those of dead writers only, never a live process's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use rand::{Rng, SeedableRng};

use crate::common;

use common::{dpbench_command, root, tempdir};

/// A small scenario (one robot, two controllers, three criteria: every kind of output file) with
/// the given seed and duration, as `dir/crash.toml`.
fn scenario(dir: &Path, seed: u64, t_final: f64) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let r = root().display().to_string();
    let text = format!(
        "version = \"v1\"\nseed = {seed}\nrepetitions = 2\n[simulation]\nt_final = {t_final}\n[[robots]]\nrobot = \
         \"pendubot\"\nmodel = \"{r}/scenarios/models/design_A.0_model_2.0_leaderboard.toml\"\ncontrollers = \
         [\"{r}/controllers/pendubot/lqr.toml\", \"{r}/controllers/common/zero.toml\"]\n[criteria.model]\nparameters \
         = [\"m1r1\"]\n[criteria.model.grids]\nm1r1 = {{ relative = [0.9, 1.1, 3] }}\n[criteria.u_noise]\nvalues = \
         [0.5]\n[criteria.perturbation]\nrepetitions = 2\n"
    );
    let p = dir.join("crash.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(scenario: &Path, out: &Path, env: &[(&str, String)]) -> std::process::Output {
    let mut c = dpbench_command();
    c.args(["run", &scenario.display().to_string(), "--out", &out.display().to_string(), "--threads", "1"]);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// Every file under `dir` (relative path → bytes), leaving out the journal and temporary files.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(d: &Path, base: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(entries) = std::fs::read_dir(d) else { return };
        for e in entries {
            let e = e.unwrap();
            if e.file_type().unwrap().is_dir() {
                walk(&e.path(), base, out);
            } else {
                out.insert(
                    e.path().strip_prefix(base).unwrap().display().to_string(),
                    std::fs::read(e.path()).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out.retain(|name, _| !is_temporary(name) && !name.ends_with("run.journal"));
    out
}

fn is_temporary(name: &str) -> bool {
    Path::new(name).file_name().is_some_and(|f| f.to_string_lossy().starts_with('.') && name.contains(".tmp-"))
}

fn temporaries(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .chain(std::fs::read_dir(dir.join("data")).into_iter().flatten())
        .filter(|e| is_temporary(&e.as_ref().unwrap().path().display().to_string()))
        .count()
}

fn rows(bytes: &[u8]) -> Option<usize> {
    use polars::prelude::SerReader;
    polars::prelude::ParquetReader::new(std::io::Cursor::new(bytes.to_vec())).finish().ok().map(|df| df.height())
}

/// Every output present is the old or the new version, complete.
fn assert_old_or_new(out: &Path, old: &BTreeMap<String, Vec<u8>>, new: &BTreeMap<String, Vec<u8>>, when: &str) {
    for (name, bytes) in files(out) {
        let (o, n) = (old.get(&name), new.get(&name));
        assert!(o.is_some() || n.is_some(), "{when}: {name} is in neither run's outputs");
        if name == "timings.parquet" {
            let got = rows(&bytes);
            assert!(
                got.is_some() && (got == o.and_then(|b| rows(b)) || got == n.and_then(|b| rows(b))),
                "{when}: timings.parquet is torn ({} bytes)",
                bytes.len()
            );
        } else {
            assert!(
                Some(&bytes) == o || Some(&bytes) == n,
                "{when}: {name} ({} bytes) is neither the old ({:?} bytes) nor the new ({:?} bytes) file",
                bytes.len(),
                o.map(Vec::len),
                n.map(Vec::len)
            );
        }
    }
}

struct Setup {
    _tmp: tempfile::TempDir,
    new_scenario: PathBuf,
    old_out: PathBuf,
    old: BTreeMap<String, Vec<u8>>,
    new: BTreeMap<String, Vec<u8>>,
}

fn setup() -> Setup {
    let tmp = tempdir();
    let old_scenario = scenario(&tmp.path().join("a"), 7, 2.0);
    let new_scenario = scenario(&tmp.path().join("b"), 8, 2.5);
    let old_out = tmp.path().join("old");
    common::ok(&run(&old_scenario, &old_out, &[]));
    let new_out = tmp.path().join("new");
    common::ok(&run(&new_scenario, &new_out, &[]));
    let (old, new) = (files(&old_out), files(&new_out));
    assert_eq!(old.keys().collect::<Vec<_>>(), new.keys().collect::<Vec<_>>(), "the same outputs");
    let differing = old.iter().filter(|(k, v)| new.get(*k) != Some(v)).count();
    assert!(differing > old.len() / 2, "the seeds give different outputs ({differing} of {})", old.len());
    Setup { _tmp: tmp, new_scenario, old_out, old, new }
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    for (name, bytes) in files(from) {
        let p = to.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
}

#[test]
fn an_abort_at_any_step_of_any_atomic_write_leaves_old_or_new_files() {
    let s = setup();
    let work = s._tmp.path().join("work");
    let mut aborted = 0;
    for n in 1.. {
        copy_dir(&s.old_out, &work);
        let o = run(&s.new_scenario, &work, &[("DPBENCH_TEST_CRASH_AT", n.to_string())]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        if o.status.success() {
            assert!(n > 40, "the run has only {} write steps", n - 1);
            // past the last step: the run completed with the new outputs
            assert_eq!(files(&work).keys().collect::<Vec<_>>(), s.new.keys().collect::<Vec<_>>());
            assert_old_or_new(&work, &s.new, &s.new, "the run without a crash");
            break;
        }
        assert!(stderr.contains(&format!("DPBENCH_TEST_CRASH_AT: aborting at write step {n} ")), "step {n}: {stderr}");
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(o.status.signal(), Some(libc::SIGABRT), "step {n}");
        aborted += 1;
        let when = format!("abort at write step {n}");
        assert_old_or_new(&work, &s.old, &s.new, &when);
        // the next run succeeds, gives the new outputs and removes the crashed run's temporary file
        common::ok(&run(&s.new_scenario, &work, &[]));
        assert_old_or_new(&work, &s.new, &s.new, &format!("the run after the {when}"));
        assert_eq!(temporaries(&work), 0, "the run after the {when} left a temporary file");
    }
    eprintln!("crash safety: aborted at each of {aborted} write steps; every output old or new, every next run ok");
}

#[test]
fn sigkills_at_random_times_leave_old_or_new_files() {
    let s = setup();
    let work = s._tmp.path().join("work");
    // how long a run takes here
    copy_dir(&s.old_out, &work);
    let t0 = Instant::now();
    common::ok(&run(&s.new_scenario, &work, &[]));
    let full = t0.elapsed();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(18);
    let kills = 30;
    let (mut during_write, mut finished_first) = (0, 0);
    for i in 0..kills {
        copy_dir(&s.old_out, &work);
        let mut c = Command::new(env!("CARGO_BIN_EXE_dpbench"));
        c.args(["run", &s.new_scenario.display().to_string(), "--out", &work.display().to_string(), "--threads", "1"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        let mut child = c.spawn().unwrap();
        // kill times spread over the run (the outputs are written in its second half)
        let at = full.mul_f64(rng.random_range(0.05..0.95));
        std::thread::sleep(at);
        let killed = child.try_wait().unwrap().is_none();
        let _ = child.kill();
        let _ = child.wait();
        if !killed {
            finished_first += 1;
        }
        if temporaries(&work) > 0 {
            during_write += 1;
        }
        let when = format!("SIGKILL {i} at {:?}", at);
        assert_old_or_new(&work, &s.old, &s.new, &when);
        common::ok(&run(&s.new_scenario, &work, &[]));
        assert_old_or_new(&work, &s.new, &s.new, &format!("the run after {when}"));
    }
    eprintln!(
        "crash safety: {kills} SIGKILLs over a {:.0}-ms run, {during_write} during a write (a temporary file left), \
         {finished_first} after the run had finished; every output old or new, every next run ok",
        full.as_secs_f64() * 1e3
    );
}

/// The temporary files under `dir` (any depth).
fn temporaries_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            if e.file_type().unwrap().is_dir() {
                stack.push(e.path());
            } else if is_temporary(&e.path().display().to_string()) {
                found.push(e.path());
            }
        }
    }
    found.sort();
    found
}

/// `.NAME.tmp-PID-HOST` with another PID.
fn with_pid(temp: &Path, pid: u32) -> String {
    let name = temp.file_name().unwrap().to_string_lossy().to_string();
    let (head, tail) = name.rsplit_once(".tmp-").unwrap();
    let host = tail.split_once('-').map(|(_, h)| h).unwrap();
    format!("{head}.tmp-{pid}-{host}")
}

#[test]
fn a_run_removes_dead_writers_temporary_files_at_any_depth_and_keeps_a_live_writers() {
    let s = setup();
    let work = s._tmp.path().join("work");
    copy_dir(&s.old_out, &work);
    // a crash at the first write step leaves a real temporary file of a dead process
    let o = run(&s.new_scenario, &work, &[("DPBENCH_TEST_CRASH_AT", "1".into())]);
    assert!(!o.status.success());
    let left = temporaries_under(&work);
    assert_eq!(left.len(), 1, "{left:?}");
    let crashed = &left[0];
    // the same name in a subfolder, and a live process's (a `sleep`, started before its file is written)
    let mut live = Command::new("sleep").arg("60").spawn().unwrap();
    let deep = work.join("data/deeper");
    std::fs::create_dir_all(&deep).unwrap();
    let dead_deep = deep.join(crashed.file_name().unwrap());
    std::fs::copy(crashed, &dead_deep).unwrap();
    let live_file = deep.join(with_pid(crashed, live.id()));
    std::fs::write(&live_file, b"being written").unwrap();
    let o = run(&s.new_scenario, &work, &[]);
    let stderr = common::ok(&o).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("removed 2 temporary file(s) of crashed writers under"), "{stderr}");
    assert_eq!(temporaries_under(&work), vec![live_file.clone()], "only the live writer's file is left");
    assert_old_or_new(&work, &s.new, &s.new, "the run after the crash");
    // once its writer has ended, the next run removes it too
    live.kill().unwrap();
    live.wait().unwrap();
    common::ok(&run(&s.new_scenario, &work, &[]));
    assert_eq!(temporaries_under(&work), Vec::<PathBuf>::new());
}

#[test]
fn a_site_crashed_at_its_first_write_is_rebuilt_without_force() {
    let s = setup();
    let site = s._tmp.path().join("site");
    let build = |env: &[(&str, &str)]| {
        let mut c = dpbench_command();
        c.args(["site", &s.old_out.display().to_string(), "--out", &site.display().to_string()]);
        c.envs(env.iter().copied()).output().unwrap()
    };
    assert!(!build(&[("DPBENCH_TEST_CRASH_AT", "1")]).status.success());
    assert_eq!(temporaries_under(&site).len(), 1);
    // the leftover is no foreign file: it is removed, and the site is written
    let o = build(&[]);
    common::ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("removed 1 temporary file(s) of crashed writers"));
    assert_eq!(temporaries_under(&site), Vec::<PathBuf>::new());
    assert!(site.join("index.html").is_file());
}
