//! Energy-Based Generative Adversarial Imitation Learning (EB-GAIL).
//!
//! The discriminator is an auto-encoder whose reconstruction error is an energy (eq. 4):
//! `D(x) = ||Dec(Enc(x)) - x||` on normalised state-action pairs `x = (s, a)`. It is trained to
//! give expert pairs low energy and to push policy pairs above a margin `m` (eq. 2):
//! `L_D = D(x_E) + [m - D(x_pi)]^+`. The policy maximises the reward `r = -D` (eq. 3) with TRPO
//! and an entropy bonus (Algorithm 1, step 5), through the shared adversarial driver of the
//! `imitation` crate: this crate only supplies the energy model.
//!
//! ## The sign of the reward
//! The paper's `r = -D` is never positive, so on a task that ends on failure (cart-pole, Hopper,
//! ...) every extra step of life costs reward and the policy learns to end episodes early.
//! [`RewardForm::Shifted`] pays `m - D` instead: the same ranking of pairs, shifted by the margin
//! so that a pair the discriminator cannot tell from the expert's (`D < m` at the equilibrium of
//! Theorem 2) earns a positive reward. But a positive reward is wrong where ending the episode is
//! the goal (mountain car: the expert terminates at the flag), since it pays the policy to stay
//! out. The default [`RewardForm::Auto`] reads the answer from the demonstrations: if most expert
//! episodes terminate, termination is what the expert does and the paper's `-D` is kept;
//! otherwise the smooth hinge is used. [`RewardForm::Paper`] always keeps `-D`. With absorbing
//! states (`adversarial.absorbing`, see the `imitation` driver) a terminated episode goes on to
//! the horizon in the absorbing state, whose learned energy decides whether ending pays, so
//! every episode is one that does not terminate and `Auto` takes the smooth hinge whatever the
//! demonstrations do.

use faer::{Mat, MatRef};
use imitation::{
    Adversarial, AdversarialConfig, LearnerContext, LearnerError, RewardBatch, RewardModel,
    RewardModelStats,
};
use nn::{Activation, MlpTrainer};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// How the energy becomes the policy's reward.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RewardForm {
    /// [`RewardForm::Paper`] if most demonstrations end by termination and absorbing states
    /// are off, else [`RewardForm::SoftHinge`].
    Auto,
    /// `r = -D`, eq. 3 of the paper.
    Paper,
    /// `r = m - D`: eq. 3 shifted by the margin, positive where the policy passes for the expert.
    Shifted,
    /// `r = [m - D]^+`: the hinge of eq. 2's second term, never negative, so staying alive never
    /// costs reward; but flat (no signal) wherever `D >= m`.
    Hinge,
    /// `r = softplus(m - D) = ln(1 + e^(m - D))`: a smooth hinge. Never negative (alive never
    /// costs reward), about `m - D` near the expert, and still decreasing in `D` far from it,
    /// so the policy is told which of two unlike-the-expert states is less unlike.
    SoftHinge,
}

/// EB-GAIL's hyperparameters; defaults from the paper's Appendix A.2 unless stated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EbGailConfig {
    /// Hidden layers of the auto-encoder. Default four of 100 (tanh).
    pub hidden: Vec<usize>,
    /// Adam step size of the auto-encoder. Default 1e-3.
    pub lr: f32,
    /// The margin `m` of eq. 2. Default 5.
    pub margin: f32,
    /// Reward given to the policy. Default [`RewardForm::Auto`] (see the crate docs).
    pub reward: RewardForm,
    /// The adversarial loop (minibatch 64 per side, TRPO settings, entropy bonus).
    pub adversarial: AdversarialConfig,
}

impl EbGailConfig {
    /// Defaults for a task family.
    pub fn for_family(family: envs_core::TaskFamily) -> Self {
        Self {
            hidden: vec![100; 4],
            lr: 1e-3,
            margin: 5.0,
            reward: RewardForm::Auto,
            adversarial: AdversarialConfig::for_family(family),
        }
    }
}

/// The auto-encoder energy `D(x) = ||Dec(Enc(x)) - x||` and its margin-loss training.
pub struct EnergyModel {
    net: MlpTrainer,
    margin: f32,
    form: RewardForm,
    scratch: Scratch,
}

/// Buffers of [`EnergyModel::update`], kept so that a step on same-sized batches allocates
/// nothing.
struct Scratch {
    x: Mat<f32>,
    d_out: Mat<f32>,
    energies: Vec<f32>,
    sums: Vec<f64>,
}

impl Default for Scratch {
    fn default() -> Self {
        Self {
            x: Mat::new(),
            d_out: Mat::new(),
            energies: Vec::new(),
            sums: Vec::new(),
        }
    }
}

