//! Energy-Based Generative Adversarial Imitation Learning (EB-GAIL).
//!
//! The discriminator is an auto-encoder whose reconstruction error is an energy (eq. 4):
//! `D(x) = ||Dec(Enc(x)) - x||` on normalised state-action pairs `x = (s, a)`. It is trained to
//! give expert pairs low energy and to push policy pairs above a margin `m` (eq. 2):
//! `L_D = D(x_E) + [m - D(x_pi)]^+`. The policy maximises a reward that falls with `D` (eq. 3's
//! `r = -D`, or a shifted form, below) with TRPO. This crate supplies only the energy model,
//! [`EnergyModel`]; the loop is the adversarial driver of the `imitation` crate, shared with GAIL
//! and GCL.
//!
//! ## Algorithm 1 in code
//! 1. *For `i = 0..N`*: the harness calls
//!    [`Learner::train_iteration`](imitation::Learner::train_iteration) of an [`EbGail`] (built
//!    by [`ebgail`]) until the environment budget is spent.
//! 2. *Sample trajectories `tau_i ~ pi_theta_i`*: [`trpo::collect`], `steps_per_iteration`
//!    steps over the environment copies, inside `train_iteration`.
//! 3. *Sample `chi_i ~ tau_i` and `chi_E ~ pi_E` with the same batch size*: the driver draws
//!    [`AdversarialConfig::minibatch`] rows per side, from the batch and from the thinned expert
//!    pairs ([`AdversarialConfig::expert_thinning`]), into a [`RewardBatch`];
//!    [`AdversarialConfig::reward_updates`] times per iteration, each followed by step 4.
//! 4. *Update `w` along the gradient of the margin loss*: [`RewardModel::update`] of the
//!    [`EnergyModel`], one Adam step on `L_D` along the gradient derived by hand in
//!    [`EnergyModel::margin_loss_gradient`].
//! 5. *A TRPO step on the reward `-D`, objective `E[-D] - lambda H(pi)`*: the batch is
//!    relabelled by [`RewardModel::reward`] (the [`RewardForm`]), then
//!    [`trpo::trpo_step_timed`] takes the step. `lambda` is
//!    [`trpo::TrpoConfig::entropy_coef`] (`adversarial.trpo.entropy_coef`), 0 for every
//!    learner.
//!
//! Step 4 of Algorithm 1 writes the two expectations with `chi_i` and `chi_E` exchanged relative
//! to eq. 2; the code follows eq. 2 (expert energy down, policy energy up to the margin), the
//! reading under which the expert's pairs get low energy as section 3.1 says.
//!
//! ## The sign of the reward
//! The paper's `r = -D` is never positive, so on a task that ends on failure (cart-pole, Hopper,
//! ...) every extra step of life costs reward and the policy learns to end episodes early. A
//! positive reward is wrong the other way where ending the episode is the goal (mountain car:
//! the expert terminates at the flag), since it pays the policy to stay out. The default
//! [`RewardForm::Auto`] reads the answer from the demonstrations
//! ([`AdversarialConfig::resolve_auto`]): if most expert episodes terminate, termination is what
//! the expert does and the paper's `-D` is kept ([`RewardMap::Paper`]); otherwise the smooth
//! hinge `softplus(m - D)` ([`RewardMap::SoftHinge`]), never negative and still decreasing in
//! `D`. With absorbing states (`adversarial.absorbing`, see [`imitation::Adversarial`]) the
//! learned energy of the absorbing state decides whether ending pays, and `Auto` takes the
//! smooth hinge whatever the demonstrations do. The measurements behind this are in
//! `docs/defaults.md` and `docs/lab-notes.md`.
//!
//! ## The equilibrium
//! [`equilibrium`] checks Theorem 1 on the energy model alone: fed the expert's pairs on both
//! sides, its margin loss settles at the margin and no lower (`docs/energy.md`).

pub mod equilibrium;

use faer::{Mat, MatRef};
use imitation::{
    Adversarial, AdversarialConfig, LearnerContext, LearnerError, RewardBatch, RewardMaps,
    RewardModel, RewardModelConfig, RewardModelStats,
};
use nn::MlpTrainer;
use nn::check::{self, ConfigError};
use nn::math::{mean, softplus_cut_at_20};
use serde::{Deserialize, Serialize};

