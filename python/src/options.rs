//! An environment's keyword arguments, passed from Python as JSON, into the table
//! [`dpbench::gym::GymConfig::read`] reads (its errors: "ENV: key `k`: problem").

use dpbench::gym::GymConfig;
use dpbench::model::Robot;
use pyo3::exceptions::PyValueError;
use pyo3::PyResult;

/// The settings of `robot`'s environment `name` from the JSON object `options`.
pub fn config(robot: &str, options: &str, name: &str) -> PyResult<GymConfig> {
    let robot: Robot =
        robot.parse().map_err(|e: dpbench::model::UnknownRobot| PyValueError::new_err(format!("{name}: {e}")))?;
    let table: toml::Table =
        serde_json::from_str(options).map_err(|e| PyValueError::new_err(format!("{name}: keyword arguments: {e}")))?;
    GymConfig::read(robot, &table, name).map_err(|e| PyValueError::new_err(e.to_string()))
}
