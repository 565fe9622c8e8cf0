//! A multilayer perceptron on faer with exact reverse-mode (VJP) and forward-mode (JVP)
//! derivatives.
//!
//! # Shapes and layout
//! A batch is a matrix with one **row per sample**. Layer `l` maps `sizes[l]` inputs to
//! `sizes[l + 1]` outputs as `Z = X W_l + 1 b_lᵀ`, with `W_l` of shape `sizes[l] × sizes[l+1]`.
//! Hidden layers apply the [`Activation`]; the last layer is linear.
//!
//! The **flat parameter vector** is, layer after layer, `W_l` in column-major order (column `j`
//! holds the `sizes[l]` weights into output unit `j`) followed by `b_l`:
//! `[W_0 (col-major), b_0, W_1 (col-major), b_1, ...]`. Gradients use the same layout. The
//! parameters are stored flat, so [`Mlp::set_params`] is one copy and faer reads the weights
//! as views of that vector.
//!
//! # Calling sequence
//! ```
//! use faer::Mat;
//! use nn::{Activation, Mlp, MlpCache, MlpConfig, Rng};
//! use rand::SeedableRng;
//!
//! let mut rng = Rng::seed_from_u64(0);
//! let net = Mlp::new(&MlpConfig::new(vec![3, 16, 2], Activation::Tanh), &mut rng);
//! let x = Mat::<f32>::from_fn(5, 3, |i, j| (i + j) as f32 * 0.1);
//! let mut cache = MlpCache::new();
//! let y = net.forward(x.as_ref(), &mut cache).to_owned(); // 5 × 2, kept in `cache`
//! // Reverse mode: gradients of L = sum(y) accumulate into `grad`.
//! let mut grad = vec![0.0; net.num_params()];
//! let d_y = Mat::<f32>::ones(5, 2);
//! net.backward(&mut cache, d_y.as_ref(), &mut grad, None);
//! // Forward mode: d y / d theta · v, for the same batch (still in `cache`).
//! let v = vec![1e-3; net.num_params()];
//! let mut dy = Mat::<f32>::zeros(5, 2);
//! net.jvp(&mut cache, &v, dy.as_mut());
//! # let _ = y;
//! ```
//! [`Mlp::backward`] and [`Mlp::jvp`] use the activations of the **last** [`Mlp::forward`] on
//! the same cache; they can be called any number of times, in any order, after it.
//!
//! # Speed
//! Every product goes through `faer::linalg::matmul::matmul` with `Par::Seq` (parallelism lives
//! across rollouts, not inside a product), followed by a `vzeroupper` (see
//! [`clear_upper_vector_state`]). Bias and activation are fused into one pass over each
//! contiguous column. Batches of at most [`SMALL_BATCH`] rows skip faer in the forward pass: a
//! faer product has about 3 µs of fixed cost, more than a whole 27→100→100→8 policy evaluation
//! by hand. The two paths can differ in the last bits (summation order); each is deterministic.
//!
//! [`Mlp::predict`] on a large batch (at least [`PARALLEL_MIN_ROWS`] rows: TRPO's 50,000-step
//! batches, a reward model relabelling them) splits it into [`row_blocks`] that run on rayon's
//! current pool. The blocks depend only on the row count, so the numbers do not depend on the
//! number of threads.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::Rng as _;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::activation::Activation;
use crate::check::{self, ConfigError};
use crate::io::{self, NnError, Persist};

/// `out = alpha * a * b` (or `out += ...`) by faer on this thread, then
/// [`clear_upper_vector_state`].
fn product(out: MatMut<'_, f32>, accum: Accum, a: MatRef<'_, f32>, b: MatRef<'_, f32>, alpha: f32) {
    matmul(out, accum, a, b, alpha, Par::Seq);
    clear_upper_vector_state();
}

