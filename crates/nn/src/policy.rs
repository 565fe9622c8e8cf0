//! A diagonal Gaussian policy with a state-independent, trained log-std, and the exact Fisher
//! information TRPO needs.
//!
//! `π(a | s) = N(a; μ(s; θ), diag(exp(2 l)))`: the mean `μ` is an [`Mlp`], the log standard
//! deviation `l` is one trained number per action dimension (as in the TRPO and GAIL reference
//! implementations). Flat parameters are `[mean-network params..., l...]`.

use faer::{Mat, MatRef};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::activation::Activation;
use crate::check::{self, ConfigError};
use crate::io::{self, NnError, Persist};
use crate::mlp::{Mlp, MlpCache, MlpConfig, PARALLEL_MIN_ROWS, check_finite};

/// `ln(2π)`.
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// How a [`GaussianPolicy`] chooses actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionMode {
    /// The mean action (the protocol's scoring, and evaluation generally).
    Deterministic,
    /// Samples from the Gaussian (training, and stochastic evaluation).
    Stochastic,
}

/// How to build a [`GaussianPolicy`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaussianPolicyConfig {
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
    /// Hidden widths of the mean network. Default `[100, 100]` (paper, Section 5: "two hidden
    /// layers of 100 units each").
    pub hidden: Vec<usize>,
    /// Hidden activation. Default [`Activation::Tanh`] (paper, Section 5).
    pub activation: Activation,
    /// Initial log-std of every action dimension. Default 0.0 (std 1), as in the TRPO/GAIL
    /// reference code; lower it for tasks whose actions span less than ±1.
    pub init_log_std: f32,
    /// Scale of the mean network's last-layer initial weights. Default 0.01 (OpenAI baselines),
    /// so the initial mean is near 0 and early behaviour is driven by the noise, not by an
    /// arbitrary random mean.
    pub scale_last: f32,
}

impl GaussianPolicyConfig {
    /// The defaults above for the given observation and action widths.
    pub fn new(obs_dim: usize, act_dim: usize) -> Self {
        Self {
            obs_dim,
            act_dim,
            hidden: vec![100, 100],
            activation: Activation::Tanh,
            init_log_std: 0.0,
            scale_last: 0.01,
        }
    }
}

/// Diagonal Gaussian policy; see the [module docs](self).
///
/// Methods without a cache argument allocate a temporary [`MlpCache`]; the `_with` variants
/// reuse yours.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaussianPolicy {
    mean: Mlp,
    log_std: Vec<f32>,
}

impl GaussianPolicy {
    /// A seeded policy (mean network initialised as in [`Mlp::new`]).
    ///
    /// # Panics
    /// If `config` is unusable ([`GaussianPolicy::try_new`] says why).
    pub fn new(config: &GaussianPolicyConfig, rng: &mut crate::Rng) -> Self {
        Self::try_new(config, rng).unwrap_or_else(|e| panic!("GaussianPolicy::new: {e}"))
    }

    /// [`GaussianPolicy::new`] for a config that may be unusable. Draws nothing from `rng`
    /// when it is.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field: `obs_dim`, `act_dim` or a `hidden` width of 0, or a
    /// non-finite `init_log_std` or `scale_last`.
    pub fn try_new(
        config: &GaussianPolicyConfig,
        rng: &mut crate::Rng,
    ) -> Result<Self, ConfigError> {
        check::at_least_one("obs_dim", config.obs_dim)?;
        check::at_least_one("act_dim", config.act_dim)?;
        check::widths("hidden", &config.hidden)?;
        check::finite("init_log_std", config.init_log_std)?;
        check::finite("scale_last", config.scale_last)?;
        let mut sizes = vec![config.obs_dim];
        sizes.extend_from_slice(&config.hidden);
        sizes.push(config.act_dim);
        let mlp_config = MlpConfig {
            sizes,
            activation: config.activation,
            scale_last: config.scale_last,
        };
        Ok(Self {
            mean: Mlp::try_new(&mlp_config, rng)?,
            log_std: vec![config.init_log_std; config.act_dim],
        })
    }

    /// A policy from a mean network and a log-std vector.
    ///
    /// # Errors
    /// [`NnError::Inconsistent`] (empty path) if `log_std.len() != mean.output_dim()`.
    pub fn from_parts(mean: Mlp, log_std: Vec<f32>) -> Result<Self, NnError> {
        let policy = Self { mean, log_std };
        policy.validate().map_err(|what| NnError::Inconsistent {
            path: Default::default(),
            kind: Self::KIND,
            what,
        })?;
        Ok(policy)
    }

