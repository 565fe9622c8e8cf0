//! Generative Adversarial Imitation Learning (Ho & Ermon 2016), the EB-GAIL paper's main
//! baseline.
//!
//! A logistic discriminator `D(s, a) = sigmoid(z(s, a))` (an MLP of two hidden layers of 100
//! tanh units, the paper's Appendix A.2) is trained by binary cross-entropy to tell policy pairs
//! from expert pairs; the policy maximises a reward derived from `D` with TRPO, through the
//! shared adversarial driver of the `imitation` crate: this crate only supplies the
//! discriminator.
//!
//! ## Sign convention
//! As in GAIL's code, `D` is the probability that a pair came from the **policy**: policy label
//! 1, expert label 0, and the logit is named [`Discriminator::logits_policy_is_high`]. The loss
//! (GAIL's eq. 17 as a minimisation) is
//! `L_D = mean_pi softplus(-z) + mean_E softplus(z)`, halved so that it is the mean binary
//! cross-entropy over the two equally sized batches; computed from logits, it never takes the
//! log of a rounded-off probability.
//!
//! ## The reward and termination
//! The policy wants `D` small (to look like the expert). Two rewards with that ranking:
//! - [`RewardMap::PositiveNegLogD`]: `r = -log D = softplus(-z)`, always positive.
//!   This is what GAIL's code uses. On tasks that end on failure (cart-pole, Hopper, Walker,
//!   ...) a positive reward makes every extra step alive worth something, so the policy learns
//!   to survive (a bias that happens to agree with these tasks' experts).
//! - [`RewardMap::LogOneMinusD`]: `r = log(1 - D) = -softplus(z)`, the minimax objective's own
//!   term, always negative: on a task that ends on failure it teaches the policy to end
//!   episodes early. Right where ending the episode is the goal (mountain car's flag).
//! - [`RewardMap::Logit`]: `r = log(1 - D) - log D = -z`, zero where the discriminator cannot
//!   tell: no sign bias either way (AIRL's reward; `compare --learners gail-logit`).
//! - [`RewardForm::Auto`] (default) picks `LogOneMinusD` when most demonstrations end by
//!   termination and `PositiveNegLogD` otherwise ([`AdversarialConfig::resolve_auto`]), as
//!   GAIL's code chose the sign per task. With absorbing states (`adversarial.absorbing`, see
//!   [`imitation::Adversarial`]) the absorbing state's own `-log D` decides whether ending pays,
//!   and `Auto` picks `PositiveNegLogD` whatever the demonstrations do.
//!
//! On cart-pole the sign does most of the work (any positive reward rewards survival, which is
//! the task); the measurements are in `docs/defaults.md`.
//!
//! The policy step is TRPO's with the entropy weight `adversarial.trpo.entropy_coef` = 0, as in
//! GAIL's code.

use faer::{Mat, MatRef};
use imitation::{
    Adversarial, AdversarialConfig, LearnerContext, LearnerError, RewardBatch, RewardMaps,
    RewardModel, RewardModelConfig, RewardModelStats,
};
use nn::MlpTrainer;
use nn::check::ConfigError;
use nn::math::{sigmoid, softplus};
use serde::{Deserialize, Serialize};

/// How the discriminator's output becomes the policy's reward (see the crate docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RewardMap {
    /// `r = -log D = softplus(-z)`, positive: GAIL's code, survival-friendly.
    PositiveNegLogD,
    /// `r = log(1 - D) = -softplus(z)`, negative: rewards ending episodes early.
    LogOneMinusD,
    /// `r = log(1 - D) - log D = -z`, the logit (AIRL's form): zero where the discriminator
    /// cannot tell, so neither surviving nor ending is paid for itself.
    Logit,
}

/// `Auto` is [`RewardMap::LogOneMinusD`] if most demonstrations end by termination (ending is
/// what the expert does) and absorbing states are off, else [`RewardMap::PositiveNegLogD`];
/// resolved by [`gail`].
impl RewardMaps for RewardMap {
    const PAYS_FOR_ENDING: RewardMap = RewardMap::LogOneMinusD;
    const PAYS_FOR_LIVING: RewardMap = RewardMap::PositiveNegLogD;
}

