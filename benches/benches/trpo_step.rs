//! One TRPO step on a 50,000-step Ant-sized batch (27 observations, 8 actions, 50 episodes of
//! 1,000 steps cut by the time limit): GAE, the policy gradient, 10 conjugate-gradient
//! iterations on exact Fisher-vector products (on a fifth of the batch, the locomotion
//! setting), the line search, and the value function's refit.
//!
//! Run: `cargo bench -p benches --bench main -- trpo`.

use std::hint::black_box;

use criterion::Criterion;
use rand::{Rng as _, SeedableRng};
use trpo::{Agent, Boundary, Rollouts, TrpoConfig, trpo_step};

fn ant_sized_batch(rng: &mut nn::Rng) -> Rollouts {
    let (n, obs_dim, act_dim) = (50_000, 27, 8);
    let mut batch = Rollouts {
        obs_dim,
        act_dim,
        obs: (0..n * obs_dim)
            .map(|_| rng.random_range(-1.0f32..1.0))
            .collect(),
        acts: (0..n * act_dim)
            .map(|_| rng.random_range(-1.0f32..1.0))
            .collect(),
        rewards: (0..n).map(|_| rng.random_range(0.0f32..2.0)).collect(),
        ..Rollouts::default()
    };
    for t in 0..n {
        if (t + 1) % 1000 == 0 {
            batch
                .cut_obs
                .extend_from_slice(&batch.obs[t * obs_dim..(t + 1) * obs_dim]);
            batch
                .boundaries
                .push(Boundary::Cut(batch.cut_obs.len() / obs_dim - 1));
        } else {
            batch.boundaries.push(Boundary::Continues);
        }
    }
    batch
}

/// Every benchmark of this file.
pub fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("trpo");
    group.sample_size(10);
    let mut rng = nn::Rng::seed_from_u64(3);
    let batch = ant_sized_batch(&mut rng);
    let config = TrpoConfig {
        fisher_fraction: 0.2,
        ..TrpoConfig::default()
    };
    let agent = Agent::new(27, 8, &config, 0);
    group.bench_function("step_ant_50000", |b| {
        b.iter_batched(
            || agent.clone(),
            |mut agent| {
                black_box(trpo_step(
                    &mut agent,
                    &batch,
                    &batch.rewards,
                    &config,
                    &mut rng,
                ))
            },
            criterion::BatchSize::LargeInput,
        )
    });
    group.finish();
}