    /// The mean network `μ(s; θ)`: use its [`Mlp::jvp`] and [`Mlp::backward`] for Fisher
    /// products.
    pub fn mean_net(&self) -> &Mlp {
        &self.mean
    }

    /// The mean network, mutably.
    pub fn mean_net_mut(&mut self) -> &mut Mlp {
        &mut self.mean
    }

    /// The state-independent log standard deviations, one per action dimension.
    pub fn log_std(&self) -> &[f32] {
        &self.log_std
    }

    /// The log standard deviations, mutably.
    pub fn log_std_mut(&mut self) -> &mut [f32] {
        &mut self.log_std
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.mean.input_dim()
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.log_std.len()
    }

    /// Length of the flat parameter vector: mean-network params then log-std.
    pub fn num_params(&self) -> usize {
        self.mean.num_params() + self.log_std.len()
    }

    /// A copy of the flat parameters `[mean params..., log_std...]`.
    pub fn params(&self) -> Vec<f32> {
        let mut out = vec![0.0; self.num_params()];
        self.copy_params_to(&mut out);
        out
    }

    /// Copies the flat parameters into `out`.
    ///
    /// # Panics
    /// If `out.len() != self.num_params()`.
    pub fn copy_params_to(&self, out: &mut [f32]) {
        assert_eq!(
            out.len(),
            self.num_params(),
            "GaussianPolicy::copy_params_to: length"
        );
        let (m, l) = out.split_at_mut(self.mean.num_params());
        self.mean.copy_params_to(m);
        l.copy_from_slice(&self.log_std);
    }

    /// Replaces the flat parameters.
    ///
    /// # Panics
    /// If `params.len() != self.num_params()`.
    pub fn set_params(&mut self, params: &[f32]) {
        assert_eq!(
            params.len(),
            self.num_params(),
            "GaussianPolicy::set_params: length"
        );
        let (m, l) = params.split_at(self.mean.num_params());
        self.mean.set_params(m);
        self.log_std.copy_from_slice(l);
    }

    /// `params += alpha * direction`.
    ///
    /// # Panics
    /// If `direction.len() != self.num_params()`.
    pub fn add_scaled(&mut self, direction: &[f32], alpha: f32) {
        assert_eq!(
            direction.len(),
            self.num_params(),
            "GaussianPolicy::add_scaled: length"
        );
        let (m, l) = direction.split_at(self.mean.num_params());
        self.mean.add_scaled(m, alpha);
        for (x, d) in self.log_std.iter_mut().zip(l) {
            *x += alpha * d;
        }
    }

    /// Deterministic action `μ(s)` for each row of `obs`.
    pub fn mean_action(&self, obs: MatRef<'_, f32>) -> Mat<f32> {
        self.mean.predict(obs)
    }

