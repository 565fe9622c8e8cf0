//! The experts' demonstrations as numpy arrays, with the final observation of every episode.
//!
//! `demos.npz` stores the observation before each action, so an episode of `T` steps has `T`
//! observations; Gymnasium-style trajectories (and `imitation`'s `Trajectory`) hold `T + 1`.
//! The last one is recovered by replaying each episode: demonstration episode `k` of the
//! recording was sampled with reset seed `experts::DEMO_SEED + k'` (`k' >= k`, as
//! episodes that missed the task's criterion were skipped), and a task is a bitwise function
//! of its seed and actions, so replaying the stored actions from the seed whose reset
//! observation is the stored first one re-creates every stored observation and reward
//! exactly (checked, bit for bit) and then the final observation.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use envs::{Env, EnvSpec};
use imitation::Demonstrations;
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::env::make;

/// The committed demonstrations of `task` (the first `trajectories` episodes, or all), more
/// recorded from the committed expert when more are asked for (as `compare` does), with the
/// final observations replayed.
///
/// # Errors
/// No expert in `experts_dir`, too few episodes, or a replay that does not reproduce the file
/// (the task's dynamics changed since the demonstrations were recorded).
pub fn load(
    spec: &EnvSpec,
    trajectories: Option<usize>,
    experts_dir: &Path,
) -> Result<(Demonstrations, Vec<f32>)> {
    let dir = experts_dir.join(spec.name);
    let expert = imitation::Expert::load(&dir, spec)?;
    let demos = match trajectories {
        None => expert.demos,
        Some(n) => experts::demonstrations(&expert, spec, n)?,
    };
    let final_obs = final_observations(&demos, spec, &dir.join("demos.npz"))?;
    Ok((demos, final_obs))
}

/// Seeds tried per episode before giving up: the recording itself gives up after
/// `4 * episodes` attempts in all, so no accepted episode is further than that from its index.
fn seed_window(episodes: usize) -> u64 {
    4 * episodes as u64
}

/// Replays every episode of `demos` (see the module's doc); returns the final observations,
/// `num_episodes x obs_dim`.
pub fn final_observations(demos: &Demonstrations, spec: &EnvSpec, file: &Path) -> Result<Vec<f32>> {
    let mut env = envs::make(spec.name)?;
    let d = spec.obs_dim;
    let mut final_obs = Vec::with_capacity(demos.num_episodes() * d);
    let mut next_seed = experts::DEMO_SEED;
    let last_seed = experts::DEMO_SEED + seed_window(demos.num_episodes());
    for e in 0..demos.num_episodes() {
        let rows = demos.episode(e);
        let found = (next_seed..last_seed).find_map(|seed| {
            replay(&mut env, demos, rows.clone(), e, seed).map(|last| (seed, last))
        });
        let Some((seed, last)) = found else {
            anyhow::bail!(
                "{}: episode {e} is not reproduced by replaying its actions from any reset seed \
                 in {next_seed}..{last_seed}: the task's dynamics changed since the \
                 demonstrations were recorded (re-record them with `cargo run --release -p \
                 compare -- expert --task {}`)",
                file.display(),
                spec.name
            );
        };
        final_obs.extend_from_slice(&last);
        next_seed = seed + 1;
    }
    Ok(final_obs)
}

/// Episode `e` (rows `rows`) replayed from `seed`: its final observation if every stored
/// observation, reward and the way it ended come out bit for bit, else `None`.
fn replay(
    env: &mut envs::BoxedEnv,
    demos: &Demonstrations,
    rows: std::ops::Range<usize>,
    e: usize,
    seed: u64,
) -> Option<Vec<f32>> {
    let (d, a) = (demos.obs_dim, demos.act_dim);
    let bits = |xs: &[f32]| xs.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut obs = vec![0.0; d];
    env.reset(seed, &mut obs);
    for t in rows.clone() {
        if bits(&obs) != bits(&demos.obs[t * d..(t + 1) * d]) {
            return None;
        }
        let step = env.step(&demos.acts[t * a..(t + 1) * a], &mut obs).ok()?;
        if step.reward.to_bits() != demos.rews[t].to_bits() {
            return None;
        }
        let last = t + 1 == rows.end;
        if step.done() != last || (last && step.terminated != demos.episode_terminated[e]) {
            return None;
        }
    }
    Some(obs)
}