/// GAIL's reward form as its config states it: a [`RewardMap`] or `Auto`.
pub type RewardForm = imitation::RewardForm<RewardMap>;

/// GAIL's hyperparameters; defaults from the EB-GAIL paper's Appendix A.2 unless stated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GailConfig {
    /// Hidden layers of the discriminator. Default two of 100 (tanh), Appendix A.2.
    pub hidden: Vec<usize>,
    /// Adam step size of the discriminator. Default 1e-3, Appendix A.2.
    pub lr: f32,
    /// Reward given to the policy. Default [`RewardForm::Auto`]: GAIL's code chose the sign per
    /// task; this chooses it from the demonstrations.
    pub reward: RewardForm,
    /// The adversarial loop (minibatch 64 per side, reward-model updates per iteration, expert
    /// thinning, TRPO settings).
    pub adversarial: AdversarialConfig,
}

impl GailConfig {
    /// Defaults for a task family.
    pub fn for_family(family: envs_core::TaskFamily) -> Self {
        Self {
            hidden: vec![100, 100],
            lr: 1e-3,
            reward: RewardForm::Auto,
            adversarial: AdversarialConfig::for_family(family),
        }
    }
}

impl RewardModelConfig for GailConfig {
    type Map = RewardMap;
    type Model = Discriminator;
    const LEARNER: &'static str = "gail";

    /// The fields [`Discriminator`] uses.
    fn validate_model(&self) -> Result<(), ConfigError> {
        imitation::check_network(&self.hidden, self.lr)
    }

    fn adversarial(&self) -> &AdversarialConfig {
        &self.adversarial
    }

    fn reward_form(&self) -> RewardForm {
        self.reward
    }

    fn build_model(
        &self,
        dim: usize,
        reward: RewardMap,
        seed: u64,
    ) -> Result<Discriminator, ConfigError> {
        Discriminator::try_new(dim, self, reward, seed)
    }
}

/// The logistic discriminator and its cross-entropy training.
pub struct Discriminator {
    net: MlpTrainer,
    form: RewardMap,
    /// Buffers of `update` (stacked inputs, output gradient), reused across steps.
    x: Mat<f32>,
    d_z: Mat<f32>,
}

impl Discriminator {
    /// A fresh discriminator for normalised `(s, a)` rows of width `dim` that rewards the
    /// policy by `reward` (`config.reward` resolved; [`gail`] resolves it).
    ///
    /// # Panics
    /// If `config` is unusable ([`Discriminator::try_new`] says why).
    pub fn new(dim: usize, config: &GailConfig, reward: RewardMap, seed: u64) -> Self {
        Self::try_new(dim, config, reward, seed)
            .unwrap_or_else(|e| panic!("Discriminator::new: {e}"))
    }

    /// [`Discriminator::new`] for a config that may be unusable.
    ///
    /// # Errors
    /// [`ConfigError`] naming `hidden` or `lr`, or `dim` if it is 0.
    pub fn try_new(
        dim: usize,
        config: &GailConfig,
        reward: RewardMap,
        seed: u64,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            net: imitation::reward_network(dim, &config.hidden, 1, config.lr, seed)?,
            form: reward,
            x: Mat::new(),
            d_z: Mat::new(),
        })
    }

    /// The logit `z` of every row: high means "this pair came from the policy".
    pub fn logits_policy_is_high(&self, x: MatRef<'_, f32>) -> Vec<f32> {
        let z = self.net.net().predict(x);
        (0..z.nrows()).map(|i| z[(i, 0)]).collect()
    }

    /// How `D` becomes the reward.
    pub fn reward_map(&self) -> RewardMap {
        self.form
    }

    /// `D = sigmoid(z)`, the probability that each row came from the policy.
    pub fn prob_policy(&self, x: MatRef<'_, f32>) -> Vec<f32> {
        self.logits_policy_is_high(x)
            .into_iter()
            .map(sigmoid)
            .collect()
    }

    /// The cross-entropy loss on a pair of batches, without updating (for tests and logs).
    pub fn loss(&self, expert: MatRef<'_, f32>, policy: MatRef<'_, f32>) -> f64 {
        bce_policy_is_one(
            &self.logits_policy_is_high(expert),
            &self.logits_policy_is_high(policy),
        )
    }
}

