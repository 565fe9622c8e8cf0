//! The one pin on every task's dynamics: each task's version and the [`fingerprint`] of the
//! dynamics that version names.
//!
//! Every committed expert and result stands on the dynamics pinned here. A change of a task's
//! physics, observation, reward, termination, reset noise or spec changes its fingerprint, and
//! `tests/fingerprints.rs` fails naming the task; such a change is a new version of the task
//! (its row's `version` bumped with the new fingerprint, so its Gymnasium id changes too), with
//! its expert retrained and its results rerun. The Python binding's Gymnasium ids are made from
//! these rows, so they cannot drift from what is checked.

use envs_core::{EnvError, EnvRng, Fnv};
use rand::{Rng, SeedableRng};

use crate::Env;

/// One task's row: the version of its dynamics and their fingerprint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pinned {
    /// The registry name ([`crate::make`]).
    pub task: &'static str,
    /// Its name in Gymnasium ids, `ebgail_rs/{gym_name}-v{version}`.
    pub gym_name: &'static str,
    /// Bumped whenever the fingerprint changes: a new version is a new MDP.
    pub version: u32,
    /// [`fingerprint`] of the dynamics this version names.
    pub fingerprint: u64,
}

/// Every task, in [`crate::task_names`] order: the rapier tasks, then (with the `mujoco`
/// feature) the MuJoCo ones.
pub const PINNED: &[Pinned] = if cfg!(feature = "mujoco") {
    &WITH_MUJOCO
} else {
    &RAPIER
};

/// The rapier tasks. Version 1 is the dynamics of the committed experts and results: the tasks
/// as first released.
const RAPIER: [Pinned; 12] = [
    pin("cartpole", "CartPole", 1, 0xb3f7_809a_e6cb_9040),
    pin(
        "cartpole-swingup",
        "CartPoleSwingUp",
        1,
        0x49c4_fa74_5fbe_9cfd,
    ),
    pin("mountain-car", "MountainCar", 1, 0xb754_e58e_7a2a_b863),
    pin("acrobot", "Acrobot", 1, 0x6994_a85b_cdcb_83dc),
    pin(
        "double-pendulum",
        "DoublePendulum",
        1,
        0xae36_e735_0a22_4ecd,
    ),
    pin("swimmer", "Swimmer", 1, 0x5143_20f9_8864_56d1),
    pin("hopper", "Hopper", 1, 0xd265_5094_fe50_3a99),
    pin("walker", "Walker2d", 1, 0x7fae_6e55_b2c9_16fc),
    pin("half-cheetah", "HalfCheetah", 1, 0xc83f_9d6d_3261_2336),
    pin("ant", "Ant", 1, 0xadea_95fd_8f66_e7cd),
    pin(
        "simple-humanoid",
        "SimpleHumanoid",
        1,
        0xc2d0_9c9e_a3a3_839d,
    ),
    pin("humanoid", "Humanoid", 1, 0xd517_963e_66ed_3ebf),
];

/// The MuJoCo tasks (`envs-mujoco`): Gymnasium 1.4.0's v5 tasks on MuJoCo 4.2.0. Their
/// Gymnasium-style names are never registered from Python (the binding is built without the
/// backend); a new MuJoCo or Gymnasium pin that changes a trajectory is a new version here.
const MUJOCO: [Pinned; 6] = [
    pin("swimmer-mujoco", "SwimmerMuJoCo", 1, 0xd6fb_e2e4_48e7_106b),
    pin("hopper-mujoco", "HopperMuJoCo", 1, 0x54f9_c825_034d_48d8),
    pin("walker-mujoco", "Walker2dMuJoCo", 1, 0xed0d_8f8b_440b_2f67),
    pin(
        "half-cheetah-mujoco",
        "HalfCheetahMuJoCo",
        1,
        0x780b_ecdc_621c_9895,
    ),
    pin("ant-mujoco", "AntMuJoCo", 1, 0x8631_bf4a_ee0d_2008),
    pin(
        "humanoid-mujoco",
        "HumanoidMuJoCo",
        1,
        0xe78e_cdf0_9321_3e3f,
    ),
];

