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
//! * [`Adam`], [`Sgd`], [`Normalizer`].
//! * [`io`]: the `{ "format": "ebgail-nn", "version": 1, "kind", "data" }` envelope and
//!   [`NnError`].
//!
//! Everything is `f32`, single-threaded (faer with `Par::Seq`), and deterministic for a given
//! seed and batch size. Batches are matrices with one row per sample.

pub mod activation;
pub mod io;
pub mod mlp;
pub mod normalizer;
pub mod optim;
pub mod policy;
pub mod trainer;

pub use activation::{Activation, TANH_APPROX_MAX_ABS_ERROR, tanh_approx, tanh_in_place};
pub use io::{NnError, Persist};
pub use mlp::{Mlp, MlpCache, MlpConfig};
pub use normalizer::{Normalizer, NormalizerConfig};
pub use optim::{Adam, AdamConfig, Sgd};
pub use policy::{FisherOperator, GaussianPolicy, GaussianPolicyConfig, fisher_vector_product};
pub use trainer::MlpTrainer;

/// The project-wide random number generator: small, fast, with a stable stream across
/// platforms and rand versions. Seed it with `rand::SeedableRng::seed_from_u64`.
pub type Rng = rand_pcg::Pcg64Mcg;
