//! First-order optimisers over flat parameter vectors.
//!
//! Both take `&mut [f32]` parameters and `&[f32]` gradients of the same length (e.g.
//! [`crate::Mlp::params`] layout) and **descend**: to maximise, negate the gradient.

use serde::{Deserialize, Serialize};

use crate::io::{self, NnError, Persist};
use crate::mlp::check_finite;

/// Adam's hyperparameters (Kingma & Ba, 2015). Use as
/// `AdamConfig { lr: 1e-3, ..Default::default() }`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdamConfig {
    /// Step size. Default 1e-3, the paper's discriminator (auto-encoder) learning rate
    /// (Appendix A.2).
    pub lr: f32,
    /// Decay of the first-moment average. Default 0.9.
    pub beta1: f32,
    /// Decay of the second-moment average. Default 0.999.
    pub beta2: f32,
    /// Added to `sqrt(v̂)` to avoid dividing by zero. Default 1e-8.
    pub eps: f32,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// Adam with bias correction. Its state (moments and step count) serialises, so training can
/// resume exactly after [`Adam::save`] / [`Adam::load`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    config: AdamConfig,
    /// First-moment estimate `m`.
    m: Vec<f32>,
    /// Second-moment estimate `v`.
    v: Vec<f32>,
    /// Steps taken so far.
    t: u64,
}

impl Adam {
    /// Fresh state (zero moments, step 0) for `num_params` parameters.
    pub fn new(config: AdamConfig, num_params: usize) -> Self {
        Self {
            config,
            m: vec![0.0; num_params],
            v: vec![0.0; num_params],
            t: 0,
        }
    }

    /// The hyperparameters.
    pub fn config(&self) -> &AdamConfig {
        &self.config
    }

    /// Changes the step size (e.g. a schedule); the moments are kept.
    pub fn set_lr(&mut self, lr: f32) {
        self.config.lr = lr;
    }

    /// Steps taken so far.
    pub fn step_count(&self) -> u64 {
        self.t
    }

    /// Number of parameters this state is for.
    pub fn num_params(&self) -> usize {
        self.m.len()
    }

    /// One step: `t += 1`, `m = β1 m + (1-β1) g`, `v = β2 v + (1-β2) g²`,
    /// `p -= lr · m̂ / (sqrt(v̂) + eps)` with `m̂ = m / (1-β1ᵗ)`, `v̂ = v / (1-β2ᵗ)`.
    ///
    /// # Panics
    /// If `params` or `grads` is not of length [`Adam::num_params`].
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        assert_eq!(params.len(), self.m.len(), "Adam::step: params length");
        assert_eq!(grads.len(), self.m.len(), "Adam::step: grads length");
        self.t += 1;
        let AdamConfig {
            lr,
            beta1,
            beta2,
            eps,
        } = self.config;
        // Bias corrections in f64: 1 - β2ᵗ is tiny in early steps.
        let t = self.t as i32;
        let c1 = (1.0 / (1.0 - (beta1 as f64).powi(t))) as f32;
        let c2 = (1.0 / (1.0 - (beta2 as f64).powi(t))) as f32;
        for (((p, &g), m), v) in params
            .iter_mut()
            .zip(grads)
            .zip(&mut self.m)
            .zip(&mut self.v)
        {
            *m = beta1 * *m + (1.0 - beta1) * g;
            *v = beta2 * *v + (1.0 - beta2) * g * g;
            *p -= lr * (*m * c1) / ((*v * c2).sqrt() + eps);
        }
    }

    /// Saves the state to `path` (versioned JSON envelope, kind `"adam"`).
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<(), NnError> {
        io::save(self, path)
    }

    /// Loads a state saved by [`Adam::save`].
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, NnError> {
        io::load(path)
    }
}

impl Persist for Adam {
    const KIND: &'static str = "adam";

    fn validate(&self) -> Result<(), String> {
        if self.m.len() != self.v.len() {
            return Err(format!(
                "first moment has {} entries, second moment {}",
                self.m.len(),
                self.v.len()
            ));
        }
        check_finite("m", &self.m)?;
        check_finite("v", &self.v)?;
        let c = &self.config;
        check_finite("config", &[c.lr, c.beta1, c.beta2, c.eps])?;
        // Where `step`'s arithmetic is defined: sqrt(v) of a negative second moment, and the
        // bias correction 1 / (1 - beta^t) at beta = 1, are NaN; `t` is raised to as an i32.
        if let Some(i) = self.v.iter().position(|&v| v < 0.0) {
            return Err(format!("second moment v[{i}] is negative"));
        }
        for (name, beta) in [("beta1", c.beta1), ("beta2", c.beta2)] {
            if !(0.0..1.0).contains(&beta) {
                return Err(format!("{name} is {beta}, must be in [0, 1)"));
            }
        }
        if c.eps <= 0.0 {
            return Err(format!("eps is {}, must be positive", c.eps));
        }
        if c.lr < 0.0 {
            return Err(format!("lr is {}, must be at least 0", c.lr));
        }
        if self.t >= i32::MAX as u64 {
            return Err(format!(
                "{} steps taken, more than the bias correction counts",
                self.t
            ));
        }
        Ok(())
    }
}
