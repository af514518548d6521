//! The test-only environment hooks, all read here (`docs/robustness-of-inputs.md`, "Test-only hooks").
//! They are environment variables rather than flags so that a test can drive the real binary (the
//! fuzzer, the crash and resume tests) without options users would see. A value that does not parse is
//! ignored, as if the variable were unset: the hooks are not a user interface.
//!
//! This module reads the environment only; what each hook does lives with the code it stops.

/// Abort the process at the N-th step (counted from 1 over all atomic writes of the process) of the
/// atomic-write sequence, as a crash there would (`write_atomic_with` of the `io` module).
pub const CRASH_AT: &str = "DPBENCH_TEST_CRASH_AT";
/// `dpbench run`: exit (code 86) right after this many runs were journaled by this process.
pub const STOP_AFTER: &str = "DPBENCH_TEST_STOP_AFTER";
/// `dpbench run`: run at most this many runs of the plan (the first ones of the shard), after the plan
/// was checked against the limits in full, so the fuzzer's valid cases take milliseconds.
pub const MAX_RUNS: &str = "DPBENCH_TEST_MAX_RUNS";
/// `dpbench run`: load the scenario and check its plan, then exit 0 without starting any run (the fuzzer
/// loads mutated external-controller files this way, never starting their programs).
pub const LOAD_ONLY: &str = "DPBENCH_TEST_LOAD_ONLY";

/// The value of the hook `name` as a count, `None` when unset or not a non-negative integer.
fn count(name: &str) -> Option<usize> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

/// [`CRASH_AT`]'s write step.
pub fn crash_at() -> Option<usize> {
    count(CRASH_AT)
}

/// [`STOP_AFTER`]'s run count.
pub fn stop_after() -> Option<usize> {
    count(STOP_AFTER)
}

/// [`MAX_RUNS`]'s run count.
pub fn max_runs() -> Option<usize> {
    count(MAX_RUNS)
}

/// Whether [`LOAD_ONLY`] is set (to anything).
pub fn load_only() -> bool {
    std::env::var_os(LOAD_ONLY).is_some()
}
