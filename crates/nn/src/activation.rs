//! Hidden-layer activations and a fast, vectorisable `tanh`.
//!
//! `f32::tanh` calls libm and costs about 41 ns (see `docs/stack.md`): in a 64×100 tanh layer
//! it took about 6× longer than the layer's matmul. [`tanh_approx`] is a branch-free rational
//! function that LLVM turns into packed SIMD code when it is applied over a slice.

use serde::{Deserialize, Serialize};

/// The nonlinearity applied after every hidden layer of an [`crate::Mlp`] (the output layer is
/// always linear).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// Hyperbolic tangent, computed with [`tanh_approx`]. The paper uses tanh everywhere
    /// (Section 5: "tanh nonlinearities in between").
    Tanh,
    /// Rectified linear unit, `max(x, 0)`.
    Relu,
}

impl Activation {
    /// Adds `biases[j]` to column `j` of the column-major `n`-row block `zs` and applies the
    /// activation, in place (`zs.len() == n * biases.len()`).
    ///
    /// Columns are contiguous (one unit over all samples), so one bias value serves a whole
    /// slice and the loop vectorises.
    ///
    /// # Panics
    /// If `zs.len() != n * biases.len()`.
    pub fn bias_and_apply(self, zs: &mut [f32], n: usize, biases: &[f32]) {
        assert_eq!(zs.len(), n * biases.len(), "bias_and_apply: shape mismatch");
        if n == 0 {
            return;
        }
        match self {
            Activation::Tanh => simd_dispatch!(bias_tanh(zs, n, biases)),
            Activation::Relu => simd_dispatch!(bias_relu(zs, n, biases)),
        }
    }

    /// Multiplies `ds` element-wise by the activation's derivative, computed from the
    /// activation's *output* `ys` (tanh: `1 - y²`; relu: `1` where `y > 0`, else `0`).
    ///
    /// Working from the output means the forward pass only has to keep its outputs, not the
    /// pre-activations. For tanh, `1 - y²` is the exact derivative at the exact tanh; with the
    /// approximation it differs from the approximant's own derivative by a few 1e-7.
    ///
    /// # Panics
    /// If `ys` and `ds` differ in length.
    pub fn mul_derivative_from_output(self, ys: &[f32], ds: &mut [f32]) {
        assert_eq!(ys.len(), ds.len(), "activation derivative: length mismatch");
        match self {
            Activation::Tanh => simd_dispatch!(mul_tanh_derivative(ys, ds)),
            Activation::Relu => simd_dispatch!(mul_relu_derivative(ys, ds)),
        }
    }
}

/// Calls `$f` compiled for AVX-512 or AVX2 when the CPU has it, else the baseline (SSE2) build
/// of the same code. All perform the same IEEE operations in the same order (no FMA
/// contraction in Rust), so the results are bitwise identical; the wider builds only process
/// 8 or 16 lanes at a time.
macro_rules! simd_dispatch {
    ($f:ident($($arg:expr),*)) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512F, checked just above.
                unsafe { kernels::avx512::$f($($arg),*) }
            } else if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                unsafe { kernels::avx2::$f($($arg),*) }
            } else {
                kernels::$f($($arg),*)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            kernels::$f($($arg),*)
        }
    }};
}
pub(crate) use simd_dispatch;

/// The element-wise loops, written once and compiled three times (baseline, AVX2, AVX-512).
pub(crate) mod kernels {
    use super::tanh_approx;

