//! One CPU per conversation: a sweep's worker thread and the submission process it talks to run on
//! the same CPU, so each round trip is a switch between two processes on one core instead of a
//! wake-up of an idle core (measured: ≈80 µs → ≈8 µs per step for a lone worker). Linux only;
//! elsewhere, and wherever a call fails, nothing is pinned and nothing fails.

/// Where worker 0 of this process pins (see [`set_first_cpu`]).
static FIRST_CPU: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Shift the pinning of this process: worker `i` gets the `(first + i)`-th allowed CPU (modulo their
/// number) instead of the `i`-th. Shards on one host each see every CPU; `dpbench run --shard K/N
/// --threads T` sets `(K − 1)·T`, so the shards' workers spread over the CPUs instead of all taking the
/// first ones.
pub fn set_first_cpu(first: usize) {
    FIRST_CPU.store(first, std::sync::atomic::Ordering::Relaxed);
}

/// Called from a rayon worker thread (outside a pool — a single `simulate`, tests — nothing
/// happens). `pin`: the worker thread and `child` go to the worker's CPU, worker `i` of the pool
/// getting the `(first + i)`-th CPU (modulo their number) that dpbench may run on. Otherwise
/// `child` may run on every such CPU again: a process started by a pinned worker inherits the
/// worker's one CPU.
pub(super) fn place(child: u32, pin: bool) {
    #[cfg(target_os = "linux")]
    if let Some(i) = rayon::current_thread_index() {
        let first = FIRST_CPU.load(std::sync::atomic::Ordering::Relaxed);
        linux::pin(pin.then_some(first.wrapping_add(i)), child);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (child, pin);
}

#[cfg(target_os = "linux")]
mod linux {
    use std::sync::OnceLock;

    const SET: usize = std::mem::size_of::<libc::cpu_set_t>();

    /// The CPUs of dpbench's main thread (the process's own mask, which pinning workers leaves alone).
    fn allowed() -> &'static [usize] {
        static CPUS: OnceLock<Vec<usize>> = OnceLock::new();
        CPUS.get_or_init(|| {
            // SAFETY: sched_getaffinity(2) fills the zeroed set it is given; CPU_ISSET only reads it.
            unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                if libc::sched_getaffinity(libc::getpid(), SET, &mut set) != 0 {
                    return Vec::new();
                }
                (0..libc::CPU_SETSIZE as usize).filter(|&c| libc::CPU_ISSET(c, &set)).collect()
            }
        })
    }

    /// `Some(worker)`: the worker thread and `child` to the worker's CPU; `None`: `child` to
    /// all of them.
    pub(super) fn pin(worker: Option<usize>, child: u32) {
        let cpus = allowed();
        if cpus.is_empty() {
            return;
        }
        // SAFETY: CPU_SET writes into a zeroed set owned here; sched_setaffinity(2) only reads it.
        // Errors (e.g. the child has just exited) leave the affinity as it was.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            match worker {
                Some(i) => {
                    libc::CPU_SET(cpus[i % cpus.len()], &mut set);
                    libc::sched_setaffinity(0, SET, &set);
                }
                None => cpus.iter().for_each(|&c| libc::CPU_SET(c, &mut set)),
            }
            libc::sched_setaffinity(child as libc::pid_t, SET, &set);
        }
    }
}
