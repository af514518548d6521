//! Protocol 2 on the dpbench side: a [`Session`] is one batch's conversation with a submission
//! process (its `reset`, then one `step` per control step for the runs that need a torque), with
//! the pool, the start-up give-up rule and the failure handling of protocol 1, timeouts scaled by the
//! runs a message carries, and the attribution of a reply's torques to runs
//! (`docs/controller-protocol.md`, "Version 2"). [`External2`] serves one run as a batch of one.

use std::sync::Arc;
use std::time::{Duration, Instant};

use super::process::{self, Fault, Process};
use super::protocol::ReplyError;
use super::protocol2::{self, BatchError, Framing, Reply};
use super::{affinity, Limits, Shared};
use crate::control::{Ask, Controller, LockstepBatch};
use crate::{State, Torque};

/// `max(1, n/16)`: how a protocol-1 timeout scales for a message carrying `n` runs.
pub(super) fn timeout_scale(n: usize) -> f64 {
    (n as f64 / 16.0).max(1.0)
}

/// One batch of runs served by one process.
pub(crate) struct Session {
    shared: Arc<Shared>,
    /// `None` once the batch failed.
    process: Option<Process>,
    failure: Option<String>,
    framing: Framing,
    /// Runs in the batch.
    n: usize,
    waited: Duration,
    /// Total wait the batch may spend (`run_timeout` scaled).
    budget: Duration,
    msg: Vec<u8>,
    reply: Reply,
    /// Per run: the number of the step that last asked it, and answered it.
    asked_in: Vec<u64>,
    answered_in: Vec<u64>,
    /// Per run: its position in the current step's `asked`.
    slot: Vec<usize>,
    step_no: u64,
}

impl Session {
    /// Take a process from the pool (or start one) and send the batch's `reset`.
    pub(super) fn start(shared: Arc<Shared>, runs: &[(u64, State)]) -> Session {
        let n = runs.len();
        let scale = timeout_scale(n);
        let mut s = Session {
            budget: shared.process.timeouts.run.mul_f64(scale),
            shared,
            process: None,
            failure: None,
            framing: Framing::Json,
            n,
            waited: Duration::ZERO,
            msg: Vec::new(),
            reply: Reply::default(),
            asked_in: vec![0; n],
            answered_in: vec![0; n],
            slot: vec![0; n],
            step_no: 0,
        };
        let idle = s.shared.idle.lock().expect("pool lock").pop();
        let fresh = idle.is_none();
        if fresh {
            if let Some(why) = s.shared.given_up() {
                s.failure = Some(why);
                return s;
            }
        }
        let mut p = match idle.map_or_else(|| s.shared.spawn(), Ok) {
            Ok(p) => p,
            Err(why) => {
                s.failure = Some(why.to_string());
                s.shared.count_start(&s.failure);
                return s;
            }
        };
        affinity::place(p.id(), s.shared.process.pin_cpu);
        p.allow_line(process::MAX_LINE + 256 * n);
        s.process = Some(p);
        let line = protocol2::reset_line(&s.shared.reset_members, runs);
        let timeout = s.shared.process.timeouts.reset.mul_f64(scale);
        let reply = s.talk(line.as_bytes(), "reset", timeout, |p, deadline| p.receive(deadline));
        if let Some(line) = reply {
            match protocol2::parse_ready(s.bytes(line)) {
                Ok(f) => s.framing = f,
                Err(why) => s.fail(why.to_string()),
            }
        }
        if fresh {
            s.shared.count_start(&s.failure);
        }
        s
    }

    /// Send `msg` and read the reply with `read`, within `timeout` and what is left of the batch's
    /// budget. On a fault the batch fails and the result is `None`.
    fn talk<R>(
        &mut self,
        msg: &[u8],
        what: &str,
        timeout: Duration,
        read: impl FnOnce(&mut Process, Instant) -> Result<R, Fault>,
    ) -> Option<R> {
        let budget = self.budget.saturating_sub(self.waited);
        let start = Instant::now();
        let deadline = start + timeout.min(budget);
        let p = self.process.as_mut().expect("a process while the batch is healthy");
        let result = p.send(msg, deadline).and_then(|()| read(p, deadline));
        self.waited += start.elapsed();
        let fault = match result {
            Ok(r) => return Some(r),
            Err(f) => f,
        };
        let limits = Limits { timeout, budget, run_timeout: self.budget, max_line: process::MAX_LINE + 256 * self.n };
        let why = self.shared.fault_reason(fault, what, limits, &mut self.process);
        self.fail(why);
        None
    }

    fn bytes(&self, r: std::ops::Range<usize>) -> &[u8] {
        self.process.as_ref().expect("a process after a successful exchange").bytes(r)
    }

    /// The batch fails: remember why and kill the process.
    fn fail(&mut self, why: String) {
        if let Some(p) = self.process.take() {
            self.shared.kill(p, &why);
        }
        self.failure = Some(why);
    }

    /// Ask the process for the torques of `asked` at `t`; `out[j]` answers `asked[j]`.
    pub(super) fn step(&mut self, t: f64, asked: &[Ask], out: &mut Vec<Result<Torque, String>>) {
        out.clear();
        if self.failure.is_none() {
            if let Err(why) = self.exchange_step(t, asked, out) {
                self.fail(why);
            }
        }
        if let Some(why) = &self.failure {
            out.clear();
            out.extend(asked.iter().map(|_| Err(why.clone())));
        }
    }