impl EnergyModel {
    /// A fresh auto-encoder for inputs of width `dim`. `config.reward` must be resolved
    /// ([`RewardForm::Auto`] is treated as [`RewardForm::SoftHinge`]; [`ebgail`] resolves it).
    pub fn new(dim: usize, config: &EbGailConfig, seed: u64) -> Self {
        let mut sizes = vec![dim];
        sizes.extend_from_slice(&config.hidden);
        sizes.push(dim);
        let mut rng = nn::Rng::seed_from_u64(seed);
        Self {
            net: MlpTrainer::new(sizes, Activation::Tanh, config.lr, &mut rng),
            margin: config.margin,
            form: config.reward,
            scratch: Scratch::default(),
        }
    }

    /// The energy of every row of `x` (eq. 4).
    pub fn energy(&self, x: MatRef<'_, f32>) -> Vec<f32> {
        let y = self.net.net().predict(x);
        let (mut energies, mut sums) = (Vec::new(), Vec::new());
        reconstruction_errors(x, y.as_ref(), &mut energies, &mut sums);
        energies
    }

    /// How the energy becomes the reward ([`ebgail`] resolves [`RewardForm::Auto`]).
    pub fn reward_form(&self) -> RewardForm {
        self.form
    }

    /// The margin loss of eq. 2 on a pair of batches, without updating (for tests and logs).
    pub fn loss(&self, expert: MatRef<'_, f32>, policy: MatRef<'_, f32>) -> f64 {
        let e = self.energy(expert);
        let p = self.energy(policy);
        mean(&e)
            + p.iter()
                .map(|&d| f64::from((self.margin - d).max(0.0)))
                .sum::<f64>()
                / p.len().max(1) as f64
    }
}

impl RewardModel for EnergyModel {
    fn name(&self) -> &'static str {
        "ebgail"
    }

    /// One Adam step on `L_D = mean D(x_E) + mean [m - D(x_pi)]^+` (Algorithm 1, step 4).
    fn update(&mut self, batch: &RewardBatch<'_>) -> RewardModelStats {
        let (ne, np) = (batch.expert.nrows(), batch.policy.nrows());
        let width = batch.expert.ncols();
        let Scratch {
            x,
            d_out,
            energies,
            sums,
        } = &mut self.scratch;
        // Both sides in one forward pass: expert rows first.
        batch.stack_into(x);
        let y = self.net.forward(x.as_ref());
        reconstruction_errors(x.as_ref(), y, energies, sums);
        // dD/dy = (y - x) / D. Expert rows descend D; policy rows below the margin ascend it.
        // The per-row factor weight / D goes in `sums`, now free.
        let mut loss = 0.0f64;
        for (i, (&d, factor)) in energies.iter().zip(sums.iter_mut()).enumerate() {
            let weight = if i < ne {
                loss += f64::from(d) / ne as f64;
                1.0 / ne as f32
            } else if d < self.margin {
                loss += f64::from(self.margin - d) / np as f64;
                -1.0 / np as f32
            } else {
                0.0
            };
            *factor = f64::from(if weight != 0.0 && d > 0.0 {
                weight
            } else {
                0.0
            });
        }
        d_out.resize_with(ne + np, width, |_, _| 0.0);
        for j in 0..width {
            let (xj, yj) = (column(x.as_ref(), j), column(y, j));
            let dj = d_out
                .col_mut(j)
                .try_as_col_major_mut()
                .expect("a Mat's columns are contiguous")
                .as_slice_mut();
            for i in 0..ne + np {
                let weight = sums[i] as f32;
                dj[i] = if weight == 0.0 {
                    0.0
                } else {
                    weight * (yj[i] - xj[i]) / energies[i]
                };
            }
        }
        self.net.descend(d_out.as_ref());
        RewardModelStats {
            loss,
            expert_score: mean(&energies[..ne]),
            policy_score: mean(&energies[ne..]),
            mean_reward: 0.0,
        }
    }

    fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
        let energies = self.energy(inputs);
        match self.form {
            RewardForm::Paper => energies.iter().map(|&d| -d).collect(),
            RewardForm::Shifted => energies.iter().map(|&d| self.margin - d).collect(),
            RewardForm::Hinge => energies
                .iter()
                .map(|&d| (self.margin - d).max(0.0))
                .collect(),
            RewardForm::SoftHinge | RewardForm::Auto => energies
                .iter()
                .map(|&d| softplus(self.margin - d))
                .collect(),
        }
    }
}

/// The EB-GAIL learner: the shared adversarial loop around an [`EnergyModel`].
pub type EbGail = Adversarial<EnergyModel>;

