//! Guided Cost Learning (Finn, Levine & Abbeel 2016) as sample-based maximum-entropy inverse
//! reinforcement learning, the EB-GAIL paper's GCL baseline.
//!
//! Maximum-entropy IRL models expert pairs as `p(x) = exp(-c(x)) / Z` with a learned cost
//! `c(s, a)` (an MLP of two hidden layers of 100 tanh units, output 1). The cost minimises the
//! negative log-likelihood of the demonstrations (Finn et al., eq. 2, per pair):
//! ```text
//! L_cost = mean_{x in expert batch} c(x) + log Z,
//! Z ≈ (1/M) Σ_j exp(-c(x_j)) / q(x_j)          over the union of both batches (M rows)
//! q(x) = ½ π(a|s) + ½ q_demo(a|s)             the "fused" sampling density (Finn et al. 4.1)
//! ```
//! `q_demo` is a fixed estimate of the demonstrations' density: by default
//! ([`DemoDensity::ClonedExpertPairs`]) behavioural cloning's Gaussian policy, fitted to the
//! expert side's pairs before training starts (its standard deviation is the cloning error).
//! The simpler choice, `q_demo = π` ([`DemoDensity::Policy`], so `q = π`), breaks down once
//! actions have a few dimensions: the expert's actions are rare under the policy, so the
//! expert rows' `exp(-c) / q` dwarf the policy rows' and the policy rows get almost no gradient
//! (measured on Hopper in `docs/lab-notes.md`). Including the expert batch in the sum bounds
//! the loss from below (without it the cost of the few policy samples could run to infinity).
//!
//! The gradient with respect to each cost is exact: `+1/B` for each of the `B` expert rows
//! (first term) and `-w_j` for every row of the union (the `log Z` term), with the normalised
//! importance weights `w_j ∝ exp(-c_j - log q_j)`, computed by log-sum-exp in f64.
//!
//! The policy maximises `-c` with TRPO through the shared adversarial driver (Finn et al. use
//! guided policy search; the EB-GAIL paper's comparison trains every learner's policy the same
//! way), with the entropy weight `adversarial.trpo.entropy_coef` = 0. Their policy is
//! re-optimised between cost updates;
//! `adversarial.policy_steps_per_reward_update = k` gives ours k TRPO steps per cost update
//! (default 1, the EB-GAIL paper's alternation).
//!
//! ## The local-constancy regulariser
//! Finn et al. (section 4.2) regularise the cost by how it changes along trajectories. Their
//! `g_lcr` penalises the cost's second difference along each trajectory, so that it changes at
//! a locally constant rate; with [`GclConfig::lcr_weight`] = `w > 0` each update adds
//! ```text
//! w · mean over runs (c(x_{t+1}) - 2 c(x_t) + c(x_{t-1}))²
//! ```
//! over `adversarial.minibatch` runs of three consecutive steps from the policy's batch and as
//! many from the demonstrations ([`imitation::Triples`]), both sides pooled. Default 0 (off, the
//! EB-GAIL paper's GCL). Their `g_mono`, which asks the cost to fall along every demonstration,
//! assumes tasks that approach a goal; the locomotion tasks, whose expert repeats a gait, have
//! no such progress, so it is not offered.
//!
//! ## The logistic form (GAN-GCL)
//! [`CostObjective::Logistic`] trains the same cost network as GAN-GCL does (Finn, Christiano,
//! Abbeel & Levine 2016, "A connection between generative adversarial networks, inverse
//! reinforcement learning, and energy-based models"): as a classifier of expert against policy
//! pairs whose discriminator is `D(x) = exp(-c(x)) / (exp(-c(x)) + π(a|s))`, the cost's model
//! of the expert's density (`exp(-c) / Z`, with `log Z` absorbed into the cost's output bias)
//! against the sampler's. Its logit is `z = -c(x) - log π(a|s)` and the loss is the logistic
//! one, `mean_E softplus(-z) + mean_P softplus(z)`, whose optimum is the max-ent model's but
//! whose gradient needs no partition estimate: `dL/dc = (1 - σ(z)) / B` on expert rows and
//! `-σ(z) / B` on policy rows. The policy's reward is the same map of `c` as above. Off by
//! default (the EB-GAIL paper's GCL is the sample-based form).
//!
//! ## The reward's offset
//! `L_cost` does not change when a constant is added to `c`, so the cost's level is arbitrary
//! and drifts during training. On a task that ends on failure that level decides whether living
//! longer is rewarded: [`RewardMap::BatchShifted`] pays `r = max_batch c - c`,
//! never negative, so every step alive is worth at least zero (survival-friendly, like GAIL's
//! `-log D`). Where ending is the goal (mountain car's flag), the mirror image
//! [`RewardMap::BatchShiftedDown`] pays `r = min_batch c - c`, never positive, so every step
//! costs (like GAIL's `log(1 - D)`). [`RewardMap::NegCost`] pays the raw `-c`. Because the
//! shifts are per batch, [`RewardModel::reward`] of a batch depends on the whole batch, not on
//! each row alone. The default [`RewardForm::Auto`] uses `BatchShiftedDown` when most
//! demonstrations end by termination and `BatchShifted` otherwise
//! ([`AdversarialConfig::resolve_auto`]). With absorbing states (`adversarial.absorbing`, see
//! [`imitation::Adversarial`]) the absorbing state's learned cost decides whether ending pays,
//! and `Auto` takes `BatchShifted` whatever the demonstrations do (the absorbing pair is
//! relabelled with the batch and shares its shift). The measurements behind the default are in
//! `docs/defaults.md` and `docs/lab-notes.md`.

