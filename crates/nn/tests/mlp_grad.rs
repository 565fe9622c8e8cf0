//! Reverse mode (params and input) and forward mode of `Mlp` against central finite
//! differences of an independent f64 reference implementation (exact `tanh`, same documented
//! flat layout), so the check also pins the layout and the forward pass.

use faer::Mat;
use nn::{Activation, Mlp, MlpCache, MlpConfig, Rng};
use rand::{Rng as _, SeedableRng};

/// f64 forward pass written directly from the layout docs: layer after layer, `W` column-major
/// (`sizes[l] × sizes[l+1]`) then `b`. `x` is row-major `n × sizes[0]`; returns row-major.
fn reference_forward(sizes: &[usize], act: Activation, p: &[f64], x: &[f64], n: usize) -> Vec<f64> {
    let mut cur = x.to_vec();
    let mut off = 0;
    for l in 0..sizes.len() - 1 {
        let (fi, fo) = (sizes[l], sizes[l + 1]);
        let mut next = vec![0.0; n * fo];
        for i in 0..n {
            for j in 0..fo {
                let mut z = p[off + fi * fo + j];
                for k in 0..fi {
                    z += cur[i * fi + k] * p[off + j * fi + k];
                }
                next[i * fo + j] = if l + 2 < sizes.len() {
                    match act {
                        Activation::Tanh => z.tanh(),
                        Activation::Relu => z.max(0.0),
                    }
                } else {
                    z
                };
            }
        }
        off += (fi + 1) * fo;
        cur = next;
    }
    cur
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Relative error `max|a - b| / max|b|`.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    max_abs(&d) / max_abs(b).max(1e-12)
}

/// Relative tolerance of every check below. The analytic side runs in f32 (unit roundoff 6e-8,
/// grown by sums over up to 100 terms) with the tanh approximation (abs error 5e-7); the f64
/// central differences with step 1e-5 have truncation and rounding error below 1e-8. Observed
/// errors are at most 5e-7 (run with `--nocapture` to see them).
const RTOL: f64 = 1e-4;

/// Cases: sizes, batch. Batch 1 and 3 use the small-batch forward path, the others faer.
const CASES: &[(&[usize], usize)] = &[
    (&[3, 5, 2], 1),
    (&[4, 8, 8, 3], 3),
    (&[4, 8, 8, 3], 9),
    (&[6, 16, 1], 17),
    (&[35, 100, 100, 100, 100, 35], 2),
    (&[27, 100, 100, 8], 12),
];

