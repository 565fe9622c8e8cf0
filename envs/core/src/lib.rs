//! The environment API of ebgail-rs.
//!
//! Every learner and the expert trainer talk to tasks through this crate:
//!
//! - [`Env`]: a task in the spirit of Gymnasium: seeded [`Env::reset`], [`Env::step`] returning
//!   the reward and distinct `terminated` / `truncated` flags, and an [`EnvSpec`].
//! - [`Checked`]: the wrapper every task is handed out in (like Gymnasium's `TimeLimit`,
//!   `ClipAction` and `PassiveEnvChecker` together): it validates and clips actions, counts steps
//!   to the horizon, and turns a physics blow-up into a reported end of episode.
//! - [`VecEnv`]: many copies of a task stepped across threads, each with its own seed derived
//!   from one master seed, so results never depend on the thread count or on scheduling.
//!
//! Conventions (see `docs/tasks.md`): actions are in `[-1, 1]` per dimension and scaled by the
//! task; observations and actions are `f32`; a raw task never truncates, [`Checked`] does.

mod checked;
mod error;
mod fnv;
mod protocol;
mod seed;
mod spec;
mod vec_env;

pub use checked::{BoxedEnv, Checked, EnvFactory};
pub use error::EnvError;
pub use fnv::Fnv;
pub use protocol::{ExpertCriterion, StartingPolicy, TaskEntry, TaskProtocol};
/// Helpers for a task crate's `TASKS` table.
pub mod task_table {
    pub use crate::protocol::{find, names};
}
pub use seed::{EnvRng, derive_seed};
pub use spec::{EnvSpec, Sampling, TaskFamily};
pub use vec_env::{Autoreset, CopyState, EpisodeSummary, VecEnv, VecEnvState, VecStep};

/// The outcome of one control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Step {
    /// The task's reward for the transition just taken.
    pub reward: f32,
    /// The episode ended inside the MDP (failure or success): do not bootstrap its value.
    pub terminated: bool,
    /// The episode was cut by the time limit: bootstrap from the value of the last observation.
    pub truncated: bool,
    /// The physics produced a non-finite state. The episode is over (`terminated` is set too)
    /// and the observation written is the last finite one.
    pub diverged: bool,
}

impl Step {
    /// Whether the episode is over for any reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A task: what every environment of the project implements.
///
/// Raw tasks assume a valid, clipped action and never truncate; hand them out wrapped in
/// [`Checked`] (the registry does), which adds validation, clipping, the horizon and the
/// blow-up check.
pub trait Env: Send {
    /// Dimensions, horizon and time step of the task.
    fn spec(&self) -> &EnvSpec;

    /// Starts a new episode with reset noise drawn from `seed`, writing the first observation.
    ///
    /// `obs.len()` must equal `spec().obs_dim`.
    fn reset(&mut self, seed: u64, obs: &mut [f32]);

    /// Advances one control period under `action`, writing the next observation.
    ///
    /// # Errors
    /// [`Checked`] returns [`EnvError`] for an action of the wrong length, a non-finite action,
    /// or a step outside an episode; raw tasks never fail.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError>;
}

impl<E: Env + ?Sized> Env for Box<E> {
    fn spec(&self) -> &EnvSpec {
        (**self).spec()
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        (**self).reset(seed, obs)
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        (**self).step(action, obs)
    }
}
