//! Properties every basic task must have: dimensions, determinism, seed dependence, and no
//! blow-up under random and extreme actions.

use envs_core::{Checked, Env, EnvRng, TaskFamily};
use rand::{Rng, SeedableRng};

fn make(name: &str) -> Checked<Box<dyn Env>> {
    Checked::new(envs_classic::make_raw(name).expect("registered task"))
}

#[test]
fn every_task_is_registered_with_its_dimensions() {
    let expected = [
        ("cartpole", 4),
        ("cartpole-swingup", 5),
        ("mountain-car", 2),
        ("acrobot", 6),
        ("double-pendulum", 8),
    ];
    assert_eq!(
        envs_classic::TASK_NAMES,
        expected.map(|(name, _)| name).as_slice()
    );
    for (name, obs_dim) in expected {
        let env = make(name);
        let spec = env.spec();
        assert_eq!(spec.name, name);
        assert_eq!((spec.obs_dim, spec.act_dim), (obs_dim, 1), "{name}");
        assert_eq!(spec.action_scale.len(), 1, "{name}");
        assert_eq!(spec.horizon, 500, "{name}");
        assert_eq!(spec.family, TaskFamily::Basic, "{name}");
    }
    assert!(envs_classic::make_raw("cartpol").is_none());
}

/// Observations and rewards (as bits) of `episodes` episodes from `seed` under actions drawn
/// from `action_seed`, resetting on done.
fn rollout(env: &mut Checked<Box<dyn Env>>, seed: u64, action_seed: u64, steps: usize) -> Vec<u32> {
    let mut obs = vec![0.0; env.spec().obs_dim];
    let mut rng = EnvRng::seed_from_u64(action_seed);
    let mut trace = Vec::new();
    env.reset(seed, &mut obs);
    trace.extend(obs.iter().map(|x| x.to_bits()));
    let mut episode = 0;
    for _ in 0..steps {
        let a = [rng.random_range(-1.0..1.0)];
        let step = env.step(&a, &mut obs).unwrap();
        trace.push(step.reward.to_bits());
        trace.extend(obs.iter().map(|x| x.to_bits()));
        if step.done() {
            episode += 1;
            env.reset(seed + 1000 * episode, &mut obs);
            trace.extend(obs.iter().map(|x| x.to_bits()));
        }
    }
    trace
}

#[test]
fn same_seed_and_actions_give_bitwise_identical_trajectories() {
    for &name in envs_classic::TASK_NAMES {
        let a = rollout(&mut make(name), 7, 1, 600);
        let b = rollout(&mut make(name), 7, 1, 600);
        assert!(a == b, "{name}: two fresh copies diverged");
        // A used copy reset with the same seed replays the same trajectory.
        let mut used = make(name);
        rollout(&mut used, 3, 2, 321);
        let c = rollout(&mut used, 7, 1, 600);
        assert!(
            a == c,
            "{name}: a reset after other episodes changed the trajectory"
        );
    }
}

#[test]
fn different_seeds_give_different_trajectories() {
    for &name in envs_classic::TASK_NAMES {
        let mut env = make(name);
        let mut first = vec![0.0; env.spec().obs_dim];
        env.reset(0, &mut first);
        let mut other = first.clone();
        env.reset(1, &mut other);
        assert_ne!(
            first, other,
            "{name}: seeds 0 and 1 start in the same state"
        );
        assert_ne!(
            rollout(&mut make(name), 0, 5, 50),
            rollout(&mut make(name), 1, 5, 50),
            "{name}"
        );
    }
}

/// How the stress tests choose actions.
#[derive(Clone, Copy, Debug)]
enum Actions {
    Uniform,
    RandomSign,
    ConstantPlusOne,
    ConstantMinusOne,
}

fn stress(name: &str, actions: Actions, steps: usize) {
    let mut env = make(name);
    let mut obs = vec![0.0; env.spec().obs_dim];
    let mut rng = EnvRng::seed_from_u64(11);
    env.reset(0, &mut obs);
    let mut episodes = 1;
    for t in 0..steps {
        let a = match actions {
            Actions::Uniform => rng.random_range(-1.0..1.0),
            Actions::RandomSign => {
                if rng.random::<bool>() {
                    1.0
                } else {
                    -1.0
                }
            }
            Actions::ConstantPlusOne => 1.0,
            Actions::ConstantMinusOne => -1.0,
        };
        let step = env.step(&[a], &mut obs).unwrap();
        assert!(
            !step.diverged && step.reward.is_finite() && obs.iter().all(|x| x.is_finite()),
            "{name}, {actions:?}: non-finite at step {t}: {obs:?} reward {}",
            step.reward
        );
        if step.done() {
            env.reset(episodes, &mut obs);
            episodes += 1;
        }
    }
    assert_eq!(env.divergences(), 0, "{name}, {actions:?}");
}

#[test]
fn ten_thousand_random_and_extreme_steps_stay_finite() {
    for &name in envs_classic::TASK_NAMES {
        for actions in [
            Actions::Uniform,
            Actions::RandomSign,
            Actions::ConstantPlusOne,
            Actions::ConstantMinusOne,
        ] {
            stress(name, actions, 10_000);
        }
    }
}
