//! Single-thread control steps per second of the five basic tasks, as a learner sees them: built
//! by the registry's recipe (`Checked::new(make_raw(name))`), uniform random actions in [-1, 1],
//! a reset whenever an episode ends.
//!
//! Run: `cargo bench -p benches --bench main -- env_steps`. Criterion's throughput line reads
//! directly as steps/s (each iteration is 1,000 control steps).

use criterion::{Criterion, Throughput};
use envs_core::{Checked, Env, EnvRng};
use rand::{Rng, SeedableRng};

/// Control steps per criterion iteration.
const STEPS: u64 = 1_000;

/// Registers `env_steps/<task>` for each basic task.
pub fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("env_steps");
    group.throughput(Throughput::Elements(STEPS));
    for &name in envs_classic::TASK_NAMES {
        let mut env = Checked::new(envs_classic::make_raw(name).expect("registered task"));
        let mut obs = vec![0.0; env.spec().obs_dim];
        let mut action = vec![0.0; env.spec().act_dim];
        let mut rng = EnvRng::seed_from_u64(0);
        let mut episodes = 0;
        env.reset(episodes, &mut obs);
        group.bench_function(name, |b| {
            b.iter(|| {
                for _ in 0..STEPS {
                    action
                        .iter_mut()
                        .for_each(|a| *a = rng.random_range(-1.0..1.0));
                    if env.step(&action, &mut obs).expect("valid action").done() {
                        episodes += 1;
                        env.reset(episodes, &mut obs);
                    }
                }
                obs[0]
            })
        });
    }
    group.finish();
}
