//! The tasks' Gymnasium ids, their versions, and the fingerprint that says when a version must
//! change.
//!
//! Gymnasium's rule is that an id's version changes whenever the environment's dynamics do, so
//! that a result recorded against `ebgail_rs/Hopper-v1` always means the same MDP. Each task
//! here carries a pinned [`fingerprint`]: a hash of every bit of a fixed trajectory. A change
//! of the physics, the reward, the reset noise or the time limit changes it, and the test
//! `the_pinned_fingerprints_hold` fails with the message to bump that task's version.

use envs::{Env, Fnv};

/// One task as Gymnasium sees it.
#[derive(Clone, Copy, Debug)]
pub struct TaskId {
    /// The registry name (`envs::make`).
    pub task: &'static str,
    /// The name in the Gymnasium id, `ebgail_rs/{gym_name}-v{version}`.
    pub gym_name: &'static str,
    /// Bumped whenever the task's dynamics change.
    pub version: u32,
    /// [`fingerprint`] of the dynamics this version names.
    pub fingerprint: u64,
}

impl TaskId {
    /// `ebgail_rs/Hopper-v1`.
    pub fn gym_id(&self) -> String {
        format!("{NAMESPACE}/{}-v{}", self.gym_name, self.version)
    }
}

/// Gymnasium namespace of every id.
pub const NAMESPACE: &str = "ebgail_rs";

/// Every task in the registry's order (the paper's). Version 1 is the dynamics of the
/// committed experts and results: the rapier tasks as first released ("locomotion physics
/// version 1").
pub const TASKS: &[TaskId] = &[
    TaskId {
        task: "cartpole",
        gym_name: "CartPole",
        version: 1,
        fingerprint: 0xf5f1_f456_53cd_3f89,
    },
    TaskId {
        task: "cartpole-swingup",
        gym_name: "CartPoleSwingUp",
        version: 1,
        fingerprint: 0x1731_f4f8_8b6e_1279,
    },
    TaskId {
        task: "mountain-car",
        gym_name: "MountainCar",
        version: 1,
        fingerprint: 0x9e82_0325_2cde_5b79,
    },
    TaskId {
        task: "acrobot",
        gym_name: "Acrobot",
        version: 1,
        fingerprint: 0x7c96_6140_1bca_f98b,
    },
    TaskId {
        task: "double-pendulum",
        gym_name: "DoublePendulum",
        version: 1,
        fingerprint: 0x50ee_6115_758a_9991,
    },
    TaskId {
        task: "swimmer",
        gym_name: "Swimmer",
        version: 1,
        fingerprint: 0x4baf_3687_fdf9_7c13,
    },
    TaskId {
        task: "hopper",
        gym_name: "Hopper",
        version: 1,
        fingerprint: 0x30d0_6c32_d7b7_1500,
    },
    TaskId {
        task: "walker",
        gym_name: "Walker2d",
        version: 1,
        fingerprint: 0xcd7c_82d6_ab8a_51ca,
    },
    TaskId {
        task: "half-cheetah",
        gym_name: "HalfCheetah",
        version: 1,
        fingerprint: 0x7281_aa23_4273_5d22,
    },
    TaskId {
        task: "ant",
        gym_name: "Ant",
        version: 1,
        fingerprint: 0xcfea_7c78_48aa_2128,
    },
    TaskId {
        task: "simple-humanoid",
        gym_name: "SimpleHumanoid",
        version: 1,
        fingerprint: 0xb9d5_3d7c_0390_88f3,
    },
    TaskId {
        task: "humanoid",
        gym_name: "Humanoid",
        version: 1,
        fingerprint: 0x71c9_3772_2df2_e099,
    },
];

/// Reset seed of the fingerprint's first episode; episode `k` uses `FINGERPRINT_SEED + k`.
pub const FINGERPRINT_SEED: u64 = 20;
/// Episodes hashed.
pub const FINGERPRINT_EPISODES: u64 = 2;
/// Steps per episode at most (episodes that end sooner are hashed to their end).
pub const FINGERPRINT_STEPS: usize = 100;

/// Component `j` of the fingerprint's `t`-th action: a fixed spread of values over `[-1, 1]`
/// from integer arithmetic (so any language computes the same floats).
pub fn probe_action(t: usize, j: usize) -> f32 {
    let k = (t as u64 * 7919 + j as u64 * 104_729 + 17).wrapping_mul(2_654_435_761) % 2001;
    k as f32 / 1000.0 - 1.0
}

/// The hash of every bit of [`FINGERPRINT_EPISODES`] episodes of `task` under the
/// [`probe_action`] sequence: per episode the reset observation, then per step the
/// observation, the reward and one byte of flags (1 terminated, 2 truncated, 4 diverged).
///
/// # Errors
/// An unknown task.
pub fn fingerprint(task: &str) -> Result<u64, envs::EnvError> {
    let mut env = envs::make(task)?;
    let spec = env.spec().clone();
    let mut obs = vec![0.0; spec.obs_dim];
    let mut action = vec![0.0; spec.act_dim];
    let mut hash = Fnv::default();
    for episode in 0..FINGERPRINT_EPISODES {
        env.reset(FINGERPRINT_SEED + episode, &mut obs);
        hash.f32s(&obs);
        for t in 0..FINGERPRINT_STEPS {
            for (j, a) in action.iter_mut().enumerate() {
                *a = probe_action(t, j);
            }
            let step = env.step(&action, &mut obs)?;
            hash.f32s(&obs);
            hash.f32s(&[step.reward]);
            hash.bytes(&[u8::from(step.terminated)
                | u8::from(step.truncated) << 1
                | u8::from(step.diverged) << 2]);
            if step.done() {
                break;
            }
        }
    }
    Ok(hash.finish())
}

/// The entry of a registry name.
pub fn find(task: &str) -> Option<&'static TaskId> {
    TASKS.iter().find(|t| t.task == task)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_task_has_one_id_in_the_registrys_order() {
        let names: Vec<&str> = TASKS.iter().map(|t| t.task).collect();
        assert_eq!(names, envs::task_names());
        let mut ids: Vec<String> = TASKS.iter().map(TaskId::gym_id).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), TASKS.len());
        assert_eq!(find("hopper").unwrap().gym_id(), "ebgail_rs/Hopper-v1");
    }

    #[test]
    fn probe_actions_spread_over_the_action_range() {
        let values: Vec<f32> = (0..500).map(|t| probe_action(t, 0)).collect();
        assert!(values.iter().all(|a| (-1.0..=1.0).contains(a)));
        assert!(values.iter().any(|&a| a < -0.9) && values.iter().any(|&a| a > 0.9));
        // Components of one action differ, so every actuator is probed.
        assert_ne!(probe_action(3, 0), probe_action(3, 1));
    }

    /// A task's dynamics changed (physics, reward, reset noise, horizon) when its fingerprint
    /// did: the Gymnasium id must then name a new version.
    #[test]
    fn the_pinned_fingerprints_hold() {
        let mut changed = Vec::new();
        for t in TASKS {
            let now = fingerprint(t.task).unwrap();
            if now != t.fingerprint {
                changed.push(format!(
                    "{} ({}): fingerprint {now:#018x}, pinned {:#018x}",
                    t.task,
                    t.gym_id(),
                    t.fingerprint
                ));
            }
        }
        assert!(
            changed.is_empty(),
            "the dynamics of these tasks changed; bump each one's `version` in \
             crates/ebgail-py/src/tasks.rs (so its Gymnasium id changes) and pin the new \
             fingerprint:\n{}",
            changed.join("\n")
        );
    }
}