    /// [`GaussianPolicy::mean_action`] into a reused cache; the result borrows the cache.
    pub fn mean_action_with<'c>(
        &self,
        obs: MatRef<'_, f32>,
        cache: &'c mut MlpCache,
    ) -> MatRef<'c, f32> {
        self.mean.forward(obs, cache)
    }

    /// One action per row of `obs`: `a = μ(s) + exp(l) ⊙ ε`, `ε ~ N(0, I)`. Noise is drawn row
    /// by row, dimension by dimension, so a seed gives the same actions.
    pub fn sample(&self, obs: MatRef<'_, f32>, rng: &mut crate::Rng) -> Mat<f32> {
        self.sample_with(obs, rng, &mut MlpCache::new())
    }

    /// [`GaussianPolicy::sample`] with a reused cache.
    pub fn sample_with(
        &self,
        obs: MatRef<'_, f32>,
        rng: &mut crate::Rng,
        cache: &mut MlpCache,
    ) -> Mat<f32> {
        let mu = self.mean.forward(obs, cache);
        let std: Vec<f32> = self.log_std.iter().map(|l| l.exp()).collect();
        let mut out = Mat::zeros(mu.nrows(), mu.ncols());
        for i in 0..mu.nrows() {
            for (j, s) in std.iter().enumerate() {
                let eps: f32 = StandardNormal.sample(rng);
                out[(i, j)] = mu[(i, j)] + s * eps;
            }
        }
        out
    }

    /// `log π(a_i | s_i)` for each row: `Σ_j [-½ ((a_ij - μ_ij) / σ_j)² - l_j] - (d/2) ln 2π`
    /// (accumulated in f64).
    pub fn log_prob(&self, obs: MatRef<'_, f32>, acts: MatRef<'_, f32>) -> Vec<f32> {
        self.log_prob_with(obs, acts, &mut MlpCache::new())
    }

    /// [`GaussianPolicy::log_prob`] with a reused cache (a large batch goes through
    /// [`Mlp::predict`]'s row blocks instead, on rayon's current pool).
    ///
    /// # Panics
    /// If `acts` is not `obs.nrows() × act_dim`.
    pub fn log_prob_with(
        &self,
        obs: MatRef<'_, f32>,
        acts: MatRef<'_, f32>,
        cache: &mut MlpCache,
    ) -> Vec<f32> {
        let split;
        let mu = if obs.nrows() >= PARALLEL_MIN_ROWS {
            split = self.mean.predict(obs);
            split.as_ref()
        } else {
            self.mean.forward(obs, cache)
        };
        self.log_prob_of_means(mu, acts)
    }

    /// [`GaussianPolicy::log_prob`] from the mean actions `mu` this policy gives the states
    /// (its mean network's output on them), for a caller that already has them.
    ///
    /// # Panics
    /// If `acts` is not the shape of `mu`.
    pub fn log_prob_of_means(&self, mu: MatRef<'_, f32>, acts: MatRef<'_, f32>) -> Vec<f32> {
        assert_eq!(
            (acts.nrows(), acts.ncols()),
            (mu.nrows(), mu.ncols()),
            "log_prob: acts shape"
        );
        let inv_std: Vec<f64> = self.log_std.iter().map(|&l| (-l as f64).exp()).collect();
        let constant = -self.log_std.iter().map(|&l| l as f64).sum::<f64>()
            - 0.5 * self.act_dim() as f64 * LN_2PI;
        (0..mu.nrows())
            .map(|i| {
                let quad: f64 = (0..mu.ncols())
                    .map(|j| {
                        let z = (acts[(i, j)] as f64 - mu[(i, j)] as f64) * inv_std[j];
                        z * z
                    })
                    .sum();
                (constant - 0.5 * quad) as f32
            })
            .collect()
    }

    /// Differential entropy of the action distribution (the same for every state):
    /// `Σ_j (l_j + ½ ln(2πe))`.
    pub fn entropy(&self) -> f32 {
        let per_dim = 0.5 * (LN_2PI + 1.0);
        self.log_std
            .iter()
            .map(|&l| l as f64 + per_dim)
            .sum::<f64>() as f32
    }

    /// Mean over the rows of `obs` of `KL(self(·|s) || other(·|s))`, in closed form for
    /// diagonal Gaussians: `Σ_j [l2_j - l1_j + (σ1_j² + (μ1_j - μ2_j)²) / (2 σ2_j²) - ½]`.
    pub fn kl(&self, other: &GaussianPolicy, obs: MatRef<'_, f32>) -> f32 {
        assert_eq!(
            self.act_dim(),
            other.act_dim(),
            "kl: policies differ in action width"
        );
        if obs.nrows() == 0 {
            return 0.0;
        }
        let mu1 = self.mean.predict(obs);
        let mu2 = other.mean.predict(obs);
        self.kl_of_means(other, mu1.as_ref(), mu2.as_ref())
    }

    /// [`GaussianPolicy::kl`] from the mean actions of both policies on the same states
    /// (`mu1` this policy's, `mu2` the other's), for a caller that already has them.
    ///
    /// # Panics
    /// If the policies differ in action width or the means in shape.
    pub fn kl_of_means(
        &self,
        other: &GaussianPolicy,
        mu1: MatRef<'_, f32>,
        mu2: MatRef<'_, f32>,
    ) -> f32 {
        assert_eq!(
            self.act_dim(),
            other.act_dim(),
            "kl: policies differ in action width"
        );
        assert_eq!(
            (mu1.nrows(), mu1.ncols()),
            (mu2.nrows(), mu2.ncols()),
            "kl: means differ in shape"
        );
        let n = mu1.nrows();
        if n == 0 {
            return 0.0;
        }
        let mut total = 0.0f64;
        for j in 0..self.act_dim() {
            let (l1, l2) = (self.log_std[j] as f64, other.log_std[j] as f64);
            let inv_2var2 = 0.5 * (-2.0 * l2).exp();
            let mut sq = 0.0f64;
            for i in 0..n {
                let d = mu1[(i, j)] as f64 - mu2[(i, j)] as f64;
                sq += d * d;
            }
            // σ1²/(2σ2²) - ½ as ½ expm1(2(l1 - l2)): exactly 0 for equal log-stds.
            total += n as f64 * (l2 - l1 + 0.5 * (2.0 * (l1 - l2)).exp_m1()) + sq * inv_2var2;
        }
        (total / n as f64) as f32
    }

    /// **Adds** to `grad` (flat layout, length [`GaussianPolicy::num_params`]) the gradient of
    /// `Σ_i w_i log π(a_i | s_i)` with respect to all parameters, log-std included, and returns
    /// that weighted sum. TRPO's surrogate gradient is this with `w_i = A_i ratio_i / N`.
    ///
    /// Per row: `∂/∂μ_ij = w_i (a_ij - μ_ij) / σ_j²` (back-propagated through the mean
    /// network) and `∂/∂l_j = w_i (((a_ij - μ_ij) / σ_j)² - 1)`.
    ///
    /// # Panics
    /// If the shapes disagree.
    pub fn grad_weighted_log_prob(
        &self,
        obs: MatRef<'_, f32>,
        acts: MatRef<'_, f32>,
        weights: &[f32],
        grad: &mut [f32],
        cache: &mut MlpCache,
    ) -> f64 {
        let n = obs.nrows();
        assert_eq!(
            weights.len(),
            n,
            "grad_weighted_log_prob: one weight per row"
        );
        assert_eq!(
            grad.len(),
            self.num_params(),
            "grad_weighted_log_prob: grad length"
        );
        let mu = self.mean.forward(obs, cache);
        assert_eq!(
            (acts.nrows(), acts.ncols()),
            (n, self.act_dim()),
            "acts shape"
        );
        let mut d_mu = Mat::<f32>::zeros(n, self.act_dim());
        let (g_mean, g_log_std) = grad.split_at_mut(self.mean.num_params());
        let constant = -self.log_std.iter().map(|&l| l as f64).sum::<f64>()
            - 0.5 * self.act_dim() as f64 * LN_2PI;
        let mut objective = constant * weights.iter().map(|&w| w as f64).sum::<f64>();
        for j in 0..self.act_dim() {
            let inv_var = (-2.0 * self.log_std[j] as f64).exp();
            let mut g_l = 0.0f64;
            for i in 0..n {
                let w = weights[i] as f64;
                let diff = acts[(i, j)] as f64 - mu[(i, j)] as f64;
                let z2 = diff * diff * inv_var;
                objective -= 0.5 * w * z2;
                d_mu[(i, j)] = (w * diff * inv_var) as f32;
                g_l += w * (z2 - 1.0);
            }
            g_log_std[j] += g_l as f32;
        }
        self.mean.backward(cache, d_mu.as_ref(), g_mean, None);
        objective
    }

    /// **Adds** to `grad` the gradient, with respect to `self`'s parameters, of the mean over
    /// rows of `KL(old(·|s) || self(·|s))`, and returns that mean KL. TRPO's constraint;
    /// at `self == old` the gradient is zero.
    ///
    /// Per row: `∂/∂μ_j = (μ_j - μ_old_j) / σ_j²` and
    /// `∂/∂l_j = 1 - (σ_old_j² + (μ_old_j - μ_j)²) / σ_j²`, each divided by `N`.
    pub fn grad_kl_from(
        &self,
        old: &GaussianPolicy,
        obs: MatRef<'_, f32>,
        grad: &mut [f32],
        cache: &mut MlpCache,
    ) -> f32 {
        let n = obs.nrows();
        assert_eq!(grad.len(), self.num_params(), "grad_kl_from: grad length");
        if n == 0 {
            return 0.0;
        }
        let mu_old = old.mean.predict(obs);
        let mu = self.mean.forward(obs, cache);
        let mut d_mu = Mat::<f32>::zeros(n, self.act_dim());
        let (g_mean, g_log_std) = grad.split_at_mut(self.mean.num_params());
        let inv_n = 1.0 / n as f64;
        let mut kl = 0.0f64;
        for j in 0..self.act_dim() {
            let (l, l_old) = (self.log_std[j] as f64, old.log_std[j] as f64);
            let inv_var = (-2.0 * l).exp();
            // σ_old²/σ² - 1, exactly 0 when the log-stds are equal.
            let var_ratio_m1 = (2.0 * (l_old - l)).exp_m1();
            let mut g_l = 0.0f64;
            for i in 0..n {
                let diff = mu[(i, j)] as f64 - mu_old[(i, j)] as f64;
                let mean_term = diff * diff * inv_var;
                kl += l - l_old + 0.5 * (var_ratio_m1 + mean_term);
                d_mu[(i, j)] = (diff * inv_var * inv_n) as f32;
                g_l -= var_ratio_m1 + mean_term;
            }
            g_log_std[j] += (g_l * inv_n) as f32;
        }
        self.mean.backward(cache, d_mu.as_ref(), g_mean, None);
        (kl * inv_n) as f32
    }

    /// Saves the policy to `path` (versioned JSON envelope, kind `"gaussian_policy"`).
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), NnError> {
        io::save(self, path)
    }

    /// Loads a policy saved by [`GaussianPolicy::save`], checking version, kind and shapes.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, NnError> {
        io::load(path)
    }
}

