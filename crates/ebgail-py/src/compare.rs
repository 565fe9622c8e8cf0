//! The comparison from Python: `compare::cli::run`, the `compare` command itself, with the GIL
//! released. `ebgail_rs.compare(...)` (python/ebgail_rs/_compare.py) builds the command line
//! from its keyword arguments and reads the summary the command writes.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Runs `compare` with `args` (without the program name). A usage error (an unknown flag, a
/// value clap cannot parse) is a `ValueError` with clap's message; any other failure a
/// `RuntimeError` with the whole chain of causes.
#[pyfunction]
pub fn run_compare(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    let argv = std::iter::once("compare".to_owned()).chain(args);
    py.detach(|| compare::cli::run(argv))
        .map_err(|e| match e.downcast_ref::<clap::Error>() {
            Some(usage) => PyValueError::new_err(usage.render().to_string()),
            None => PyRuntimeError::new_err(format!("{e:#}")),
        })
}

/// The directory `compare --task TASK` writes to when `--out` is not given (relative to the
/// working directory).
#[pyfunction]
pub fn default_out(task: &str) -> String {
    compare::settings::default_out(task).display().to_string()
}

/// The default `experts/` folder: the repository's this binding was built from.
#[pyfunction]
pub fn default_experts_dir() -> std::path::PathBuf {
    experts::default_experts_dir()
}

/// Every learner `--learners` accepts.
#[pyfunction]
pub fn learners() -> Vec<&'static str> {
    compare::learners::LearnerName::ALL
        .iter()
        .map(|n| n.as_str())
        .collect()
}
