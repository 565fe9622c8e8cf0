//! The Python binding of ebgail-rs: the extension module `ebgail_rs._core`.
//!
//! The Rust crates stay free of Python; this crate is the only one that knows it. What Python
//! users import is the package in `python/ebgail_rs/`, which wraps these pieces in Gymnasium's
//! classes:
//!
//! | here | Python |
//! |---|---|
//! | [`env::Task`] (one `Checked` task) | `ebgail_rs.RustEnv`, a `gymnasium.Env` |
//! | [`vector::VecTask`] (`envs::VecEnv` on a rayon pool, GIL released) | `ebgail_rs.RustVectorEnv`, a `gymnasium.vector.VectorEnv` |
//! | [`demos::demonstrations`] | `ebgail_rs.demonstrations(...)`, numpy arrays and `imitation` trajectories |
//! | [`compare::run`] (`compare::run_comparison`, typed) | `ebgail_rs.compare(...)` |
//! | [`tasks::gym_id`] of every row of `envs::PINNED` (versions, fingerprints) | the Gymnasium registrations `ebgail_rs/Hopper-v1`, ... |
//! | [`reference`] (loops with no Python inside) | the bitwise tests |

pub mod compare;
pub mod demos;
pub mod env;
pub mod reference;
pub mod tasks;
mod team;
pub mod vector;

use pyo3::prelude::*;

/// The extension module; see the crate's doc.
#[pymodule]
mod _core {
    #[pymodule_export]
    use super::compare::{default_experts_dir, default_out, learners, run};
    #[pymodule_export]
    use super::demos::demonstrations;
    #[pymodule_export]
    use super::env::Task;
    #[pymodule_export]
    use super::reference::{rollout, vec_rollout};
    #[pymodule_export]
    use super::vector::VecTask;

    use envs::Env;
    use numpy::{PyArray1, PyArray2, PyArrayMethods};
    use pyo3::exceptions::PyValueError;

    use super::*;

    /// The seed of sub-stream `stream` of `master` (`envs::derive_seed`): copy `i` of a vector
    /// env seeded `s` starts its `k`-th episode with `derive_seed(derive_seed(s, i), k)`.
    #[pyfunction]
    fn derive_seed(master: u64, stream: u64) -> u64 {
        envs::derive_seed(master, stream)
    }

    /// The fingerprint of a task's dynamics as the registry pins it (`envs::fingerprint` over
    /// `FINGERPRINT_STEPS` steps).
    #[pyfunction]
    fn fingerprint(task: &str) -> PyResult<u64> {
        envs::fingerprint(task, envs::FINGERPRINT_STEPS)
            .map(|f| f.hash)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The actions of a task's fingerprint, `(FINGERPRINT_STEPS, act_dim)`, so that Python can
    /// step the same trajectory and hash it itself.
    #[pyfunction]
    fn fingerprint_actions<'py>(
        py: Python<'py>,
        task: &str,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let act_dim = env::make(task)?.spec().act_dim;
        let actions = envs::pinned::fingerprint_actions(act_dim, envs::FINGERPRINT_STEPS);
        PyArray1::from_vec(py, actions).reshape([envs::FINGERPRINT_STEPS, act_dim])
    }

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        let table: Vec<(&str, &str, u32, String, u64)> = envs::PINNED
            .iter()
            .map(|t| {
                (
                    t.task,
                    t.gym_name,
                    t.version,
                    tasks::gym_id(t),
                    t.fingerprint,
                )
            })
            .collect();
        m.add("TASKS", table)?;
        m.add("NAMESPACE", tasks::NAMESPACE)?;
        m.add("FINGERPRINT_STEPS", envs::FINGERPRINT_STEPS)?;
        m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
        m.add("DEMO_SEED", ::experts::DEMO_SEED)?;
        Ok(())
    }
}
