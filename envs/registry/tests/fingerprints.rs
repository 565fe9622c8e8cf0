//! Bitwise fingerprints of every task: the spec, then a long run of seeded random actions through
//! [`envs::make`] with a reset after every episode end, every observation, reward and flag hashed
//! bit for bit.
//!
//! The constants were taken from the code that made the committed experts and results
//! ("version 1" of the physics); a refactoring of `envs/` must leave all of them unchanged. A
//! deliberate change of a task's dynamics, observation, reward, termination, reset or spec shows
//! up here first, and invalidates that task's experts and results.

use envs::{Env, EnvRng};
use rand::{Rng, SeedableRng};

/// Control steps per task: enough for several episodes of the short-lived tasks, and one
/// truncation at the horizon (500 or 1000) for the others, while the test stays a few seconds.
const STEPS: usize = 2000;

/// Fingerprints from the committed physics, in `envs::task_names()` order.
const FINGERPRINTS: &[(&str, u64)] = &[
    ("cartpole", 0xb3f7_809a_e6cb_9040),
    ("cartpole-swingup", 0x49c4_fa74_5fbe_9cfd),
    ("mountain-car", 0xb754_e58e_7a2a_b863),
    ("acrobot", 0x6994_a85b_cdcb_83dc),
    ("double-pendulum", 0xae36_e735_0a22_4ecd),
    ("swimmer", 0x5143_20f9_8864_56d1),
    ("hopper", 0xd265_5094_fe50_3a99),
    ("walker", 0x7fae_6e55_b2c9_16fc),
    ("half-cheetah", 0xc83f_9d6d_3261_2336),
    ("ant", 0xadea_95fd_8f66_e7cd),
    ("simple-humanoid", 0xc2d0_9c9e_a3a3_839d),
    ("humanoid", 0xd517_963e_66ed_3ebf),
];

/// FNV-1a, 64-bit: a fixed, dependency-free hash over bytes.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f32s(&mut self, xs: &[f32]) {
        for x in xs {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
    fn usize(&mut self, n: usize) {
        self.bytes(&(n as u64).to_le_bytes());
    }
}

/// The fingerprint of task `name`: its spec, then `steps` control steps of uniform-random
/// actions in `[-1, 1]` (seeded), resetting with seeds 0, 1, 2, ... whenever an episode ends;
/// also how many episodes ended.
fn fingerprint(name: &str, steps: usize) -> (u64, u64) {
    let mut env = envs::make(name).unwrap();
    let spec = env.spec().clone();
    let mut hash = Fnv::new();
    hash.bytes(spec.name.as_bytes());
    hash.bytes(format!("{:?}", spec.family).as_bytes());
    hash.usize(spec.obs_dim);
    hash.usize(spec.act_dim);
    hash.f32s(&spec.action_scale);
    hash.usize(spec.horizon);
    hash.f32s(&[spec.control_dt]);

    let mut obs = vec![0.0; spec.obs_dim];
    let mut action = vec![0.0; spec.act_dim];
    let mut rng = EnvRng::seed_from_u64(0x5eed);
    let mut episode = 0;
    env.reset(episode, &mut obs);
    hash.f32s(&obs);
    for _ in 0..steps {
        for a in &mut action {
            *a = rng.random_range(-1.0..=1.0);
        }
        let step = env.step(&action, &mut obs).unwrap();
        hash.f32s(&obs);
        hash.f32s(&[step.reward]);
        hash.bytes(&[
            u8::from(step.terminated),
            u8::from(step.truncated),
            u8::from(step.diverged),
        ]);
        if step.done() {
            episode += 1;
            env.reset(episode, &mut obs);
            hash.f32s(&obs);
        }
    }
    (hash.0, episode)
}

#[test]
fn every_task_reproduces_its_committed_trajectory_fingerprint() {
    let names: Vec<&str> = FINGERPRINTS.iter().map(|&(name, _)| name).collect();
    assert_eq!(
        names,
        envs::task_names(),
        "every registered task needs a fingerprint here"
    );
    let mismatches: Vec<String> = FINGERPRINTS
        .iter()
        .filter_map(|&(name, expected)| {
            let (got, episodes) = fingerprint(name, STEPS);
            // Every run crosses resets, so the reset distribution is covered too.
            assert!(episodes >= 2, "{name}: only {episodes} episodes ended");
            (got != expected).then(|| format!("{name}: expected {expected:#018x}, got {got:#018x}"))
        })
        .collect();
    assert!(
        mismatches.is_empty(),
        "trajectories changed bitwise:\n{}",
        mismatches.join("\n")
    );
}

#[test]
fn the_fingerprint_depends_on_every_step() {
    // One step fewer must hash differently, or the test above would prove nothing.
    assert_ne!(
        fingerprint("cartpole", 100).0,
        fingerprint("cartpole", 99).0
    );
    assert_ne!(fingerprint("hopper", 10).0, fingerprint("hopper", 9).0);
}