/// How the energy becomes the policy's reward.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RewardMap {
    /// `r = -D`, eq. 3 of the paper.
    Paper,
    /// `r = m - D`: eq. 3 shifted by the margin, positive where the policy passes for the expert
    /// (`D < m`). Used by no default.
    Shifted,
    /// `r = [m - D]^+`: the hinge of eq. 2's second term, never negative, so staying alive never
    /// costs reward; but flat (no signal) wherever `D >= m`. Used by no default.
    Hinge,
    /// `r = softplus(m - D) = ln(1 + e^(m - D))`: a smooth hinge. Never negative (alive never
    /// costs reward), about `m - D` near the expert, and still decreasing in `D` far from it,
    /// so the policy is told which of two unlike-the-expert states is less unlike.
    SoftHinge,
}

/// `Auto` is [`RewardMap::Paper`] if most demonstrations end by termination and absorbing
/// states are off, else [`RewardMap::SoftHinge`].
impl RewardMaps for RewardMap {
    const PAYS_FOR_ENDING: RewardMap = RewardMap::Paper;
    const PAYS_FOR_LIVING: RewardMap = RewardMap::SoftHinge;
}

/// EB-GAIL's reward form as its config states it: a [`RewardMap`] or `Auto`.
pub type RewardForm = imitation::RewardForm<RewardMap>;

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
    /// The adversarial loop (minibatch 64 per side, reward-model updates per iteration, expert
    /// thinning, the TRPO step, whose entropy weight is 0).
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

impl RewardModelConfig for EbGailConfig {
    type Map = RewardMap;
    type Model = EnergyModel;
    const LEARNER: &'static str = "ebgail";

    /// The fields [`EnergyModel`] uses.
    fn validate_model(&self) -> Result<(), ConfigError> {
        imitation::check_network(&self.hidden, self.lr)?;
        check::positive("margin", self.margin)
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
    ) -> Result<EnergyModel, ConfigError> {
        EnergyModel::try_new(dim, self, reward, seed)
    }
}

/// The auto-encoder energy `D(x) = ||Dec(Enc(x)) - x||` and its margin-loss training.
pub struct EnergyModel {
    net: MlpTrainer,
    margin: f32,
    form: RewardMap,
    scratch: Scratch,
}

/// Buffers of [`RewardModel::update`], kept so that a step on same-sized batches allocates
/// nothing.
struct Scratch {
    /// The stacked inputs, expert rows first.
    x: Mat<f32>,
    /// `dL_D/dy`, the gradient at the auto-encoder's output.
    d_out: Mat<f32>,
    /// `D` of every row.
    energies: Vec<f32>,
    /// `D^2` of every row, summed in f64.
    sums: Vec<f64>,
    /// `dL_D/dD` of every row.
    weights: Vec<f32>,
}

impl Default for Scratch {
    fn default() -> Self {
        Self {
            x: Mat::new(),
            d_out: Mat::new(),
            energies: Vec::new(),
            sums: Vec::new(),
            weights: Vec::new(),
        }
    }
}

impl EnergyModel {
    /// A fresh auto-encoder for inputs of width `dim` that rewards the policy by `reward`
    /// (`config.reward` resolved; [`ebgail`] resolves it).
    ///
    /// # Panics
    /// If `config` is unusable ([`EnergyModel::try_new`] says why).
    pub fn new(dim: usize, config: &EbGailConfig, reward: RewardMap, seed: u64) -> Self {
        Self::try_new(dim, config, reward, seed).unwrap_or_else(|e| panic!("EnergyModel::new: {e}"))
    }

    /// [`EnergyModel::new`] for a config that may be unusable.
    ///
    /// # Errors
    /// [`ConfigError`] naming `hidden`, `lr` or `margin`, or `dim` if it is 0.
    pub fn try_new(
        dim: usize,
        config: &EbGailConfig,
        reward: RewardMap,
        seed: u64,
    ) -> Result<Self, ConfigError> {
        check::positive("margin", config.margin)?;
        Ok(Self {
            net: imitation::reward_network(dim, &config.hidden, dim, config.lr, seed)?,
            margin: config.margin,
            form: reward,
            scratch: Scratch::default(),
        })
    }

    /// The energy of every row of `x` (eq. 4).
    pub fn energy(&self, x: MatRef<'_, f32>) -> Vec<f32> {
        let y = self.net.net().predict(x);
        let (mut energies, mut sums) = (Vec::new(), Vec::new());
        reconstruction_errors(x, y.as_ref(), &mut energies, &mut sums);
        energies
    }

