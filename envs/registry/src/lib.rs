//! Every task of the paper by name.
//!
//! ```
//! use envs::Env;
//!
//! let env = envs::make("cartpole").unwrap();
//! assert_eq!(env.spec().obs_dim, 4);
//! ```
//! [`make`] hands tasks out wrapped in [`Checked`] (validation, clipping to `[-1, 1]`, the
//! horizon, blow-up detection), so every caller sees the same conventions; [`protocol`] gives
//! what the paper's protocol asks of each, and [`factory`] makes copies for a learner. A task is
//! registered by one line in its crate's `TASKS` table (`envs_classic::TASKS`,
//! `envs_locomotion::TASKS`), and its dynamics are pinned by its row in [`PINNED`]
//! (`src/pinned.rs`: its version and fingerprint), the one table that guards the physics.

pub mod pinned;

pub use envs_classic::control::{Controller, teacher};
// What a caller of `make` needs besides it: the task's interface and spec, the wrapper and its
// errors, the vectorised env, and the seeding. The two left out, `VecStep` and `EpisodeSummary`
// (what `VecEnv` returns), are named only in `trpo`, which depends on `envs_core` itself.
pub use envs_core::{
    Autoreset, BoxedEnv, Checked, Env, EnvError, EnvFactory, EnvRng, EnvSpec, ExpertCriterion, Fnv,
    Sampling, StartingPolicy, Step, TaskEntry, TaskFamily, TaskProtocol, VecEnv, VecEnvState,
    derive_seed,
};
pub use pinned::{FINGERPRINT_STEPS, Fingerprint, PINNED, Pinned, fingerprint, pinned};

/// Which build of the physics steps the tasks: it changes when stepping gets faster or slower
/// while the dynamics stay the same to the bit (those are pinned by [`PINNED`]), so
/// that the cost of a run can be told from the cost of runs on another build. 1: rapier 0.36.1
/// from crates.io; 2: `vendor/rapier3d`, the mass matrix on each link's non-zero columns
/// (`vendor/rapier3d/PATCHED.md`).
pub const PHYSICS_BUILD: u32 = 2;

/// Every registered task name: the five basic tasks, then the seven locomotion tasks, then,
/// with the `mujoco` feature, the six locomotion tasks on MuJoCo.
pub fn task_names() -> Vec<&'static str> {
    envs_classic::TASK_NAMES
        .iter()
        .chain(envs_locomotion::TASK_NAMES)
        .chain(&mujoco::TASK_NAMES)
        .copied()
        .collect()
}

/// The physics engine a task runs on when it is not our rapier build ([`PHYSICS_BUILD`]), as
/// run files and experts record it: `mujoco 4.2.0` for the MuJoCo tasks, `None` for the rest.
pub fn physics_engine(name: &str) -> Option<String> {
    mujoco::TASK_NAMES.contains(&name).then(mujoco::physics)
}

/// The MuJoCo tasks' names, in a build with the backend or without it: a build without it
/// refuses them with [`EnvError::Backend`] saying how to get it, not as unknown names.
pub const MUJOCO_TASKS: [&str; 6] = [
    "swimmer-mujoco",
    "hopper-mujoco",
    "walker-mujoco",
    "half-cheetah-mujoco",
    "ant-mujoco",
    "humanoid-mujoco",
];

/// The MuJoCo backend when the `mujoco` feature is on, and no tasks otherwise.
#[cfg(feature = "mujoco")]
mod mujoco {
    pub use envs_mujoco::{TASK_NAMES, make_raw, physics, protocol};
}
#[cfg(not(feature = "mujoco"))]
mod mujoco {
    pub const TASK_NAMES: [&str; 0] = [];
    pub fn make_raw(name: &str) -> Option<Result<Box<dyn envs_core::Env>, envs_core::EnvError>> {
        let task = super::MUJOCO_TASKS.into_iter().find(|&t| t == name)?;
        Some(Err(envs_core::EnvError::Backend {
            task,
            message: "this build has no MuJoCo backend; build with `--features mujoco` \
                      (after `scripts/mujoco-setup.sh`)"
                .to_owned(),
        }))
    }
    pub fn physics() -> String {
        unreachable!("no MuJoCo task without the `mujoco` feature")
    }
    pub fn protocol(_: &str) -> Option<envs_core::TaskProtocol> {
        None
    }
}

/// The protocol of the task registered under `name` (see [`TaskProtocol`]).
///
/// # Errors
/// [`EnvError::UnknownTask`], listing the valid names, if no task has that name.
pub fn protocol(name: &str) -> Result<TaskProtocol, EnvError> {
    envs_classic::protocol(name)
        .or_else(|| envs_locomotion::protocol(name))
        .or_else(|| mujoco::protocol(name))
        .ok_or_else(|| EnvError::UnknownTask {
            name: name.to_owned(),
            valid: task_names(),
        })
}

