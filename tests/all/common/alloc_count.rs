//! The counting global allocator of the no-allocation tests (`sim_no_alloc`, `policy_no_alloc`), installed
//! for the whole test binary by `main.rs`. Each thread counts its own allocations, so tests running in
//! parallel threads of the one binary do not see each other's; the code measured runs on the test's thread
//! (the step loop and the controllers spawn no threads).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// `System`, counting each allocation (a `realloc` too, through the default `GlobalAlloc::realloc`) on the
/// calling thread.
pub(crate) struct Counting;

thread_local! {
    /// The calling thread's allocations so far (a const `Cell`: no lazy initialisation, nothing allocated).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // `try_with`: a thread being torn down allocates uncounted
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// The number of allocations the calling thread has made so far.
pub(crate) fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}
