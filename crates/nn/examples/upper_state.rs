//! Why `nn` clears the vector registers' upper halves after every faer product
//! ([`nn::mlp::clear_upper_vector_state`]): the cost of `f32::exp`, a libm call made from
//! baseline (SSE) code, before a product, after one, and after clearing.
//!
//! ```text
//! cargo run --release -p nn --example upper_state
//! ```
//!
//! Measured on the project's machine (Sapphire Rapids Xeon), idle: 2.7 ns per call before,
//! about 140 ns after a bare faer product, 2.6 ns after the clear and after `Mlp::predict`;
//! with the other core busy 3.5-4.1 ns before, 166 ns after, 3.7-4.8 ns after the clear.

use std::hint::black_box;
use std::time::Instant;

use faer::{Accum, Mat, Par, linalg::matmul::matmul};
use nn::{Activation, Mlp, MlpConfig};
use rand::SeedableRng;

/// Nanoseconds per `f32::exp` call over a million calls.
fn ns_per_exp() -> f64 {
    let n = 1_000_000;
    let start = Instant::now();
    let mut sum = 0.0f32;
    for i in 0..n {
        sum += black_box((-(i as f32) * 1e-6).exp());
    }
    black_box(sum);
    start.elapsed().as_secs_f64() / n as f64 * 1e9
}

fn main() {
    let a = Mat::<f32>::from_fn(256, 256, |i, j| (i + j) as f32 * 1e-3);
    let mut c = Mat::<f32>::zeros(256, 256);
    println!("exp before any product: {:.1} ns", ns_per_exp());
    matmul(
        c.as_mut(),
        Accum::Replace,
        a.as_ref(),
        a.as_ref(),
        1.0,
        Par::Seq,
    );
    black_box(&c);
    println!("exp after a bare faer product: {:.1} ns", ns_per_exp());
    nn::mlp::clear_upper_vector_state();
    println!("exp after clearing: {:.1} ns", ns_per_exp());
    let mut rng = nn::Rng::seed_from_u64(1);
    let net = Mlp::new(
        &MlpConfig::new(vec![27, 100, 100, 8], Activation::Tanh),
        &mut rng,
    );
    let x = Mat::<f32>::from_fn(64, 27, |i, j| (i * j) as f32 * 1e-3);
    black_box(net.predict(x.as_ref()));
    println!("exp after Mlp::predict: {:.1} ns", ns_per_exp());
}
