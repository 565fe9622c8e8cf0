//! Trajectories stepped entirely in Rust, for the bitwise checks against the same trajectories
//! stepped from Python (`python-tests/test_bitwise.py`): the loops here are the learners' own
//! (`Env::reset` / `Env::step` on `envs::make`, and `VecEnv::step`), with no Python between
//! the steps.

use envs::{Env, VecEnv};
use numpy::ndarray::{Array1, Array2, Array3, ArrayView2, ArrayView3};
use numpy::{IntoPyArray, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::env::make;

/// One episode of `task` from reset seed `seed` under `actions` `(T, act_dim)`, stopping at
/// the episode's end: a dict of `obs` `(steps + 1, obs_dim)` (the reset observation first),
/// `rewards`, `terminated`, `truncated` (each `(steps,)`).
#[pyfunction]
pub fn rollout<'py>(
    py: Python<'py>,
    task: &str,
    seed: u64,
    actions: PyReadonlyArray2<'py, f32>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut env = make(task)?;
    let spec = env.spec().clone();
    let actions: ArrayView2<f32> = actions.as_array();
    if actions.ncols() != spec.act_dim {
        return Err(PyValueError::new_err(format!(
            "task `{task}`: actions have {} columns, the task takes {}",
            actions.ncols(),
            spec.act_dim
        )));
    }
    let mut obs = vec![0.0; spec.obs_dim];
    env.reset(seed, &mut obs);
    let mut trajectory = obs.clone();
    let (mut rewards, mut terminated, mut truncated) = (Vec::new(), Vec::new(), Vec::new());
    for row in actions.rows() {
        let action: Vec<f32> = row.to_vec();
        let step = env
            .step(&action, &mut obs)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        trajectory.extend_from_slice(&obs);
        rewards.push(step.reward);
        terminated.push(step.terminated);
        truncated.push(step.truncated);
        if step.done() {
            break;
        }
    }
    let steps = rewards.len();
    let out = PyDict::new(py);
    let obs = Array2::from_shape_vec((steps + 1, spec.obs_dim), trajectory).expect("rows");
    out.set_item("obs", obs.into_pyarray(py))?;
    out.set_item("rewards", Array1::from(rewards).into_pyarray(py))?;
    out.set_item("terminated", Array1::from(terminated).into_pyarray(py))?;
    out.set_item("truncated", Array1::from(truncated).into_pyarray(py))?;
    Ok(out)
}

/// `T` steps of a `VecEnv` of `num_envs` copies from master `seed` under `actions`
/// `(T, num_envs, act_dim)`: a dict of `obs` `(T + 1, num_envs, obs_dim)` (after each step,
/// the reset observations first), `rewards`, `terminated`, `truncated` `(T, num_envs)` and
/// `final_obs` `(T, num_envs, obs_dim)` (meaningful where an episode ended).
#[pyfunction]
pub fn vec_rollout<'py>(
    py: Python<'py>,
    task: &str,
    num_envs: usize,
    seed: u64,
    actions: PyReadonlyArray3<'py, f32>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = make(task)?.spec().clone();
    let actions: ArrayView3<f32> = actions.as_array();
    let (t_len, n, a) = actions.dim();
    if num_envs == 0 || n != num_envs || a != spec.act_dim {
        return Err(PyValueError::new_err(format!(
            "task `{task}`: actions have shape ({t_len}, {n}, {a}), expected (T, {num_envs}, {})",
            spec.act_dim
        )));
    }
    let name = spec.name;
    let mut envs = VecEnv::new(num_envs, seed, || envs::make(name).expect("registered"));
    let d = spec.obs_dim;
    let mut obs = Array3::<f32>::zeros((t_len + 1, n, d));
    let mut final_obs = Array3::<f32>::zeros((t_len, n, d));
    let mut rewards = Array2::<f32>::zeros((t_len, n));
    let mut terminated = Array2::<bool>::from_elem((t_len, n), false);
    let mut truncated = Array2::<bool>::from_elem((t_len, n), false);
    let copy_rows = |dst: numpy::ndarray::ArrayViewMut2<f32>, src: &[f32]| {
        let mut dst = dst;
        dst.assign(&ArrayView2::from_shape((n, d), src).expect("rows"));
    };
    copy_rows(
        obs.index_axis_mut(numpy::ndarray::Axis(0), 0),
        envs.observations(),
    );
    for t in 0..t_len {
        let batch: Vec<f32> = actions
            .index_axis(numpy::ndarray::Axis(0), t)
            .iter()
            .copied()
            .collect();
        let out = envs
            .step(&batch)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        for i in 0..n {
            rewards[[t, i]] = out.rewards[i];
            terminated[[t, i]] = out.steps[i].terminated;
            truncated[[t, i]] = out.steps[i].truncated;
        }
        copy_rows(
            final_obs.index_axis_mut(numpy::ndarray::Axis(0), t),
            &out.final_obs,
        );
        copy_rows(
            obs.index_axis_mut(numpy::ndarray::Axis(0), t + 1),
            envs.observations(),
        );
    }
    let dict = PyDict::new(py);
    dict.set_item("obs", obs.into_pyarray(py))?;
    dict.set_item("final_obs", final_obs.into_pyarray(py))?;
    dict.set_item("rewards", rewards.into_pyarray(py))?;
    dict.set_item("terminated", terminated.into_pyarray(py))?;
    dict.set_item("truncated", truncated.into_pyarray(py))?;
    Ok(dict)
}
