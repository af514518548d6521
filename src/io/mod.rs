//! Leaf module for file I/O that must survive interruption: atomic writes and the run journal. Knows
//! nothing of the formats written; imports no other dpbench module.

mod atomic;
mod journal;

pub use atomic::{write_atomic, write_atomic_with, AtomicWriteError, FillError};
pub use journal::{read_journal, JournalContents, JournalError, JournalWriter, SYNC_INTERVAL};
