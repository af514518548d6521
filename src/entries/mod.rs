//! Reference leaderboard entries (`con_*.py` files with a `leaderboard_config` dict) turned into dpbench
//! submission folders (`dpbench import-entries`, `docs/icra2025.md`): each entry's config is read from its
//! source without importing it ([`config`]), then one folder per entry gets a `controller.toml` that serves
//! the file through `python -m dpbench_client.wrap` and the entry's readme ([`import`]).

pub mod config;
pub mod import;

pub use config::{read_configs, EntryConfig, EntryRead, HelperError};
pub use import::{import_entries, ImportError, ImportOptions, ImportReport, Imported};