    /// One step message and its reply, attributed to the runs; `Err`: the batch fails with that reason
    /// (faults of the conversation itself have already failed it in `talk`, leaving `out` empty).
    fn exchange_step(&mut self, t: f64, asked: &[Ask], out: &mut Vec<Result<Torque, String>>) -> Result<(), String> {
        let mut msg = std::mem::take(&mut self.msg);
        match self.framing {
            Framing::Json => protocol2::write_step_json(&mut msg, t, asked),
            Framing::Binary => protocol2::write_step_binary(&mut msg, t, asked),
        }
        let timeout = self.shared.process.timeouts.step.mul_f64(timeout_scale(asked.len()));
        let binary = self.framing == Framing::Binary;
        let m = asked.len();
        // a binary frame (header checked before the body is read), or else a line
        let got = self.talk(&msg, "step", timeout, |p, deadline| {
            if binary && p.peek(deadline)? == protocol2::MAGIC[0] {
                let header = p.receive_exact(protocol2::HEADER, deadline)?;
                let n = match protocol2::parse_binary_header(p.bytes(header.clone()), m) {
                    Ok(n) => n,
                    Err(e) => return Ok((header, Some(Err(e)))),
                };
                // the header's bytes may move while the body is read; it has been checked
                let body = p.receive_exact(protocol2::torque_body_len(n), deadline)?;
                return Ok((body, Some(Ok(n))));
            }
            p.receive(deadline).map(|r| (r, None))
        });
        self.msg = msg;
        let Some((range, frame)) = got else { return Ok(()) };
        let mut reply = std::mem::take(&mut self.reply);
        let parsed = match frame {
            None => protocol2::parse_json_reply(self.bytes(range), asked, &mut reply),
            Some(Err(e)) => Err(e),
            Some(Ok(n)) => {
                protocol2::parse_binary_body(self.bytes(range), n, &mut reply);
                Ok(())
            }
        };
        let result = parsed.map_err(|e| e.to_string()).and_then(|()| self.attribute(asked, &reply, out));
        self.reply = reply;
        result
    }

    /// Put a parsed reply's torques and errors on the asked runs.
    fn attribute(&mut self, asked: &[Ask], reply: &Reply, out: &mut Vec<Result<Torque, String>>) -> Result<(), String> {
        self.step_no += 1;
        let no = self.step_no;
        for (j, a) in asked.iter().enumerate() {
            self.asked_in[a.run] = no;
            self.slot[a.run] = j;
            out.push(Err(format!("reply to step has no torque for run {}", a.run)));
        }
        let check = |s: &Session, id: u64| -> Result<usize, String> {
            let run =
                usize::try_from(id).ok().filter(|&r| r < s.n).ok_or_else(|| BatchError::Unknown(id).to_string())?;
            if s.asked_in[run] != no {
                return Err(BatchError::NotAsked(id).to_string());
            }
            Ok(run)
        };
        for &(id, u) in &reply.torques {
            let run = check(self, id)?;
            let j = self.slot[run];
            out[j] = if self.answered_in[run] == no {
                Err(format!("reply to step names run {id} twice"))
            } else if u.iter().all(|v| v.is_finite()) {
                Ok(Torque::from(u))
            } else {
                Err(ReplyError::NonFinite(u[0], u[1]).to_string())
            };
            self.answered_in[run] = no;
        }
        for (id, why) in &reply.errors {
            let run = check(self, *id)?;
            out[self.slot[run]] = Err(ReplyError::Reported(why.clone()).to_string());
            self.answered_in[run] = no;
        }
        Ok(())
    }
}

impl LockstepBatch for Session {
    fn control(&mut self, t: f64, asked: &[Ask], out: &mut Vec<Result<Torque, String>>) {
        self.step(t, asked, out);
    }
}

impl Drop for Session {
    /// A healthy process goes back to the pool for the next batch.
    fn drop(&mut self) {
        if let Some(p) = self.process.take() {
            self.shared.idle.lock().expect("pool lock").push(p);
        }
    }
}

/// One run of a protocol-2 controller served on its own (`dpbench simulate`, or under a `[filter]`).
pub(crate) struct External2 {
    session: Session,
    after_reset: bool,
    failure: Option<String>,
    out: Vec<Result<Torque, String>>,
}

impl External2 {
    pub(super) fn new(shared: Arc<Shared>, seed: u64, x0: State) -> Self {
        External2 { session: Session::start(shared, &[(seed, x0)]), after_reset: false, failure: None, out: Vec::new() }
    }
}

impl Controller for External2 {
    fn control(&mut self, t: f64, x: &State) -> Torque {
        if self.failure.is_some() {
            return Torque::new(f64::NAN, f64::NAN);
        }
        let ask = [Ask { run: 0, x: *x, after_reset: std::mem::take(&mut self.after_reset) }];
        self.session.step(t, &ask, &mut self.out);
        match self.out.pop() {
            Some(Ok(u)) => u,
            Some(Err(why)) => {
                self.failure = Some(why);
                Torque::new(f64::NAN, f64::NAN)
            }
            None => unreachable!("one answer per asked run"),
        }
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }

    fn after_reset(&mut self) {
        self.after_reset = true;
    }
}
