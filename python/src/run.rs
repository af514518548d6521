//! `dpbench.run`: the library's job on a worker thread while this thread watches for Ctrl-C
//! (`Python::check_signals` every 100 ms); a signal cancels the job (no run starts, no table is
//! written) and raises `KeyboardInterrupt` once the runs under way have finished.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use dpbench::bench::cost::Limits;
use dpbench::bench::Only;
use dpbench::job::{run_scenario, RunJob, RunOutcome};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrow::Table;
use crate::DpbenchError;

/// How often the watcher looks for a signal.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// What `dpbench.run` returns: the tables (Arrow) and where the files went.
#[pyclass(frozen, module = "dpbench._native")]
pub struct RunResult {
    #[pyo3(get)]
    runs: Py<Table>,
    #[pyo3(get)]
    scores: Py<Table>,
    #[pyo3(get)]
    traces: Py<Table>,
    #[pyo3(get)]
    timings: Py<Table>,
    /// The results folder (Parquet tables).
    #[pyo3(get)]
    results: PathBuf,
    /// The report folder.
    #[pyo3(get)]
    report: PathBuf,
}

#[pymethods]
impl RunResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "<dpbench RunResult: {} runs, {} score rows; results in {}>",
            self.runs.borrow(py).__len__(),
            self.scores.borrow(py).__len__(),
            self.results.display()
        )
    }
}

/// Run `scenario` as `dpbench run` does (journaled, the CLI's progress and summary on stderr).
#[pyfunction]
#[pyo3(signature = (scenario, out=None, threads=0, only=Vec::new(), resume=false, journal=true))]
pub fn run(
    py: Python<'_>,
    scenario: PathBuf,
    out: Option<PathBuf>,
    threads: usize,
    only: Vec<String>,
    resume: bool,
    journal: bool,
) -> PyResult<RunResult> {
    let only: Vec<Only> = only
        .iter()
        .map(|o| o.parse().map_err(|e| PyValueError::new_err(format!("invalid value '{o}' for '--only <ONLY>': {e}"))))
        .collect::<PyResult<_>>()?;
    let cancel = Arc::new(AtomicBool::new(false));
    let (send, receive) = mpsc::channel();
    let flag = cancel.clone();
    std::thread::spawn(move || {
        let job = RunJob {
            scenario,
            out,
            threads,
            only,
            shard: None,
            resume,
            journal,
            limits: Limits::default(),
            max_runs: None,
            load_only: false,
            after_record: None,
            cancel: Some(flag.as_ref()),
        };
        let _ = send.send(run_scenario(&job));
    });
    let mut receive = receive;
    let outcome = loop {
        // the receiver goes into the interpreter-free closure and comes back (it is not `Sync`)
        let (r, got) = py.detach(move || {
            let got = receive.recv_timeout(SIGNAL_POLL);
            (receive, got)
        });
        receive = r;
        match got {
            Ok(result) => break result,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(interrupt) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    // the runs under way finish, nothing more is written
                    let _ = py.detach(move || receive.recv());
                    return Err(interrupt);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(DpbenchError::new_err("the run's worker thread ended without a result (it panicked)"))
            }
        }
    }
    .map_err(|e| DpbenchError::new_err(chain(&e)))?;
    result(py, outcome)
}

/// An error and its causes as the CLI prints them (`outer: cause: …`).
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

fn result(py: Python<'_>, outcome: RunOutcome) -> PyResult<RunResult> {
    for line in &outcome.messages {
        eprintln!("{line}");
    }
    let t = outcome.tables.ok_or_else(|| DpbenchError::new_err("the job ran no run"))?;
    let scores = t.scores.ok_or_else(|| DpbenchError::new_err("the job wrote no scores"))?;
    let tables = t.tables;
    Ok(RunResult {
        runs: Py::new(py, Table::new(tables.runs))?,
        scores: Py::new(py, Table::new(scores))?,
        traces: Py::new(py, Table::new(tables.traces))?,
        timings: Py::new(py, Table::new(tables.timings))?,
        results: outcome.results,
        report: outcome.report,
    })
}
