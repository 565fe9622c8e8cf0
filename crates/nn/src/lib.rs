//! Neural networks for ebgail-rs: multilayer perceptrons on faer with exact reverse-mode and
//! forward-mode derivatives, a diagonal Gaussian policy with the exact Fisher-vector product
//! TRPO needs, Adam and SGD over flat parameter vectors, running observation normalisers, and
//! versioned save/load.
//!
//! * [`Mlp`] + [`MlpCache`]: `forward`, then any number of `backward` (VJP) and `jvp` calls.
//!   The EB-GAIL discriminator is an `Mlp` auto-encoder (paper, Section 3.2 and Appendix A.2:
//!   four hidden layers of 100 tanh units), its energy the reconstruction error.
//! * [`GaussianPolicy`], [`FisherOperator`]: the TRPO generator (Section 5: two hidden layers of
//!   100 tanh units).
//! * [`Adam`], [`Normalizer`]; [`math`]: softplus, sigmoid and the mean the reward
//!   models share.
//! * [`io`]: the `{ "format": "ebgail-nn", "version": 1, "kind", "data" }` envelope and
//!   [`NnError`].
//! * [`check`]: range checks of config fields and [`ConfigError`], which names the field; the
//!   `try_new` constructors ([`Mlp::try_new`], [`GaussianPolicy::try_new`],
//!   [`MlpTrainer::try_new`]) return it for settings that come from a file or a flag, and the
//!   panicking `new`s are for sizes the program itself chose.
//!
//! Everything is `f32` and deterministic for a given seed and batch size, whatever the number
//! of threads. Each matrix product runs on one thread (faer with `Par::Seq`); a batch of at
//! least [`mlp::PARALLEL_MIN_ROWS`] rows in [`Mlp::predict`] (which the policy's log-probabilities
//! of a whole TRPO batch use) or in [`MlpTrainer`] is split into row blocks
//! ([`mlp::row_blocks`], a function of the row count alone) that run on rayon's current pool.
//! Batches are matrices with one row per sample.

pub mod activation;
pub mod check;
pub mod io;
pub mod math;
pub mod mlp;
pub mod normalizer;
pub mod optim;
pub mod policy;
pub mod trainer;

pub use activation::{Activation, TANH_APPROX_MAX_ABS_ERROR, tanh_approx, tanh_in_place};
pub use check::ConfigError;
pub use io::{NnError, Persist};
pub use mlp::{Mlp, MlpCache, MlpConfig};
pub use normalizer::{Normalizer, NormalizerConfig, rows_to_mat};
pub use optim::{Adam, AdamConfig};
pub use policy::{
    ActionMode, FisherOperator, GaussianPolicy, GaussianPolicyConfig, fisher_vector_product,
};
pub use trainer::{MlpTrainer, TrainerState};

/// The project-wide random number generator: small, fast, with a stable stream across
/// platforms and rand versions. Seed it with `rand::SeedableRng::seed_from_u64`.
pub type Rng = rand_pcg::Pcg64Mcg;