impl Persist for GaussianPolicy {
    const KIND: &'static str = "gaussian_policy";

    fn validate(&self) -> Result<(), String> {
        self.mean
            .validate()
            .map_err(|e| format!("mean network: {e}"))?;
        if self.log_std.len() != self.mean.output_dim() {
            return Err(format!(
                "{} log-std entries, but the mean network outputs {} actions",
                self.log_std.len(),
                self.mean.output_dim()
            ));
        }
        check_finite("log_std", &self.log_std)
    }
}

/// The exact Fisher information matrix of a [`GaussianPolicy`] (averaged over a batch of
/// states), applied to vectors without forming it: TRPO's `F v` for conjugate gradient.
///
/// For a diagonal Gaussian with mean `μ(s; θ)` and log-std `l`, the Fisher matrix is block
/// diagonal:
///
/// ```text
///        ⎡ E_s[Jᵀ diag(exp(-2 l)) J]    0  ⎤
///   F =  ⎣            0               2 I  ⎦ ,      J = ∂μ(s; θ)/∂θ  (act_dim × |θ|)
/// ```
///
/// (mean block, log-std block; the cross terms vanish because `E[a - μ] = 0`). It equals the
/// Hessian of the mean `KL(π_old || π)` at `π = π_old`. The mean block is computed exactly with
/// one JVP (`u = J v`), a scaling by `exp(-2 l) / N`, and one VJP (`Jᵀ u`). The forward pass
/// over the batch runs once, in [`FisherOperator::new`]; each [`FisherOperator::apply`] costs
/// about two forward passes and no allocation.
#[derive(Debug)]
pub struct FisherOperator<'p> {
    policy: &'p GaussianPolicy,
    damping: f32,
    cache: MlpCache,
    tangent: Mat<f32>,
    /// `exp(-2 l_j) / N` per action dimension.
    scale: Vec<f32>,
}