    /// How the energy becomes the reward.
    pub fn reward_map(&self) -> RewardMap {
        self.form
    }

    /// The margin loss `L_D` of eq. 2 on the rows of `x` (expert rows first, `n_expert` of
    /// them) whose reconstructions are `y`, and its gradient with respect to `y` into `d_out`.
    ///
    /// With `D_i = ||y_i - x_i||`, `dD_i/dy_i = (y_i - x_i) / D_i`, and `dL_D/dD_i` is `+1/n_E`
    /// for an expert row, `-1/n_pi` for a policy row below the margin, 0 for one above it (and
    /// 0 where `D_i = 0`, where the norm has no gradient). Also leaves each row's energy in
    /// `energies`.
    pub fn margin_loss_gradient(
        &self,
        x: MatRef<'_, f32>,
        y: MatRef<'_, f32>,
        n_expert: usize,
        energies: &mut Vec<f32>,
        d_out: &mut Mat<f32>,
    ) -> f64 {
        let (mut sums, mut weights) = (Vec::new(), Vec::new());
        // The helper reads whole columns as slices.
        let (x, y) = (x.to_owned(), y.to_owned());
        margin_loss_gradient(
            x.as_ref(),
            y.as_ref(),
            n_expert,
            self.margin,
            energies,
            &mut sums,
            &mut weights,
            d_out,
        )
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

    /// One Adam step on `L_D = mean D(x_E) + mean [m - D(x_pi)]^+` (eq. 2; Algorithm 1, step
    /// 4), along the gradient of [`EnergyModel::margin_loss_gradient`].
    fn update(&mut self, batch: &RewardBatch<'_>) -> RewardModelStats {
        let ne = batch.expert.nrows();
        let Scratch {
            x,
            d_out,
            energies,
            sums,
            weights,
        } = &mut self.scratch;
        // Both sides in one forward pass: expert rows first.
        batch.stack_into(x);
        let y = self.net.forward(x.as_ref());
        let loss = margin_loss_gradient(
            x.as_ref(),
            y,
            ne,
            self.margin,
            energies,
            sums,
            weights,
            d_out,
        );
        self.net.descend(d_out.as_ref());
        RewardModelStats {
            loss,
            expert_score: mean(&energies[..ne]),
            policy_score: mean(&energies[ne..]),
            ..RewardModelStats::default()
        }
    }

    fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
        let energies = self.energy(inputs);
        match self.form {
            RewardMap::Paper => energies.iter().map(|&d| -d).collect(),
            RewardMap::Shifted => energies.iter().map(|&d| self.margin - d).collect(),
            RewardMap::Hinge => energies
                .iter()
                .map(|&d| (self.margin - d).max(0.0))
                .collect(),
            RewardMap::SoftHinge => energies
                .iter()
                .map(|&d| softplus_cut_at_20(self.margin - d))
                .collect(),
        }
    }

    /// The energy D (eq. 4), the quantity the margin loss pushes down on the expert's pairs
    /// and up to the margin on the policy's.
    fn state(&self) -> Option<nn::TrainerState> {
        Some(self.net.state())
    }

    fn restore(&mut self, state: nn::TrainerState) -> Result<(), String> {
        self.net.restore(state)
    }

    fn score(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
        self.energy(inputs)
    }
}

/// The EB-GAIL learner: the shared adversarial loop around an [`EnergyModel`].
pub type EbGail = Adversarial<EnergyModel>;

/// Builds EB-GAIL for a task, resolving [`RewardForm::Auto`] from the demonstrations.
///
/// # Errors
/// [`LearnerError::Config`] for a setting out of range ([`RewardModelConfig::validate`] names it) or
/// demonstrations without pairs.
pub fn ebgail(config: &EbGailConfig, ctx: &LearnerContext) -> Result<EbGail, LearnerError> {
    imitation::adversarial_learner(config, ctx)
}

