//! [`ControllerError`]: why a controller file could not be loaded (one line naming the file and
//! the key, or the artifact).

use super::replay::TorqueTableError;
use crate::toml_reader::KeyError;

/// Error loading a controller file: one line naming the file and the key.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    #[error(transparent)]
    Key(#[from] KeyError),
    /// A `replay` controller's torque table.
    #[error(transparent)]
    TorqueTable(#[from] TorqueTableError),
}
