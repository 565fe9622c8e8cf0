//! Environment steps per second of every locomotion task: one step is the task's whole control
//! period, single thread, uniform-random actions in [-1, 1], resetting when an episode ends
//! (through the raw task; the `Checked` wrapper costs nothing measurable next to the physics).
//!
//! Run: `cargo bench -p benches --bench main -- locomotion`.

use criterion::{Criterion, Throughput};
use envs_core::{Env, EnvRng};
use rand::{Rng, SeedableRng};

/// Registers one benchmark per locomotion task in the group `locomotion`.
pub fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("locomotion");
    group.throughput(Throughput::Elements(1));
    for &name in envs_locomotion::TASK_NAMES {
        let mut env = envs_locomotion::make_raw(name).expect("registered task");
        let mut obs = vec![0.0; env.spec().obs_dim];
        let mut act = vec![0.0; env.spec().act_dim];
        let mut rng = EnvRng::seed_from_u64(0);
        let mut episode = 0u64;
        let mut t = 0usize;
        env.reset(episode, &mut obs);
        group.bench_function(name, |b| {
            b.iter(|| {
                for a in act.iter_mut() {
                    *a = rng.random_range(-1.0..=1.0);
                }
                let step = env.step(&act, &mut obs).expect("valid action");
                t += 1;
                if step.terminated || t >= 1000 {
                    episode += 1;
                    t = 0;
                    env.reset(episode, &mut obs);
                }
                step.reward
            })
        });
    }
    group.finish();
}
