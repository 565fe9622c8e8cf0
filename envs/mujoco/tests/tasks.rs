//! The MuJoCo tasks' interface: Gymnasium v5's dimensions and control periods, seeded resets
//! within Gymnasium's noise, and the project's action convention. Needs MuJoCo.
#![cfg(feature = "mujoco")]

use envs_core::{Env, TaskFamily};
use envs_mujoco::{DEFINITIONS, Mujoco};

/// Gymnasium 1.4.0's observation and action sizes and `dt` of each v5 task.
const GYMNASIUM: [(&str, usize, usize, f32); 6] = [
    ("Swimmer-v5", 8, 2, 0.04),
    ("Hopper-v5", 11, 3, 0.008),
    ("Walker2d-v5", 17, 6, 0.008),
    ("HalfCheetah-v5", 17, 6, 0.05),
    ("Ant-v5", 105, 8, 0.05),
    ("Humanoid-v5", 348, 17, 0.015),
];

#[test]
fn every_task_has_gymnasiums_sizes_and_control_period() {
    for (definition, &(id, obs, act, dt)) in DEFINITIONS.iter().zip(&GYMNASIUM) {
        assert_eq!(definition.gymnasium_id, id);
        let env = Mujoco::new(definition).unwrap();
        let spec = env.spec();
        assert_eq!((spec.obs_dim, spec.act_dim), (obs, act), "{id}");
        assert!(
            (spec.control_dt - dt).abs() < 1e-7,
            "{id}: {}",
            spec.control_dt
        );
        assert_eq!(spec.family, TaskFamily::Locomotion);
        assert_eq!(spec.horizon, 1000);
    }
}

#[test]
fn resets_are_seeded_and_within_gymnasiums_noise() {
    for definition in &DEFINITIONS {
        let mut env = Mujoco::new(definition).unwrap();
        let mut a = vec![0.0; env.spec().obs_dim];
        let mut b = a.clone();
        env.reset(7, &mut a);
        let qpos = env.sim().qpos().to_vec();
        env.reset(7, &mut b);
        assert_eq!(a, b, "{}", definition.name);
        env.reset(8, &mut b);
        assert_ne!(a, b, "{}", definition.name);
        let scale = match definition.noise {
            envs_mujoco::Noise::Uniform(s) | envs_mujoco::Noise::UniformNormal(s) => s,
        };
        for (q, q0) in qpos.iter().zip(env.sim().qpos0()) {
            assert!(
                (q - q0).abs() <= scale,
                "{}: {q} from {q0}",
                definition.name
            );
        }
    }
}

/// Humanoid's controls are `[-0.4, 0.4]`: an action of 1 is 0.4, and actions beyond 1 are
/// clipped; the other tasks' are `[-1, 1]`, taken as they are.
#[test]
fn actions_map_onto_each_actuators_control_range() {
    for definition in &DEFINITIONS {
        let mut env = Mujoco::new(definition).unwrap();
        let mut obs = vec![0.0; env.spec().obs_dim];
        env.reset(0, &mut obs);
        let act = env.spec().act_dim;
        let action: Vec<f32> = (0..act).map(|j| [1.5, -1.0, 0.5][j % 3]).collect();
        env.step(&action, &mut obs).unwrap();
        let high = if definition.name == "humanoid-mujoco" {
            0.4
        } else {
            1.0
        };
        let want: Vec<f64> = (0..act).map(|j| high * [1.0, -1.0, 0.5][j % 3]).collect();
        assert_eq!(env.sim().ctrl(), want.as_slice(), "{}", definition.name);
    }
}
