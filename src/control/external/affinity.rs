//! One CPU per conversation: a sweep's worker thread and the submission process it talks to run on
//! the same CPU, so each round trip is a switch between two processes on one core instead of a
//! wake-up of an idle core (measured: ≈80 µs → ≈8 µs per step for a lone worker). Linux only;
//! elsewhere, and wherever a call fails, nothing is pinned and nothing fails.

/// Pin the calling rayon worker thread and `child` to the worker's CPU: worker `i` of the pool gets
/// the `i`-th CPU (modulo their number) that dpbench may run on. Outside a rayon pool (a single
/// `simulate`, tests) nothing happens.
pub fn share_cpu_with_worker(child: u32) {
    #[cfg(target_os = "linux")]
    if let Some(i) = rayon::current_thread_index() {
        linux::pin(Some(i), child);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = child;
}

/// Let `child` run on every CPU dpbench may use: a process started by a pinned worker inherits
/// the worker's one CPU.
pub fn release(child: u32) {
    #[cfg(target_os = "linux")]
    if rayon::current_thread_index().is_some() {
        linux::pin(None, child);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = child;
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
    pub fn pin(worker: Option<usize>, child: u32) {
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
