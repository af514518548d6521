//! Controllers in any language: `type = "external"` runs a submission's program and speaks the
//! JSON-lines protocol of `docs/controller-protocol.md` with it.
//!
//! The spec keeps a pool of idle processes. A run takes one (or starts one), sends `reset`, and
//! gives it back when the run ends, so a sweep holds one long-lived process per worker thread.
//! Whatever goes wrong — the program will not start, exits, answers garbage or late, sends a
//! non-finite torque — the run's controller returns a NaN torque and reports the reason through
//! [`Controller::failure`]; the simulator ends the run as failed, and the process is killed.
//! In runs with resets (simulation v3) the process is not asked during a reset, and the first `step`
//! after one carries `"after_reset":true` ([`Controller::after_reset`]).
//!
//! With `protocol = 2` the spec is also a [`Lockstep`] controller: `batch` runs a `batch::Session`
//! per batch of runs over `protocol2`'s messages, from the same pool.

mod affinity;
mod batch;
mod config;
mod process;
mod protocol;
mod protocol2;

pub use affinity::set_first_cpu;
pub use config::{find_on_path, resolve_program, ProgramError};

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use self::config::ProcessConfig;
use self::process::{describe_exit, Fault, Process, EXIT_GRACE};
use super::context::DesignContext;
use super::error::ControllerError;
use super::{Controller, ControllerSpec, Lockstep, LockstepBatch};
use crate::model::Robot;
use crate::sim::System;
use crate::toml_reader::TableReader;
use crate::{State, Torque};

/// Read an external controller's keys (`dir`: the file's folder; `name`: the controller's name,
/// for its log file).
pub(crate) fn read_external(
    r: &mut TableReader<'_>,
    dir: &Path,
    name: &str,
    ctx: &DesignContext,
) -> Result<ExternalSpec, ControllerError> {
    let process = config::read(r, dir)?;
    let torque_limit = System::for_robot(ctx.model, ctx.robot).torque_limit;
    let log = ctx.log_dir.as_ref().map(|d| d.join(format!("{name}.{}.stderr.log", ctx.robot.name())));
    let reset_members = match process.protocol {
        2 => protocol2::shared_members(ctx.robot, &ctx.model, &ctx.sim, &torque_limit),
        _ => protocol::reset_members(ctx.robot, &ctx.model, &ctx.sim, &torque_limit),
    };
    Ok(ExternalSpec {
        shared: Arc::new(Shared {
            reset_members,
            x0: ctx.sim.x0,
            process,
            robot: ctx.robot,
            log,
            log_file: Mutex::new(None),
            idle: Mutex::new(Vec::new()),
            start_failures: Mutex::new(StartFailures::default()),
        }),
    })
}

/// After this many fresh processes in a row fail before their first `ready`, with the same
/// reason, no more are started: the remaining runs fail at once with that reason (a broken
/// submission costs seconds, not one start-up per run).
pub(crate) const GIVE_UP_AFTER: usize = 3;

/// Consecutive fresh processes that failed before their first `ready`.
#[derive(Debug, Default)]
struct StartFailures {
    count: usize,
    reason: String,
}

/// An external controller for one robot: its process settings and its pool of idle processes.
#[derive(Debug, Clone)]
pub(crate) struct ExternalSpec {
    shared: Arc<Shared>,
}

/// The bounds an exchange was held to, for its failure reason: its timeout, what was left of the
/// run's (or batch's) budget, the whole budget, and the longest reply accepted.
#[derive(Clone, Copy)]
struct Limits {
    timeout: Duration,
    budget: Duration,
    run_timeout: Duration,
    max_line: usize,
}

#[derive(Debug)]
struct Shared {
    process: ProcessConfig,
    robot: Robot,
    /// The run-independent members of a `reset` (protocol 1 or 2, as the file says).
    reset_members: String,
    /// The start state of runs built one at a time.
    x0: State,
    /// Where the processes' stderr goes (`None`: dpbench's own stderr).
    log: Option<PathBuf>,
    /// Opened (truncated) when the first process starts.
    log_file: Mutex<Option<File>>,
    idle: Mutex<Vec<Process>>,
    start_failures: Mutex<StartFailures>,
}

impl Shared {
    /// The restart rule: the reason fresh processes keep failing with, once [`GIVE_UP_AFTER`] in a
    /// row failed before their first `ready` (no more are started then).
    fn given_up(&self) -> Option<String> {
        let f = self.start_failures.lock().expect("start lock");
        (f.count >= GIVE_UP_AFTER).then(|| f.reason.clone())
    }