/// [`EnergyModel::margin_loss_gradient`] with the buffers of [`Scratch`].
#[allow(clippy::too_many_arguments)]
fn margin_loss_gradient(
    x: MatRef<'_, f32>,
    y: MatRef<'_, f32>,
    ne: usize,
    margin: f32,
    energies: &mut Vec<f32>,
    sums: &mut Vec<f64>,
    weights: &mut Vec<f32>,
    d_out: &mut Mat<f32>,
) -> f64 {
    let (rows, width) = (x.nrows(), x.ncols());
    let np = rows - ne;
    reconstruction_errors(x, y, energies, sums);
    // dL_D/dD per row, and L_D itself.
    let mut loss = 0.0f64;
    weights.clear();
    for (i, &d) in energies.iter().enumerate() {
        let weight = if i < ne {
            loss += f64::from(d) / ne as f64;
            1.0 / ne as f32
        } else if d < margin {
            loss += f64::from(margin - d) / np as f64;
            -1.0 / np as f32
        } else {
            0.0
        };
        weights.push(if d > 0.0 { weight } else { 0.0 });
    }
    // dL_D/dy = dL_D/dD * (y - x) / D, column by column (faer stores columns contiguously).
    d_out.resize_with(rows, width, |_, _| 0.0);
    for j in 0..width {
        let (xj, yj) = (column(x, j), column(y, j));
        let dj = d_out
            .col_mut(j)
            .try_as_col_major_mut()
            .expect("a Mat's columns are contiguous")
            .as_slice_mut();
        for i in 0..rows {
            let weight = weights[i];
            dj[i] = if weight == 0.0 {
                0.0
            } else {
                weight * (yj[i] - xj[i]) / energies[i]
            };
        }
    }
    loss
}

