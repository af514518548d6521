//! Logged real-robot experiments (`docs/hardware.md`): reading the logs of a `src_data`-style folder,
//! scoring them into the run table's rows (the same metrics, RealAI formula, scores table and
//! leaderboard as simulated runs), the hardware scenario file, and simulation against reality.

pub mod experiments;
pub mod folder;
pub mod gap;
pub mod log;
pub mod scenario;
pub mod simulate;

pub use experiments::{log_metrics, log_trace, score_folder, ScoredLogs};
pub use folder::{scan, ControllerLogs, FolderError, INFO_FILES};
pub use gap::{gap_csv, gap_markdown, gap_table, GapRow, GapTable};
pub use log::{Log, LogError, DEFAULT_MAX_LOG_BYTES, LOG_COLUMNS};
pub use scenario::HardwareScenario;
pub use simulate::{simulate_log, simulate_logs, stage_model, Simulated};