    /// Count how a fresh process's first reset went: one more failure in a row with this reason,
    /// or success (the count starts over).
    fn count_start(&self, failure: &Option<String>) {
        let mut f = self.start_failures.lock().expect("start lock");
        match failure {
            Some(why) => {
                if f.reason != *why {
                    *f = StartFailures { count: 0, reason: why.clone() };
                }
                f.count += 1;
                if f.count == GIVE_UP_AFTER {
                    drop(f);
                    self.note(&format!(
                        "{GIVE_UP_AFTER} fresh processes in a row failed before their first ready ({why}); no more are started"
                    ));
                }
            }
            None => *f = StartFailures::default(),
        }
    }

    /// The failure reason of an exchange that ended in `fault` (both protocols). A closed process is
    /// taken from `process`, ended and noted in the log.
    fn fault_reason(&self, fault: Fault, what: &str, l: Limits, process: &mut Option<Process>) -> String {
        match fault {
            Fault::TimedOut if l.budget <= l.timeout => format!("run_timeout of {} s exceeded", secs(l.run_timeout)),
            Fault::TimedOut => format!("no reply to {what} within {} s", secs(l.timeout)),
            Fault::TooLong => format!("reply to {what} longer than {} bytes", l.max_line),
            Fault::Io(e) => format!("talking to the process during {what}: {e}"),
            Fault::Closed => {
                let p = process.take().expect("a process while the run is healthy");
                let id = p.id();
                let (status, _) = p.terminate(Instant::now() + Duration::from_millis(200));
                let exit = describe_exit(&status);
                self.note(&format!("pid {id} ended ({exit}) during {what}"));
                format!("the process exited ({exit}) before answering {what}")
            }
        }
    }

    /// A line of dpbench's own in the log (start and end of processes).
    fn note(&self, text: &str) {
        if let Some(f) = self.log_file.lock().expect("log lock").as_ref() {
            let _ = writeln!(&*f, "--- dpbench: {text}");
        }
    }

    fn spawn(&self) -> Result<Process, SpawnError> {
        let stderr = {
            let mut file = self.log_file.lock().expect("log lock");
            if file.is_none() {
                if let Some(path) = &self.log {
                    *file = Some(open_log(path).map_err(|err| SpawnError::Log { path: path.clone(), err })?);
                }
            }
            process::stderr_to(file.as_ref()).map_err(SpawnError::PassLog)?
        };
        let cfg = &self.process;
        let p = Process::spawn(cfg, stderr).map_err(|err| SpawnError::Start { program: cfg.program.clone(), err })?;
        self.note(&format!("started pid {} for the {}: {} {:?}", p.id(), self.robot, cfg.command, cfg.args));
        Ok(p)
    }

    /// Kill a process whose run failed (its protocol state is unknown).
    fn kill(&self, p: Process, why: &str) {
        let id = p.id();
        let (status, _) = p.terminate(Instant::now());
        self.note(&format!("pid {id} ended ({}), killed after: {why}", describe_exit(&status)));
    }
}

/// Why a fresh process could not be started; the text is the run's failure reason (the cause is
/// part of it, not a separate source).
#[derive(Debug, thiserror::Error)]
enum SpawnError {
    #[error("cannot open the log {}: {err}", path.display())]
    Log { path: PathBuf, err: std::io::Error },
    #[error("cannot pass the log to the process: {0}")]
    PassLog(std::io::Error),
    #[error("cannot start {}: {err}", program.display())]
    Start { program: PathBuf, err: std::io::Error },
}

impl Drop for Shared {
    /// Close every idle process's stdin at once, then give them all one grace period to exit.
    fn drop(&mut self) {
        let mut idle = std::mem::take(self.idle.get_mut().expect("pool lock"));
        idle.iter_mut().for_each(Process::close_stdin);
        let deadline = Instant::now() + EXIT_GRACE;
        for p in idle {
            let id = p.id();
            let (status, on_its_own) = p.terminate(deadline);
            let how = if on_its_own { "exited" } else { "killed: it did not exit within 1 s of end of input" };
            self.note(&format!("pid {id} {how} ({})", describe_exit(&status)));
        }
    }
}

fn open_log(path: &Path) -> std::io::Result<File> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    File::create(path)?;
    OpenOptions::new().append(true).open(path)
}

impl ControllerSpec for ExternalSpec {
    fn build(&self, seed: u64) -> Box<dyn Controller> {
        if self.shared.process.protocol == 2 {
            return Box::new(batch::External2::new(self.shared.clone(), seed, self.shared.x0));
        }
        let mut c = External {
            shared: self.shared.clone(),
            process: None,
            failure: None,
            waited: Duration::ZERO,
            line: String::with_capacity(256),
            after_reset: false,
        };
        c.reset(seed);
        Box::new(c)
    }