use faer::{Mat, MatRef};
use imitation::{
    Adversarial, AdversarialConfig, LearnerContext, LearnerError, RewardBatch, RewardMaps,
    RewardModel, RewardModelConfig, RewardModelStats,
};
use nn::MlpTrainer;
use nn::check::ConfigError;
use nn::math::mean;
use serde::{Deserialize, Serialize};

/// How the learned cost becomes the policy's reward (see the crate docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RewardMap {
    /// `r = max c - c` over the relabelled batch: the maximum-entropy reward `-c`, shifted to
    /// be non-negative.
    BatchShifted,
    /// `r = min c - c` over the relabelled batch: `-c` shifted to be never positive, so that
    /// every step costs and reaching the goal sooner pays.
    BatchShiftedDown,
    /// `r = -c`, at whatever level the cost network has drifted to.
    NegCost,
}

/// `Auto` is [`RewardMap::BatchShiftedDown`] if most demonstrations end by termination (ending
/// is what the expert does) and absorbing states are off, else [`RewardMap::BatchShifted`];
/// resolved by [`gcl`].
impl RewardMaps for RewardMap {
    const PAYS_FOR_ENDING: RewardMap = RewardMap::BatchShiftedDown;
    const PAYS_FOR_LIVING: RewardMap = RewardMap::BatchShifted;
}

/// GCL's reward form as its config states it: a [`RewardMap`] or `Auto`.
pub type RewardForm = imitation::RewardForm<RewardMap>;

/// What stands for the demonstrations' own density `q_demo(a|s)` in the sampling density
/// `q = ½ π + ½ q_demo` of the importance weights (see the crate docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DemoDensity {
    /// The current policy, `q_demo = π`, so `q = π` for every row.
    Policy,
    /// Behavioural cloning's Gaussian policy, fitted before training starts (with BC's
    /// defaults and the run's seed) to the pairs GCL's expert side holds, the protocol's
    /// subsampled demonstrations, and then fixed. The default: GCL sees no more of the
    /// demonstrations than the other learners.
    ClonedExpertPairs,
    /// As [`DemoDensity::ClonedExpertPairs`], fitted to every demonstration pair: GCL as it
    /// ran before the protocol subsampled BC's data, 20 times the expert side's pairs on
    /// locomotion.
    BehaviouralCloning,
}

/// What the cost network minimises (see the crate docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CostObjective {
    /// The sample-based maximum-entropy negative log-likelihood with its importance-sampled
    /// partition estimate (Finn, Levine & Abbeel 2016, eq. 2): the EB-GAIL paper's GCL.
    #[default]
    MaxEnt,
    /// GAN-GCL's logistic loss with the discriminator `exp(-c) / (exp(-c) + π)`.
    Logistic,
}

impl CostObjective {
    /// Whether this is the default, which run files leave out of a config (so that the
    /// configs recorded before the field existed still describe their runs).
    fn is_max_ent(&self) -> bool {
        *self == CostObjective::MaxEnt
    }
}

/// GCL's hyperparameters; defaults from the EB-GAIL paper's Appendix A.2 unless stated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GclConfig {
    /// Hidden layers of the cost network. Default two of 100 (tanh), as the paper's other
    /// networks (Appendix A.2 gives GCL only its learning rate).
    pub hidden: Vec<usize>,
    /// Adam step size of the cost. Default 1e-3, Appendix A.2.
    pub lr: f32,
    /// Reward given to the policy. Default [`RewardForm::Auto`] (see the crate docs).
    pub reward: RewardForm,
    /// The demonstrations' density in the importance weights. Default
    /// [`DemoDensity::ClonedExpertPairs`] (see the crate docs for why not the policy).
    pub demo_density: DemoDensity,
    /// What the cost minimises. Default [`CostObjective::MaxEnt`].
    #[serde(default, skip_serializing_if = "CostObjective::is_max_ent")]
    pub objective: CostObjective,
    /// Weight of Finn et al.'s local-constancy regulariser (see the crate docs). Default 0,
    /// off; left out of the serialised config while 0, so that earlier runs stay reusable.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lcr_weight: f64,
    /// The adversarial loop (minibatch 64 per side, cost updates per iteration, expert
    /// thinning, TRPO settings).
    pub adversarial: AdversarialConfig,
}

impl GclConfig {
    /// Defaults for a task family.
    pub fn for_family(family: envs_core::TaskFamily) -> Self {
        Self {
            hidden: vec![100, 100],
            lr: 1e-3,
            reward: RewardForm::Auto,
            demo_density: DemoDensity::ClonedExpertPairs,
            objective: CostObjective::MaxEnt,
            lcr_weight: 0.0,
            adversarial: AdversarialConfig::for_family(family),
        }
    }
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// BC's density ([`DemoDensity::ClonedExpertPairs`]) is fitted with BC's defaults, which need
/// no check.
impl RewardModelConfig for GclConfig {
    type Map = RewardMap;
    type Model = CostModel;
    const LEARNER: &'static str = "gcl";

    /// The fields [`CostModel`] uses.
    fn validate_model(&self) -> Result<(), ConfigError> {
        imitation::check_network(&self.hidden, self.lr)?;
        nn::check::non_negative("lcr_weight", self.lcr_weight)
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
    ) -> Result<CostModel, ConfigError> {
        CostModel::try_new(dim, self, reward, seed)
    }
}

/// The cost network `c(s, a)` and its maximum-entropy IRL training.
pub struct CostModel {
    net: MlpTrainer,
    form: RewardMap,
    objective: CostObjective,
    lcr_weight: f64,
    /// Runs of three steps per side for the regulariser, 0 when it is off.
    lcr_runs: usize,
    /// Both sides of the last update, stacked; kept so that same-sized updates do not allocate.
    x: Mat<f32>,
}

impl CostModel {
    /// A fresh cost network for normalised `(s, a)` rows of width `dim` that rewards the policy
    /// by `reward` (`config.reward` resolved; [`gcl`] resolves it).
    ///
    /// # Panics
    /// If `config` is unusable ([`CostModel::try_new`] says why).
    pub fn new(dim: usize, config: &GclConfig, reward: RewardMap, seed: u64) -> Self {
        Self::try_new(dim, config, reward, seed).unwrap_or_else(|e| panic!("CostModel::new: {e}"))
    }

