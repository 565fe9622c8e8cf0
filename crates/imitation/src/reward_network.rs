//! What the three reward models (GAIL's discriminator, EB-GAIL's energy, GCL's cost) share
//! besides the adversarial loop: a seeded tanh network over the `(s, a)` rows, and the steps
//! that turn a learner's config into a learner (check it, resolve its `Auto` reward form from
//! the demonstrations, build the model with the run's derived seed, wrap it in the loop). Each
//! reward-model crate keeps only its loss and its reward map.

use nn::check::{self, ConfigError};
use nn::{Activation, MlpTrainer};
use rand::SeedableRng;

use crate::{
    Adversarial, AdversarialConfig, LearnerContext, LearnerError, RewardForm, RewardMaps,
    RewardModel,
};

/// The network of a reward model: `dim` inputs, the `hidden` tanh layers, `outputs` linear
/// outputs (1 for a score, `dim` for EB-GAIL's auto-encoder), trained by Adam with step `lr`,
/// its weights drawn from a generator seeded with `seed`.
///
/// # Errors
/// [`ConfigError`] naming `dim` if it is 0, `hidden` or `lr` ([`check_network`]), or `sizes`
/// if `outputs` is 0 (a model's own constant, not a config field).
pub fn reward_network(
    dim: usize,
    hidden: &[usize],
    outputs: usize,
    lr: f32,
    seed: u64,
) -> Result<MlpTrainer, ConfigError> {
    check::at_least_one("dim", dim)?;
    check_network(hidden, lr)?;
    let sizes = [&[dim][..], hidden, &[outputs]].concat();
    let mut rng = nn::Rng::seed_from_u64(seed);
    MlpTrainer::try_new(sizes, Activation::Tanh, lr, &mut rng)
}

/// Checks a reward network's `hidden` widths and Adam step `lr`, naming the field.
///
/// # Errors
/// [`ConfigError`] naming `hidden` or `lr`.
pub fn check_network(hidden: &[usize], lr: f32) -> Result<(), ConfigError> {
    check::widths("hidden", hidden)?;
    check::step_size("lr", lr)
}

/// The config of a reward model, as the shared builder [`adversarial_learner`] needs it.
pub trait RewardModelConfig {
    /// The ways the model's output becomes the policy's reward.
    type Map: RewardMaps;
    /// The model this config builds.
    type Model: RewardModel;
    /// The learner's name in errors (`gail`, `ebgail`, `gcl`).
    const LEARNER: &'static str;

    /// Checks the model's own fields (not `adversarial.*`), naming the first one out of range.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field.
    fn validate_model(&self) -> Result<(), ConfigError>;

    /// The adversarial loop's settings.
    fn adversarial(&self) -> &AdversarialConfig;

    /// The reward form as configured, which the builder resolves if it is `Auto`.
    fn reward_form(&self) -> RewardForm<Self::Map>;

    /// A fresh model over rows of width `dim` that applies `reward`, its weights seeded with
    /// `seed`.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field that makes it unbuildable.
    fn build_model(
        &self,
        dim: usize,
        reward: Self::Map,
        seed: u64,
    ) -> Result<Self::Model, ConfigError>;

    /// Checks every field, naming the first one outside its range (`adversarial.*` for the
    /// loop's and `adversarial.trpo.*` for the policy step's). The builder calls it; a harness
    /// can call it for every run before a sweep starts.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field.
    fn validate(&self) -> Result<(), ConfigError> {
        self.validate_model()?;
        self.adversarial()
            .validate()
            .map_err(|e| e.within("adversarial"))
    }
}

/// The adversarial learner of `config` for `ctx`, its reward form resolved from the
/// demonstrations ([`AdversarialConfig::resolve_auto`]). The model's weights are seeded with
/// the run seed's derived stream 10.
///
/// # Errors
/// [`LearnerError::Config`] for a setting out of range ([`RewardModelConfig::validate`] names
/// it) or demonstrations without pairs.
pub fn adversarial_learner<C: RewardModelConfig>(
    config: &C,
    ctx: &LearnerContext,
) -> Result<Adversarial<C::Model>, LearnerError> {
    let bad = |e: ConfigError| LearnerError::Config {
        learner: C::LEARNER,
        reason: e.to_string(),
    };
    config.validate().map_err(bad)?;
    let adversarial = config.adversarial();
    let reward = adversarial.resolve_auto(config.reward_form(), &ctx.demos);
    let dim = adversarial.reward_input_dim(&ctx.spec);
    let model = config
        .build_model(dim, reward, envs_core::derive_seed(ctx.seed, 10))
        .map_err(bad)?;
    Adversarial::new(model, adversarial.clone(), ctx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_network_has_the_asked_shape_and_every_bad_width_is_named() {
        let net = reward_network(3, &[8, 4], 2, 1e-3, 0).unwrap();
        // 3*8+8 + 8*4+4 + 4*2+2 weights and biases.
        assert_eq!(net.net().num_params(), 32 + 36 + 10);
        let field = |r: Result<MlpTrainer, ConfigError>| r.unwrap_err().field;
        assert_eq!(field(reward_network(0, &[8], 1, 1e-3, 0)), "dim");
        assert_eq!(field(reward_network(3, &[8, 0], 1, 1e-3, 0)), "hidden");
        assert_eq!(field(reward_network(3, &[8], 1, 0.0, 0)), "lr");
        assert_eq!(field(reward_network(3, &[8], 0, 1e-3, 0)), "sizes");
    }
}
