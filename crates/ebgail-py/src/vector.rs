//! N copies of a task stepped on Rust threads: the Rust half of `ebgail_rs.RustVectorEnv`.

use std::sync::Mutex;

use envs::{BoxedEnv, Env, VecEnv};
use numpy::ndarray::ArrayView2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods, ToPyArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::env::{env_error, make};

/// `envs::VecEnv` over `Checked` tasks with its own rayon pool. Copy `i` starts its `k`-th
/// episode with seed `derive_seed(derive_seed(seed, i), k)` and is reset in the step its
/// episode ends (Gymnasium's same-step autoreset); the thread count never changes a number.
#[pyclass(module = "ebgail_rs._core")]
pub struct VecTask {
    envs: Mutex<Batch>,
    pool: rayon::ThreadPool,
    name: &'static str,
    num_envs: usize,
    obs_dim: usize,
    act_dim: usize,
}

struct Batch {
    envs: VecEnv<BoxedEnv>,
    /// The actions of the step under way, copied out of the caller's array before the GIL is
    /// released (another Python thread may write the array meanwhile).
    actions: Vec<f32>,
}

/// What one vectorised step returns to Python.
type StepArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<bool>>,
);

#[pymethods]
impl VecTask {
    /// `num_envs` copies of `task` reset from `seed`, stepped on `threads` threads (default:
    /// every core).
    #[new]
    #[pyo3(signature = (task, num_envs, seed, threads=None))]
    fn new(task: &str, num_envs: usize, seed: u64, threads: Option<usize>) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads must be at least 1"));
        }
        let spec = make(task)?.spec().clone();
        let mut pool = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            pool = pool.num_threads(n);
        }
        let pool = pool
            .build()
            .map_err(|e| PyValueError::new_err(format!("starting {threads:?} threads: {e}")))?;
        let name = spec.name;
        Ok(Self {
            envs: Mutex::new(Batch {
                envs: VecEnv::new(num_envs, seed, || envs::make(name).expect("registered")),
                actions: vec![0.0; num_envs * spec.act_dim],
            }),
            pool,
            name,
            num_envs,
            obs_dim: spec.obs_dim,
            act_dim: spec.act_dim,
        })
    }

    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Threads of the pool the copies are stepped on.
    #[getter]
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Rebuilds every copy from a new master `seed`; returns the first observations
    /// `(num_envs, obs_dim)`.
    fn reset<'py>(&self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray2<f32>> {
        let name = self.name;
        let n = self.num_envs;
        let mut batch = self.lock();
        batch.envs = py.detach(|| {
            self.pool
                .install(|| VecEnv::new(n, seed, || envs::make(name).expect("registered")))
        });
        self.rows(py, batch.envs.observations())
    }

    /// Steps every copy with its row of `actions` `(num_envs, act_dim)`, with the GIL released.
    ///
    /// Returns `(obs, rewards, terminated, truncated, final_obs, diverged)`: `obs` holds the
    /// first observation of the next episode for a copy that just finished, whose last
    /// observation is its row of `final_obs` (other rows of `final_obs` are stale).
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<StepArrays<'py>> {
        let shape = actions.shape();
        if shape != [self.num_envs, self.act_dim] {
            return Err(PyValueError::new_err(format!(
                "task `{}`: actions have shape {shape:?}, the vector env takes ({}, {})",
                self.name, self.num_envs, self.act_dim
            )));
        }
        let mut batch = self.lock();
        let Batch { envs, actions: a } = &mut *batch;
        match actions.as_slice() {
            Ok(slice) => a.copy_from_slice(slice),
            Err(_) => {
                for (o, &x) in a.iter_mut().zip(actions.as_array().iter()) {
                    *o = x;
                }
            }
        }
        let pool = &self.pool;
        let out = py
            .detach(|| pool.install(|| envs.step(a)))
            .map_err(|e| env_error(py, &e))?;
        let rewards: Vec<f64> = out.rewards.iter().map(|&r| f64::from(r)).collect();
        let flag = |f: fn(&envs::Step) -> bool| out.steps.iter().map(f).collect::<Vec<bool>>();
        let (terminated, truncated, diverged) = (
            flag(|s| s.terminated),
            flag(|s| s.truncated),
            flag(|s| s.diverged),
        );
        let final_obs = self.rows(py, &out.final_obs);
        Ok((
            self.rows(py, envs.observations()),
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, terminated),
            PyArray1::from_vec(py, truncated),
            final_obs,
            PyArray1::from_vec(py, diverged),
        ))
    }
}

impl VecTask {
    fn lock(&self) -> std::sync::MutexGuard<'_, Batch> {
        self.envs.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A `(num_envs, obs_dim)` array copied from a row-major buffer in one pass.
    fn rows<'py>(&self, py: Python<'py>, flat: &[f32]) -> Bound<'py, PyArray2<f32>> {
        ArrayView2::from_shape((self.num_envs, self.obs_dim), flat)
            .expect("VecEnv buffers are num_envs x obs_dim")
            .to_pyarray(py)
    }
}