/// Marks the upper halves of the vector registers clean (`vzeroupper`).
///
/// faer's x86 GEMM kernels return with them dirty, and until something clears them every
/// legacy-SSE instruction that follows pays for the mixed state: all code compiled for the
/// baseline target, rapier's physics and libm's callers among it (a `f32::exp` about 50 times
/// slower; measured in `docs/performance.md`, `cargo run --release -p nn --example
/// upper_state`). Clearing takes a few cycles and changes no value.
#[inline]
pub fn clear_upper_vector_state() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX, checked just above.
        unsafe { zero_upper() }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}

/// Forward passes over at most this many rows use the hand-written matrix-vector path.
pub const SMALL_BATCH: usize = 2;

/// Batches with at least this many rows are split across threads; below it a block of work
/// is too small to pay for the hand-off.
pub const PARALLEL_MIN_ROWS: usize = 4096;
/// Row blocks of a split batch: a multiple of the thread counts that matter (1, 2, 4, 8), so
/// that the blocks share out evenly.
pub const CHUNKS: usize = 8;

/// The `(first row, rows)` blocks a batch of `n` rows is split into: one block below
/// [`PARALLEL_MIN_ROWS`] (also for `n = 0`), else [`CHUNKS`] nearly equal ones. A function of
/// `n` alone.
pub fn row_blocks(n: usize) -> impl Iterator<Item = (usize, usize)> {
    let (rows, count) = if n < PARALLEL_MIN_ROWS {
        (n, 1)
    } else {
        let rows = n.div_ceil(CHUNKS);
        (rows, n.div_ceil(rows))
    };
    (0..count).map(move |b| (b * rows, rows.min(n - b * rows)))
}

/// How to build an [`Mlp`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlpConfig {
    /// Layer widths from input to output, e.g. `[27, 100, 100, 8]`. At least two entries, all
    /// positive.
    pub sizes: Vec<usize>,
    /// Hidden-layer nonlinearity. The paper uses [`Activation::Tanh`].
    pub activation: Activation,
    /// Factor applied to the initial weights of the **last** layer. Default 1.0. Policies use
    /// 0.01 (as in OpenAI baselines' PPO/TRPO policies), so that the initial mean action is
    /// close to 0 and the initial policy is dominated by its exploration noise.
    pub scale_last: f32,
}

impl MlpConfig {
    /// Config with the given sizes and activation and `scale_last = 1.0`.
    pub fn new(sizes: Vec<usize>, activation: Activation) -> Self {
        Self {
            sizes,
            activation,
            scale_last: 1.0,
        }
    }
}

/// A fully connected network with a linear output layer. See the [module docs](self) for the
/// parameter layout and the calling sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mlp {
    sizes: Vec<usize>,
    activation: Activation,
    params: Vec<f32>,
}

/// Reusable buffers for [`Mlp::forward`], [`Mlp::backward`] and [`Mlp::jvp`].
///
/// Holds the input and every layer's output of the last forward pass (what backward and JVP
/// need) plus scratch space. Buffers grow on first use and are only resized when the batch size
/// or the network shape changes, so a training loop with a fixed batch size does not allocate.
/// One cache can serve several networks in turn, but backward/JVP must use the network that
/// ran the forward pass.
#[derive(Clone, Debug, Default)]
pub struct MlpCache {
    /// Rows of the last forward pass.
    batch: usize,
    /// `acts[0]` is the input, `acts[l + 1]` the output of layer `l`; each `batch × sizes[l]`,
    /// column-major.
    acts: Vec<Vec<f32>>,
    /// Ping-pong buffers for backward deltas and JVP tangents, `batch × max(sizes)` each.
    scratch: [Vec<f32>; 2],
    /// One input row, gathered contiguously for the small-batch path.
    row: Vec<f32>,
}

