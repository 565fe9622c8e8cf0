//! N copies of a task stepped on Rust threads: the Rust half of `ebgail_rs.RustVectorEnv`.

use std::sync::Mutex;

use envs::{Autoreset, Env, EnvError, EnvSpec, VecEnv};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::env::{env_error, make};
use crate::team::{Outcome, Part, Team};

/// `num_envs` copies of a `Checked` task, split into one contiguous part per thread
/// ([`Team`]). Copy `i` starts its `k`-th episode with seed `derive_seed(derive_seed(seed, i),
/// k)` whatever the split, so the thread count never changes a number.
#[pyclass(module = "ebgail_rs._core")]
pub struct VecTask {
    team: Team,
    /// Held for a whole step or reset, taken with the GIL released (a Python thread waiting
    /// for it must not hold the GIL that the stepping thread needs to return).
    stepping: Mutex<()>,
    spec: EnvSpec,
    num_envs: usize,
    /// The copies of each part, in part order.
    ranges: Vec<std::ops::Range<usize>>,
    autoreset: Autoreset,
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

/// One step's outputs gathered from the parts, copy order.
#[derive(Default)]
struct Gathered {
    obs: Vec<f32>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    final_obs: Vec<f32>,
    diverged: Vec<bool>,
}

enum StepError {
    Env(EnvError),
    Panic(String),
}

/// The contiguous ranges of copies the threads take: as even as possible, none empty.
fn split(num_envs: usize, threads: usize) -> Vec<std::ops::Range<usize>> {
    let parts = threads.clamp(1, num_envs);
    let block = num_envs.div_ceil(parts);
    (0..num_envs)
        .step_by(block)
        .map(|start| start..(start + block).min(num_envs))
        .collect()
}

fn build_parts(
    name: &'static str,
    ranges: &[std::ops::Range<usize>],
    seed: u64,
    autoreset: Autoreset,
) -> Vec<Part> {
    ranges
        .iter()
        .map(|r| {
            let envs = VecEnv::copies(r.clone(), seed, || envs::make(name).expect("registered"))
                .with_autoreset(autoreset)
                .on_calling_thread();
            Part::new(envs)
        })
        .collect()
}

#[pymethods]
impl VecTask {
    /// `num_envs` copies of `task` reset from `seed`, stepped on `threads` threads (default:
    /// every core), with `autoreset` `"next-step"` (Gymnasium's default) or `"same-step"`.
    #[new]
    #[pyo3(signature = (task, num_envs, seed, threads=None, autoreset="next-step"))]
    fn new(
        task: &str,
        num_envs: usize,
        seed: u64,
        threads: Option<usize>,
        autoreset: &str,
    ) -> PyResult<Self> {
        let spec = make(task)?.spec().clone();
        let name = spec.name;
        if num_envs == 0 {
            return Err(PyValueError::new_err(format!(
                "task `{name}`: num_envs=0: at least 1 copy"
            )));
        }
        let threads = match threads {
            Some(0) => {
                return Err(PyValueError::new_err(format!(
                    "task `{name}`: threads=0: at least 1"
                )));
            }
            Some(n) if n > 1024 => {
                return Err(PyValueError::new_err(format!(
                    "task `{name}`: threads={n}: at most 1024 (one per copy is the most that helps)"
                )));
            }
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let autoreset = match autoreset {
            "same-step" => Autoreset::SameStep,
            "next-step" => Autoreset::NextStep,
            other => {
                return Err(PyValueError::new_err(format!(
                    "task `{name}`: autoreset={other:?}: \"same-step\" or \"next-step\""
                )));
            }
        };
        let ranges = split(num_envs, threads);
        let parts = build_parts(spec.name, &ranges, seed, autoreset);
        let team = Team::new(parts)
            .map_err(|e| PyRuntimeError::new_err(format!("starting {threads} threads: {e}")))?;
        Ok(Self {
            team,
            stepping: Mutex::new(()),
            spec,
            num_envs,
            ranges,
            autoreset,
        })
    }

    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Threads the copies are stepped on (the caller's included; at most one per copy).
    #[getter]
    fn threads(&self) -> usize {
        self.team.len()
    }

    /// `"same-step"` or `"next-step"`.
    #[getter]
    fn autoreset(&self) -> &'static str {
        match self.autoreset {
            Autoreset::SameStep => "same-step",
            Autoreset::NextStep => "next-step",
        }
    }

    /// Rebuilds every copy from a new master `seed`; returns the first observations
    /// `(num_envs, obs_dim)`.
    fn reset<'py>(&self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let obs = py.detach(|| {
            let _stepping = self.lock();
            let parts = build_parts(self.spec.name, &self.ranges, seed, self.autoreset);
            let mut obs = Vec::with_capacity(self.num_envs * self.spec.obs_dim);
            for (k, fresh) in parts.into_iter().enumerate() {
                obs.extend_from_slice(fresh.envs.observations());
                *self.team.part(k) = fresh;
            }
            obs
        });
        self.rows(py, obs)
    }

    /// Steps every copy with its row of `actions` `(num_envs, act_dim)`, with the GIL released.
    ///
    /// Returns `(obs, rewards, terminated, truncated, final_obs, diverged)`. Same-step
    /// autoreset: `obs` holds the first observation of the next episode for a copy that just
    /// finished, whose last observation is its row of `final_obs` (other rows are stale).
    /// Next-step autoreset: `obs` holds the last observation, and the copy's next step only
    /// resets it (reward 0, no end flag, its action ignored).
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<StepArrays<'py>> {
        let shape = actions.shape();
        let act_dim = self.spec.act_dim;
        if shape != [self.num_envs, act_dim] {
            return Err(PyValueError::new_err(format!(
                "task `{}`: actions have shape {shape:?}, the vector env takes ({}, {act_dim})",
                self.spec.name, self.num_envs
            )));
        }
        // Copied while the GIL is held: another Python thread may write the array later.
        let flat: Vec<f32> = match actions.as_slice() {
            Ok(slice) => slice.to_vec(),
            Err(_) => actions.as_array().iter().copied().collect(),
        };
        let gathered = py
            .detach(|| self.step_released(&flat))
            .map_err(|e| match e {
                StepError::Env(e) => env_error(py, &e),
                StepError::Panic(msg) => PyRuntimeError::new_err(format!(
                    "task `{}`: a copy panicked while stepping: {msg}",
                    self.spec.name
                )),
            })?;
        let Gathered {
            obs,
            rewards,
            terminated,
            truncated,
            final_obs,
            diverged,
        } = gathered;
        Ok((
            self.rows(py, obs)?,
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, terminated),
            PyArray1::from_vec(py, truncated),
            self.rows(py, final_obs)?,
            PyArray1::from_vec(py, diverged),
        ))
    }
}