fn check_case(sizes: &[usize], n: usize, act: Activation, seed: u64) {
    let mut rng = Rng::seed_from_u64(seed);
    let net = Mlp::new(&MlpConfig::new(sizes.to_vec(), act), &mut rng);
    // Nonzero biases, so the bias paths are exercised.
    let mut params = net.params();
    for p in params.iter_mut() {
        *p += rng.random_range(-0.1f32..0.1);
    }
    let mut net = net;
    net.set_params(&params);
    let (d_in, d_out) = (sizes[0], *sizes.last().unwrap());
    let x = Mat::<f32>::from_fn(n, d_in, |_, _| rng.random_range(-1.5f32..1.5));
    let g = Mat::<f32>::from_fn(n, d_out, |_, _| rng.random_range(-1.0f32..1.0));
    let x64: Vec<f64> = (0..n * d_in)
        .map(|k| x[(k / d_in, k % d_in)] as f64)
        .collect();
    let p64: Vec<f64> = params.iter().map(|&p| p as f64).collect();
    let loss = |p: &[f64], x: &[f64]| -> f64 {
        let y = reference_forward(sizes, act, p, x, n);
        (0..n * d_out)
            .map(|k| y[k] * g[(k / d_out, k % d_out)] as f64)
            .sum()
    };
    let h = 1e-5;
    let ctx = format!("{act:?} sizes {sizes:?} batch {n}");

    // Forward agrees with the reference.
    let mut cache = MlpCache::new();
    let y = net.forward(x.as_ref(), &mut cache).to_owned();
    let y_ref = reference_forward(sizes, act, &p64, &x64, n);
    let y64: Vec<f64> = (0..n * d_out)
        .map(|k| y[(k / d_out, k % d_out)] as f64)
        .collect();
    assert!(rel_err(&y64, &y_ref) < RTOL, "{ctx}: forward");

    // Reverse mode: parameters (about 150 indices, spread over every layer) and input.
    let mut grad = vec![0.0f32; net.num_params()];
    let mut dx = Mat::<f32>::zeros(n, d_in);
    net.backward(&mut cache, g.as_ref(), &mut grad, Some(dx.as_mut()));
    let stride = (net.num_params() / 150).max(1);
    let idx: Vec<usize> = (0..net.num_params()).step_by(stride).collect();
    let (mut an, mut fd) = (vec![], vec![]);
    for &k in &idx {
        let (mut pp, mut pm) = (p64.clone(), p64.clone());
        pp[k] += h;
        pm[k] -= h;
        fd.push((loss(&pp, &x64) - loss(&pm, &x64)) / (2.0 * h));
        an.push(grad[k] as f64);
    }
    let e = rel_err(&an, &fd);
    eprintln!("{ctx}: param gradient rel err {e:.1e}");
    assert!(e < RTOL, "{ctx}: param gradient rel err {e:e}");
    // Bias gradients of the last layer are column sums of g: check them exactly-ish too.
    let last_bias = net.num_params() - d_out;
    for j in 0..d_out {
        let s: f64 = (0..n).map(|i| g[(i, j)] as f64).sum();
        assert!(
            (grad[last_bias + j] as f64 - s).abs() < 1e-5,
            "{ctx}: last bias grad"
        );
    }
    let (mut an, mut fd) = (vec![], vec![]);
    for k in (0..n * d_in).step_by((n * d_in / 60).max(1)) {
        let (mut xp, mut xm) = (x64.clone(), x64.clone());
        xp[k] += h;
        xm[k] -= h;
        fd.push((loss(&p64, &xp) - loss(&p64, &xm)) / (2.0 * h));
        an.push(dx[(k / d_in, k % d_in)] as f64);
    }
    let e = rel_err(&an, &fd);
    eprintln!("{ctx}: input gradient rel err {e:.1e}");
    assert!(e < RTOL, "{ctx}: input gradient rel err {e:e}");

    // Accumulation: a second backward doubles the gradient.
    let mut grad2 = grad.clone();
    net.backward(&mut cache, g.as_ref(), &mut grad2, None);
    for (a, b) in grad.iter().zip(&grad2) {
        assert!(
            (2.0 * a - b).abs() <= 1e-6 * a.abs().max(1.0),
            "{ctx}: accumulate"
        );
    }

    // Forward mode along a random direction.
    let v: Vec<f32> = (0..net.num_params())
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect();
    let mut jv = Mat::<f32>::zeros(n, d_out);
    net.jvp(&mut cache, &v, jv.as_mut());
    let (pp, pm): (Vec<f64>, Vec<f64>) = p64
        .iter()
        .zip(&v)
        .map(|(&p, &d)| (p + h * d as f64, p - h * d as f64))
        .unzip();
    let (yp, ym) = (
        reference_forward(sizes, act, &pp, &x64, n),
        reference_forward(sizes, act, &pm, &x64, n),
    );
    let fd: Vec<f64> = yp
        .iter()
        .zip(&ym)
        .map(|(a, b)| (a - b) / (2.0 * h))
        .collect();
    let an: Vec<f64> = (0..n * d_out)
        .map(|k| jv[(k / d_out, k % d_out)] as f64)
        .collect();
    let e = rel_err(&an, &fd);
    eprintln!("{ctx}: jvp rel err {e:.1e}");
    assert!(e < RTOL, "{ctx}: jvp rel err {e:e}");

    // JVP and VJP are adjoint: <g, J v> = <Jᵀ g, v>.
    let lhs: f64 = an
        .iter()
        .enumerate()
        .map(|(k, a)| a * g[(k / d_out, k % d_out)] as f64)
        .sum();
    let rhs: f64 = grad
        .iter()
        .zip(&v)
        .map(|(&a, &b)| a as f64 * b as f64)
        .sum();
    assert!(
        (lhs - rhs).abs() < RTOL * lhs.abs().max(rhs.abs()).max(1e-3),
        "{ctx}: adjoint"
    );
}

#[test]
fn tanh_gradients_match_finite_differences() {
    for (seed, &(sizes, n)) in CASES.iter().enumerate() {
        check_case(sizes, n, Activation::Tanh, seed as u64);
    }
}

#[test]
fn relu_gradients_match_finite_differences() {
    for (seed, &(sizes, n)) in CASES.iter().enumerate() {
        check_case(sizes, n, Activation::Relu, 100 + seed as u64);
    }
}