    /// [`CostModel::new`] for a config that may be unusable.
    ///
    /// # Errors
    /// [`ConfigError`] naming `hidden` or `lr`, or `dim` if it is 0.
    pub fn try_new(
        dim: usize,
        config: &GclConfig,
        reward: RewardMap,
        seed: u64,
    ) -> Result<Self, ConfigError> {
        Ok(Self {
            net: imitation::reward_network(dim, &config.hidden, 1, config.lr, seed)?,
            form: reward,
            objective: config.objective,
            lcr_weight: config.lcr_weight,
            lcr_runs: if config.lcr_weight > 0.0 {
                config.adversarial.minibatch
            } else {
                0
            },
            x: Mat::new(),
        })
    }

    /// The cost of every row (low means expert-like).
    pub fn cost(&self, x: MatRef<'_, f32>) -> Vec<f32> {
        let c = self.net.net().predict(x);
        (0..c.nrows()).map(|i| c[(i, 0)]).collect()
    }

    /// How the cost becomes the reward.
    pub fn reward_map(&self) -> RewardMap {
        self.form
    }

    /// The objective's loss on a batch, without updating (for tests and logs).
    pub fn loss(&self, batch: &RewardBatch<'_>) -> f64 {
        let costs = [self.cost(batch.expert), self.cost(batch.policy)].concat();
        self.loss_and_gradient(&costs, batch).0
    }

    /// The loss and `dL/dc` of every row (expert rows first) under the configured objective.
    fn loss_and_gradient(&self, costs: &[f32], batch: &RewardBatch<'_>) -> (f64, Vec<f64>) {
        let ne = batch.expert.nrows();
        match self.objective {
            CostObjective::MaxEnt => {
                let (loss, weights) = max_ent_loss(costs, &fused_log_density(batch), ne);
                // dL/dc_j = [j is expert] / B - w_j.
                let d_c = weights
                    .iter()
                    .enumerate()
                    .map(|(j, &w)| {
                        let first = if j < ne { 1.0 / ne as f64 } else { 0.0 };
                        first - w
                    })
                    .collect();
                (loss, d_c)
            }
            CostObjective::Logistic => {
                let log_pi: Vec<f64> = batch
                    .expert_log_prob
                    .iter()
                    .chain(batch.policy_log_prob)
                    .map(|&l| f64::from(l))
                    .collect();
                logistic_loss(costs, &log_pi, ne)
            }
        }
    }
}

impl RewardModel for CostModel {
    fn name(&self) -> &'static str {
        "gcl"
    }

    /// One Adam step on the objective's loss (`L_cost = mean_E c + log Z` by default; see the
    /// crate docs).
    fn update(&mut self, batch: &RewardBatch<'_>) -> RewardModelStats {
        let (ne, np) = (batch.expert.nrows(), batch.policy.nrows());
        batch.stack_into(&mut self.x);
        let runs = match batch.triples.filter(|_| self.lcr_weight > 0.0) {
            Some(t) => {
                append_rows(&mut self.x, t.expert);
                append_rows(&mut self.x, t.policy);
                [t.expert.nrows() / 3, t.policy.nrows() / 3]
            }
            None => [0, 0],
        };
        let out = self.net.forward(self.x.as_ref());
        let all: Vec<f32> = (0..out.nrows()).map(|i| out[(i, 0)]).collect();
        let costs = &all[..ne + np];
        let (mut loss, mut gradient) = self.loss_and_gradient(costs, batch);
        let (lcr, lcr_gradient) = lcr_loss(&all[ne + np..], runs, self.lcr_weight);
        loss += lcr;
        gradient.extend(lcr_gradient);
        let d_c = Mat::from_fn(gradient.len(), 1, |j, _| gradient[j] as f32);
        self.net.descend(d_c.as_ref());
        RewardModelStats {
            loss,
            expert_score: mean(&costs[..ne]),
            policy_score: mean(&costs[ne..]),
            ..RewardModelStats::default()
        }
    }

    fn triples_per_update(&self) -> usize {
        self.lcr_runs
    }

    fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
        let costs = self.cost(inputs);
        match self.form {
            RewardMap::NegCost => costs.iter().map(|&c| -c).collect(),
            RewardMap::BatchShiftedDown => {
                let bottom = costs.iter().copied().fold(f32::INFINITY, f32::min);
                costs.iter().map(|&c| bottom - c).collect()
            }
            RewardMap::BatchShifted => {
                let top = costs.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                costs.iter().map(|&c| top - c).collect()
            }
        }
    }

    /// The cost itself: the batch-shifted rewards move with every batch, the cost does not.
    fn state(&self) -> Option<nn::TrainerState> {
        Some(self.net.state())
    }

    fn restore(&mut self, state: nn::TrainerState) -> Result<(), String> {
        self.net.restore(state)
    }

    fn score(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
        self.cost(inputs)
    }
}

/// The GCL learner: the shared adversarial loop around a [`CostModel`].
pub type Gcl = Adversarial<CostModel>;

