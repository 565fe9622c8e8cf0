//! Our MuJoCo tasks against Gymnasium's, from the data `scripts/mujoco-parity.py` recorded
//! with the pinned MuJoCo and Gymnasium: from each recorded start state and under the same
//! actions, every observation (all 64 bits of every component), reward and termination must be
//! Gymnasium's. Needs MuJoCo (the `mujoco` feature), not Python.
#![cfg(feature = "mujoco")]

use envs_core::{Env, Fnv};
use envs_mujoco::{DEFINITIONS, Mujoco};
use serde_json::Value;

const DATA: &str = include_str!("data/gymnasium-parity.json");

/// `action` of `scripts/mujoco-parity.py`: 24 bits of SplitMix64, exactly onto [-1, 1).
fn action(seed: u64, step: u64, component: u64) -> f32 {
    let mut z = ((seed << 40) ^ (step << 8) ^ component).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    let bits = (z ^ (z >> 31)) >> 40;
    bits as f32 / (1u32 << 23) as f32 - 1.0
}

fn hash(values: &[f64]) -> String {
    let mut h = Fnv::default();
    h.f64s(values);
    format!("{:016x}", h.finish())
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// The first component where `ours` and `theirs` differ, for the failure message.
fn first_difference(ours: &[f64], theirs: &[f64]) -> String {
    match ours
        .iter()
        .zip(theirs)
        .position(|(a, b)| a.to_bits() != b.to_bits())
    {
        Some(i) => format!("component {i}: ours {} theirs {}", ours[i], theirs[i]),
        None => format!("lengths {} and {}", ours.len(), theirs.len()),
    }
}

#[test]
fn every_task_steps_as_gymnasiums_does_to_the_bit() {
    let data: Value = serde_json::from_str(DATA).unwrap();
    assert_eq!(data["mujoco"], envs_mujoco::version_string().as_str());
    let seed = data["seed"].as_u64().unwrap();
    let mut checked = 0;
    for definition in &DEFINITIONS {
        let recorded = &data["tasks"][definition.name];
        assert_eq!(recorded["gymnasium_id"], definition.gymnasium_id);
        let mut env = Mujoco::new(definition).unwrap();
        let mut obs = vec![0.0; env.spec().obs_dim];
        let mut taken = 0u64;
        for (k, episode) in recorded["episodes"].as_array().unwrap().iter().enumerate() {
            let at = |step: &str| format!("{} episode {k} {step}", definition.name);
            env.set_state(
                &floats(&episode["qpos"]),
                &floats(&episode["qvel"]),
                &mut obs,
            );
            if k == 0 {
                let theirs = floats(&episode["first_observation"]);
                assert!(
                    env.observation() == theirs.as_slice(),
                    "{}: {}",
                    at("reset"),
                    first_difference(env.observation(), &theirs)
                );
            }
            assert_eq!(
                hash(env.observation()),
                episode["first_observation_hash"],
                "{}",
                at("reset")
            );
            let full = episode["observations"].as_array().unwrap();
            let rewards = episode["rewards"].as_array().unwrap();
            for (t, reward) in rewards.iter().enumerate() {
                let a: Vec<f32> = (0..env.spec().act_dim as u64)
                    .map(|j| action(seed, taken, j))
                    .collect();
                taken += 1;
                let step = env.step(&a, &mut obs).unwrap();
                let step_name = at(&format!("step {t}"));
                if let Some(theirs) = full.get(t) {
                    let theirs = floats(theirs);
                    assert!(
                        env.observation() == theirs.as_slice(),
                        "{step_name}: {}",
                        first_difference(env.observation(), &theirs)
                    );
                }
                assert_eq!(
                    hash(env.observation()),
                    episode["observation_hashes"][t],
                    "{step_name}: observation"
                );
                assert_eq!(
                    step.reward,
                    reward.as_f64().unwrap() as f32,
                    "{step_name}: reward"
                );
                assert_eq!(
                    step.terminated,
                    episode["terminated"][t].as_bool().unwrap(),
                    "{step_name}: terminated"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 6 * data["steps"].as_u64().unwrap());
}
