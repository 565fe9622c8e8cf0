//! One task, stepped from Python: the Rust half of `ebgail_rs.RustEnv`.

use std::sync::Mutex;

use envs::{BoxedEnv, Env, EnvError};
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};

/// An `EnvError` as the Python exception a Gymnasium user expects: stepping outside an episode
/// is Gymnasium's `ResetNeeded`, a bad action a `ValueError`; both keep the task-naming message.
pub(crate) fn env_error(py: Python<'_>, e: &EnvError) -> PyErr {
    match e {
        EnvError::NotInEpisode { .. } => py
            .import("gymnasium.error")
            .and_then(|m| m.getattr("ResetNeeded"))
            .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from))
            .map(|c| PyErr::from_type(c, e.to_string()))
            .unwrap_or_else(|_| PyRuntimeError::new_err(e.to_string())),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// `envs::make(task)`, with an unknown name as a `ValueError` listing the valid ones.
pub(crate) fn make(task: &str) -> PyResult<BoxedEnv> {
    envs::make(task).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Copies a 1-D action of `act_dim` values into `out`, accepting any array-like of numbers
/// (numpy converts other dtypes to float32, as a Box(float32) space's values are).
pub(crate) fn read_action(task: &str, action: &Bound<'_, PyAny>, out: &mut [f32]) -> PyResult<()> {
    let array =
        PyArrayLike1::<f32, AllowTypeChange>::extract(action.as_borrowed()).map_err(|e| {
            PyValueError::new_err(format!(
                "task `{task}`: the action must be a 1-D array of {} floats ({e})",
                out.len()
            ))
        })?;
    if array.len() != out.len() {
        return Err(PyValueError::new_err(format!(
            "task `{task}`: action has {} components, the task takes {}",
            array.len(),
            out.len()
        )));
    }
    match array.as_slice() {
        Ok(slice) => out.copy_from_slice(slice),
        Err(_) => {
            for (o, &a) in out.iter_mut().zip(array.as_array().iter()) {
                *o = a;
            }
        }
    }
    Ok(())
}

/// One task in its `Checked` wrapper (actions clipped to `[-1, 1]`, the horizon, the blow-up
/// check), exactly as the Rust learners step it.
#[pyclass(module = "ebgail_rs._core")]
pub struct Task {
    // `Env` is `Send` but not `Sync`; the mutex makes the class shareable between Python
    // threads (PyO3 requires it), at the price of an uncontended lock per call.
    env: Mutex<Stepper>,
    name: &'static str,
}

struct Stepper {
    env: BoxedEnv,
    action: Vec<f32>,
    obs: Vec<f32>,
}

#[pymethods]
impl Task {
    #[new]
    fn new(task: &str) -> PyResult<Self> {
        let env = make(task)?;
        let spec = env.spec();
        let name = spec.name;
        Ok(Self {
            env: Mutex::new(Stepper {
                action: vec![0.0; spec.act_dim],
                obs: vec![0.0; spec.obs_dim],
                env,
            }),
            name,
        })
    }

    /// Registry name.
    #[getter]
    fn name(&self) -> &'static str {
        self.name
    }

    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.lock().env.spec().obs_dim
    }

    /// Action length.
    #[getter]
    fn act_dim(&self) -> usize {
        self.lock().env.spec().act_dim
    }

    /// Episode length limit in control steps.
    #[getter]
    fn horizon(&self) -> usize {
        self.lock().env.spec().horizon
    }

    /// Simulated seconds per control step.
    #[getter]
    fn control_dt(&self) -> f32 {
        self.lock().env.spec().control_dt
    }

    /// What an action of 1.0 means in physical units, per dimension.
    #[getter]
    fn action_scale(&self) -> Vec<f32> {
        self.lock().env.spec().action_scale.clone()
    }

    /// `basic` or `locomotion`.
    #[getter]
    fn family(&self) -> &'static str {
        match self.lock().env.spec().family {
            envs::TaskFamily::Basic => "basic",
            envs::TaskFamily::Locomotion => "locomotion",
        }
    }

    /// Episodes that ended in a physics blow-up since this task was made.
    #[getter]
    fn divergences(&self) -> u64 {
        self.lock().env.divergences()
    }

    /// Starts an episode with reset noise drawn from `seed`; returns the first observation.
    fn reset<'py>(&self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f32>> {
        let mut s = self.lock();
        let Stepper { env, obs, .. } = &mut *s;
        env.reset(seed, obs);
        PyArray1::from_slice(py, obs)
    }

    /// One control step: `(obs, reward, terminated, truncated, info)`, Gymnasium's tuple;
    /// `info` is `{"diverged": True}` after a physics blow-up and empty otherwise.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let mut s = self.lock();
        let Stepper {
            env,
            action: a,
            obs,
        } = &mut *s;
        read_action(self.name, action, a)?;
        let step = env.step(a, obs).map_err(|e| env_error(py, &e))?;
        let info = PyDict::new(py);
        if step.diverged {
            info.set_item("diverged", true)?;
        }
        Ok((
            PyArray1::from_slice(py, obs),
            f64::from(step.reward),
            step.terminated,
            step.truncated,
            info,
        ))
    }
}

impl Task {
    fn lock(&self) -> std::sync::MutexGuard<'_, Stepper> {
        // A panic inside a step (a bug, not bad input) poisons the lock; the state is still
        // the task's own, so later calls go on rather than fail for ever.
        self.env.lock().unwrap_or_else(|e| e.into_inner())
    }
}
