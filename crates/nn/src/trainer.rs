//! An [`Mlp`] with its Adam state: forward a batch, then descend along an output gradient.
//!
//! Every learned reward (EB-GAIL's auto-encoder, GAIL's discriminator, GCL's cost) trains the
//! same way; only the loss's gradient with respect to the network output differs.
//!
//! Large batches (at least [`PARALLEL_MIN_ROWS`] rows) are split into [`CHUNKS`] row blocks
//! ([`row_blocks`]) whose forward and backward passes run on rayon's current thread pool; their
//! gradients are summed in block order. The split depends only on the batch size, so an update gives the
//! same numbers on any number of threads. Smaller batches (the protocol's minibatches of 64
//! per side) take the one-block path.

use faer::{Mat, MatRef};
use rayon::prelude::*;

use serde::{Deserialize, Serialize};

use crate::check::{self, ConfigError};
use crate::io::Persist;
pub use crate::mlp::{CHUNKS, PARALLEL_MIN_ROWS, row_blocks};
use crate::{Activation, Adam, AdamConfig, Mlp, MlpCache, MlpConfig};

/// A network trained by Adam, with the scratch one update needs.
#[derive(Clone, Debug)]
pub struct MlpTrainer {
    net: Mlp,
    optimizer: Adam,
    /// One cache and one gradient per row block (a single one for small batches).
    caches: Vec<MlpCache>,
    grads: Vec<Vec<f32>>,
    /// The row blocks of the last forward pass: (first row, rows).
    blocks: Vec<(usize, usize)>,
    /// The output of a split forward pass, gathered from the blocks.
    output: Mat<f32>,
}

/// What an update changes: the network and its Adam state. A run's checkpoint saves it, and
/// [`MlpTrainer::restore`] puts it back, so training continues as if never stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// The network's weights (and shape).
    pub net: Mlp,
    /// Adam's moments and step count.
    pub optimizer: Adam,
}

impl MlpTrainer {
    /// A fresh network of `sizes` (hidden `activation`, linear output) trained with step `lr`.
    ///
    /// # Panics
    /// If the sizes or `lr` are unusable ([`MlpTrainer::try_new`] says why).
    pub fn new(sizes: Vec<usize>, activation: Activation, lr: f32, rng: &mut crate::Rng) -> Self {
        Self::try_new(sizes, activation, lr, rng).unwrap_or_else(|e| panic!("MlpTrainer::new: {e}"))
    }

    /// [`MlpTrainer::new`] for settings that may be unusable. Draws nothing from `rng` when
    /// they are.
    ///
    /// # Errors
    /// [`ConfigError`] naming `lr` if it is not positive and at most [`check::MAX_STEP_SIZE`], or the network's `sizes`
    /// ([`Mlp::try_new`]).
    pub fn try_new(
        sizes: Vec<usize>,
        activation: Activation,
        lr: f32,
        rng: &mut crate::Rng,
    ) -> Result<Self, ConfigError> {
        check::step_size("lr", lr)?;
        Self::from_net(Mlp::try_new(&MlpConfig::new(sizes, activation), rng)?, lr)
    }

    /// Trains `net` as it is (weights from a file, or set by hand in a test) with step `lr`.
    ///
    /// # Errors
    /// [`ConfigError`] naming `lr` if it is not positive and at most [`check::MAX_STEP_SIZE`].
    pub fn from_net(net: Mlp, lr: f32) -> Result<Self, ConfigError> {
        check::step_size("lr", lr)?;
        let optimizer = Adam::new(
            AdamConfig {
                lr,
                ..AdamConfig::default()
            },
            net.num_params(),
        );
        Ok(Self {
            grads: vec![vec![0.0; net.num_params()]],
            caches: vec![MlpCache::new()],
            blocks: Vec::new(),
            output: Mat::new(),
            net,
            optimizer,
        })
    }

    /// The network and its optimiser as they are now ([`MlpTrainer::restore`]).
    pub fn state(&self) -> TrainerState {
        TrainerState {
            net: self.net.clone(),
            optimizer: self.optimizer.clone(),
        }
    }

    /// Continues from `state`, saved by [`MlpTrainer::state`] of a trainer built the same way.
    ///
    /// # Errors
    /// If `state`'s network has other sizes or activation than this one's, its optimiser is
    /// for another number of parameters, or either is inconsistent (non-finite weights or
    /// moments, say): the message says which. Nothing changes then.
    pub fn restore(&mut self, state: TrainerState) -> Result<(), String> {
        let TrainerState { net, optimizer } = state;
        if net.sizes() != self.net.sizes() || net.activation() != self.net.activation() {
            return Err(format!(
                "the saved network is {:?} {:?}, this one {:?} {:?}",
                net.sizes(),
                net.activation(),
                self.net.sizes(),
                self.net.activation()
            ));
        }
        net.validate().map_err(|e| format!("network: {e}"))?;
        optimizer
            .validate()
            .map_err(|e| format!("optimiser: {e}"))?;
        if optimizer.num_params() != net.num_params() {
            return Err(format!(
                "the optimiser is for {} parameters, the network has {}",
                optimizer.num_params(),
                net.num_params()
            ));
        }
        self.net = net;
        self.optimizer = optimizer;
        Ok(())
    }

    /// The network, e.g. to `predict` without touching the training cache.
    pub fn net(&self) -> &Mlp {
        &self.net
    }

