//! The locomotion tasks of the paper's benchmark on rapier3d: each robot is one
//! reduced-coordinate multibody with torque actuators, built from a Rust-side description of
//! the reference MJCF model ([`model`]), with gymnasium v5's observations (without contact
//! forces), rewards, termination and reset noise ([`task`]).
//!
//! | name | module | obs | act | control step |
//! |---|---|---|---|---|
//! | `swimmer` | [`swimmer`] | 8 | 2 | 0.04 s |
//! | `hopper` | [`hopper`] | 11 | 3 | 0.008 s |
//! | `walker` | [`walker`] | 17 | 6 | 0.008 s |
//! | `half-cheetah` | [`half_cheetah`] | 17 | 6 | 0.05 s |
//! | `ant` | [`ant`] | 27 | 8 | 0.05 s |
//! | `simple-humanoid` | [`simple_humanoid`] | 31 | 10 | 0.01 s |
//! | `humanoid` | [`humanoid`] | 45 | 17 | 0.015 s |
//!
//! Every task module documents its definition side by side with gymnasium v5 and every
//! deviation; `README.md` collects them in one table, with the integration settings and the
//! tolerances the tests hold them to. Tasks are handed out raw by [`make_raw`]; the registry
//! wraps them in `Checked` (clipping, horizon 1000, blow-up check).

use envs_core::{Env, TaskEntry, TaskProtocol, task_table};

pub mod ant;
pub mod half_cheetah;
pub mod hopper;
pub mod humanoid;
pub mod model;
pub mod simple_humanoid;
pub mod swimmer;
pub mod task;
pub mod walker;

#[cfg(test)]
mod tests;

pub use ant::Ant;
pub use half_cheetah::HalfCheetah;
pub use hopper::Hopper;
pub use humanoid::Humanoid;
pub use simple_humanoid::SimpleHumanoid;
pub use swimmer::Swimmer;
pub use task::Locomotion;
pub use walker::Walker;

/// Every task of this crate, in the order the registry lists them (only robots that are
/// finished and tested). Registering a task is its file (a [`task::Task`], with its protocol)
/// and one line here.
pub const TASKS: [TaskEntry; 7] = [
    task::entry::<swimmer::SwimmerTask>(),
    task::entry::<hopper::HopperTask>(),
    task::entry::<walker::WalkerTask>(),
    task::entry::<half_cheetah::HalfCheetahTask>(),
    task::entry::<ant::AntTask>(),
    task::entry::<simple_humanoid::SimpleHumanoidTask>(),
    task::entry::<humanoid::HumanoidTask>(),
];

/// Names of the tasks this crate provides.
pub const TASK_NAMES: &[&str] = &task_table::names(&TASKS);

/// Builds the raw (unwrapped) task registered under `name`, or `None` if this crate has none.
pub fn make_raw(name: &str) -> Option<Box<dyn Env>> {
    task_table::find(&TASKS, name).map(|task| (task.make)())
}

/// The protocol of the task registered under `name`, or `None` if this crate has none.
pub fn protocol(name: &str) -> Option<TaskProtocol> {
    task_table::find(&TASKS, name).map(|task| task.protocol)
}