/// The small-batch path and the faer path compute the same function.
#[test]
fn small_and_large_batch_paths_agree() {
    let mut rng = Rng::seed_from_u64(7);
    let net = Mlp::new(
        &MlpConfig::new(vec![27, 100, 100, 8], Activation::Tanh),
        &mut rng,
    );
    let x = Mat::<f32>::from_fn(64, 27, |_, _| rng.random_range(-2.0f32..2.0));
    let big = net.predict(x.as_ref());
    let mut cache = MlpCache::new();
    for i in 0..64 {
        let row = x.subrows(i, 1);
        let y = net.forward(row, &mut cache);
        for j in 0..8 {
            assert!((y[(0, j)] - big[(i, j)]).abs() < 1e-5);
        }
    }
}

#[test]
fn same_seed_same_network() {
    let cfg = MlpConfig::new(vec![5, 7, 3], Activation::Relu);
    let a = Mlp::new(&cfg, &mut Rng::seed_from_u64(42));
    let b = Mlp::new(&cfg, &mut Rng::seed_from_u64(42));
    let c = Mlp::new(&cfg, &mut Rng::seed_from_u64(43));
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.num_params(), 5 * 7 + 7 + 7 * 3 + 3);
    // Zero biases; Glorot/He bound respected.
    assert!(a.bias(0).iter().chain(a.bias(1)).all(|&b| b == 0.0));
    let bound = (6.0f32 / 5.0).sqrt();
    assert!(
        a.weight(0)
            .col_iter()
            .flat_map(|c| c.iter().copied().collect::<Vec<_>>())
            .all(|w| w.abs() <= bound)
    );
}

#[test]
fn scale_last_shrinks_output_layer() {
    let mut cfg = MlpConfig::new(vec![4, 10, 2], Activation::Tanh);
    cfg.scale_last = 0.01;
    let net = Mlp::new(&cfg, &mut Rng::seed_from_u64(1));
    let bound = 0.01 * (6.0f32 / 12.0).sqrt();
    for j in 0..2 {
        for i in 0..10 {
            assert!(net.weight(1)[(i, j)].abs() <= bound);
        }
    }
}

#[test]
fn params_roundtrip_and_add_scaled() {
    let mut net = Mlp::new(
        &MlpConfig::new(vec![2, 3, 1], Activation::Tanh),
        &mut Rng::seed_from_u64(3),
    );
    let p = net.params();
    let mut q = vec![0.0; net.num_params()];
    net.copy_params_to(&mut q);
    assert_eq!(p, q);
    let ones = vec![1.0; net.num_params()];
    net.add_scaled(&ones, 0.5);
    assert!(net.params().iter().zip(&p).all(|(a, b)| *a == b + 0.5));
    net.set_params(&p);
    assert_eq!(net.params(), p);
    // The layout: weight(l) and bias(l) are views of the flat vector.
    assert_eq!(net.weight(0)[(1, 2)], p[2 * 2 + 1]);
    assert_eq!(net.bias(0)[2], p[6 + 2]);
    assert_eq!(net.weight(1)[(2, 0)], p[9 + 2]);
}

/// A batch large enough to be split into row blocks predicts exactly what one forward pass over
/// the whole batch gives, on one thread and on two.
#[test]
fn split_predict_matches_one_pass_on_any_thread_count() {
    let mut rng = Rng::seed_from_u64(8);
    let net = Mlp::new(
        &MlpConfig::new(vec![27, 100, 100, 8], Activation::Tanh),
        &mut rng,
    );
    let n = nn::mlp::PARALLEL_MIN_ROWS + 77;
    let x = Mat::<f32>::from_fn(n, 27, |_, _| rng.random_range(-2.0f32..2.0));
    let whole = net.forward(x.as_ref(), &mut MlpCache::new()).to_owned();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let split = pool.install(|| net.predict(x.as_ref()));
        assert_eq!(split, whole, "{threads} thread(s)");
    }
}

/// Row blocks cover every row once, in order: one block for small batches (empty ones too),
/// `CHUNKS` for large ones.
#[test]
fn row_blocks_partition_the_batch() {
    use nn::mlp::{CHUNKS, PARALLEL_MIN_ROWS, row_blocks};
    assert_eq!(row_blocks(0).collect::<Vec<_>>(), vec![(0, 0)]);
    assert_eq!(row_blocks(64).collect::<Vec<_>>(), vec![(0, 64)]);
    for n in [PARALLEL_MIN_ROWS, 5_000, 50_001] {
        let blocks: Vec<_> = row_blocks(n).collect();
        assert_eq!(blocks.len(), CHUNKS, "n = {n}");
        let mut next = 0;
        for (start, rows) in blocks {
            assert_eq!(start, next);
            assert!(rows > 0);
            next += rows;
        }
        assert_eq!(next, n);
    }
}