impl<'p> FisherOperator<'p> {
    /// The operator `v ↦ (F + damping I) v` over the states `obs`. `damping` (TRPO's usual
    /// 0.1) keeps conjugate gradient stable where `F` is nearly singular.
    pub fn new(policy: &'p GaussianPolicy, obs: MatRef<'_, f32>, damping: f32) -> Self {
        let mut cache = MlpCache::new();
        policy.mean.forward(obs, &mut cache);
        let n = obs.nrows().max(1) as f32;
        let scale = policy
            .log_std
            .iter()
            .map(|&l| (-2.0 * l).exp() / n)
            .collect();
        let tangent = Mat::zeros(obs.nrows(), policy.act_dim());
        Self {
            policy,
            damping,
            cache,
            tangent,
            scale,
        }
    }

    /// Length of the vectors the operator acts on ([`GaussianPolicy::num_params`]).
    pub fn dim(&self) -> usize {
        self.policy.num_params()
    }

    /// Writes `(F + damping I) v` into `out`.
    ///
    /// # Panics
    /// If `v` or `out` is not of length [`FisherOperator::dim`].
    pub fn apply(&mut self, v: &[f32], out: &mut [f32]) {
        let net = &self.policy.mean;
        let k = net.num_params();
        assert_eq!(v.len(), self.dim(), "FisherOperator::apply: v length");
        assert_eq!(out.len(), self.dim(), "FisherOperator::apply: out length");
        net.jvp(&mut self.cache, &v[..k], self.tangent.as_mut());
        for (j, &s) in self.scale.iter().enumerate() {
            for x in self.tangent.col_mut(j).iter_mut() {
                *x *= s;
            }
        }
        out.fill(0.0);
        let (o_mean, o_log_std) = out.split_at_mut(k);
        net.backward(&mut self.cache, self.tangent.as_ref(), o_mean, None);
        for (o, &x) in o_log_std.iter_mut().zip(&v[k..]) {
            *o = 2.0 * x;
        }
        for (o, &x) in out.iter_mut().zip(v) {
            *o += self.damping * x;
        }
    }
}

/// `(F + damping I) v` for the states `obs` (see [`FisherOperator`]; build that once instead
/// when applying `F` repeatedly, as conjugate gradient does).
pub fn fisher_vector_product(
    policy: &GaussianPolicy,
    obs: MatRef<'_, f32>,
    v: &[f32],
    damping: f32,
) -> Vec<f32> {
    let mut op = FisherOperator::new(policy, obs, damping);
    let mut out = vec![0.0; v.len()];
    op.apply(v, &mut out);
    out
}
