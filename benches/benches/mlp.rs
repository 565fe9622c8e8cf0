//! Networks: the EB-GAIL auto-encoder (paper, Appendix A.2: four hidden layers of 100 tanh
//! units, input and output the state-action width d) and the policy's mean network (Section 5:
//! two hidden layers of 100 tanh units). d = 35 and 27 -> 8 are Ant-sized, d = 14 Hopper-sized.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion};
use faer::Mat;
use nn::{Activation, Adam, AdamConfig, Mlp, MlpCache, MlpConfig, Rng};
use rand::{Rng as _, SeedableRng};

fn autoencoder(d: usize, rng: &mut Rng) -> Mlp {
    Mlp::new(
        &MlpConfig::new(vec![d, 100, 100, 100, 100, d], Activation::Tanh),
        rng,
    )
}

fn random(rows: usize, cols: usize, rng: &mut Rng) -> Mat<f32> {
    Mat::from_fn(rows, cols, |_, _| rng.random_range(-1.0f32..1.0))
}

/// Forward and backward (parameter gradients only) of the auto-encoder.
fn forward_backward(c: &mut Criterion) {
    let mut group = c.benchmark_group("mlp/autoencoder_fwd_bwd");
    for d in [35, 14] {
        for n in [64, 5000] {
            let mut rng = Rng::seed_from_u64(0);
            let net = autoencoder(d, &mut rng);
            let x = random(n, d, &mut rng);
            let dy = random(n, d, &mut rng);
            let mut cache = MlpCache::new();
            let mut grad = vec![0.0f32; net.num_params()];
            group.bench_function(BenchmarkId::new(format!("d{d}"), n), |b| {
                b.iter(|| {
                    net.forward(x.as_ref(), &mut cache);
                    net.backward(&mut cache, dy.as_ref(), &mut grad, None);
                    black_box(&grad);
                })
            });
        }
    }
    group.finish();
}

/// One discriminator update with `n` expert and `n` generated rows, run as one batch of 2n:
/// forward, the gradient of the EB-GAIL loss
/// `mean_expert D + mean_generated [margin - D]^+` with `D = ||AE(x) - x||² / d`, backward, Adam.
fn update(c: &mut Criterion) {
    let mut group = c.benchmark_group("mlp/autoencoder_update");
    let d = 35;
    let margin = 5.0f32;
    for n in [64, 5000] {
        let mut rng = Rng::seed_from_u64(1);
        let mut net = autoencoder(d, &mut rng);
        let x = random(2 * n, d, &mut rng);
        let mut cache = MlpCache::new();
        let mut grad = vec![0.0f32; net.num_params()];
        let mut adam = Adam::new(AdamConfig::default(), net.num_params());
        let mut d_out = Mat::<f32>::zeros(2 * n, d);
        let mut energy = vec![0.0f32; 2 * n];
        group.bench_function(BenchmarkId::new("d35_per_side", n), |b| {
            b.iter(|| {
                let y = net.forward(x.as_ref(), &mut cache);
                // Column by column: the matrices are column-major.
                energy.fill(0.0);
                for j in 0..d {
                    for ((e, &yi), &xi) in
                        energy.iter_mut().zip(y.col(j).iter()).zip(x.col(j).iter())
                    {
                        *e += (yi - xi) * (yi - xi);
                    }
                }
                // Expert rows (first half) pull the energy down; generated rows push it up while
                // it is below the margin.
                let weight: Vec<f32> = energy
                    .iter()
                    .enumerate()
                    .map(|(i, &e)| {
                        let w = if i < n {
                            1.0
                        } else if e / (d as f32) < margin {
                            -1.0
                        } else {
                            0.0
                        };
                        w * 2.0 / (d as f32 * n as f32)
                    })
                    .collect();
                for j in 0..d {
                    let (yj, xj) = (y.col(j), x.col(j));
                    for (i, o) in d_out.col_mut(j).iter_mut().enumerate() {
                        *o = weight[i] * (yj[i] - xj[i]);
                    }
                }
                grad.fill(0.0);
                net.backward(&mut cache, d_out.as_ref(), &mut grad, None);
                adam.step(net.params_mut(), &grad);
            })
        });
    }
    group.finish();
}

/// The policy's mean network, 27 -> 100 -> 100 -> 8.
fn policy_forward(c: &mut Criterion) {
    let mut group = c.benchmark_group("mlp/policy_forward");
    let mut rng = Rng::seed_from_u64(2);
    let net = Mlp::new(
        &MlpConfig::new(vec![27, 100, 100, 8], Activation::Tanh),
        &mut rng,
    );
    for n in [1, 5000] {
        let x = random(n, 27, &mut rng);
        let mut cache = MlpCache::new();
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                black_box(net.forward(black_box(x.as_ref()), &mut cache));
            })
        });
    }
    group.finish();
}

/// All network benchmarks.
pub fn benches(c: &mut Criterion) {
    forward_backward(c);
    update(c);
    policy_forward(c);
}
