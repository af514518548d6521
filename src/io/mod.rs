//! Leaf module for file I/O that must survive interruption: atomic writes (and, later, the run
//! journal). Knows nothing of the formats written; imports no other dpbench module.

mod atomic;

pub use atomic::{write_atomic, write_atomic_with, AtomicWriteError, FillError};
