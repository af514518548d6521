//! [`ControllerError`]: why a controller file could not be loaded (one line naming the file and
//! the key, or the artifact).

use super::replay::TorqueTableError;
use crate::toml_reader::KeyError;

/// Error loading a controller file: one line naming the file and the key.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// A key of the controller file (or of a file it names: model, trajectory, policy, `rho_file`)
    /// is missing, unknown or invalid, or the file cannot be read or parsed.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// A `replay` controller's torque table.
    #[error(transparent)]
    TorqueTable(#[from] TorqueTableError),
}