impl MlpCache {
    /// An empty cache; it sizes itself on the first forward pass.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rows of the last forward pass (0 before any).
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// The output of the last forward pass (`batch × output_dim`).
    ///
    /// # Panics
    /// If no forward pass has run.
    pub fn output(&self) -> MatRef<'_, f32> {
        let last = self
            .acts
            .last()
            .expect("MlpCache::output before any forward pass");
        let n = self.batch;
        MatRef::from_column_major_slice(last, n, last.len().checked_div(n).unwrap_or(0))
    }

    fn prepare(&mut self, sizes: &[usize], n: usize) {
        self.batch = n;
        self.acts.resize_with(sizes.len(), Vec::new);
        for (buf, &width) in self.acts.iter_mut().zip(sizes) {
            buf.resize(n * width, 0.0);
        }
        let widest = sizes.iter().copied().max().unwrap_or(0);
        for buf in &mut self.scratch {
            buf.resize(n * widest, 0.0);
        }
    }
}

/// Column-major view of a flat slice.
fn view(data: &[f32], nrows: usize, ncols: usize) -> MatRef<'_, f32> {
    MatRef::from_column_major_slice(&data[..nrows * ncols], nrows, ncols)
}

/// Mutable column-major view of a flat slice.
fn view_mut(data: &mut [f32], nrows: usize, ncols: usize) -> MatMut<'_, f32> {
    MatMut::from_column_major_slice_mut(&mut data[..nrows * ncols], nrows, ncols)
}

/// Copies any-stride `src` into the column-major buffer `dst`.
fn copy_to_col_major(src: MatRef<'_, f32>, dst: &mut [f32]) {
    let n = src.nrows();
    if src.row_stride() == 1 {
        // Contiguous columns (e.g. an owned `Mat`): one memcpy per column.
        for j in 0..src.ncols() {
            let col = src.col(j).try_as_col_major().expect("unit row stride");
            dst[j * n..(j + 1) * n].copy_from_slice(col.as_slice());
        }
        return;
    }
    for j in 0..src.ncols() {
        let col = &mut dst[j * n..(j + 1) * n];
        for (i, d) in col.iter_mut().enumerate() {
            *d = src[(i, j)];
        }
    }
}