/// A factory of checked copies of the task registered under `name` (what a learner's context,
/// `imitation::LearnerContext::make_env`, holds): the name is checked here, once, and a first
/// copy made (which opens a MuJoCo task's library and compiles its model), so that making
/// another cannot fail.
///
/// # Errors
/// [`EnvError::UnknownTask`], listing the valid names, if there is no such task;
/// [`EnvError::Backend`] if its physics cannot run here.
pub fn factory(name: &str) -> Result<EnvFactory, EnvError> {
    let name = make(name)?.spec().name;
    Ok(std::sync::Arc::new(move || {
        make(name).expect("a task that was made once")
    }))
}

/// Builds the task registered under `name`, wrapped in [`Checked`].
///
/// # Errors
/// [`EnvError::UnknownTask`], listing the valid names, if there is no such task;
/// [`EnvError::Backend`] if its physics cannot run here.
pub fn make(name: &str) -> Result<BoxedEnv, EnvError> {
    envs_classic::make_raw(name)
        .or_else(|| envs_locomotion::make_raw(name))
        .map(Ok)
        .or_else(|| mujoco::make_raw(name))
        .ok_or_else(|| EnvError::UnknownTask {
            name: name.to_owned(),
            valid: task_names(),
        })?
        .map(Checked::new)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without the backend a MuJoCo task is refused with how to get it; with it, the names
    /// here are the backend's.
    #[test]
    fn a_mujoco_task_is_known_with_or_without_the_backend() {
        #[cfg(feature = "mujoco")]
        assert_eq!(MUJOCO_TASKS, envs_mujoco::TASK_NAMES);
        #[cfg(not(feature = "mujoco"))]
        for name in MUJOCO_TASKS {
            let Err(e) = make(name) else {
                panic!("{name} needs the backend");
            };
            assert!(e.to_string().contains("--features mujoco"), "{e}");
            assert!(factory(name).is_err());
        }
    }

    #[test]
    fn an_unknown_name_lists_the_valid_ones() {
        let Err(e) = make("cartpol") else {
            panic!("`cartpol` should not resolve");
        };
        let msg = e.to_string();
        assert!(msg.contains("unknown task `cartpol`"), "{msg}");
        for name in task_names() {
            assert!(msg.contains(name), "{msg} should list {name}");
        }
    }

    /// Every task has a protocol whose sizes are increasing, whose default size is one of them,
    /// and whose expert criterion fits the task (a goal's observation component exists); and
    /// no name without a task has one.
    #[test]
    fn every_task_has_a_usable_protocol() {
        for name in task_names() {
            let p = protocol(name).unwrap();
            let spec = make(name).unwrap().spec().clone();
            assert!(p.dataset_sizes.windows(2).all(|w| w[0] < w[1]), "{name}");
            assert!(p.dataset_sizes.contains(&p.default_trajectories), "{name}");
            assert!(p.budget > 0, "{name}");
            // The protocol's batch is one full horizon per copy, on both families.
            let sampling = spec.family.sampling();
            assert_eq!(
                sampling.steps_per_iteration,
                sampling.num_envs * spec.horizon,
                "{name}"
            );
            match p.expert {
                ExpertCriterion::ReachGoal { index, goal } => {
                    assert!(index < spec.obs_dim && goal.is_finite(), "{name}")
                }
                ExpertCriterion::FullHorizon(f)
                | ExpertCriterion::Walks {
                    full_horizon: f, ..
                } => {
                    assert!(f > 0.0 && f <= 1.0, "{name}")
                }
                ExpertCriterion::Held { steps, .. } => assert!(steps > 0, "{name}"),
            }
        }
        assert!(matches!(
            protocol("cartpol"),
            Err(EnvError::UnknownTask { .. })
        ));
    }

    /// A factory refuses an unknown name up front, and its copies carry the time limit: the
    /// swimmer, which never terminates, is truncated at its horizon.
    #[test]
    fn a_factory_checks_the_name_once_and_makes_time_limited_copies() {
        assert!(matches!(
            factory("cartpol"),
            Err(EnvError::UnknownTask { .. })
        ));
        let make = factory("swimmer").unwrap();
        let mut env = make();
        let spec = env.spec().clone();
        let mut obs = vec![0.0; spec.obs_dim];
        env.reset(0, &mut obs);
        let action = vec![0.0; spec.act_dim];
        let mut steps = 0;
        loop {
            let step = env.step(&action, &mut obs).unwrap();
            steps += 1;
            assert!(!step.terminated);
            if step.truncated {
                break;
            }
        }
        assert_eq!(steps, spec.horizon);
    }

    #[test]
    fn every_listed_name_builds_with_its_own_name_in_the_spec() {
        for name in task_names() {
            let env = make(name).unwrap();
            assert_eq!(env.spec().name, name);
            assert!(env.spec().obs_dim > 0 && env.spec().act_dim > 0);
        }
    }
}
