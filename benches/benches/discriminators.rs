//! Reward-model updates and relabelling: one full step each (forward on both batches, loss,
//! backward, Adam) for the EB-GAIL auto-encoder (four hidden layers of 100 tanh, margin loss),
//! the GAIL logistic discriminator (2x100 tanh) and the GCL cost (2x100 tanh, importance-sampled
//! partition estimate), at Ant's input width (27 + 8 = 35) and Hopper's (11 + 3 = 14).
//!
//! Run: `cargo bench -p benches --bench main -- discriminator`.

use std::hint::black_box;

use criterion::{BatchSize, BenchmarkId, Criterion};
use envs_core::TaskFamily;
use faer::Mat;
use imitation::{RewardBatch, RewardModel};
use rand::{Rng as _, SeedableRng};

fn random(rows: usize, cols: usize, rng: &mut nn::Rng) -> Mat<f32> {
    Mat::from_fn(rows, cols, |_, _| rng.random_range(-1.0f32..1.0))
}

fn models(d: usize) -> Vec<(&'static str, Box<dyn RewardModel>)> {
    let family = TaskFamily::Locomotion;
    vec![
        (
            "ebgail",
            Box::new(ebgail::EnergyModel::new(
                d,
                &ebgail::EbGailConfig::for_family(family),
                ebgail::RewardMap::SoftHinge,
                0,
            )),
        ),
        (
            "gail",
            Box::new(gail::Discriminator::new(
                d,
                &gail::GailConfig::for_family(family),
                gail::RewardMap::PositiveNegLogD,
                0,
            )),
        ),
        (
            "gcl",
            Box::new(gcl::CostModel::new(
                d,
                &gcl::GclConfig::for_family(family),
                gcl::RewardMap::BatchShifted,
                0,
            )),
        ),
    ]
}

/// One update on `n` policy and `n` expert rows.
///
/// Every iteration gets a fresh pair of batches (made outside the timed region), the expert
/// side shifted from the policy side by a quarter of its spread, as in training, where every
/// update sees new minibatches of two overlapping distributions. (Updating thousands of times
/// on one fixed pair let the networks memorise it: the GAIL discriminator's logits grew until
/// `exp` took glibc's slow path for subnormal results, and saturated tanh units fed subnormal
/// gradients to the 5000-row products, which measured 18-22% slower than on fresh data.)
fn updates(c: &mut Criterion) {
    let mut group = c.benchmark_group("discriminator/update");
    for d in [35, 14] {
        for n in [64, 1024, 5000] {
            let mut rng = nn::Rng::seed_from_u64(1);
            let log_prob: Vec<f32> = (0..n).map(|_| rng.random_range(-5.0f32..0.0)).collect();
            for (name, mut model) in models(d) {
                group.bench_function(BenchmarkId::new(format!("{name}/d{d}"), n), |b| {
                    b.iter_batched(
                        || {
                            let policy = random(n, d, &mut rng);
                            let expert =
                                Mat::from_fn(n, d, |_, _| rng.random_range(-0.75f32..1.25));
                            (policy, expert)
                        },
                        |(policy, expert)| {
                            black_box(model.update(&RewardBatch {
                                policy: policy.as_ref(),
                                expert: expert.as_ref(),
                                policy_log_prob: &log_prob,
                                expert_log_prob: &log_prob,
                                demo_log_prob: None,
                                triples: None,
                            }))
                        },
                        BatchSize::SmallInput,
                    )
                });
            }
        }
    }
    group.finish();
}

/// Rewards for a 50,000-step batch (one locomotion iteration).
fn relabel(c: &mut Criterion) {
    let mut group = c.benchmark_group("discriminator/relabel_50000");
    group.sample_size(20);
    let mut rng = nn::Rng::seed_from_u64(2);
    let inputs = random(50_000, 35, &mut rng);
    for (name, model) in models(35) {
        group.bench_function(name, |b| {
            b.iter(|| black_box(model.reward(inputs.as_ref())))
        });
    }
    group.finish();
}

/// Every benchmark of this file.
pub fn benches(c: &mut Criterion) {
    updates(c);
    relabel(c);
}
