//! Whole training iterations of EB-GAIL and GAIL (sampling with the current policy, the reward
//! model's updates, relabelling, the TRPO step) on cart-pole and Ant, with the protocol's batch
//! (5,000 steps over 10 copies; 50,000 over 50), on one and on two threads. Throughput is in
//! environment steps per second. `physics` steps the same copies with uniform-random actions
//! and nothing else: the floor that sampling and updates are measured against.
//!
//! Needs the committed experts (their demonstrations feed the reward models); a task without
//! one is skipped with a message.
//!
//! Run: `cargo bench -p benches --bench main -- end_to_end`. `EBGAIL_BENCH_TASKS=hopper,walker`
//! measures other tasks than the default cart-pole and Ant (any registered task with an expert).

use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput};
use envs::Env;
use imitation::{Expert, Learner, LearnerContext};
use rand::{Rng as _, SeedableRng};

fn learner(name: &str, ctx: &LearnerContext) -> Box<dyn Learner> {
    let family = ctx.spec.family;
    match name {
        "ebgail" => Box::new(
            ebgail::ebgail(&ebgail::EbGailConfig::for_family(family), ctx).expect("valid config"),
        ),
        "gail" => {
            Box::new(gail::gail(&gail::GailConfig::for_family(family), ctx).expect("valid config"))
        }
        other => unreachable!("no learner {other} in this bench"),
    }
}

/// Every benchmark of this file.
pub fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("end_to_end");
    group.sample_size(10);
    let experts = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experts");
    let tasks = std::env::var("EBGAIL_BENCH_TASKS").unwrap_or_else(|_| "cartpole,ant".into());
    for task in tasks.split(',') {
        let spec = match envs::make(task) {
            Ok(env) => env.spec().clone(),
            Err(e) => panic!("EBGAIL_BENCH_TASKS: {e}"),
        };
        let expert = match Expert::load(&experts.join(task), &spec) {
            Ok(e) => e,
            Err(e) => {
                eprintln!("end_to_end/{task}: skipped ({e})");
                continue;
            }
        };
        let make_env = envs::factory(task).expect("registered");
        let ctx = LearnerContext::with_protocol(spec.clone(), expert.demos.clone(), 0, make_env);
        group.throughput(Throughput::Elements(ctx.steps_per_iteration as u64));
        if spec.family == envs::TaskFamily::Locomotion {
            group.measurement_time(Duration::from_secs(60));
        } else {
            group.measurement_time(Duration::from_secs(10));
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a thread pool");
            for name in ["ebgail", "gail"] {
                // One learner across all samples: later iterations are the steady state
                // (the first ones also normalise inputs from scratch).
                let mut learner = pool.install(|| learner(name, &ctx));
                group.bench_function(
                    BenchmarkId::new(format!("{task}/{name}"), format!("{threads}t")),
                    |b| {
                        b.iter_custom(|iters| {
                            let started = Instant::now();
                            for _ in 0..iters {
                                pool.install(|| learner.train_iteration())
                                    .expect("training runs");
                            }
                            started.elapsed()
                        })
                    },
                );
            }
            let mut envs = envs::VecEnv::new(ctx.num_envs, 7, || envs::make(task).expect("task"));
            let mut rng = nn::Rng::seed_from_u64(7);
            let mut actions = vec![0.0f32; ctx.num_envs * spec.act_dim];
            let steps_per_env = ctx.steps_per_iteration / ctx.num_envs;
            group.bench_function(
                BenchmarkId::new(format!("{task}/physics"), format!("{threads}t")),
                |b| {
                    // Inside one `install`, as a learner's iteration runs: an `install` per
                    // step hands each step to the pool's thread and back, which costs more than
                    // a cart-pole step (measured: 14.2 against 12.8 us per environment step
                    // on one thread, 19.3 on two).
                    b.iter_custom(|iters| {
                        pool.install(|| {
                            let mut spent = Duration::ZERO;
                            for _ in 0..iters {
                                for _ in 0..steps_per_env {
                                    actions
                                        .iter_mut()
                                        .for_each(|a| *a = rng.random_range(-1.0f32..1.0));
                                    let started = Instant::now();
                                    envs.step(&actions).expect("steps");
                                    spent += started.elapsed();
                                }
                            }
                            spent
                        })
                    })
                },
            );
        }
    }
    group.finish();
}