/// `D = ||y - x||` of every row into `out` (`sums` holds `D^2`, summed in f64).
fn reconstruction_errors(
    x: MatRef<'_, f32>,
    y: MatRef<'_, f32>,
    out: &mut Vec<f32>,
    sums: &mut Vec<f64>,
) {
    if x.row_stride() != 1 || y.row_stride() != 1 {
        // Views with strided columns (a transpose, say) are copied into contiguous ones.
        let (x, y) = (x.to_owned(), y.to_owned());
        return reconstruction_errors(x.as_ref(), y.as_ref(), out, sums);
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

#[cfg(test)]
mod tests {
    use super::*;
    use nn::Activation;
    use rand::{Rng, SeedableRng};

    fn batch(rows: usize, dim: usize, shift: f32, seed: u64) -> Mat<f32> {
        let mut rng = nn::Rng::seed_from_u64(seed);
        Mat::from_fn(rows, dim, |_, _| shift + rng.random_range(-1.0f32..1.0))
    }

    fn update(model: &mut EnergyModel, expert: &Mat<f32>, policy: &Mat<f32>) -> RewardModelStats {
        let lp = vec![0.0f32; expert.nrows()];
        model.update(&RewardBatch {
            policy: policy.as_ref(),
            expert: expert.as_ref(),
            policy_log_prob: &lp,
            expert_log_prob: &lp,
            demo_log_prob: None,
            triples: None,
        })
    }

    #[test]
    fn training_lowers_the_margin_loss_and_separates_expert_from_policy() {
        let config = EbGailConfig::for_family(envs_core::TaskFamily::Basic);
        let mut model = EnergyModel::new(6, &config, RewardMap::SoftHinge, 3);
        let expert = batch(64, 6, 0.0, 1);
        let policy = batch(64, 6, 2.0, 2);
        let before = model.loss(expert.as_ref(), policy.as_ref());
        for _ in 0..300 {
            update(&mut model, &expert, &policy);
        }
        let after = model.loss(expert.as_ref(), policy.as_ref());
        assert!(after < 0.5 * before, "loss {before} -> {after}");
        let e = mean(&model.energy(expert.as_ref()));
        let p = mean(&model.energy(policy.as_ref()));
        assert!(
            e < 1.0 && p > 4.0,
            "expert energy {e}, policy energy {p} (margin 5)"
        );
        // Every reward form ranks the pairs the other way round.
        for form in [
            RewardMap::Paper,
            RewardMap::Shifted,
            RewardMap::Hinge,
            RewardMap::SoftHinge,
        ] {
            model.form = form;
            let r_e = mean(&model.reward(expert.as_ref()));
            let r_p = mean(&model.reward(policy.as_ref()));
            assert!(r_e > r_p, "{form:?}: expert {r_e}, policy {r_p}");
        }
    }

    /// An auto-encoder whose weights are all zero reconstructs every row as 0, so its energy is
    /// the norm of the row (eq. 4): 5, 1 and 10 for the rows below. With the margin 5 each
    /// form's reward is worked by hand.
    #[test]
    fn each_reward_form_maps_known_energies_to_its_reward() {
        let mut config = EbGailConfig::for_family(envs_core::TaskFamily::Basic);
        config.hidden = vec![3];
        let zero = nn::Mlp::from_parts(vec![4, 3, 4], Activation::Tanh, vec![0.0; 31]).unwrap();
        let mut model = EnergyModel::new(4, &config, RewardMap::SoftHinge, 0);
        model.net = MlpTrainer::from_net(zero, config.lr).unwrap();
        let x = Mat::from_fn(3, 4, |i, j| {
            [
                [3.0, 4.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, -1.0],
                [0.0, 6.0, 8.0, 0.0],
            ][i][j]
        });
        assert_eq!(model.energy(x.as_ref()), [5.0, 1.0, 10.0]);
        let soft = |v: f64| (1.0 + v.exp()).ln() as f32;
        for (form, want) in [
            (RewardMap::Paper, [-5.0, -1.0, -10.0]),
            (RewardMap::Shifted, [0.0, 4.0, -5.0]),
            (RewardMap::Hinge, [0.0, 4.0, 0.0]),
            (RewardMap::SoftHinge, [soft(0.0), soft(4.0), soft(-5.0)]),
        ] {
            model.form = form;
            let got = model.reward(x.as_ref());
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (g - w).abs() <= 1e-6 * w.abs().max(1.0),
                    "{form:?}: {got:?}"
                );
            }
        }
    }

    /// The loss of eq. 2 in f64, straight from its definition, for the finite differences.
    fn margin_loss(x: &Mat<f32>, y: &Mat<f64>, ne: usize, margin: f64) -> f64 {
        let n = x.nrows();
        let energy = |i: usize| {
            (0..x.ncols())
                .map(|j| (y[(i, j)] - f64::from(x[(i, j)])).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let expert = (0..ne).map(energy).sum::<f64>() / ne as f64;
        let policy = (ne..n).map(|i| (margin - energy(i)).max(0.0)).sum::<f64>() / (n - ne) as f64;
        expert + policy
    }

    /// The hand-derived `dL_D/dy` against central differences of `L_D` itself, over every
    /// output of three expert rows and four policy rows: two below the margin, one above it
    /// (no gradient) and one reconstructed exactly (`D = 0`: the norm has no gradient there,
    /// and central differences of the symmetric `[m - |h|]^+` are 0 too). A sign or a factor of
    /// 2 wrong would give a relative error of 1 or more; the bound is 1e-4.
    /// On the zero auto-encoder, whose energy is each row's norm: the margin loss of eq. 2 worked
    /// by hand; a policy row exactly at the margin adds no gradient, as one above it does not;
    /// and a transposed (row-strided) view is scored like its contiguous copy.
    #[test]
    fn the_margin_loss_by_hand_on_known_energies() {
        let mut config = EbGailConfig::for_family(envs_core::TaskFamily::Basic);
        config.hidden = vec![3];
        assert_eq!(config.margin, 5.0);
        let zero = nn::Mlp::from_parts(vec![2, 3, 2], Activation::Tanh, vec![0.0; 17]).unwrap();
        let mut model = EnergyModel::new(2, &config, RewardMap::SoftHinge, 0);
        model.net = MlpTrainer::from_net(zero, config.lr).unwrap();
        let rows = |r: &[[f32; 2]]| Mat::from_fn(r.len(), 2, |i, j| r[i][j]);
        // Expert energies 1 and 5, policy energies 10, 1 and 5.
        let expert = rows(&[[1.0, 0.0], [3.0, 4.0]]);
        let policy = rows(&[[6.0, 8.0], [0.0, -1.0], [-4.0, 3.0]]);
        // mean(1, 5) + mean([5 - 10]^+, [5 - 1]^+, [5 - 5]^+) = 3 + 4/3.
        let loss = model.loss(expert.as_ref(), policy.as_ref());
        assert!((loss - (3.0 + 4.0 / 3.0)).abs() < 1e-6, "{loss}");
        let both = rows(&[[1.0, 0.0], [3.0, 4.0], [6.0, 8.0], [0.0, -1.0], [-4.0, 3.0]]);
        let (mut energies, mut d_out) = (Vec::new(), Mat::new());
        let y = Mat::<f32>::zeros(5, 2);
        let same =
            model.margin_loss_gradient(both.as_ref(), y.as_ref(), 2, &mut energies, &mut d_out);
        assert!((same - loss).abs() < 1e-6);
        assert_eq!(energies, [1.0, 5.0, 10.0, 1.0, 5.0]);
        let row = |i: usize| [d_out[(i, 0)], d_out[(i, 1)]];
        // Expert rows: (y - x) / D / n_E; the policy row below the margin: -(y - x) / D / n_pi.
        assert_eq!(row(0), [-0.5, 0.0]);
        assert_eq!(row(3), [0.0, -1.0 / 3.0]);
        assert_eq!((row(2), row(4)), ([0.0, 0.0], [0.0, 0.0]));
        let transposed = both.transpose().to_owned();
        assert_eq!(model.energy(transposed.transpose()), energies);
    }

    #[test]
    fn the_margin_loss_gradient_matches_finite_differences() {
        let config = EbGailConfig {
            margin: 1.0,
            ..EbGailConfig::for_family(envs_core::TaskFamily::Basic)
        };
        let model = EnergyModel::new(4, &config, RewardMap::SoftHinge, 0);
        let x = batch(7, 4, 0.0, 5);
        // Reconstruction errors of about 0.2, 0.5 (below the margin) and 2 (above it).
        let scale = [0.2, 0.3, 0.25, 0.2, 0.15, 1.5, 0.0];
        let noise = batch(7, 4, 0.0, 6);
        let y = Mat::from_fn(7, 4, |i, j| x[(i, j)] + scale[i] * noise[(i, j)]);
        let (mut energies, mut d_out) = (Vec::new(), Mat::new());
        let loss = model.margin_loss_gradient(x.as_ref(), y.as_ref(), 3, &mut energies, &mut d_out);
        assert!(
            energies[3] < 1.0 && energies[4] < 1.0 && energies[5] > 1.5,
            "{energies:?}"
        );
        assert_eq!(energies[6], 0.0);
        let y64 = Mat::from_fn(7, 4, |i, j| f64::from(y[(i, j)]));
        assert!((loss - margin_loss(&x, &y64, 3, 1.0)).abs() < 1e-6);
        let h = 1e-4;
        let (mut err, mut norm) = (0.0f64, 0.0f64);
        for i in 0..7 {
            for j in 0..4 {
                let mut plus = y64.clone();
                plus[(i, j)] += h;
                let mut minus = y64.clone();
                minus[(i, j)] -= h;
                let numeric =
                    (margin_loss(&x, &plus, 3, 1.0) - margin_loss(&x, &minus, 3, 1.0)) / (2.0 * h);
                let exact = f64::from(d_out[(i, j)]);
                err += (exact - numeric).powi(2);
                norm += numeric.powi(2);
                if i >= 5 {
                    assert_eq!(exact, 0.0, "row {i} has no gradient");
                }
            }
        }
        let relative = (err / norm).sqrt();
        assert!(relative < 1e-4, "relative error {relative}");
    }

    #[test]
    fn every_field_out_of_range_is_named() {
        let cases: &[(testkit::ConfigEdit<EbGailConfig>, &str)] = &[
            (|c| c.hidden = vec![100, 0], "hidden"),
            (|c| c.lr = 0.0, "lr"),
            (|c| c.lr = f32::NAN, "lr"),
            (|c| c.margin = -1.0, "margin"),
            (|c| c.margin = f32::INFINITY, "margin"),
            (
                |c| c.adversarial.reward_updates = 0,
                "adversarial.reward_updates",
            ),
            (
                |c| c.adversarial.trpo.value.hidden = vec![0],
                "adversarial.trpo.value.hidden",
            ),
        ];
        testkit::assert_bad_configs_name_their_fields(
            &EbGailConfig::for_family(envs_core::TaskFamily::Basic),
            &EbGailConfig::for_family(envs_core::TaskFamily::Locomotion),
            cases,
        );
    }

    /// `Auto` is the default and its two choices are these; the model's name is its learner's.
    #[test]
    fn auto_s_choices_and_the_model_s_name() {
        testkit::assert_auto_choices_and_name(
            &EbGailConfig::for_family(envs_core::TaskFamily::Basic),
            (RewardMap::Paper, RewardMap::SoftHinge),
        );
    }
}
