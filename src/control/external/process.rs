//! One submission process: started without a shell in its own process group, spoken to in lines (and,
//! protocol 2, binary frames) over non-blocking pipes with a deadline on every read and write, killed as a group.

use std::fs::File;
use std::io::{self, Read, Write};
use std::ops::Range;
use std::os::fd::AsRawFd;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::process::{Child, ChildStdin, ChildStdout, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use super::config::ProcessConfig;

/// Replies longer than this are a protocol error (a flood never grows dpbench's memory).
pub(super) const MAX_LINE: usize = 64 * 1024;

/// How long a process may take to exit once its stdin is closed.
pub(super) const EXIT_GRACE: Duration = Duration::from_secs(1);

/// Why talking to the process failed.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Fault {
    /// stdout closed (or stdin broken): the process is gone or going.
    Closed,
    TimedOut,
    TooLong,
    Io(String),
}

/// A running submission process.
#[derive(Debug)]
pub(super) struct Process {
    child: Child,
    stdin: Option<ChildStdin>,
    stdout: ChildStdout,
    buf: Vec<u8>,
    /// `buf[start..filled]` is read but not yet consumed.
    start: usize,
    filled: usize,
    /// Lines longer than this are a fault ([`MAX_LINE`] unless [`Process::allow_line`] raised it).
    max_line: usize,
}

impl Process {
    /// Start the program with `stderr` as its standard error.
    pub(super) fn spawn(cfg: &ProcessConfig, stderr: Stdio) -> io::Result<Process> {
        let mut child = Command::new(&cfg.program)
            .args(&cfg.args)
            .current_dir(&cfg.workdir)
            .env_clear()
            .envs(cfg.env.iter().map(|(k, v)| (k, v)))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(stderr)
            .process_group(0)
            .spawn()?;
        let stdin = child.stdin.take().expect("piped");
        let stdout = child.stdout.take().expect("piped");
        if let Err(e) = set_nonblocking(stdin.as_raw_fd()).and_then(|()| set_nonblocking(stdout.as_raw_fd())) {
            let _ = child.kill();
            let _ = child.wait();
            return Err(e);
        }
        Ok(Process {
            child,
            stdin: Some(stdin),
            stdout,
            buf: vec![0; MAX_LINE + 1],
            start: 0,
            filled: 0,
            max_line: MAX_LINE,
        })
    }

    pub(super) fn id(&self) -> u32 {
        self.child.id()
    }

    /// Write all of `msg` before `deadline`.
    pub(super) fn send(&mut self, msg: &[u8], deadline: Instant) -> Result<(), Fault> {
        let stdin = self.stdin.as_mut().ok_or(Fault::Closed)?;
        let fd = stdin.as_raw_fd();
        let mut rest = msg;
        while !rest.is_empty() {
            match stdin.write(rest) {
                Ok(0) => return Err(Fault::Closed),
                Ok(n) => rest = &rest[n..],
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => wait_for(fd, libc::POLLOUT, deadline)?,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => return Err(Fault::Closed),
                Err(e) => return Err(Fault::Io(e.to_string())),
            }
        }
        Ok(())
    }

