//! `dpbench._native`: the Python binding over the dpbench library (`docs/python.md`). It holds no
//! logic of its own: `run` calls [`dpbench::job::run_scenario`] and hands its tables over as Arrow
//! streams ([`arrow`]); the environments step [`dpbench::gym`]'s engine in place in numpy arrays
//! ([`envs`]).

use pyo3::prelude::*;

mod arrow;
mod buffers;
mod envs;
mod options;
mod run;

pyo3::create_exception!(
    _native,
    DpbenchError,
    pyo3::exceptions::PyException,
    "A dpbench job failed (the CLI's message)."
);

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DpbenchError", m.py().get_type::<DpbenchError>())?;
    m.add("MAX_ENVS", dpbench::gym::MAX_ENVS)?;
    m.add("SHIPPED_MODELS", dpbench::gym::SHIPPED_MODELS.iter().map(|(n, _)| *n).collect::<Vec<_>>())?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_class::<arrow::Table>()?;
    m.add_class::<run::RunResult>()?;
    m.add_class::<envs::Env>()?;
    m.add_class::<envs::VecEnv>()?;
    Ok(())
}
