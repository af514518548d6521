//! Opening the CSV inputs dpbench reads (trajectories, recorded torques, traces).

use std::fs::File;
use std::path::Path;

/// Open `path` as a CSV with a header row, fields trimmed. Errors name the file.
pub fn open_csv(path: &Path) -> Result<(csv::Reader<File>, csv::StringRecord), String> {
    let file = path.display();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| format!("{file}: cannot read: {e}"))?;
    let header = reader.headers().map_err(|e| format!("{file}: cannot read the header: {e}"))?.clone();
    Ok((reader, header))
}