/// `load` for Python: a dict of numpy arrays, `demos.npz`'s (`obs`, `acts`, `rews`,
/// `episode_starts`, `episode_terminated`) plus `final_obs` `(episodes, obs_dim)`. Runs with
/// the GIL released.
#[pyfunction]
#[pyo3(signature = (task, trajectories=None, experts_dir=None))]
pub fn demonstrations<'py>(
    py: Python<'py>,
    task: &str,
    trajectories: Option<usize>,
    experts_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = make(task)?.spec().clone();
    if trajectories == Some(0) {
        return Err(PyValueError::new_err(format!(
            "task `{}`: trajectories=0: at least 1 episode",
            spec.name
        )));
    }
    let dir = experts_dir.unwrap_or_else(experts::default_experts_dir);
    if !imitation::Expert::is_present(&dir.join(spec.name)) {
        return Err(PyFileNotFoundError::new_err(format!(
            "no expert for `{}` in {} (pass experts_dir=, the folder holding one folder per \
             task, as in the repository's experts/)",
            spec.name,
            dir.join(spec.name).display()
        )));
    }
    let (demos, final_obs) = py
        .detach(|| load(&spec, trajectories, &dir))
        .with_context(|| format!("demonstrations of `{}`", spec.name))
        .map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))?;
    let (n, e) = (demos.len(), demos.num_episodes());
    let matrix = |v: Vec<f32>, rows: usize, cols: usize| {
        Array2::from_shape_vec((rows, cols), v)
            .expect("demonstration rows")
            .into_pyarray(py)
    };
    let starts: Vec<i64> = demos.episode_starts.iter().map(|&s| s as i64).collect();
    let out = PyDict::new(py);
    out.set_item("obs", matrix(demos.obs, n, demos.obs_dim))?;
    out.set_item("acts", matrix(demos.acts, n, demos.act_dim))?;
    out.set_item("rews", Array1::from(demos.rews).into_pyarray(py))?;
    out.set_item("episode_starts", Array1::from(starts).into_pyarray(py))?;
    out.set_item(
        "episode_terminated",
        Array1::from(demos.episode_terminated).into_pyarray(py),
    )?;
    out.set_item("final_obs", matrix(final_obs, e, demos.obs_dim))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cart-pole's committed episodes replay bit for bit; the last recorded observation of
    /// an episode is one step before the replayed final one, so they differ.
    #[test]
    fn committed_cartpole_episodes_replay_to_their_final_observations() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let dir = experts::default_experts_dir();
        let (demos, final_obs) = load(&spec, Some(3), &dir).unwrap();
        assert_eq!(final_obs.len(), 3 * spec.obs_dim);
        let last_row = demos.episode(0).end - 1;
        assert_ne!(
            &final_obs[..spec.obs_dim],
            &demos.obs[last_row * spec.obs_dim..(last_row + 1) * spec.obs_dim]
        );
        assert!(final_obs.iter().all(|x| x.is_finite()));
    }

    /// An episode altered by one bit is reproduced from no seed, and the error names the file.
    #[test]
    fn a_tampered_episode_is_an_error_naming_the_file() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let dir = experts::default_experts_dir();
        let (mut demos, _) = load(&spec, Some(2), &dir).unwrap();
        let row = demos.episode(1).start + 7;
        demos.rews[row] = f32::from_bits(demos.rews[row].to_bits() ^ 1);
        let e = final_observations(&demos, &spec, Path::new("x/demos.npz")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("x/demos.npz") && msg.contains("episode 1"),
            "{msg}"
        );
    }
}