/// Builds GCL for a task, resolving [`RewardForm::Auto`] from the demonstrations and, by
/// default, fitting BC's density to them.
///
/// # Errors
/// [`LearnerError::Config`] for a setting out of range ([`RewardModelConfig::validate`] names it) or
/// demonstrations without pairs (or too few to fit BC's density).
pub fn gcl(config: &GclConfig, ctx: &LearnerContext) -> Result<Gcl, LearnerError> {
    let mut learner = imitation::adversarial_learner(config, ctx)?;
    let subsample = match config.demo_density {
        DemoDensity::Policy => None,
        DemoDensity::ClonedExpertPairs => Some(config.adversarial.expert_thinning),
        DemoDensity::BehaviouralCloning => Some(1),
    };
    if let Some(subsample) = subsample {
        let density = bc::BcConfig {
            subsample,
            ..bc::BcConfig::for_family(ctx.spec.family)
        };
        let cloned = bc::fit(&density, ctx)?;
        learner.set_demo_density(cloned)?;
    }
    Ok(learner)
}

// ---- math helpers ----------------------------------------------------------------------------

/// `log q` of every row of the union (expert rows first): `q = ½ π + ½ q_demo`, in log space,
/// with the batch's demonstration density where it has one and `π` where it does not.
fn fused_log_density(batch: &RewardBatch<'_>) -> Vec<f64> {
    let log_pi = batch.expert_log_prob.iter().chain(batch.policy_log_prob);
    let log_demo = match batch.demo_log_prob {
        Some(demo) => demo.expert.iter().chain(demo.policy),
        None => log_pi.clone(),
    };
    log_pi
        .zip(log_demo)
        .map(|(&log_pi, &log_demo)| {
            log_sum_exp(&[f64::from(log_pi), f64::from(log_demo)]) - std::f64::consts::LN_2
        })
        .collect()
}

/// `L = mean_{j < n_expert} c_j + log((1/M) Σ_j exp(-c_j - log q_j))` and the normalised
/// importance weights `w_j = softmax_j(-c_j - log q_j)`, in f64. Expert rows come first.
pub fn max_ent_loss(costs: &[f32], log_q: &[f64], n_expert: usize) -> (f64, Vec<f64>) {
    assert_eq!(costs.len(), log_q.len(), "max_ent_loss: one log q per cost");
    let m = costs.len();
    let log_w: Vec<f64> = costs
        .iter()
        .zip(log_q)
        .map(|(&c, &lq)| -f64::from(c) - lq)
        .collect();
    let lse = log_sum_exp(&log_w);
    let weights = log_w.iter().map(|&l| (l - lse).exp()).collect();
    let expert_mean =
        costs[..n_expert].iter().map(|&c| f64::from(c)).sum::<f64>() / n_expert.max(1) as f64;
    (expert_mean + lse - (m as f64).ln(), weights)
}

/// GAN-GCL's logistic loss `mean_E softplus(-z) + mean_P softplus(z)` with the logit
/// `z_j = -c_j - log π_j`, and `dL/dc_j`: `(1 - σ(z_j)) / n_E` on the `n_expert` expert rows
/// (first), `-σ(z_j) / n_P` on the policy rows. In f64.
pub fn logistic_loss(costs: &[f32], log_pi: &[f64], n_expert: usize) -> (f64, Vec<f64>) {
    assert_eq!(
        costs.len(),
        log_pi.len(),
        "logistic_loss: one log pi per cost"
    );
    let (ne, np) = (
        n_expert.max(1) as f64,
        (costs.len() - n_expert).max(1) as f64,
    );
    let softplus = |x: f64| x.max(0.0) + (-x.abs()).exp().ln_1p();
    let sigmoid = |x: f64| {
        if x >= 0.0 {
            1.0 / (1.0 + (-x).exp())
        } else {
            let e = x.exp();
            e / (1.0 + e)
        }
    };
    let mut loss = 0.0;
    let gradient = costs
        .iter()
        .zip(log_pi)
        .enumerate()
        .map(|(j, (&c, &lp))| {
            let z = -f64::from(c) - lp;
            if j < n_expert {
                loss += softplus(-z) / ne;
                (1.0 - sigmoid(z)) / ne
            } else {
                loss += softplus(z) / np;
                -sigmoid(z) / np
            }
        })
        .collect();
    (loss, gradient)
}

/// Appends the rows of `rows` to `x` (same width).
fn append_rows(x: &mut Mat<f32>, rows: MatRef<'_, f32>) {
    let top = x.nrows();
    x.resize_with(top + rows.nrows(), x.ncols(), |_, _| 0.0);
    for j in 0..rows.ncols() {
        for i in 0..rows.nrows() {
            x[(top + i, j)] = rows[(i, j)];
        }
    }
}

/// The local-constancy penalty `w · mean_runs (c_next - 2 c_t + c_prev)²` over the costs of
/// `runs[0] + runs[1]` runs of three (each side laid out as [`imitation::Triples`], the sides
/// one after the other), and `dL/dc` of every one of those costs. In f64.
pub fn lcr_loss(costs: &[f32], runs: [usize; 2], weight: f64) -> (f64, Vec<f64>) {
    let total = runs[0] + runs[1];
    assert_eq!(costs.len(), 3 * total, "lcr_loss: three costs per run");
    let mut gradient = vec![0.0; costs.len()];
    if total == 0 {
        return (0.0, gradient);
    }
    let scale = weight / total as f64;
    let mut loss = 0.0;
    let mut side_start = 0;
    for n in runs {
        for i in 0..n {
            let [prev, now, next] = [i, n + i, 2 * n + i].map(|k| side_start + k);
            let d = f64::from(costs[next]) - 2.0 * f64::from(costs[now]) + f64::from(costs[prev]);
            loss += scale * d * d;
            gradient[prev] += 2.0 * scale * d;
            gradient[now] -= 4.0 * scale * d;
            gradient[next] += 2.0 * scale * d;
        }
        side_start += 3 * n;
    }
    (loss, gradient)
}

