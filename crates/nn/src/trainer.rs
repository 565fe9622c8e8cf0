//! An [`Mlp`] with its Adam state: forward a batch, then descend along an output gradient.
//!
//! Every learned reward (EB-GAIL's auto-encoder, GAIL's discriminator, GCL's cost) trains the
//! same way; only the loss's gradient with respect to the network output differs.

use faer::MatRef;

use crate::{Activation, Adam, AdamConfig, Mlp, MlpCache, MlpConfig};

/// A network trained by Adam, with the scratch one update needs.
#[derive(Clone, Debug)]
pub struct MlpTrainer {
    net: Mlp,
    optimizer: Adam,
    cache: MlpCache,
    grad: Vec<f32>,
}

impl MlpTrainer {
    /// A fresh network of `sizes` (hidden `activation`, linear output) trained with step `lr`.
    pub fn new(sizes: Vec<usize>, activation: Activation, lr: f32, rng: &mut crate::Rng) -> Self {
        let net = Mlp::new(&MlpConfig::new(sizes, activation), rng);
        let optimizer = Adam::new(
            AdamConfig {
                lr,
                ..AdamConfig::default()
            },
            net.num_params(),
        );
        Self {
            grad: vec![0.0; net.num_params()],
            net,
            optimizer,
            cache: MlpCache::new(),
        }
    }

    /// The network, e.g. to `predict` without touching the training cache.
    pub fn net(&self) -> &Mlp {
        &self.net
    }

    /// Forward pass over `x`, kept for the following [`MlpTrainer::descend`].
    pub fn forward(&mut self, x: MatRef<'_, f32>) -> MatRef<'_, f32> {
        self.net.forward(x, &mut self.cache)
    }

    /// One Adam step on the loss whose gradient with respect to the output of the last
    /// [`MlpTrainer::forward`] is `d_output`; the parameters are updated in place.
    pub fn descend(&mut self, d_output: MatRef<'_, f32>) {
        self.grad.fill(0.0);
        self.net
            .backward(&mut self.cache, d_output, &mut self.grad, None);
        self.optimizer.step(self.net.params_mut(), &self.grad);
    }
}
