//! The state-value baseline `V(s)` of GAE, fitted by Adam regression every iteration.
//!
//! GAIL's code fits its value network with a trust-region step of its own; we use minibatch Adam
//! on the TD(lambda) returns, as spinningup and Stable-Baselines3 do, because it is simpler,
//! has no second-order machinery to get wrong, and a few epochs per iteration fit the targets
//! well. The targets are standardised with running statistics (returns of 10 per step over
//! hundreds of steps reach the thousands, which an output layer initialised near 0 would take
//! Adam tens of thousands of steps to reach).

use faer::{Mat, MatRef};
use nn::check::{self, ConfigError};
use nn::{Activation, Adam, AdamConfig, Mlp, MlpCache, MlpConfig, Normalizer, NormalizerConfig};
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

/// How the value function is built and fitted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValueConfig {
    /// Hidden layer widths. Default `[100, 100]` with tanh, the paper's policy architecture.
    pub hidden: Vec<usize>,
    /// Adam step size. Default 1e-3.
    pub lr: f32,
    /// Passes over the batch per iteration. Default 5.
    pub epochs: usize,
    /// Minibatch size. Default 64, the paper's minibatch for every network (Appendix A.2).
    pub minibatch: usize,
}

impl ValueConfig {
    /// Checks every field, naming the first one outside its range.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::widths("hidden", &self.hidden)?;
        check::step_size("lr", self.lr)?;
        check::at_least_one("epochs", self.epochs)?;
        check::at_least_one("minibatch", self.minibatch)
    }
}

impl Default for ValueConfig {
    fn default() -> Self {
        Self {
            hidden: vec![100, 100],
            lr: 1e-3,
            epochs: 5,
            minibatch: 64,
        }
    }
}

/// `V(s) = mean + std * net(s)` with running target statistics.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ValueFunction {
    net: Mlp,
    targets: Normalizer,
    optimizer: Adam,
    config: ValueConfig,
}

impl ValueFunction {
    /// Checks a value function read from a file (a checkpoint) as nn's loader checks its
    /// files: the network's weights fit its sizes and map `obs_dim` inputs to one value, the
    /// targets' statistics are one-dimensional and consistent, the optimiser holds moments of
    /// the network's parameters; every number finite and in its domain.
    ///
    /// # Errors
    /// What is wrong, naming the part.
    pub fn check(&self, obs_dim: usize) -> Result<(), String> {
        use nn::Persist;
        self.net
            .validate()
            .map_err(|e| format!("value network: {e}"))?;
        let (inputs, outputs) = (self.net.input_dim(), self.net.output_dim());
        if (inputs, outputs) != (obs_dim, 1) {
            return Err(format!(
                "value network maps {inputs} inputs to {outputs}, expected {obs_dim} to 1"
            ));
        }
        self.targets
            .validate()
            .map_err(|e| format!("value targets' normaliser: {e}"))?;
        if self.targets.dim() != 1 {
            return Err(format!(
                "value targets' normaliser has {} dimensions, expected 1",
                self.targets.dim()
            ));
        }
        self.optimizer
            .validate()
            .map_err(|e| format!("value optimiser: {e}"))?;
        if self.optimizer.num_params() != self.net.num_params() {
            return Err(format!(
                "value optimiser holds moments of {} parameters, the value network has {}",
                self.optimizer.num_params(),
                self.net.num_params()
            ));
        }
        Ok(())
    }

    /// A fresh value function for `obs_dim` inputs.
    ///
    /// # Panics
    /// If `config` is unusable ([`ValueFunction::try_new`] says why).
    pub fn new(obs_dim: usize, config: &ValueConfig, rng: &mut nn::Rng) -> Self {
        Self::try_new(obs_dim, config, rng).unwrap_or_else(|e| panic!("ValueFunction::new: {e}"))
    }

    /// [`ValueFunction::new`] for a config that may be unusable. Draws nothing from `rng`
    /// when it is.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field ([`ValueConfig::validate`]), or `obs_dim` if 0.
    pub fn try_new(
        obs_dim: usize,
        config: &ValueConfig,
        rng: &mut nn::Rng,
    ) -> Result<Self, ConfigError> {
        check::at_least_one("obs_dim", obs_dim)?;
        config.validate()?;
        let mut sizes = vec![obs_dim];
        sizes.extend_from_slice(&config.hidden);
        sizes.push(1);
        let net = Mlp::try_new(&MlpConfig::new(sizes, Activation::Tanh), rng)?;
        let optimizer = Adam::new(
            AdamConfig {
                lr: config.lr,
                ..AdamConfig::default()
            },
            net.num_params(),
        );
        let targets = Normalizer::new(
            1,
            NormalizerConfig {
                // Targets are not clipped (JSON has no infinity, so the largest finite value).
                clip: f32::MAX,
                min_std: 1e-2,
            },
        );
        Ok(Self {
            net,
            targets,
            optimizer,
            config: config.clone(),
        })
    }

    /// Values of the (already normalised) observations `obs`, one per row.
    pub fn predict(&self, obs: MatRef<'_, f32>) -> Vec<f32> {
        let (mean, std) = self.target_scale();
        let out = self.net.predict(obs);
        (0..obs.nrows())
            .map(|i| (mean + std * f64::from(out[(i, 0)])) as f32)
            .collect()
    }

    fn target_scale(&self) -> (f64, f64) {
        if self.targets.count() == 0.0 {
            (0.0, 1.0)
        } else {
            (self.targets.mean()[0], self.targets.std()[0].max(1e-2))
        }
    }

    /// Fits the network to `targets` (one per row of `obs`) and returns the mean squared error
    /// in target units before fitting (the explained error of last iteration's baseline).
    pub fn fit(&mut self, obs: MatRef<'_, f32>, targets: &[f32], rng: &mut nn::Rng) -> f64 {
        let n = obs.nrows();
        assert_eq!(targets.len(), n, "ValueFunction::fit: one target per row");
        if n == 0 {
            return 0.0;
        }
        let before = {
            let v = self.predict(obs);
            v.iter()
                .zip(targets)
                .map(|(&p, &t)| f64::from(p - t).powi(2))
                .sum::<f64>()
                / n as f64
        };
        self.targets
            .update(Mat::from_fn(n, 1, |i, _| targets[i]).as_ref());
        let (mean, std) = self.target_scale();
        let scaled: Vec<f32> = targets
            .iter()
            .map(|&t| ((f64::from(t) - mean) / std) as f32)
            .collect();

        let mb = self.config.minibatch.max(1).min(n);
        let mut order: Vec<usize> = (0..n).collect();
        let mut grad = vec![0.0f32; self.net.num_params()];
        let mut cache = MlpCache::new();
        let mut x = Mat::<f32>::zeros(mb, obs.ncols());
        let mut d_out = Mat::<f32>::zeros(mb, 1);
        for _ in 0..self.config.epochs {
            order.shuffle(rng);
            for chunk in order.chunks_exact(mb) {
                for (r, &i) in chunk.iter().enumerate() {
                    for j in 0..obs.ncols() {
                        x[(r, j)] = obs[(i, j)];
                    }
                }
                let out = self.net.forward(x.as_ref(), &mut cache);
                // d/dy of mean (y - t)^2 / 2.
                for (r, &i) in chunk.iter().enumerate() {
                    d_out[(r, 0)] = (out[(r, 0)] - scaled[i]) / mb as f32;
                }
                grad.fill(0.0);
                self.net
                    .backward(&mut cache, d_out.as_ref(), &mut grad, None);
                self.optimizer.step(self.net.params_mut(), &grad);
            }
        }
        before
    }
}