/// [`RAPIER`] then [`MUJOCO`].
const WITH_MUJOCO: [Pinned; 18] = {
    let mut all = [RAPIER[0]; 18];
    let mut i = 0;
    while i < 18 {
        all[i] = if i < 12 { RAPIER[i] } else { MUJOCO[i - 12] };
        i += 1;
    }
    all
};

const fn pin(task: &'static str, gym_name: &'static str, version: u32, fingerprint: u64) -> Pinned {
    Pinned {
        task,
        gym_name,
        version,
        fingerprint,
    }
}

/// The row of a registry name.
pub fn pinned(task: &str) -> Option<&'static Pinned> {
    PINNED.iter().find(|p| p.task == task)
}

/// Control steps a pinned fingerprint covers: several episodes of the short-lived tasks and one
/// truncation at the horizon (500 or 1000) for the others, in a few seconds.
pub const FINGERPRINT_STEPS: usize = 2000;

/// Seed of the fingerprint's actions ([`fingerprint_actions`]).
pub const FINGERPRINT_ACTION_SEED: u64 = 0x5eed;

/// The hash of a fixed trajectory, and how many episodes ended in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fingerprint {
    /// FNV-1a over every bit the trajectory produced.
    pub hash: u64,
    /// Episodes that ended (each followed by a reset), so that resets are covered too.
    pub episodes: u64,
}

/// The actions of a fingerprint, `steps x act_dim` row-major: uniform in `[-1, 1]`, seeded by
/// [`FINGERPRINT_ACTION_SEED`] (so that another language can step the same trajectory).
pub fn fingerprint_actions(act_dim: usize, steps: usize) -> Vec<f32> {
    let mut rng = EnvRng::seed_from_u64(FINGERPRINT_ACTION_SEED);
    (0..steps * act_dim)
        .map(|_| rng.random_range(-1.0..=1.0))
        .collect()
}

/// The fingerprint of `task`'s dynamics over `steps` control steps of [`crate::make`]: the
/// spec (name, family, dimensions, action scale, horizon, control step), then the first
/// observation, and per step of [`fingerprint_actions`] the observation, the reward and one
/// byte each for terminated, truncated and diverged; an episode that ends is followed by a
/// reset with the next seed (0, 1, 2, ...) and its observation.
///
/// # Errors
/// An unknown task.
pub fn fingerprint(task: &str, steps: usize) -> Result<Fingerprint, EnvError> {
    let mut env = crate::make(task)?;
    let spec = env.spec().clone();
    let mut hash = Fnv::default();
    hash.bytes(spec.name.as_bytes());
    hash.bytes(format!("{:?}", spec.family).as_bytes());
    hash.bytes(&(spec.obs_dim as u64).to_le_bytes());
    hash.bytes(&(spec.act_dim as u64).to_le_bytes());
    hash.f32s(&spec.action_scale);
    hash.bytes(&(spec.horizon as u64).to_le_bytes());
    hash.f32s(&[spec.control_dt]);

    let mut obs = vec![0.0; spec.obs_dim];
    let actions = fingerprint_actions(spec.act_dim, steps);
    let mut episodes = 0;
    env.reset(episodes, &mut obs);
    hash.f32s(&obs);
    for action in actions.chunks(spec.act_dim) {
        let step = env.step(action, &mut obs)?;
        hash.f32s(&obs);
        hash.f32s(&[step.reward]);
        hash.bytes(&[
            u8::from(step.terminated),
            u8::from(step.truncated),
            u8::from(step.diverged),
        ]);
        if step.done() {
            episodes += 1;
            env.reset(episodes, &mut obs);
            hash.f32s(&obs);
        }
    }
    Ok(Fingerprint {
        hash: hash.finish(),
        episodes,
    })
}