    /// Read what stdout has into the buffer after `filled`, waiting for it until `deadline`.
    fn read_more(&mut self, deadline: Instant) -> Result<(), Fault> {
        match self.stdout.read(&mut self.buf[self.filled..]) {
            Ok(0) => Err(Fault::Closed),
            Ok(n) => {
                self.filled += n;
                Ok(())
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                wait_for(self.stdout.as_raw_fd(), libc::POLLIN, deadline)
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(()),
            Err(e) => Err(Fault::Io(e.to_string())),
        }
    }

    /// The next line (without its `\n`), read before `deadline`: its range for [`Process::bytes`].
    pub(super) fn receive(&mut self, deadline: Instant) -> Result<Range<usize>, Fault> {
        let mut scanned = self.start;
        loop {
            if let Some(i) = self.buf[scanned..self.filled].iter().position(|&b| b == b'\n') {
                let (begin, end) = (self.start, scanned + i);
                self.start = end + 1;
                if self.start == self.filled {
                    (self.start, self.filled) = (0, 0);
                }
                return Ok(begin..end);
            }
            scanned = self.filled;
            if self.filled - self.start >= self.max_line {
                return Err(Fault::TooLong);
            }
            if self.filled == self.buf.len() {
                self.buf.copy_within(self.start..self.filled, 0);
                (scanned, self.filled, self.start) = (scanned - self.start, self.filled - self.start, 0);
            }
            self.read_more(deadline)?;
        }
    }

    /// Allow lines of up to `max` bytes (protocol 2: replies grow with the batch).
    pub(super) fn allow_line(&mut self, max: usize) {
        self.max_line = max.max(MAX_LINE);
        if self.buf.len() < self.max_line + 1 {
            self.buf.resize(self.max_line + 1, 0);
        }
    }

    /// The next unread byte, without consuming it, read before `deadline`.
    pub(super) fn peek(&mut self, deadline: Instant) -> Result<u8, Fault> {
        self.fill(1, deadline)?;
        Ok(self.buf[self.start])
    }

    /// The next `len` bytes, read before `deadline`: their range for [`Process::bytes`].
    pub(super) fn receive_exact(&mut self, len: usize, deadline: Instant) -> Result<Range<usize>, Fault> {
        self.fill(len, deadline)?;
        let begin = self.start;
        self.start += len;
        if self.start == self.filled {
            (self.start, self.filled) = (0, 0); // the bytes stay in place until the next read
        }
        Ok(begin..begin + len)
    }

    /// Read until at least `len` unconsumed bytes are buffered (the buffer grows if it must).
    fn fill(&mut self, len: usize, deadline: Instant) -> Result<(), Fault> {
        while self.filled - self.start < len {
            if self.start + len > self.buf.len() {
                self.buf.copy_within(self.start..self.filled, 0);
                (self.filled, self.start) = (self.filled - self.start, 0);
                if len > self.buf.len() {
                    self.buf.resize(len, 0);
                }
            }
            self.read_more(deadline)?;
        }
        Ok(())
    }

    /// The bytes of a line [`Process::receive`] returned (valid until the next `receive`).
    pub(super) fn bytes(&self, line: Range<usize>) -> &[u8] {
        &self.buf[line]
    }

    /// Close the process's stdin: the protocol's "no more runs".
    pub(super) fn close_stdin(&mut self) {
        self.stdin = None;
    }

    /// Wait until `deadline` for the process to exit by itself, then kill its whole process group
    /// (helpers it started included) and reap it. Returns its status and whether it exited in
    /// time on its own.
    pub(super) fn terminate(mut self, deadline: Instant) -> (io::Result<ExitStatus>, bool) {
        self.stdin = None;
        let on_its_own = loop {
            if self.has_exited() {
                break true;
            }
            if Instant::now() >= deadline {
                break false;
            }
            std::thread::sleep(Duration::from_millis(1));
        };
        // The leader is not reaped yet, so its pid is still this group's id: the signal cannot
        // reach an unrelated process.
        // SAFETY: kill(2) with a negative pid signals that process group; no memory is touched.
        unsafe { libc::kill(-(self.child.id() as libc::pid_t), libc::SIGKILL) };
        (self.child.wait(), on_its_own)
    }

    /// Whether the process has exited, without reaping it (`waitid` with `WNOWAIT`).
    fn has_exited(&self) -> bool {
        // SAFETY: `info` is a plain C struct that waitid(2) fills; the pid is our unreaped child.
        unsafe {
            let mut info: libc::siginfo_t = std::mem::zeroed();
            let r = libc::waitid(
                libc::P_PID,
                self.child.id() as libc::id_t,
                &mut info,
                libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
            );
            r == 0 && info.si_pid() != 0
        }
    }
}

/// `exit status 3`, `killed by signal 9`: how an exit reads in a failure reason.
pub(super) fn describe_exit(status: &io::Result<ExitStatus>) -> String {
    match status {
        Ok(s) => match (s.code(), s.signal()) {
            (Some(code), _) => format!("exit status {code}"),
            (None, Some(sig)) => format!("killed by signal {sig}"),
            _ => s.to_string(),
        },
        Err(e) => format!("status unknown: {e}"),
    }
}

/// Block until `fd` is ready for `events` or `deadline` passes.
fn wait_for(fd: i32, events: libc::c_short, deadline: Instant) -> Result<(), Fault> {
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(Fault::TimedOut);
        }
        let ms = left.as_micros().div_ceil(1000).min(i32::MAX as u128) as i32;
        let mut pfd = libc::pollfd { fd, events, revents: 0 };
        // SAFETY: one valid pollfd for the duration of the call.
        let r = unsafe { libc::poll(&mut pfd, 1, ms) };
        if r > 0 {
            return Ok(()); // readable, writable, or hung up: the next read or write tells which
        }
        if r < 0 {
            let e = io::Error::last_os_error();
            if e.kind() != io::ErrorKind::Interrupted {
                return Err(Fault::Io(e.to_string()));
            }
        }
    }
}

fn set_nonblocking(fd: i32) -> io::Result<()> {
    // SAFETY: fcntl(2) on a pipe end this process owns.
    let ok = unsafe {
        let flags = libc::fcntl(fd, libc::F_GETFL);
        flags >= 0 && libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK) >= 0
    };
    if ok {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// A `Stdio` writing to `file` (shared by every process of one controller, opened for append).
pub(super) fn stderr_to(file: Option<&File>) -> io::Result<Stdio> {
    Ok(match file {
        Some(f) => Stdio::from(f.try_clone()?),
        None => Stdio::inherit(),
    })
}