impl RewardModel for Discriminator {
    fn name(&self) -> &'static str {
        "gail"
    }

    /// One Adam step on `L_D = ½ [mean_pi softplus(-z) + mean_E softplus(z)]`.
    fn update(&mut self, batch: &RewardBatch<'_>) -> RewardModelStats {
        let (ne, np) = (batch.expert.nrows(), batch.policy.nrows());
        batch.stack_into(&mut self.x);
        let z = self.net.forward(self.x.as_ref());
        let (loss_sum, d_sum) = logistic_loss_gradient(z, ne, &mut self.d_z);
        self.net.descend(self.d_z.as_ref());
        let (ne, np) = (ne.max(1) as f64, np.max(1) as f64);
        RewardModelStats {
            // L_D = ½ [mean_pi softplus(-z) + mean_E softplus(z)].
            loss: 0.5 * (loss_sum[1] / np + loss_sum[0] / ne),
            expert_score: d_sum[0] / ne,
            policy_score: d_sum[1] / np,
            ..RewardModelStats::default()
        }
    }

    fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
        let logits = self.logits_policy_is_high(inputs);
        match self.form {
            RewardMap::PositiveNegLogD => logits.iter().map(|&z| softplus(-z)).collect(),
            RewardMap::LogOneMinusD => logits.iter().map(|&z| -softplus(z)).collect(),
            RewardMap::Logit => logits.iter().map(|&z| -z).collect(),
        }
    }

    /// The logit of D ("policy" high): unlike D itself, it does not saturate at 0 and 1 once
    /// the discriminator separates the two sides, so its spread still says by how much.
    fn state(&self) -> Option<nn::TrainerState> {
        Some(self.net.state())
    }

    fn restore(&mut self, state: nn::TrainerState) -> Result<(), String> {
        self.net.restore(state)
    }

    fn score(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
        self.logits_policy_is_high(inputs)
    }
}

/// The GAIL learner: the shared adversarial loop around a [`Discriminator`].
pub type Gail = Adversarial<Discriminator>;

/// Builds GAIL for a task, resolving [`RewardForm::Auto`] from the demonstrations.
///
/// # Errors
/// [`LearnerError::Config`] for a setting out of range ([`RewardModelConfig::validate`] names it) or
/// demonstrations without pairs.
pub fn gail(config: &GailConfig, ctx: &LearnerContext) -> Result<Gail, LearnerError> {
    imitation::adversarial_learner(config, ctx)
}

// ---- math helpers ----------------------------------------------------------------------------

/// `dL_D/dz = ½ (D - label) / side size` of every logit of a stacked batch (expert rows first,
/// `ne` of them; label 1 for the policy, 0 for the expert) into `d_z`, and per side (expert,
/// policy) the sums of the loss terms and of `D`.
///
/// Per row, one exp serves `D = sigmoid(z)` and the loss term `softplus(-z)` (policy) or
/// `softplus(z)` (expert): the same bits as calling [`sigmoid`] and [`softplus`], a third of
/// the calls.
fn logistic_loss_gradient(
    z: MatRef<'_, f32>,
    ne: usize,
    d_z: &mut Mat<f32>,
) -> ([f64; 2], [f64; 2]) {
    let rows = z.nrows();
    let np = rows - ne;
    d_z.resize_with(rows, 1, |_, _| 0.0);
    let (mut loss_sum, mut d_sum) = ([0.0f64; 2], [0.0f64; 2]);
    for i in 0..rows {
        let z = z[(i, 0)];
        let e = (-z.abs()).exp();
        let d = if z >= 0.0 {
            1.0 / (1.0 + e)
        } else {
            e / (1.0 + e)
        };
        let (side, label, n, x) = if i < ne {
            (0, 0.0, ne, z)
        } else {
            (1, 1.0, np, -z)
        };
        loss_sum[side] += f64::from(x.max(0.0) + e.ln_1p());
        d_sum[side] += f64::from(d);
        d_z[(i, 0)] = 0.5 * (d - label) / n as f32;
    }
    (loss_sum, d_sum)
}

