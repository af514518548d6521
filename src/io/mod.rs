//! Leaf module for file I/O that must survive interruption or hostile input: atomic writes (and the
//! removal of the temporary files crashed writers left), the run journal and bounded reads of input
//! files. Knows nothing of the formats; imports no other dpbench module.

mod atomic;
mod journal;
mod read;
mod stale;

pub use atomic::{write_atomic, write_atomic_with, AtomicWriteError, FillError};
pub use journal::{read_journal, JournalContents, JournalError, JournalWriter, SYNC_INTERVAL};
pub use read::{ensure_regular_file, read_input, read_input_to_string};
pub use stale::{remove_stale_temps, remove_stale_temps_in, remove_stale_temps_of, StaleTemps};