    /// Forward pass over `x`, kept for the following [`MlpTrainer::descend`].
    pub fn forward(&mut self, x: MatRef<'_, f32>) -> MatRef<'_, f32> {
        let n = x.nrows();
        self.blocks.clear();
        self.blocks.extend(row_blocks(n));
        if self.blocks.len() == 1 {
            return self.net.forward(x, &mut self.caches[0]);
        }
        let params = self.net.num_params();
        self.caches.resize_with(self.blocks.len(), MlpCache::new);
        self.grads
            .resize_with(self.blocks.len(), || vec![0.0; params]);
        let net = &self.net;
        self.caches
            .par_iter_mut()
            .zip(&self.blocks)
            .for_each(|(cache, &(start, rows))| {
                net.forward(x.subrows(start, rows), cache);
            });
        self.output.resize_with(n, net.output_dim(), |_, _| 0.0);
        for (cache, &(start, rows)) in self.caches.iter().zip(&self.blocks) {
            self.output
                .as_mut()
                .subrows_mut(start, rows)
                .copy_from(cache.output());
        }
        self.output.as_ref()
    }

    /// One Adam step on the loss whose gradient with respect to the output of the last
    /// [`MlpTrainer::forward`] is `d_output`; the parameters are updated in place.
    pub fn descend(&mut self, d_output: MatRef<'_, f32>) {
        let net = &self.net;
        let blocks = &self.blocks;
        let backward = |((cache, grad), &(start, rows)): ((&mut MlpCache, &mut Vec<f32>), _)| {
            grad.fill(0.0);
            net.backward(cache, d_output.subrows(start, rows), grad, None);
        };
        if blocks.len() == 1 {
            backward(((&mut self.caches[0], &mut self.grads[0]), &blocks[0]));
        } else {
            let work = self.caches.par_iter_mut().zip(&mut self.grads).zip(blocks);
            work.for_each(backward);
        }
        // Sum in block order, whatever thread finished first.
        let (first, rest) = self.grads.split_at_mut(1);
        for other in &rest[..blocks.len() - 1] {
            for (g, o) in first[0].iter_mut().zip(other) {
                *g += o;
            }
        }
        self.optimizer.step(self.net.params_mut(), &first[0]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng as _, SeedableRng};

    fn trainer() -> MlpTrainer {
        let mut rng = crate::Rng::seed_from_u64(5);
        MlpTrainer::new(vec![6, 16, 16, 3], Activation::Tanh, 1e-3, &mut rng)
    }

    /// A split batch gives the gradient of the whole batch (up to summation order) and the
    /// same parameters on one thread as on two.
    #[test]
    fn split_batches_descend_like_one_batch_on_any_thread_count() {
        let mut rng = crate::Rng::seed_from_u64(6);
        let n = PARALLEL_MIN_ROWS + 123;
        let x = Mat::from_fn(n, 6, |_, _| rng.random_range(-1.0f32..1.0));
        let d = Mat::from_fn(n, 3, |_, _| rng.random_range(-1.0f32..1.0) / n as f32);

        // The reference: one cache, one gradient.
        let reference = trainer();
        let mut cache = MlpCache::new();
        let y_ref = reference.net.forward(x.as_ref(), &mut cache).to_owned();
        let mut g_ref = vec![0.0f32; reference.net.num_params()];
        reference
            .net
            .backward(&mut cache, d.as_ref(), &mut g_ref, None);

        let mut params = Vec::new();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut t = trainer();
            pool.install(|| {
                let y = t.forward(x.as_ref()).to_owned();
                assert_eq!(t.blocks.len(), CHUNKS);
                assert_eq!(y, y_ref, "row blocks compute the same rows");
                t.descend(d.as_ref());
            });
            let summed = &t.grads[0];
            for (k, (a, b)) in summed.iter().zip(&g_ref).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                    "gradient {k}: split {a}, whole {b}"
                );
            }
            params.push(t.net.params());
        }
        assert_eq!(params[0], params[1], "bitwise the same on 1 and 2 threads");
    }

    /// A trainer restored from another's state (through JSON) descends exactly as the one it
    /// was saved from; a state of another shape is refused and changes nothing.
    #[test]
    fn a_restored_trainer_continues_bit_for_bit() {
        let mut rng = crate::Rng::seed_from_u64(8);
        let x = Mat::from_fn(32, 6, |_, _| rng.random_range(-1.0f32..1.0));
        let d = Mat::from_fn(32, 3, |_, _| rng.random_range(-1.0f32..1.0) / 32.0);
        let step = |t: &mut MlpTrainer| {
            t.forward(x.as_ref());
            t.descend(d.as_ref());
        };
        let mut saved = trainer();
        (0..3).for_each(|_| step(&mut saved));
        let json = serde_json::to_string(&saved.state()).unwrap();
        let mut restored = MlpTrainer::new(
            vec![6, 16, 16, 3],
            Activation::Tanh,
            1e-3,
            &mut crate::Rng::seed_from_u64(99),
        );
        restored
            .restore(serde_json::from_str(&json).unwrap())
            .unwrap();
        (0..2).for_each(|_| {
            step(&mut saved);
            step(&mut restored);
        });
        assert_eq!(restored.state(), saved.state());
        assert_eq!(restored.optimizer.step_count(), 5);

        let mut other = MlpTrainer::new(vec![6, 8, 3], Activation::Tanh, 1e-3, &mut rng);
        let before = other.state();
        let e = other.restore(saved.state()).unwrap_err();
        assert!(
            e.contains("[6, 16, 16, 3]") && e.contains("[6, 8, 3]"),
            "{e}"
        );
        assert_eq!(other.state(), before);
        let mut broken = saved.state();
        broken.optimizer = Adam::new(AdamConfig::default(), 7);
        let e = trainer().restore(broken).unwrap_err();
        assert!(e.contains("for 7 parameters"), "{e}");
    }
}