    fn lockstep(&self) -> Option<&dyn Lockstep> {
        (self.shared.process.protocol == 2).then_some(self as &dyn Lockstep)
    }
}

impl Lockstep for ExternalSpec {
    fn batch(&self) -> usize {
        self.shared.process.batch
    }

    fn start(&self, runs: &[(u64, State)]) -> Box<dyn LockstepBatch> {
        Box::new(batch::Session::start(self.shared.clone(), runs))
    }
}

/// One run's view of a submission process.
pub(crate) struct External {
    shared: Arc<Shared>,
    /// `None` once the run failed.
    process: Option<Process>,
    failure: Option<String>,
    /// Time spent waiting for the process in this run.
    waited: Duration,
    /// The outgoing line, reused every step.
    line: String,
    /// The next `step` is the first after a reset of simulation v3 (it carries `"after_reset":true`).
    after_reset: bool,
}

impl External {
    fn reset(&mut self, seed: u64) {
        let idle = self.shared.idle.lock().expect("pool lock").pop();
        let fresh = idle.is_none();
        if fresh {
            if let Some(why) = self.shared.given_up() {
                self.failure = Some(why);
                return;
            }
        }
        let p = match idle.map_or_else(|| self.shared.spawn(), Ok) {
            Ok(p) => p,
            Err(why) => {
                self.failure = Some(why.to_string());
                self.shared.count_start(&self.failure);
                return;
            }
        };
        affinity::place(p.id(), self.shared.process.pin_cpu);
        self.process = Some(p);
        let line = protocol::reset_line(&self.shared.reset_members, seed);
        let timeout = self.shared.process.timeouts.reset;
        if let Some(reply) = self.exchange(line.as_bytes(), "reset", timeout) {
            if let Err(why) = protocol::parse_ready(self.reply(reply)) {
                self.fail(why.to_string());
            }
        }
        if fresh {
            self.shared.count_start(&self.failure);
        }
    }

    /// Send `msg` and read one reply line, within `timeout` and what is left of the run's budget.
    /// On a fault the run fails and the result is `None` (the reason is in `self.failure`).
    fn exchange(&mut self, msg: &[u8], what: &str, timeout: Duration) -> Option<Range<usize>> {
        let run_timeout = self.shared.process.timeouts.run;
        let budget = run_timeout.saturating_sub(self.waited);
        let start = Instant::now();
        let deadline = start + timeout.min(budget);
        let p = self.process.as_mut().expect("a process while the run is healthy");
        let result = p.send(msg, deadline).and_then(|()| p.receive(deadline));
        self.waited += start.elapsed();
        let fault = match result {
            Ok(line) => return Some(line),
            Err(f) => f,
        };
        let why = self.shared.fault_reason(
            fault,
            what,
            Limits { timeout, budget, run_timeout, max_line: process::MAX_LINE },
            &mut self.process,
        );
        self.fail(why);
        None
    }

    /// The bytes of a reply line `exchange` returned.
    fn reply(&self, line: Range<usize>) -> &[u8] {
        self.process.as_ref().expect("a process after a successful exchange").bytes(line)
    }

    /// The run fails: remember why and kill the process (its state is unknown).
    fn fail(&mut self, why: String) {
        if let Some(p) = self.process.take() {
            self.shared.kill(p, &why);
        }
        self.failure = Some(why);
    }
}

fn secs(d: Duration) -> String {
    format!("{}", d.as_secs_f64())
}

const FAILED: Torque = Torque::new(f64::NAN, f64::NAN);

impl Controller for External {
    fn control(&mut self, t: f64, x: &State) -> Torque {
        if self.failure.is_some() {
            return FAILED;
        }
        let mut line = std::mem::take(&mut self.line);
        protocol::write_step(&mut line, t, x, std::mem::take(&mut self.after_reset));
        let timeout = self.shared.process.timeouts.step;
        let reply = self.exchange(line.as_bytes(), "step", timeout);
        self.line = line;
        let Some(reply) = reply else { return FAILED };
        match protocol::parse_step_reply(self.reply(reply)) {
            Ok(u) => u,
            Err(why) => {
                self.fail(why.to_string());
                FAILED
            }
        }
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }

    /// The next `step` message tells the process (a reset of simulation v3 just ended; it was not asked
    /// for torques during it).
    fn after_reset(&mut self) {
        self.after_reset = true;
    }
}

impl Drop for External {
    /// A healthy process goes back to the pool for the next run.
    fn drop(&mut self) {
        if let Some(p) = self.process.take() {
            self.shared.idle.lock().expect("pool lock").push(p);
        }
    }
}