/// `log Σ exp(x_i)`, shifted by the maximum so that nothing overflows.
pub fn log_sum_exp(x: &[f64]) -> f64 {
    let top = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return top;
    }
    top + x.iter().map(|&v| (v - top).exp()).sum::<f64>().ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use envs_core::TaskFamily;
    use imitation::{DemoLogProb, Triples};
    use nn::Activation;
    use rand::{Rng, SeedableRng};

    /// Expert pairs around +1 in every coordinate, policy pairs around -1.
    fn batches(n: usize, dim: usize, seed: u64) -> (Mat<f32>, Mat<f32>) {
        let mut rng = nn::Rng::seed_from_u64(seed);
        let mut noisy = |c: f32| Mat::from_fn(n, dim, |_, _| c + rng.random_range(-0.8..0.8));
        (noisy(1.0), noisy(-1.0))
    }

    #[test]
    fn max_ent_loss_golden_values() {
        // Costs (0 | 1, 2) with log q = 0: L = 0 + log((e^0 + e^-1 + e^-2) / 3), and the
        // weights are the softmax of (0, -1, -2).
        let (loss, w) = max_ent_loss(&[0.0, 1.0, 2.0], &[0.0; 3], 1);
        let z: f64 = 1.0 + (-1.0f64).exp() + (-2.0f64).exp();
        assert!((loss - (z / 3.0).ln()).abs() < 1e-12, "{loss}");
        assert!((w[0] - 1.0 / z).abs() < 1e-12 && (w[2] - (-2.0f64).exp() / z).abs() < 1e-12);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // Huge costs and densities neither overflow nor underflow to NaN.
        let (loss, w) = max_ent_loss(&[-500.0, 800.0], &[-300.0, 40.0], 1);
        assert!(loss.is_finite() && w.iter().all(|v| v.is_finite()));
        assert!((log_sum_exp(&[1000.0, 1000.0]) - (1000.0 + std::f64::consts::LN_2)).abs() < 1e-9);
    }

    #[test]
    fn the_loss_gradient_matches_finite_differences() {
        // d/dc_j L = [j expert] / B - w_j, checked on L itself.
        let costs = [0.3f32, -0.2, 0.5, 1.1];
        let log_q = [-1.0, -0.4, -2.0, 0.3];
        let (l0, w) = max_ent_loss(&costs, &log_q, 2);
        for j in 0..4 {
            let mut c = costs;
            c[j] += 1e-3;
            let numeric = (max_ent_loss(&c, &log_q, 2).0 - l0) / 1e-3;
            let exact = if j < 2 { 0.5 } else { 0.0 } - w[j];
            assert!((numeric - exact).abs() < 1e-3, "{j}: {numeric} vs {exact}");
        }
    }

    #[test]
    fn the_logistic_loss_matches_hand_values_and_its_gradient_finite_differences() {
        // One expert row with z = 0 (c = 0, log pi = 0): softplus(0) = ln 2, gradient 1/2;
        // one policy row with z = ln 3 (c = -ln 3, log pi = 0): softplus(ln 3) = ln 4,
        // gradient -sigmoid(ln 3) = -3/4.
        let ln3 = 3f64.ln();
        let (loss, g) = logistic_loss(&[0.0, -ln3 as f32], &[0.0, 0.0], 1);
        assert!((loss - (2f64.ln() + 4f64.ln())).abs() < 1e-6, "{loss}");
        assert!(
            (g[0] - 0.5).abs() < 1e-9 && (g[1] + 0.75).abs() < 1e-6,
            "{g:?}"
        );
        let costs = [0.3f32, -0.2, 0.5, 1.1, -40.0, 40.0];
        let log_pi = [-1.0, -0.4, -2.0, 0.3, -3.0, 2.0];
        let (l0, exact) = logistic_loss(&costs, &log_pi, 3);
        assert!(l0.is_finite());
        for j in 0..costs.len() {
            let mut c = costs;
            c[j] += 1e-3;
            let numeric = (logistic_loss(&c, &log_pi, 3).0 - l0) / 1e-3;
            assert!(
                (numeric - exact[j]).abs() < 1e-3,
                "{j}: {numeric} vs {}",
                exact[j]
            );
        }
    }

    #[test]
    fn the_logistic_objective_trains_the_cost_to_separate_the_sides() {
        let config = GclConfig {
            objective: CostObjective::Logistic,
            ..GclConfig::for_family(TaskFamily::Basic)
        };
        let mut model = CostModel::new(3, &config, RewardMap::BatchShifted, 4);
        let (expert, policy) = batches(64, 3, 9);
        let log_pi = vec![-1.0f32; 64];
        let batch = RewardBatch {
            policy: policy.as_ref(),
            expert: expert.as_ref(),
            policy_log_prob: &log_pi,
            expert_log_prob: &log_pi,
            demo_log_prob: None,
            triples: None,
        };
        let before = model.loss(&batch);
        for _ in 0..200 {
            model.update(&batch);
        }
        let after = model.loss(&batch);
        let mean = |x: &[f32]| x.iter().sum::<f32>() / x.len() as f32;
        let (ce, cp) = (
            mean(&model.cost(expert.as_ref())),
            mean(&model.cost(policy.as_ref())),
        );
        // Chance is 2 ln 2 = 1.386; a separating cost goes well below it.
        assert!(before > 1.0 && after < 0.5 * before, "{before} -> {after}");
        assert!(ce + 1.0 < cp, "expert cost {ce}, policy cost {cp}");
    }

    #[test]
    fn the_lcr_penalty_matches_hand_values_and_its_gradient_finite_differences() {
        // One expert run (0, 1, 3): second difference 1; one policy run (2, 2, 2): 0. With
        // weight 0.5 over 2 runs: 0.5 * (1 + 0) / 2 = 0.25, gradient 0.5 * (1, -2, 1) on the
        // expert run and 0 on the policy run.
        let (loss, g) = lcr_loss(&[0.0, 1.0, 3.0, 2.0, 2.0, 2.0], [1, 1], 0.5);
        assert!((loss - 0.25).abs() < 1e-12, "{loss}");
        assert_eq!(g, [0.5, -1.0, 0.5, 0.0, 0.0, 0.0]);
        // Two expert runs interleaved (prevs, then nows, then nexts), one policy run.
        let costs = [0.3f32, -0.2, 0.5, 1.1, -0.7, 0.9, 2.0, 0.1, -1.3];
        let (l0, exact) = lcr_loss(&costs, [2, 1], 0.7);
        for j in 0..costs.len() {
            let mut c = costs;
            c[j] += 1e-3;
            let numeric = (lcr_loss(&c, [2, 1], 0.7).0 - l0) / 1e-3;
            assert!(
                (numeric - exact[j]).abs() < 2e-3,
                "{j}: {numeric} vs {}",
                exact[j]
            );
        }
        assert_eq!(lcr_loss(&[], [0, 0], 1.0), (0.0, vec![]));
    }

    /// With weight 0 the model asks for no runs and ignores any it is given (the same
    /// parameters bit for bit); with weight 1 it asks for a minibatch of them per side, and
    /// 200 updates on runs whose costs start curved leave them nearly straight.
    #[test]
    fn the_lcr_term_straightens_the_cost_along_runs_and_is_off_at_weight_zero() {
        let off = GclConfig::for_family(TaskFamily::Basic);
        let on = GclConfig {
            lcr_weight: 1.0,
            ..off.clone()
        };
        let (expert, policy) = batches(64, 3, 9);
        let logp = vec![-1.0f32; 64];
        // Runs along a parabola through input space: x_t = (t, t^2, 0) / 4 for t = -1, 0, 1.
        let n = 8;
        let runs = |shift: f32| {
            Mat::from_fn(3 * n, 3, move |r, j| {
                let t = (r / n) as f32 - 1.0 + shift * (r % n) as f32;
                [t / 4.0, t * t / 4.0, 0.0][j]
            })
        };
        let (expert_runs, policy_runs) = (runs(0.05), runs(-0.05));
        let batch = |triples| RewardBatch {
            policy: policy.as_ref(),
            expert: expert.as_ref(),
            policy_log_prob: &logp,
            expert_log_prob: &logp,
            demo_log_prob: None,
            triples,
        };
        let triples = Some(Triples {
            policy: policy_runs.as_ref(),
            expert: expert_runs.as_ref(),
        });
        let mut given = CostModel::new(3, &off, RewardMap::BatchShifted, 4);
        let mut plain = CostModel::new(3, &off, RewardMap::BatchShifted, 4);
        assert_eq!(given.triples_per_update(), 0);
        for _ in 0..5 {
            given.update(&batch(triples));
            plain.update(&batch(None));
        }
        assert_eq!(given.net.net().params(), plain.net.net().params());

        let curvature = |model: &CostModel| {
            let c = [&expert_runs, &policy_runs]
                .map(|m| model.cost(m.as_ref()))
                .concat();
            lcr_loss(&c, [n, n], 1.0).0
        };
        let mut model = CostModel::new(3, &on, RewardMap::BatchShifted, 4);
        assert_eq!(model.triples_per_update(), 64);
        let mut unregularised = CostModel::new(3, &off, RewardMap::BatchShifted, 4);
        for _ in 0..200 {
            model.update(&batch(triples));
            unregularised.update(&batch(triples));
        }
        let (with, without) = (curvature(&model), curvature(&unregularised));
        assert!(
            with < 0.1 * without,
            "curvature {with} with lcr, {without} without"
        );
    }

    #[test]
    fn lcr_weight_is_left_out_of_a_recorded_config_at_zero_and_must_not_be_negative() {
        let default = GclConfig::for_family(TaskFamily::Locomotion);
        let json = serde_json::to_value(&default).unwrap();
        assert!(json.get("lcr_weight").is_none(), "{json}");
        let on = GclConfig {
            lcr_weight: 0.1,
            ..default.clone()
        };
        assert_eq!(serde_json::to_value(&on).unwrap()["lcr_weight"], 0.1);
        let negative = GclConfig {
            lcr_weight: -1.0,
            ..default
        };
        let err = negative.validate_model().unwrap_err().to_string();
        assert!(err.contains("lcr_weight"), "{err}");
    }

    #[test]
    fn the_default_objective_is_left_out_of_a_recorded_config() {
        let default = GclConfig::for_family(TaskFamily::Basic);
        let json = serde_json::to_value(&default).unwrap();
        assert!(json.get("objective").is_none(), "{json}");
        let back: GclConfig = serde_json::from_value(json).unwrap();
        assert_eq!(back, default);
        let logistic = GclConfig {
            objective: CostObjective::Logistic,
            ..default
        };
        let json = serde_json::to_value(&logistic).unwrap();
        assert_eq!(json["objective"], "Logistic");
    }

    #[test]
    fn cost_loss_decreases_and_the_expert_costs_less() {
        let config = GclConfig::for_family(TaskFamily::Basic);
        let (expert, policy) = batches(64, 5, 1);
        let logp = vec![-1.0f32; 64];
        let batch = RewardBatch {
            policy: policy.as_ref(),
            expert: expert.as_ref(),
            policy_log_prob: &logp,
            expert_log_prob: &logp,
            demo_log_prob: None,
            triples: None,
        };
        let mut model = CostModel::new(5, &config, RewardMap::BatchShifted, 2);
        let before = model.loss(&batch);
        let mut stats = RewardModelStats::default();
        for _ in 0..100 {
            stats = model.update(&batch);
        }
        let after = model.loss(&batch);
        // The loss is bounded below by -mean_E log q - ln 2 = 1 - ln 2 = 0.307 here. Measured:
        // 1.50 -> 0.328 after 100 steps; mean cost expert -3.2, policy 1.5.
        assert!(after < before - 0.5, "loss {before} -> {after}");
        eprintln!("loss {before} -> {after}, {stats:?}");
        assert!(
            stats.expert_score + 1.0 < stats.policy_score,
            "expert cost {} vs policy cost {}",
            stats.expert_score,
            stats.policy_score
        );
        // Every reward form ranks expert-like pairs above policy-like pairs. The shift is per
        // relabelled batch, so relabel both sides together.
        for form in [
            RewardMap::NegCost,
            RewardMap::BatchShifted,
            RewardMap::BatchShiftedDown,
        ] {
            model.form = form;
            let r = model.reward(batch.stacked().as_ref());
            let (r_e, r_p) = r.split_at(64);
            assert!(mean(r_e) > mean(r_p), "{form:?}");
        }
    }

    /// A linear cost `c = x_0` gives the rows below the costs -1, 0.5 and 2: `-c` is 1, -0.5,
    /// -2; shifted up by the batch's largest cost (2) it is 3, 1.5, 0; shifted down by the
    /// smallest (-1) 0, -1.5, -3. The shift belongs to the batch: the first two rows alone
    /// shift by 0.5 and -1.
    #[test]
    fn each_reward_form_maps_known_costs_to_its_reward() {
        let config = GclConfig::for_family(TaskFamily::Basic);
        let net = nn::Mlp::from_parts(vec![2, 1], Activation::Tanh, vec![1.0, 0.0, 0.0]).unwrap();
        let mut model = CostModel::new(2, &config, RewardMap::BatchShifted, 0);
        model.net = MlpTrainer::from_net(net, config.lr).unwrap();
        let x = Mat::from_fn(3, 2, |i, j| if j == 0 { [-1.0, 0.5, 2.0][i] } else { 3.0 });
        assert_eq!(model.cost(x.as_ref()), [-1.0, 0.5, 2.0]);
        let first_two = x.as_ref().subrows(0, 2);
        for (form, all, two) in [
            (RewardMap::NegCost, vec![1.0, -0.5, -2.0], vec![1.0, -0.5]),
            (RewardMap::BatchShifted, vec![3.0, 1.5, 0.0], vec![1.5, 0.0]),
            (
                RewardMap::BatchShiftedDown,
                vec![0.0, -1.5, -3.0],
                vec![0.0, -1.5],
            ),
        ] {
            model.form = form;
            assert_eq!(model.reward(x.as_ref()), all, "{form:?}");
            assert_eq!(model.reward(first_two), two, "{form:?}");
        }
    }

    #[test]
    fn a_demonstration_density_keeps_the_expert_rows_from_taking_every_weight() {
        // What the policy's density does to the weights in practice: the expert's actions are
        // rare under the policy (log pi -30 here; on Hopper the expert rows held 65-97% of the
        // weight, one row up to 73%), so with q = pi the partition estimate is a few expert
        // rows and the policy rows get almost no gradient. A density fitted to the
        // demonstrations rates the expert's actions as likely and the policy's as unlikely.
        let config = GclConfig::for_family(TaskFamily::Basic);
        let (expert, policy) = batches(64, 5, 3);
        let (policy_lp, expert_lp) = (vec![-1.0f32; 64], vec![-30.0f32; 64]);
        let (demo_policy, demo_expert) = (vec![-30.0f32; 64], vec![-1.0f32; 64]);
        let batch = |demo: bool| RewardBatch {
            policy: policy.as_ref(),
            expert: expert.as_ref(),
            policy_log_prob: &policy_lp,
            expert_log_prob: &expert_lp,
            demo_log_prob: demo.then_some(DemoLogProb {
                policy: &demo_policy,
                expert: &demo_expert,
            }),
            triples: None,
        };
        let expert_weight = |model: &CostModel, demo: bool| {
            let b = batch(demo);
            let costs = [model.cost(b.expert), model.cost(b.policy)].concat();
            max_ent_loss(&costs, &fused_log_density(&b), 64).1[..64]
                .iter()
                .sum::<f64>()
        };
        let mut gaps = Vec::new();
        for demo in [false, true] {
            let mut model = CostModel::new(5, &config, RewardMap::BatchShifted, 4);
            let share = expert_weight(&model, demo);
            let mut stats = RewardModelStats::default();
            for _ in 0..100 {
                stats = model.update(&batch(demo));
            }
            eprintln!("demo density {demo}: expert weight {share:.4}, {stats:?}");
            gaps.push(stats.policy_score - stats.expert_score);
            if demo {
                assert!((0.2..0.9).contains(&share), "expert weight {share}");
            } else {
                assert!(share > 0.999, "expert weight {share}");
            }
        }
        // Measured: after 100 steps the policy's cost is above the expert's by 0.05 with
        // q = pi and by 5.75 with the demonstrations' density (initial expert weight 0.75).
        assert!(
            gaps[1] > 1.0 && gaps[1] > 2.0 * gaps[0],
            "cost gaps {gaps:?}"
        );
    }

    #[test]
    fn bad_configs_name_the_field() {
        let cases: &[(testkit::ConfigEdit<GclConfig>, &str)] = &[
            (|c| c.lr = f32::INFINITY, "lr"),
            (|c| c.hidden = vec![0], "hidden"),
            (|c| c.adversarial.minibatch = 0, "adversarial.minibatch"),
            (
                |c| c.adversarial.reward_updates = 0,
                "adversarial.reward_updates",
            ),
            (
                |c| c.adversarial.trpo.max_kl = -0.01,
                "adversarial.trpo.max_kl",
            ),
            (
                |c| c.adversarial.trpo.value.minibatch = 0,
                "adversarial.trpo.value.minibatch",
            ),
        ];
        testkit::assert_bad_configs_name_their_fields(
            &GclConfig::for_family(envs_core::TaskFamily::Basic),
            &GclConfig::for_family(envs_core::TaskFamily::Locomotion),
            cases,
        );
    }

    /// `Auto` is the default and its two choices are these; the model's name is its learner's.
    #[test]
    fn auto_s_choices_and_the_model_s_name() {
        testkit::assert_auto_choices_and_name(
            &GclConfig::for_family(envs_core::TaskFamily::Basic),
            (RewardMap::BatchShiftedDown, RewardMap::BatchShifted),
        );
    }

    /// `log q = log(½ π + ½ q_demo)` row by row, expert rows first, from hand values; `π` stands
    /// in for the density where the batch has none.
    #[test]
    fn the_sampling_density_is_the_even_mixture_of_policy_and_demonstrations() {
        let (policy, expert) = (Mat::<f32>::zeros(2, 1), Mat::<f32>::zeros(1, 1));
        let (policy_lp, expert_lp) = ([0.0f32, -1.0], [-2.0f32]);
        let (demo_policy, demo_expert) = ([-3.0f32, -1.0], [0.0f32]);
        let mut batch = RewardBatch {
            policy: policy.as_ref(),
            expert: expert.as_ref(),
            policy_log_prob: &policy_lp,
            expert_log_prob: &expert_lp,
            demo_log_prob: Some(DemoLogProb {
                policy: &demo_policy,
                expert: &demo_expert,
            }),
            triples: None,
        };
        let mix = |a: f64, b: f64| (0.5 * a.exp() + 0.5 * b.exp()).ln();
        let want = [mix(-2.0, 0.0), mix(0.0, -3.0), mix(-1.0, -1.0)];
        for (got, want) in fused_log_density(&batch).iter().zip(want) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        batch.demo_log_prob = None;
        let alone = fused_log_density(&batch);
        assert!(
            alone
                .iter()
                .zip([-2.0, 0.0, -1.0])
                .all(|(g, w)| (g - w).abs() < 1e-12)
        );
    }

    /// The loss and gradient each objective hands the cost network, against central differences
    /// of its loss in every cost (expert rows first, so the boundary between the sides counts).
    #[test]
    fn each_objective_s_cost_gradient_matches_finite_differences() {
        let (policy, expert) = (Mat::<f32>::zeros(3, 1), Mat::<f32>::zeros(2, 1));
        let (policy_lp, expert_lp) = ([-0.5f32, -1.5, 0.2], [-1.0f32, 0.3]);
        let batch = RewardBatch {
            policy: policy.as_ref(),
            expert: expert.as_ref(),
            policy_log_prob: &policy_lp,
            expert_log_prob: &expert_lp,
            demo_log_prob: None,
            triples: None,
        };
        let costs = [0.4f32, -0.7, 1.1, -0.2, 0.6];
        for objective in [CostObjective::MaxEnt, CostObjective::Logistic] {
            let config = GclConfig {
                objective,
                ..GclConfig::for_family(TaskFamily::Basic)
            };
            let model = CostModel::new(1, &config, RewardMap::BatchShifted, 0);
            let (_, gradient) = model.loss_and_gradient(&costs, &batch);
            let h = 1e-2f32;
            for j in 0..costs.len() {
                let (mut plus, mut minus) = (costs, costs);
                plus[j] += h;
                minus[j] -= h;
                let numeric = (model.loss_and_gradient(&plus, &batch).0
                    - model.loss_and_gradient(&minus, &batch).0)
                    / (2.0 * f64::from(h));
                assert!(
                    (gradient[j] - numeric).abs() < 1e-3,
                    "{objective:?}, cost {j}: {} vs {numeric}",
                    gradient[j]
                );
            }
        }
    }

    /// Far in either tail (`z = -c - log π` of ±800, where `e^z` overflows f64) the logistic loss
    /// and its gradient stay finite, with each row's gradient within its side's weight; and the
    /// policy's log-probability enters the logit with its sign (an expert row with `c = 0` and
    /// `log π = -ln 3` has `z = ln 3`, loss `softplus(-ln 3) = ln(4/3)`).
    #[test]
    fn the_logistic_loss_is_finite_far_in_both_tails() {
        let (loss, _) = logistic_loss(&[0.0], &[-(3.0f64).ln()], 1);
        assert!((loss - (4.0f64 / 3.0).ln()).abs() < 1e-12, "{loss}");
        for c in [800.0f32, -800.0] {
            let (loss, gradient) = logistic_loss(&[c, c], &[0.0, 0.0], 1);
            assert!(loss.is_finite(), "c = {c}: loss {loss}");
            for g in gradient {
                assert!(g.is_finite() && g.abs() <= 1.0, "c = {c}: gradient {g}");
            }
        }
    }

    /// By default GCL is given BC's density of the demonstrations; with `DemoDensity::Policy` it
    /// has none (its importance weights use the policy alone).
    #[test]
    fn the_default_density_is_behavioural_cloning_s() {
        let (ctx, _) = testkit::committed_expert_context("cartpole", 1, 0);
        let default = GclConfig::for_family(ctx.spec.family);
        assert_eq!(default.demo_density, DemoDensity::ClonedExpertPairs);
        assert!(gcl(&default, &ctx).unwrap().demo_density().is_some());
        let policy = GclConfig {
            demo_density: DemoDensity::Policy,
            ..default
        };
        assert!(gcl(&policy, &ctx).unwrap().demo_density().is_none());
    }
}
