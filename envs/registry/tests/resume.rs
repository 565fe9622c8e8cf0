//! A batch of copies of every task, saved mid-episode ([`envs::VecEnv::state`]) and restored
//! into a batch built afresh, steps on bit for bit as the batch it was saved from: the replay
//! of each copy's episode rebuilds the physics exactly, contact caches and all. This is what a
//! checkpointed run's resumption rests on.

use envs::{VecEnv, VecEnvState};
use rand::{Rng, SeedableRng};

/// Every reward, end flag and observation of `steps` steps under random actions from `rng`.
fn trace(
    envs: &mut VecEnv<envs::BoxedEnv>,
    rng: &mut rand_pcg::Pcg64Mcg,
    steps: usize,
) -> Vec<u32> {
    let width = envs.num_envs() * envs.spec().act_dim;
    let mut bits = Vec::new();
    for _ in 0..steps {
        let actions: Vec<f32> = (0..width).map(|_| rng.random_range(-1.0..=1.0)).collect();
        let out = envs.step(&actions).unwrap();
        bits.extend(out.rewards.iter().map(|r| r.to_bits()));
        bits.extend(out.steps.iter().map(|s| u32::from(s.done())));
        bits.extend(envs.observations().iter().map(|x| x.to_bits()));
    }
    bits
}

#[test]
fn every_task_resumes_bit_for_bit_from_a_saved_batch() {
    for name in envs::task_names() {
        let make_env = envs::factory(name).unwrap();
        let make = || VecEnv::new(3, 5, || make_env()).resumable();
        let mut original = make();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        // Long enough on the basic tasks to cross an episode end before the save.
        trace(&mut original, &mut rng, 150);
        let state: VecEnvState =
            serde_json::from_str(&serde_json::to_string(&original.state().unwrap()).unwrap())
                .unwrap();
        assert!(
            state.copies.iter().any(|c| !c.actions.is_empty()),
            "{name}: nothing to replay"
        );
        let mut restored = make();
        restored.restore(&state).unwrap();
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(restored.observations()),
            bits(original.observations()),
            "{name}"
        );
        let mut rng_restored = rng.clone();
        let ahead = trace(&mut original, &mut rng, 100);
        let after = trace(&mut restored, &mut rng_restored, 100);
        assert!(
            ahead == after,
            "{name}: the restored batch stepped differently"
        );
    }
}