impl VecTask {
    fn lock(&self) -> std::sync::MutexGuard<'_, ()> {
        self.stepping.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The step itself, without the GIL: every action checked before any copy moves, the
    /// parts stepped together, their outputs gathered in copy order.
    fn step_released(&self, flat: &[f32]) -> Result<Gathered, StepError> {
        let _stepping = self.lock();
        let act_dim = self.spec.act_dim;
        for row in flat.chunks(act_dim) {
            self.spec.validate_action(row).map_err(StepError::Env)?;
        }
        let mut offset = 0;
        for k in 0..self.team.len() {
            let mut part = self.team.part(k);
            let len = part.actions.len();
            part.actions.copy_from_slice(&flat[offset..offset + len]);
            offset += len;
        }
        self.team.step();
        let (n, obs_dim) = (self.num_envs, self.spec.obs_dim);
        let mut out = Gathered {
            obs: Vec::with_capacity(n * obs_dim),
            rewards: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            final_obs: Vec::with_capacity(n * obs_dim),
            diverged: Vec::with_capacity(n),
        };
        for k in 0..self.team.len() {
            let mut part = self.team.part(k);
            match std::mem::replace(&mut part.outcome, Outcome::Stepped) {
                Outcome::Stepped => {}
                Outcome::Failed(e) => return Err(StepError::Env(e)),
                Outcome::Panicked(msg) => return Err(StepError::Panic(msg)),
            }
            out.obs.extend_from_slice(part.envs.observations());
            let last = part.envs.last_step();
            out.rewards
                .extend(last.rewards.iter().map(|&r| f64::from(r)));
            out.terminated
                .extend(last.steps.iter().map(|s| s.terminated));
            out.truncated.extend(last.steps.iter().map(|s| s.truncated));
            out.diverged.extend(last.steps.iter().map(|s| s.diverged));
            out.final_obs.extend_from_slice(&last.final_obs);
        }
        Ok(out)
    }

    /// A `(num_envs, obs_dim)` array that takes over a row-major buffer without a copy.
    fn rows<'py>(&self, py: Python<'py>, flat: Vec<f32>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        PyArray1::from_vec(py, flat).reshape([self.num_envs, self.spec.obs_dim])
    }
}

#[cfg(test)]
mod tests {
    use super::split;

    #[test]
    fn the_split_covers_every_copy_once_in_order() {
        for (n, threads, want) in [
            (16, 2, vec![0..8, 8..16]),
            (5, 2, vec![0..3, 3..5]),
            (3, 8, vec![0..1, 1..2, 2..3]),
        ] {
            assert_eq!(split(n, threads), want, "{n} copies on {threads} threads");
        }
        assert_eq!(split(7, 1), std::iter::once(0..7).collect::<Vec<_>>());
    }
}
