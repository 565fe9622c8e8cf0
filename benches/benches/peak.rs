//! How far our matrix products run below this core's arithmetic peak. `peak/fma-avx512` and
//! `peak/fma-avx2` are loops of independent fused multiply-adds on 16 registers (enough to
//! cover the FMA latency on both ports), the most f32 arithmetic one core can do with each
//! instruction set; `peak/gemm/RxKxN` is faer's product (one thread, as `nn` calls it) of an
//! `R x K` by a `K x N` matrix at the shapes our networks use. Throughput is in floating-point
//! operations (an FMA counts two), so criterion's `elem/s` reads as FLOP/s.
//!
//! Run: `cargo bench -p benches --bench main -- peak`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// Iterations of one call of an FMA loop.
const FMA_ITERATIONS: u64 = 1 << 20;
/// Independent accumulators per loop.
const ACCUMULATORS: u64 = 16;

#[cfg(target_arch = "x86_64")]
mod kernels {
    use std::arch::x86_64::*;

    /// `FMA_ITERATIONS` rounds of 16 independent `acc = acc * m + c` on 16-lane registers.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn fma_avx512(iterations: u64, m: f32, c: f32) -> f32 {
        let (vm, vc) = (_mm512_set1_ps(m), _mm512_set1_ps(c));
        let mut acc = [_mm512_set1_ps(1.0); 16];
        for _ in 0..iterations {
            for a in &mut acc {
                *a = _mm512_fmadd_ps(*a, vm, vc);
            }
        }
        let mut sum = _mm512_setzero_ps();
        for a in acc {
            sum = _mm512_add_ps(sum, a);
        }
        _mm512_reduce_add_ps(sum)
    }

    /// The same with 8-lane AVX2 registers.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn fma_avx2(iterations: u64, m: f32, c: f32) -> f32 {
        let (vm, vc) = (_mm256_set1_ps(m), _mm256_set1_ps(c));
        let mut acc = [_mm256_set1_ps(1.0); 16];
        for _ in 0..iterations {
            for a in &mut acc {
                *a = _mm256_fmadd_ps(*a, vm, vc);
            }
        }
        let mut sum = _mm256_setzero_ps();
        for a in acc {
            sum = _mm256_add_ps(sum, a);
        }
        let mut lanes = [0.0f32; 8];
        // SAFETY: `lanes` holds the 8 floats the store writes.
        unsafe { _mm256_storeu_ps(lanes.as_mut_ptr(), sum) };
        lanes.iter().sum()
    }
}

/// Every benchmark of this file.
pub fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("peak");
    group.measurement_time(Duration::from_secs(5));
    #[cfg(target_arch = "x86_64")]
    {
        // acc * m + c with m < 1 settles at c / (1 - m): finite, never denormal. The inputs go
        // through `black_box` inside each iteration, or the whole call is hoisted out of it.
        let (m, add) = (0.999_f32, 0.001_f32);
        if is_x86_feature_detected!("avx512f") {
            group.throughput(Throughput::Elements(FMA_ITERATIONS * ACCUMULATORS * 16 * 2));
            group.bench_function("fma-avx512", |b| {
                // SAFETY: AVX-512F was detected at run time just above.
                b.iter(|| {
                    black_box(unsafe {
                        kernels::fma_avx512(black_box(FMA_ITERATIONS), black_box(m), black_box(add))
                    })
                })
            });
        } else {
            eprintln!("peak/fma-avx512: skipped (no AVX-512F on this CPU)");
        }
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            group.throughput(Throughput::Elements(FMA_ITERATIONS * ACCUMULATORS * 8 * 2));
            group.bench_function("fma-avx2", |b| {
                // SAFETY: AVX2 and FMA were detected at run time just above.
                b.iter(|| {
                    black_box(unsafe {
                        kernels::fma_avx2(black_box(FMA_ITERATIONS), black_box(m), black_box(add))
                    })
                })
            });
        }
    }
    // (rows, inner, outer): a layer's forward pass over a batch is rows x inner times
    // inner x outer. 5,000 rows: a basic task's batch, or one side of a reward update's
    // full pass; 64: a minibatch; 50,000: relabelling a locomotion batch (Walker's 17 + 6
    // inputs); 35 = Ant-sized inputs, 100 = the paper's hidden width.
    for (rows, inner, outer) in [
        (64, 35, 100),
        (64, 100, 100),
        (5_000, 35, 100),
        (5_000, 100, 100),
        (50_000, 23, 100),
        (50_000, 100, 100),
    ] {
        let lhs = Mat::<f32>::from_fn(rows, inner, |i, j| ((i * 7 + j * 3) % 11) as f32 - 5.0);
        let rhs = Mat::<f32>::from_fn(inner, outer, |i, j| ((i * 5 + j) % 13) as f32 / 13.0);
        let mut out = Mat::<f32>::zeros(rows, outer);
        group.throughput(Throughput::Elements((rows * inner * outer * 2) as u64));
        group.bench_function(
            BenchmarkId::new("gemm", format!("{rows}x{inner}x{outer}")),
            |b| {
                b.iter(|| {
                    matmul(
                        out.as_mut(),
                        Accum::Replace,
                        lhs.as_ref(),
                        rhs.as_ref(),
                        1.0,
                        Par::Seq,
                    );
                    black_box(out[(0, 0)])
                })
            },
        );
    }
    group.finish();
}