    macro_rules! kernels {
        ($($attr:meta)?) => {
            /// Bias per column, then tanh.
            $(#[$attr])?
            pub fn bias_tanh(zs: &mut [f32], n: usize, biases: &[f32]) {
                for (col, &b) in zs.chunks_exact_mut(n).zip(biases) {
                    for z in col.iter_mut() {
                        *z = tanh_approx(*z + b);
                    }
                }
            }

            /// Bias per column, then relu.
            $(#[$attr])?
            pub fn bias_relu(zs: &mut [f32], n: usize, biases: &[f32]) {
                for (col, &b) in zs.chunks_exact_mut(n).zip(biases) {
                    for z in col.iter_mut() {
                        *z = (*z + b).max(0.0);
                    }
                }
            }

            /// `d *= 1 - y²`.
            $(#[$attr])?
            pub fn mul_tanh_derivative(ys: &[f32], ds: &mut [f32]) {
                for (d, &y) in ds.iter_mut().zip(ys) {
                    *d *= 1.0 - y * y;
                }
            }

            /// `d = 0` where `y <= 0` (a select, not a branch, so the loop vectorises).
            $(#[$attr])?
            pub fn mul_relu_derivative(ys: &[f32], ds: &mut [f32]) {
                for (d, &y) in ds.iter_mut().zip(ys) {
                    *d = if y > 0.0 { *d } else { 0.0 };
                }
            }

            /// Tanh in place.
            $(#[$attr])?
            pub fn tanh_slice(xs: &mut [f32]) {
                for x in xs.iter_mut() {
                    *x = tanh_approx(*x);
                }
            }
        };
    }

    kernels!();

    /// The same loops compiled with AVX2 enabled; call only on CPUs that have it.
    #[cfg(target_arch = "x86_64")]
    pub mod avx2 {
        use super::tanh_approx;
        kernels!(target_feature(enable = "avx2"));
    }

    /// The same loops compiled with AVX-512F enabled; call only on CPUs that have it.
    #[cfg(target_arch = "x86_64")]
    pub mod avx512 {
        use super::tanh_approx;
        kernels!(target_feature(enable = "avx512f"));
    }
}

/// Largest absolute error of [`tanh_approx`] against the exact tanh, over every finite `f32`.
///
/// Measured by an exhaustive sweep over all `f32` in `[0, 10]` against `f64::tanh` (max
/// 4.11e-7, near x = 5.83); the function is odd, and beyond the clamp it returns exactly ±1
/// while the true tanh is within 2.7e-7 of ±1. The test `tanh_approx_error_bound` re-checks a
/// dense sweep against this constant.
pub const TANH_APPROX_MAX_ABS_ERROR: f32 = 5e-7;

/// Input magnitude beyond which [`tanh_approx`] returns ±1: the rational function reaches 1.0
/// in `f32` there, and clamping keeps the polynomial from growing past it.
#[allow(clippy::excessive_precision)]
const TANH_CLAMP: f32 = 7.905_311_107_635_498;

/// Below this magnitude `tanh(x) = x` to within `x³/3 < 2.2e-11`; returning `x` keeps full
/// relative accuracy for tiny and subnormal inputs, where `x * x` would underflow.
const TANH_LINEAR_BELOW: f32 = 4e-4;

/// Fast `tanh`: the 13/6-degree odd rational minimax approximant used by Eigen, XLA and ONNX
/// Runtime's MLAS, on an input clamped to ±7.905.
///
/// Error: at most [`TANH_APPROX_MAX_ABS_ERROR`] (5e-7) absolute. It is exactly odd, returns
/// exactly ±1 for `|x| ≥ 7.905` (including ±inf) and NaN for NaN. Branch-free (clamp and
/// select only) and written with separate multiplies and adds, so the result does not depend on
/// whether the CPU has FMA: the same bits on every x86-64 machine.
#[inline(always)]
#[allow(clippy::excessive_precision)] // the published coefficients, digit for digit
pub fn tanh_approx(x: f32) -> f32 {
    // Numerator (odd) and denominator (even) monomial coefficients, Horner in x².
    const A13: f32 = -2.76076847742355e-16;
    const A11: f32 = 2.00018790482477e-13;
    const A9: f32 = -8.60467152213735e-11;
    const A7: f32 = 5.12229709037114e-08;
    const A5: f32 = 1.48572235717979e-05;
    const A3: f32 = 6.37261928875436e-04;
    const A1: f32 = 4.89352455891786e-03;
    const B6: f32 = 1.19825839466702e-06;
    const B4: f32 = 1.18534705686654e-04;
    const B2: f32 = 2.26843463243900e-03;
    const B0: f32 = 4.89352518554385e-03;

    let c = x.clamp(-TANH_CLAMP, TANH_CLAMP);
    let c2 = c * c;
    let mut p = A13;
    p = p * c2 + A11;
    p = p * c2 + A9;
    p = p * c2 + A7;
    p = p * c2 + A5;
    p = p * c2 + A3;
    p = p * c2 + A1;
    p *= c;
    let mut q = B6;
    q = q * c2 + B4;
    q = q * c2 + B2;
    q = q * c2 + B0;
    let r = p / q;
    if x.abs() < TANH_LINEAR_BELOW { x } else { r }
}

/// Applies [`tanh_approx`] to every element of `xs`, in place (vectorised).
pub fn tanh_in_place(xs: &mut [f32]) {
    simd_dispatch!(tanh_slice(xs))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense sweep of [-10, 10] at step 1e-4, plus the neighbourhood of the clamp, of the
    /// linear cut-off, and extreme magnitudes, against f64 tanh.
    #[test]
    fn tanh_approx_error_bound() {
        let mut worst = 0.0f64;
        let mut check = |x: f32| {
            let err = (tanh_approx(x) as f64 - (x as f64).tanh()).abs();
            worst = worst.max(err);
        };
        for i in -100_000..=100_000 {
            check(i as f32 * 1e-4);
        }
        // Every f32 near the places where the formula changes (clamp, linear cut-off) and near
        // the worst point found by the exhaustive sweep.
        for centre in [TANH_CLAMP, TANH_LINEAR_BELOW, 5.827_876] {
            let bits = centre.to_bits();
            for b in bits - 20_000..bits + 20_000 {
                check(f32::from_bits(b));
                check(-f32::from_bits(b));
            }
        }
        for x in [
            0.0,
            1e-45,
            1e-38,
            1e-10,
            1e3,
            1e10,
            3e38,
            f32::MAX,
            f32::MIN_POSITIVE,
        ] {
            check(x);
            check(-x);
        }
        assert!(
            worst <= TANH_APPROX_MAX_ABS_ERROR as f64,
            "max abs error {worst:e} exceeds documented bound {TANH_APPROX_MAX_ABS_ERROR:e}"
        );
    }

    #[test]
    fn tanh_approx_is_odd_and_saturates() {
        for i in 0..=200_000 {
            let x = i as f32 * 1e-4;
            assert_eq!(
                tanh_approx(-x).to_bits(),
                (-tanh_approx(x)).to_bits(),
                "x = {x}"
            );
        }
        for x in [7.91f32, 8.0, 20.0, 1e30, f32::MAX, f32::INFINITY] {
            assert_eq!(tanh_approx(x), 1.0);
            assert_eq!(tanh_approx(-x), -1.0);
        }
        // Never beyond ±1, and monotone up to rounding (a few ulp wobble near saturation).
        let mut prev = -1.0f32;
        for i in -100_000..=100_000 {
            let y = tanh_approx(i as f32 * 1e-4);
            assert!(y.abs() <= 1.0, "{y}");
            assert!(y >= prev - 4.0 * f32::EPSILON, "{prev} then {y}");
            prev = y;
        }
        assert!(tanh_approx(f32::NAN).is_nan());
        assert_eq!(tanh_approx(1e-40), 1e-40);
    }

    #[test]
    fn derivative_from_output() {
        let ys = [0.5f32, -0.2, 0.0];
        let mut ds = [2.0f32, 1.0, 3.0];
        Activation::Tanh.mul_derivative_from_output(&ys, &mut ds);
        assert_eq!(ds, [2.0 * 0.75, 1.0 - 0.04, 3.0]);
        let mut ds = [2.0f32, 1.0, 3.0];
        Activation::Relu.mul_derivative_from_output(&ys, &mut ds);
        assert_eq!(ds, [2.0, 0.0, 0.0]);
    }

    /// The baseline, AVX2 and AVX-512 builds of the kernels give the same bits (those this CPU
    /// can run), on a column length that leaves a remainder for every vector width.
    #[test]
    fn every_simd_build_gives_the_same_bits() {
        let (n, cols) = (1003, 3);
        let input: Vec<f32> = (0..n * cols)
            .map(|i| ((i as f32) * 0.618_034).sin() * 9.0)
            .collect();
        let biases = [0.3f32, -1.7, 0.0];
        let baseline = {
            let mut zs = input.clone();
            kernels::bias_tanh(&mut zs, n, &biases);
            let mut ds = input.clone();
            kernels::mul_tanh_derivative(&zs, &mut ds);
            let mut ts = input.clone();
            kernels::tanh_slice(&mut ts);
            (zs, ds, ts)
        };
        #[cfg(target_arch = "x86_64")]
        {
            // Runs the three kernels of one build on copies of the input.
            macro_rules! run {
                ($build:ident) => {{
                    let (mut zs, mut ds, mut ts) = (input.clone(), input.clone(), input.clone());
                    // SAFETY: called only after checking the CPU has the build's feature.
                    unsafe {
                        kernels::$build::bias_tanh(&mut zs, n, &biases);
                        kernels::$build::mul_tanh_derivative(&zs, &mut ds);
                        kernels::$build::tanh_slice(&mut ts);
                    }
                    (stringify!($build), (zs, ds, ts))
                }};
            }
            let mut builds = Vec::new();
            if std::arch::is_x86_feature_detected!("avx2") {
                builds.push(run!(avx2));
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                builds.push(run!(avx512));
            }
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for (name, (zs, ds, ts)) in builds {
                assert_eq!(bits(&zs), bits(&baseline.0), "{name}: bias_tanh");
                assert_eq!(bits(&ds), bits(&baseline.1), "{name}: mul_tanh_derivative");
                assert_eq!(bits(&ts), bits(&baseline.2), "{name}: tanh_slice");
            }
        }
        let _ = baseline;
    }
}