/// Dot product with eight independent accumulators, so LLVM can keep them in SIMD lanes (a
/// single running sum is a serial dependency it may not reorder).
#[inline]
pub(crate) fn dot(a: &[f32], b: &[f32]) -> f32 {
    debug_assert_eq!(a.len(), b.len());
    let split = a.len() - a.len() % 8;
    let mut acc = [0.0f32; 8];
    for (ca, cb) in a[..split].chunks_exact(8).zip(b[..split].chunks_exact(8)) {
        for k in 0..8 {
            acc[k] += ca[k] * cb[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in a[split..].iter().zip(&b[split..]) {
        s += x * y;
    }
    s
}

/// Sum with eight independent accumulators (see [`dot`]).
#[inline]
pub(crate) fn sum(a: &[f32]) -> f32 {
    let split = a.len() - a.len() % 8;
    let mut acc = [0.0f32; 8];
    for c in a[..split].chunks_exact(8) {
        for k in 0..8 {
            acc[k] += c[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for x in &a[split..] {
        s += x;
    }
    s
}

impl Mlp {
    /// A network with seeded random initialisation:
    ///
    /// * [`Activation::Tanh`]: Glorot/Xavier uniform, `U(-a, a)` with
    ///   `a = sqrt(6 / (fan_in + fan_out))`, which keeps activation and gradient variances
    ///   roughly constant through near-linear, zero-centred units like tanh (Glorot & Bengio,
    ///   2010).
    /// * [`Activation::Relu`]: He uniform, `a = sqrt(6 / fan_in)`, which compensates for relu
    ///   zeroing half of its inputs (He et al., 2015).
    /// * All biases zero; the last layer's weights multiplied by `config.scale_last`.
    ///
    /// Weights are drawn layer by layer in flat-parameter order, so the same seed gives the same
    /// network.
    ///
    /// # Panics
    /// If `config` is unusable ([`Mlp::try_new`] says why); for sizes that come from a file or
    /// a flag, call [`Mlp::try_new`].
    pub fn new(config: &MlpConfig, rng: &mut crate::Rng) -> Self {
        Self::try_new(config, rng).unwrap_or_else(|e| panic!("Mlp::new: {e}"))
    }

    /// [`Mlp::new`] for a config that may be unusable. Draws nothing from `rng` when it is.
    ///
    /// # Errors
    /// [`ConfigError`] naming `sizes` if there are fewer than two or one is 0, or `scale_last`
    /// if it is not finite.
    pub fn try_new(config: &MlpConfig, rng: &mut crate::Rng) -> Result<Self, ConfigError> {
        if let Some(rule) = size_rule_broken(&config.sizes) {
            return Err(ConfigError::new(
                "sizes",
                rule,
                format_args!("{:?}", config.sizes),
            ));
        }
        check::finite("scale_last", config.scale_last)?;
        let sizes = config.sizes.clone();
        let mut params = Vec::with_capacity(count_params(&sizes));
        let layers = sizes.len() - 1;
        for l in 0..layers {
            let (fan_in, fan_out) = (sizes[l], sizes[l + 1]);
            let mut a = match config.activation {
                Activation::Tanh => (6.0 / (fan_in + fan_out) as f64).sqrt(),
                Activation::Relu => (6.0 / fan_in as f64).sqrt(),
            } as f32;
            if l + 1 == layers {
                a *= config.scale_last;
            }
            for _ in 0..fan_in * fan_out {
                params.push(rng.random_range(-1.0f32..1.0) * a);
            }
            params.extend(std::iter::repeat_n(0.0, fan_out));
        }
        Ok(Self {
            sizes,
            activation: config.activation,
            params,
        })
    }

    /// A network from its parts, e.g. weights computed elsewhere.
    ///
    /// # Errors
    /// [`NnError::Inconsistent`] (with an empty path) if the sizes are invalid, `params` has
    /// the wrong length or holds a non-finite value.
    pub fn from_parts(
        sizes: Vec<usize>,
        activation: Activation,
        params: Vec<f32>,
    ) -> Result<Self, NnError> {
        let mlp = Self {
            sizes,
            activation,
            params,
        };
        mlp.validate().map_err(|what| NnError::Inconsistent {
            path: Default::default(),
            kind: Self::KIND,
            what,
        })?;
        Ok(mlp)
    }

    /// Layer widths from input to output.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Width of the input.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    /// Width of the output.
    pub fn output_dim(&self) -> usize {
        *self.sizes.last().unwrap()
    }

    /// Number of layers (weight matrices).
    pub fn num_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Hidden-layer activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Length of the flat parameter vector.
    pub fn num_params(&self) -> usize {
        self.params.len()
    }

    /// A copy of the flat parameters (layout in the [module docs](self)).
    pub fn params(&self) -> Vec<f32> {
        self.params.clone()
    }

    /// The flat parameters, borrowed.
    pub fn params_slice(&self) -> &[f32] {
        &self.params
    }

    /// The flat parameters, mutably (e.g. for an optimiser step in place).
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Copies the flat parameters into `out`.
    ///
    /// # Panics
    /// If `out.len() != self.num_params()`.
    pub fn copy_params_to(&self, out: &mut [f32]) {
        out.copy_from_slice(&self.params);
    }

    /// Replaces the flat parameters.
    ///
    /// # Panics
    /// If `params.len() != self.num_params()`.
    pub fn set_params(&mut self, params: &[f32]) {
        self.params.copy_from_slice(params);
    }

    /// `params += alpha * direction` (a line-search or SGD step).
    ///
    /// # Panics
    /// If `direction.len() != self.num_params()`.
    pub fn add_scaled(&mut self, direction: &[f32], alpha: f32) {
        assert_eq!(
            direction.len(),
            self.params.len(),
            "Mlp::add_scaled: length mismatch"
        );
        for (p, d) in self.params.iter_mut().zip(direction) {
            *p += alpha * d;
        }
    }

    /// Offset in the flat vector where layer `l`'s weights start (its bias follows them).
    fn layer_offset(&self, l: usize) -> usize {
        (0..l)
            .map(|k| (self.sizes[k] + 1) * self.sizes[k + 1])
            .sum()
    }

    /// Layer `l`'s weight matrix `W_l`, `sizes[l] × sizes[l+1]`.
    pub fn weight(&self, l: usize) -> MatRef<'_, f32> {
        let off = self.layer_offset(l);
        view(&self.params[off..], self.sizes[l], self.sizes[l + 1])
    }

    /// Layer `l`'s bias `b_l`, length `sizes[l+1]`.
    pub fn bias(&self, l: usize) -> &[f32] {
        let off = self.layer_offset(l) + self.sizes[l] * self.sizes[l + 1];
        &self.params[off..off + self.sizes[l + 1]]
    }

    /// Batched forward pass: returns the output (`x.nrows() × output_dim`), kept in `cache`
    /// together with everything [`Mlp::backward`] and [`Mlp::jvp`] need.
    ///
    /// # Panics
    /// If `x.ncols() != self.input_dim()`.
    pub fn forward<'c>(&self, x: MatRef<'_, f32>, cache: &'c mut MlpCache) -> MatRef<'c, f32> {
        assert_eq!(
            x.ncols(),
            self.input_dim(),
            "Mlp::forward: input has the wrong width"
        );
        let n = x.nrows();
        cache.prepare(&self.sizes, n);
        copy_to_col_major(x, &mut cache.acts[0]);
        if n == 0 {
            return cache.output();
        }
        let layers = self.num_layers();
        let mut off = 0;
        for l in 0..layers {
            let (fan_in, fan_out) = (self.sizes[l], self.sizes[l + 1]);
            let w = &self.params[off..off + fan_in * fan_out];
            let b = &self.params[off + fan_in * fan_out..off + (fan_in + 1) * fan_out];
            off += (fan_in + 1) * fan_out;
            let (before, after) = cache.acts.split_at_mut(l + 1);
            let input = &before[l];
            let out = &mut after[0];
            if n <= SMALL_BATCH {
                // out[i, j] = x[i, :] · W[:, j]; W's columns are contiguous.
                for i in 0..n {
                    cache.row.clear();
                    cache.row.extend((0..fan_in).map(|k| input[k * n + i]));
                    for (j, wj) in w.chunks_exact(fan_in).enumerate() {
                        out[j * n + i] = dot(&cache.row, wj);
                    }
                }
            } else {
                product(
                    view_mut(out, n, fan_out),
                    Accum::Replace,
                    view(input, n, fan_in),
                    view(w, fan_in, fan_out),
                    1.0,
                );
            }
            if l + 1 < layers {
                self.activation.bias_and_apply(out, n, b);
            } else {
                for (col, &bj) in out.chunks_exact_mut(n).zip(b) {
                    for z in col.iter_mut() {
                        *z += bj;
                    }
                }
            }
        }
        cache.output()
    }

    /// Reverse mode (vector-Jacobian product) for the batch of the last [`Mlp::forward`] on
    /// `cache`.
    ///
    /// Given `d_output = dL/dY` (`batch × output_dim`), **adds** `dL/dθ` to `grad` (flat
    /// layout; zero it first for a fresh gradient) and, if `d_input` is given, **writes**
    /// `dL/dX` (`batch × input_dim`) into it. Per layer, from the last:
    /// `dZ = dA ⊙ σ'(A)`, `dW += Xᵀ dZ`, `db += colsum(dZ)`, `dX = dZ Wᵀ`.
    ///
    /// # Panics
    /// If the shapes do not match the network and the cached batch.
    pub fn backward(
        &self,
        cache: &mut MlpCache,
        d_output: MatRef<'_, f32>,
        grad: &mut [f32],
        d_input: Option<MatMut<'_, f32>>,
    ) {
        let n = cache.batch;
        assert_eq!(
            cache.acts.len(),
            self.sizes.len(),
            "Mlp::backward: cache from another net"
        );
        assert_eq!(
            (d_output.nrows(), d_output.ncols()),
            (n, self.output_dim()),
            "Mlp::backward: d_output must be batch × output_dim of the last forward pass"
        );
        assert_eq!(
            grad.len(),
            self.num_params(),
            "Mlp::backward: grad has the wrong length"
        );
        let [delta, next] = &mut cache.scratch;
        copy_to_col_major(d_output, delta);
        let layers = self.num_layers();
        let mut d_input = d_input;
        for l in (0..layers).rev() {
            let (fan_in, fan_out) = (self.sizes[l], self.sizes[l + 1]);
            let off = self.layer_offset(l);
            let dz = &mut delta[..n * fan_out];
            if l + 1 < layers {
                self.activation
                    .mul_derivative_from_output(&cache.acts[l + 1], dz);
            }
            let (g_w, g_rest) = grad[off..].split_at_mut(fan_in * fan_out);
            product(
                view_mut(g_w, fan_in, fan_out),
                Accum::Add,
                view(&cache.acts[l], n, fan_in).transpose(),
                view(dz, n, fan_out),
                1.0,
            );
            for (g, col) in g_rest[..fan_out].iter_mut().zip(dz.chunks_exact(n.max(1))) {
                *g += sum(col);
            }
            let w = view(&self.params[off..], fan_in, fan_out);
            if l > 0 {
                product(
                    view_mut(next, n, fan_in),
                    Accum::Replace,
                    view(dz, n, fan_out),
                    w.transpose(),
                    1.0,
                );
                std::mem::swap(delta, next);
            } else if let Some(dx) = d_input.as_mut() {
                assert_eq!(
                    (dx.nrows(), dx.ncols()),
                    (n, fan_in),
                    "Mlp::backward: d_input shape"
                );
                product(
                    dx.as_mut(),
                    Accum::Replace,
                    view(dz, n, fan_out),
                    w.transpose(),
                    1.0,
                );
            }
        }
    }

    /// Forward mode (Jacobian-vector product) for the batch of the last [`Mlp::forward`] on
    /// `cache`: writes `out = (∂Y/∂θ) · direction` (`batch × output_dim`), the change of the
    /// output along `direction` in flat parameter space.
    ///
    /// Tangents propagate with the forward pass: `dZ = dX W + X dW + 1 dbᵀ`, `dA = σ'(A) ⊙ dZ`,
    /// starting from `dX = 0` at the input.
    ///
    /// # Panics
    /// If `direction.len() != num_params()` or `out` is not `batch × output_dim`.
    pub fn jvp(&self, cache: &mut MlpCache, direction: &[f32], mut out: MatMut<'_, f32>) {
        let n = cache.batch;
        assert_eq!(
            cache.acts.len(),
            self.sizes.len(),
            "Mlp::jvp: cache from another net"
        );
        assert_eq!(
            direction.len(),
            self.num_params(),
            "Mlp::jvp: direction has wrong length"
        );
        assert_eq!(
            (out.nrows(), out.ncols()),
            (n, self.output_dim()),
            "Mlp::jvp: out must be batch × output_dim of the last forward pass"
        );
        let [tangent, next] = &mut cache.scratch;
        let layers = self.num_layers();
        let mut off = 0;
        for l in 0..layers {
            let (fan_in, fan_out) = (self.sizes[l], self.sizes[l + 1]);
            let dw = view(&direction[off..], fan_in, fan_out);
            let db = &direction[off + fan_in * fan_out..off + (fan_in + 1) * fan_out];
            let w = view(&self.params[off..], fan_in, fan_out);
            off += (fan_in + 1) * fan_out;
            let t = &mut next[..n * fan_out];
            product(
                view_mut(t, n, fan_out),
                Accum::Replace,
                view(&cache.acts[l], n, fan_in),
                dw,
                1.0,
            );
            if l > 0 {
                product(
                    view_mut(t, n, fan_out),
                    Accum::Add,
                    view(tangent, n, fan_in),
                    w,
                    1.0,
                );
            }
            for (col, &bj) in t.chunks_exact_mut(n.max(1)).zip(db) {
                for x in col.iter_mut() {
                    *x += bj;
                }
            }
            if l + 1 < layers {
                self.activation
                    .mul_derivative_from_output(&cache.acts[l + 1], t);
            }
            std::mem::swap(tangent, next);
        }
        out.copy_from(view(tangent, n, self.output_dim()));
    }

    /// Forward pass with temporary caches, returning an owned output; large batches run as
    /// [`row_blocks`] on rayon's current pool. Allocates; use [`Mlp::forward`] with a kept
    /// [`MlpCache`] in loops over small batches.
    pub fn predict(&self, x: MatRef<'_, f32>) -> faer::Mat<f32> {
        let blocks: Vec<(usize, usize)> = row_blocks(x.nrows()).collect();
        if blocks.len() == 1 {
            let mut cache = MlpCache::new();
            return self.forward(x, &mut cache).to_owned();
        }
        let outputs: Vec<faer::Mat<f32>> = blocks
            .par_iter()
            .map(|&(start, rows)| {
                let mut cache = MlpCache::new();
                self.forward(x.subrows(start, rows), &mut cache).to_owned()
            })
            .collect();
        let mut out = faer::Mat::zeros(x.nrows(), self.output_dim());
        for (&(start, rows), block) in blocks.iter().zip(&outputs) {
            out.as_mut().subrows_mut(start, rows).copy_from(block);
        }
        out
    }

    /// Saves the network to `path` (versioned JSON envelope, kind `"mlp"`; atomic write).
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), NnError> {
        io::save(self, path)
    }

    /// Loads a network saved by [`Mlp::save`], checking version, kind and shapes.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, NnError> {
        io::load(path)
    }
}

/// What `sizes` must be, if it is not.
fn size_rule_broken(sizes: &[usize]) -> Option<&'static str> {
    if sizes.len() < 2 {
        Some("at least an input and an output width")
    } else if sizes.contains(&0) {
        Some("positive layer widths")
    } else {
        None
    }
}

fn check_sizes(sizes: &[usize]) -> Result<(), String> {
    match size_rule_broken(sizes) {
        Some(rule) => Err(format!("layer sizes must be {rule}, got {sizes:?}")),
        None => Ok(()),
    }
}

fn count_params(sizes: &[usize]) -> usize {
    checked_count_params(sizes).expect("Mlp: parameter count overflows usize")
}

/// `None` when the count overflows: sizes read from a file may be anything.
fn checked_count_params(sizes: &[usize]) -> Option<usize> {
    sizes.windows(2).try_fold(0usize, |total, w| {
        w[0].checked_add(1)?.checked_mul(w[1])?.checked_add(total)
    })
}

pub(crate) fn check_finite(name: &str, xs: &[f32]) -> Result<(), String> {
    match xs.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(format!("{name}[{i}] is {} (JSON cannot hold it)", xs[i])),
        None => Ok(()),
    }
}

impl Persist for Mlp {
    const KIND: &'static str = "mlp";

    fn validate(&self) -> Result<(), String> {
        check_sizes(&self.sizes)?;
        let expected = checked_count_params(&self.sizes).ok_or_else(|| {
            format!(
                "layer sizes {:?} need more parameters than can be addressed",
                self.sizes
            )
        })?;
        if self.params.len() != expected {
            return Err(format!(
                "{} parameters, but layer sizes {:?} need {expected}",
                self.params.len(),
                self.sizes
            ));
        }
        check_finite("params", &self.params)
    }
}
