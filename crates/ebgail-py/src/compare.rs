//! The comparison from Python: `compare::run_comparison`, the typed call that runs what the
//! `compare` command runs, with the GIL released. `ebgail_rs.compare(...)`
//! (python/ebgail_rs/_compare.py) checks and normalises its keyword arguments and passes them
//! here as typed values; the summary comes back from the call itself, not from a file.

use std::path::PathBuf;

use ::compare::learners::LearnerName;
use ::compare::settings::WarmStart;
use ::compare::{Comparison, Tasks};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Runs the comparison and returns its combined summary as JSON text (what `OUT/summary.json`
/// holds). `tasks` is `["all"]` or registry names; `None` keeps the command's default. A value
/// the command would refuse is a `ValueError` naming the argument; a failure while running a
/// `RuntimeError` with the whole chain of causes.
#[pyfunction]
#[pyo3(name = "compare", signature = (
    tasks, *, learners, seeds, budget, trajectories, out, threads, quick, warm_start, overrides,
    stop_by, experts_dir
))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    tasks: Vec<String>,
    learners: Option<Vec<String>>,
    seeds: Option<u64>,
    budget: Option<u64>,
    trajectories: Option<Vec<usize>>,
    out: Option<PathBuf>,
    threads: Option<usize>,
    quick: bool,
    warm_start: Option<String>,
    overrides: Vec<String>,
    stop_by: Option<String>,
    experts_dir: Option<PathBuf>,
) -> PyResult<String> {
    let tasks = if tasks == ["all"] {
        Tasks::All
    } else {
        Tasks::Named(tasks)
    };
    let comparison = Comparison {
        learners: learners.map(|names| learner_names(&names)).transpose()?,
        seeds,
        budget,
        trajectories,
        out,
        threads,
        quick,
        warm_start: warm_start.as_deref().map(warm_start_of).transpose()?,
        overrides,
        stop_by: stop_by
            .as_deref()
            .map(|text| {
                text.parse()
                    .map_err(|e| PyValueError::new_err(format!("stop_by: {e}")))
            })
            .transpose()?,
        experts: experts_dir.unwrap_or_else(experts::default_experts_dir),
        ..Comparison::new(tasks)
    };
    comparison
        .check()
        .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    let summary = py
        .detach(|| ::compare::run_comparison(&comparison))
        .map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))?;
    serde_json::to_string(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// `learners`, each a name `LearnerName` knows.
fn learner_names(names: &[String]) -> PyResult<Vec<LearnerName>> {
    names
        .iter()
        .map(|name| {
            name.parse()
                .map_err(|e| PyValueError::new_err(format!("learners: {e}")))
        })
        .collect()
}

/// `warm_start`: `"bc"` or `"none"`.
fn warm_start_of(name: &str) -> PyResult<WarmStart> {
    match name {
        "bc" => Ok(WarmStart::Bc),
        "none" => Ok(WarmStart::None),
        other => Err(PyValueError::new_err(format!(
            "warm_start={other:?}: \"bc\" (BC's policy) or \"none\" (random)"
        ))),
    }
}

/// The directory `compare --task TASK` writes to when `--out` is not given (relative to the
/// working directory).
#[pyfunction]
pub fn default_out(task: &str) -> String {
    ::compare::settings::default_out(task).display().to_string()
}

/// The default `experts/` folder: the repository's this binding was built from.
#[pyfunction]
pub fn default_experts_dir() -> std::path::PathBuf {
    experts::default_experts_dir()
}

/// Every learner `--learners` accepts.
#[pyfunction]
pub fn learners() -> Vec<&'static str> {
    LearnerName::ALL.iter().map(|n| n.as_str()).collect()
}
