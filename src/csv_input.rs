//! Opening the CSV inputs dpbench reads (trajectories, recorded torques, traces).

use std::fs::File;
use std::path::Path;

/// A CSV file that could not be opened or whose header could not be read; names the file.
#[derive(Debug, thiserror::Error)]
pub enum CsvOpenError {
    /// The path is not a regular file, or it could not be opened.
    #[error("{file}: cannot read: {error}")]
    Open {
        /// The path as given, for the message.
        file: String,
        /// What opening it reported.
        error: csv::Error,
    },
    /// The file opened but its first row (the header) could not be read, e.g. it is not UTF-8.
    #[error("{file}: cannot read the header: {error}")]
    Header {
        /// The path as given, for the message.
        file: String,
        /// What reading the header reported.
        error: csv::Error,
    },
}

/// For readers that still report errors as text.
impl From<CsvOpenError> for String {
    fn from(e: CsvOpenError) -> String {
        e.to_string()
    }
}

/// Open `path` as a CSV with a header row, fields trimmed. Errors name the file.
pub fn open_csv(path: &Path) -> Result<(csv::Reader<File>, csv::StringRecord), CsvOpenError> {
    let file = || path.display().to_string();
    crate::io::ensure_regular_file(path)
        .map_err(|e| CsvOpenError::Open { file: file(), error: csv::Error::from(e) })?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|error| CsvOpenError::Open { file: file(), error })?;
    let header = reader.headers().map_err(|error| CsvOpenError::Header { file: file(), error })?.clone();
    Ok((reader, header))
}