/// Mean binary cross-entropy with policy label 1 and expert label 0, from logits:
/// `½ [mean_pi softplus(-z) + mean_E softplus(z)]`.
fn bce_policy_is_one(expert_logits: &[f32], policy_logits: &[f32]) -> f64 {
    let side = |zs: &[f32], sign: f32| {
        zs.iter()
            .map(|&z| f64::from(softplus(sign * z)))
            .sum::<f64>()
            / zs.len().max(1) as f64
    };
    0.5 * (side(policy_logits, -1.0) + side(expert_logits, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use envs_core::TaskFamily;
    use nn::Activation;
    use nn::math::mean;
    use rand::{Rng, SeedableRng};

    /// Expert pairs around +1 in every coordinate, policy pairs around -1.
    fn batches(n: usize, dim: usize, seed: u64) -> (Mat<f32>, Mat<f32>) {
        let mut rng = nn::Rng::seed_from_u64(seed);
        let mut noisy = |c: f32| Mat::from_fn(n, dim, |_, _| c + rng.random_range(-0.8..0.8));
        (noisy(1.0), noisy(-1.0))
    }

    /// The statistics an update reports (computed with one exp per row) are bitwise those of
    /// `loss` and `prob_policy` on the same batch just before the step.
    #[test]
    fn update_reports_the_loss_and_scores_of_its_batch() {
        let config = GailConfig::for_family(TaskFamily::Basic);
        let (expert, policy) = batches(64, 5, 3);
        let mut d = Discriminator::new(5, &config, RewardMap::PositiveNegLogD, 4);
        let logp = vec![0.0f32; 64];
        for _ in 0..20 {
            let loss = d.loss(expert.as_ref(), policy.as_ref());
            let expert_score = mean(&d.prob_policy(expert.as_ref()));
            let policy_score = mean(&d.prob_policy(policy.as_ref()));
            let stats = d.update(&RewardBatch {
                policy: policy.as_ref(),
                expert: expert.as_ref(),
                policy_log_prob: &logp,
                expert_log_prob: &logp,
                demo_log_prob: None,
                triples: None,
            });
            assert_eq!(stats.loss.to_bits(), loss.to_bits());
            assert_eq!(stats.expert_score.to_bits(), expert_score.to_bits());
            assert_eq!(stats.policy_score.to_bits(), policy_score.to_bits());
        }
    }

    #[test]
    fn discriminator_loss_decreases_and_scores_the_policy_higher() {
        let config = GailConfig::for_family(TaskFamily::Basic);
        let (expert, policy) = batches(64, 5, 1);
        let mut d = Discriminator::new(5, &config, RewardMap::PositiveNegLogD, 2);
        let before = d.loss(expert.as_ref(), policy.as_ref());
        let logp = vec![0.0f32; 64];
        let mut stats = RewardModelStats::default();
        for _ in 0..100 {
            stats = d.update(&RewardBatch {
                policy: policy.as_ref(),
                expert: expert.as_ref(),
                policy_log_prob: &logp,
                expert_log_prob: &logp,
                demo_log_prob: None,
                triples: None,
            });
        }
        let after = d.loss(expert.as_ref(), policy.as_ref());
        eprintln!("loss {before} -> {after}, {stats:?}");
        // Measured: 0.92 -> 0.0015 after 100 steps; D(expert) 0.002, D(policy) 0.998.
        assert!(after < 0.1 * before, "loss {before} -> {after}");
        assert!(
            stats.expert_score < 0.1 && stats.policy_score > 0.9,
            "{stats:?}"
        );
        // Every reward form ranks expert-like pairs above policy-like pairs.
        for form in [
            RewardMap::PositiveNegLogD,
            RewardMap::LogOneMinusD,
            RewardMap::Logit,
        ] {
            d.form = form;
            let r_e = mean(&d.reward(expert.as_ref()));
            let r_p = mean(&d.reward(policy.as_ref()));
            assert!(r_e > r_p, "{form:?}: expert {r_e}, policy {r_p}");
        }
    }

    /// A linear discriminator `z = x_0` gives the rows below the logits -3, 0 and 2; each
    /// form's reward and `D` are worked from them in f64.
    #[test]
    fn each_reward_form_maps_known_logits_to_its_reward() {
        let config = GailConfig::for_family(TaskFamily::Basic);
        let net = nn::Mlp::from_parts(vec![2, 1], Activation::Tanh, vec![1.0, 0.0, 0.0]).unwrap();
        let mut d = Discriminator::new(2, &config, RewardMap::PositiveNegLogD, 0);
        d.net = MlpTrainer::from_net(net, config.lr).unwrap();
        let x = Mat::from_fn(3, 2, |i, j| if j == 0 { [-3.0, 0.0, 2.0][i] } else { 5.0 });
        let z = [-3.0f64, 0.0, 2.0];
        let softplus = |v: f64| v.exp().ln_1p();
        let close = |got: Vec<f32>, want: [f64; 3], what: &str| {
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (f64::from(*g) - w).abs() < 1e-6,
                    "{what}: {got:?} vs {want:?}"
                );
            }
        };
        assert_eq!(d.logits_policy_is_high(x.as_ref()), [-3.0, 0.0, 2.0]);
        close(
            d.prob_policy(x.as_ref()),
            z.map(|z| 1.0 / (1.0 + (-z).exp())),
            "D",
        );
        for (form, want) in [
            (RewardMap::PositiveNegLogD, z.map(|z| softplus(-z))),
            (RewardMap::LogOneMinusD, z.map(|z| -softplus(z))),
            (RewardMap::Logit, z.map(|z| -z)),
        ] {
            d.form = form;
            close(d.reward(x.as_ref()), want, &format!("{form:?}"));
        }
    }

    /// `L_D = ½ [mean_pi softplus(-z) + mean_E softplus(z)]` in f64, from its definition.
    fn bce(z: &[f64], ne: usize) -> f64 {
        let softplus = |v: f64| v.max(0.0) + (-v.abs()).exp().ln_1p();
        let expert = z[..ne].iter().map(|&z| softplus(z)).sum::<f64>() / ne as f64;
        let policy = z[ne..].iter().map(|&z| softplus(-z)).sum::<f64>() / (z.len() - ne) as f64;
        0.5 * (expert + policy)
    }

    /// The hand-derived `dL_D/dz` against central differences of `L_D`, on unequal sides (3
    /// expert rows, 5 policy rows) and logits in both tails and near 0. A sign error or a
    /// missing ½ gives a relative error of 1 or more; the bound is 1e-4. The per-side sums are
    /// those of the loss and of `D`.
    #[test]
    fn the_logit_gradient_matches_finite_differences() {
        let z32 = [-4.0f32, 0.3, 2.5, -1.2, 0.0, 0.8, 6.0, -7.5];
        let ne = 3;
        let z = Mat::from_fn(8, 1, |i, _| z32[i]);
        let mut d_z = Mat::new();
        let (loss_sum, d_sum) = logistic_loss_gradient(z.as_ref(), ne, &mut d_z);
        let z64 = z32.map(f64::from);
        let loss = 0.5 * (loss_sum[0] / 3.0 + loss_sum[1] / 5.0);
        assert!((loss - bce(&z64, ne)).abs() < 1e-6);
        let sigmoid = |z: f64| 1.0 / (1.0 + (-z).exp());
        assert!((d_sum[0] - z64[..3].iter().map(|&z| sigmoid(z)).sum::<f64>()).abs() < 1e-6);
        assert!((d_sum[1] - z64[3..].iter().map(|&z| sigmoid(z)).sum::<f64>()).abs() < 1e-6);
        let h = 1e-4;
        let (mut err, mut norm) = (0.0f64, 0.0f64);
        for i in 0..8 {
            let (mut plus, mut minus) = (z64, z64);
            plus[i] += h;
            minus[i] -= h;
            let numeric = (bce(&plus, ne) - bce(&minus, ne)) / (2.0 * h);
            err += (f64::from(d_z[(i, 0)]) - numeric).powi(2);
            norm += numeric.powi(2);
        }
        let relative = (err / norm).sqrt();
        assert!(relative < 1e-4, "relative error {relative}");
    }

    /// The logit reward is the sum of the other two, `-log D + log(1 - D)`, on the same
    /// discriminator (same seed), and changes sign across the batch.
    #[test]
    fn logit_reward_is_the_sum_of_the_two_log_rewards() {
        let with = |reward| {
            let config = GailConfig::for_family(TaskFamily::Basic);
            let (expert, policy) = batches(64, 3, 3);
            let mut d = Discriminator::new(3, &config, reward, 4);
            let logp = vec![0.0f32; 64];
            d.update(&RewardBatch {
                policy: policy.as_ref(),
                expert: expert.as_ref(),
                policy_log_prob: &logp,
                expert_log_prob: &logp,
                demo_log_prob: None,
                triples: None,
            });
            let mut both = expert.clone();
            both.resize_with(128, 3, |i, j| policy[(i - 64, j)]);
            d.reward(both.as_ref())
        };
        let (positive, negative, logit) = (
            with(RewardMap::PositiveNegLogD),
            with(RewardMap::LogOneMinusD),
            with(RewardMap::Logit),
        );
        for i in 0..logit.len() {
            assert!(
                (logit[i] - (positive[i] + negative[i])).abs() < 1e-5,
                "row {i}"
            );
        }
        assert!(logit.iter().any(|&r| r > 0.0) && logit.iter().any(|&r| r < 0.0));
    }

    #[test]
    fn bad_configs_name_the_field() {
        let cases: &[(testkit::ConfigEdit<GailConfig>, &str)] = &[
            (|c| c.lr = f32::NAN, "lr"),
            (|c| c.lr = -1e-3, "lr"),
            (|c| c.hidden = vec![100, 0], "hidden"),
            (|c| c.adversarial.minibatch = 0, "adversarial.minibatch"),
            (
                |c| c.adversarial.trpo.policy_hidden = vec![0],
                "adversarial.trpo.policy_hidden",
            ),
            (
                |c| c.adversarial.trpo.lambda = 2.0,
                "adversarial.trpo.lambda",
            ),
        ];
        testkit::assert_bad_configs_name_their_fields(
            &GailConfig::for_family(envs_core::TaskFamily::Basic),
            &GailConfig::for_family(envs_core::TaskFamily::Locomotion),
            cases,
        );
    }

    /// `Auto` is the default and its two choices are these; the model's name is its learner's.
    #[test]
    fn auto_s_choices_and_the_model_s_name() {
        testkit::assert_auto_choices_and_name(
            &GailConfig::for_family(envs_core::TaskFamily::Basic),
            (RewardMap::LogOneMinusD, RewardMap::PositiveNegLogD),
        );
    }

    /// A form is written as `"Auto"` or its map's name (as the configs of committed runs hold
    /// it), read back the same, and a name that is neither is refused listing both kinds.
    #[test]
    fn a_reward_form_is_written_as_auto_or_its_map_s_name() {
        for (form, text) in [
            (RewardForm::Auto, "\"Auto\""),
            (RewardForm::Fixed(RewardMap::Logit), "\"Logit\""),
            (
                RewardForm::Fixed(RewardMap::PositiveNegLogD),
                "\"PositiveNegLogD\"",
            ),
        ] {
            assert_eq!(serde_json::to_string(&form).unwrap(), text);
            assert_eq!(serde_json::from_str::<RewardForm>(text).unwrap(), form);
        }
        let err = serde_json::from_str::<RewardForm>("\"Logitt\"")
            .unwrap_err()
            .to_string();
        assert!(err.contains("`Logit`") && err.contains("`Auto`"), "{err}");
        assert!(serde_json::from_str::<RewardForm>("3").is_err());
    }
}