/// Builds EB-GAIL for a task.
///
/// # Errors
/// [`LearnerError::Config`] for unusable settings (e.g. a non-positive margin).
pub fn ebgail(config: &EbGailConfig, ctx: &LearnerContext) -> Result<EbGail, LearnerError> {
    if !(config.margin > 0.0 && config.margin.is_finite()) {
        return Err(LearnerError::Config {
            learner: "ebgail",
            reason: format!("margin must be positive, got {}", config.margin),
        });
    }
    let mut config = config.clone();
    if config.reward == RewardForm::Auto {
        config.reward = if config.adversarial.auto_reward_pays_for_ending(&ctx.demos) {
            RewardForm::Paper
        } else {
            RewardForm::SoftHinge
        };
    }
    let dim = config.adversarial.reward_input_dim(&ctx.spec);
    let model = EnergyModel::new(dim, &config, envs_core::derive_seed(ctx.seed, 10));
    Adversarial::new(model, config.adversarial, ctx)
}

fn reconstruction_errors(
    x: MatRef<'_, f32>,
    y: MatRef<'_, f32>,
    out: &mut Vec<f32>,
    sums: &mut Vec<f64>,
) {
    if x.row_stride() != 1 || y.row_stride() != 1 {
        return reconstruction_errors(x.to_owned().as_ref(), y.to_owned().as_ref(), out, sums);
    }
    // Column by column: faer stores columns contiguously.
    sums.clear();
    sums.resize(x.nrows(), 0.0);
    for j in 0..x.ncols() {
        let (xj, yj) = (column(x, j), column(y, j));
        for ((s, &a), &b) in sums.iter_mut().zip(xj).zip(yj) {
            *s += f64::from(b - a).powi(2);
        }
    }
    out.clear();
    out.extend(sums.iter().map(|s| s.sqrt() as f32));
}

/// Column `j` of a matrix whose columns are contiguous (every `Mat`, and views of whole
/// columns of one).
fn column<'a>(m: MatRef<'a, f32>, j: usize) -> &'a [f32] {
    m.col(j)
        .try_as_col_major()
        .expect("contiguous columns")
        .as_slice()
}

/// `ln(1 + e^x)`, without overflow for large `x`.
fn softplus(x: f32) -> f32 {
    if x > 20.0 { x } else { x.exp().ln_1p() }
}

fn mean(x: &[f32]) -> f64 {
    x.iter().map(|&v| f64::from(v)).sum::<f64>() / x.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    fn batch(rows: usize, dim: usize, shift: f32, seed: u64) -> Mat<f32> {
        let mut rng = nn::Rng::seed_from_u64(seed);
        Mat::from_fn(rows, dim, |_, _| shift + rng.random_range(-1.0f32..1.0))
    }

    #[test]
    fn training_lowers_the_margin_loss_and_separates_expert_from_policy() {
        let config = EbGailConfig::for_family(envs_core::TaskFamily::Basic);
        let mut model = EnergyModel::new(6, &config, 3);
        let expert = batch(64, 6, 0.0, 1);
        let policy = batch(64, 6, 2.0, 2);
        let before = model.loss(expert.as_ref(), policy.as_ref());
        let lp = vec![0.0f32; 64];
        for _ in 0..300 {
            model.update(&RewardBatch {
                policy: policy.as_ref(),
                expert: expert.as_ref(),
                policy_log_prob: &lp,
                expert_log_prob: &lp,
                demo_log_prob: None,
            });
        }
        let after = model.loss(expert.as_ref(), policy.as_ref());
        assert!(after < 0.5 * before, "loss {before} -> {after}");
        let e = mean(&model.energy(expert.as_ref()));
        let p = mean(&model.energy(policy.as_ref()));
        assert!(
            e < 1.0 && p > 4.0,
            "expert energy {e}, policy energy {p} (margin 5)"
        );
        // Rewards rank the pairs the other way round, in either form.
        let r_e = mean(&model.reward(expert.as_ref()));
        let r_p = mean(&model.reward(policy.as_ref()));
        assert!(r_e > r_p);
        assert!(
            r_e > 0.0,
            "the shifted reward is positive where the energy is below the margin"
        );
    }

    #[test]
    fn the_paper_reward_is_minus_the_energy() {
        let mut config = EbGailConfig::for_family(envs_core::TaskFamily::Basic);
        config.reward = RewardForm::Paper;
        let model = EnergyModel::new(4, &config, 0);
        let x = batch(5, 4, 0.5, 9);
        let energy = model.energy(x.as_ref());
        let reward = model.reward(x.as_ref());
        for (d, r) in energy.iter().zip(&reward) {
            assert!(*d >= 0.0);
            assert_eq!(*r, -*d);
        }
    }
}
