//! Theorem 1 of the paper on the energy model alone: with the policy's occupancy measure equal
//! to the expert's, the margin loss cannot fall below the margin.
//!
//! For one distribution on both sides, `L_D = E[D] + E[(m - D)^+] >= E[D] + E[m - D] = m`, with
//! equality exactly when `D <= m` almost everywhere: the value at a Nash equilibrium is `m`
//! (Theorem 1), and any energy at or below the margin is a best response. Theorem 2's constant
//! `D* = gamma` comes from the generator's side of the equilibrium, which this experiment does
//! not have, so whether `D` flattens here is measured, not implied.
//!
//! [`experiment`] trains a fresh [`EnergyModel`] with the driver's update,
//! [`RewardModel::update`], on minibatches whose two sides are drawn independently from the
//! expert's pairs (the policy side at the expert's occupancy measure), and, with the same
//! initial weights and the same draws, a control whose policy side holds the same states with uniform random actions: there
//! the model can tell the sides apart, and the loss falls well below `m`. Rows are normalised as
//! the driver normalises them before it has seen a policy batch: by the mean and standard
//! deviation of each column of the expert pairs. What it measures is in `docs/energy.md`.

use faer::{Mat, MatRef};
use imitation::{Demonstrations, Pairs, RewardBatch, RewardModel, pairs_matrix};
use nn::{Normalizer, NormalizerConfig};
use rand::{Rng, SeedableRng};

use crate::{EbGailConfig, EnergyModel, RewardMap};

/// The experiment's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct EquilibriumConfig {
    /// The energy model; the experiment uses its `hidden`, `lr` and `margin`.
    pub model: EbGailConfig,
    /// Adam steps of each run.
    pub updates: usize,
    /// Rows per side of each step (the driver's 64).
    pub minibatch: usize,
    /// `D` of every expert pair is measured before the first step and after every this many.
    pub measure_every: usize,
    /// The expert pairs are one step in this many of each demonstration, as on the driver's
    /// expert side ([`imitation::AdversarialConfig::expert_thinning`]).
    pub thinning: usize,
    /// Seeds the thinning, the auto-encoder, the minibatch draws and the control's actions.
    pub seed: u64,
}

impl EquilibriumConfig {
    /// The default energy model of `family` (margin 5), the expert pairs thinned by
    /// `thinning` (the task's demonstration step), 4,000 steps on minibatches of 64, `D`
    /// measured every 50 steps, seed 0.
    pub fn new(family: envs_core::TaskFamily, thinning: usize) -> Self {
        Self {
            model: EbGailConfig::for_family(family),
            updates: 4000,
            minibatch: 64,
            measure_every: 50,
            thinning,
            seed: 0,
        }
    }
}

/// What the policy side of the minibatches is drawn from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicySide {
    /// The expert's pairs themselves: `rho_pi = rho_E`.
    Expert,
    /// The expert's states, each with an action drawn uniformly in `[-1, 1]` once, before
    /// normalisation: a policy unlike the expert.
    RandomActions,
}

/// The energy on every expert pair at one point of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergySpread {
    /// Steps taken before the measurement.
    pub update: usize,
    /// Mean of `D`.
    pub mean: f64,
    /// Population standard deviation of `D`.
    pub std: f64,
    /// 5th percentile of `D`.
    pub p05: f64,
    /// 95th percentile of `D`.
    pub p95: f64,
    /// Share of the pairs with `D` above the margin.
    pub above_margin: f64,
    /// The margin loss on all pairs of both sides at once (no minibatch noise).
    pub value: f64,
}

/// One run: the loss of every step and the energy's spread at every measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// What the policy side was.
    pub side: PolicySide,
    /// The margin `m`.
    pub margin: f64,
    /// The minibatch loss of each step, as [`RewardModel::update`] reports it (before the
    /// step, so an unbiased estimate of the loss at the current weights).
    pub losses: Vec<f64>,
    /// `D` on the expert pairs before the first step and every `measure_every` steps after.
    pub spreads: Vec<EnergySpread>,
}

impl Trace {
    /// Mean loss of the last `n` steps.
    pub fn tail_loss(&self, n: usize) -> f64 {
        let tail = &self.losses[self.losses.len().saturating_sub(n)..];
        tail.iter().sum::<f64>() / tail.len().max(1) as f64
    }

    /// The measurements of the last `updates` steps (those taken after step
    /// `len - updates`).
    pub fn tail_spreads(&self, updates: usize) -> &[EnergySpread] {
        let after = self.losses.len().saturating_sub(updates);
        let first = self.spreads.partition_point(|s| s.update <= after);
        &self.spreads[first..]
    }

    /// The spread before the first step.
    pub fn first(&self) -> &EnergySpread {
        &self.spreads[0]
    }

    /// The spread after the last measured step.
    pub fn last(&self) -> &EnergySpread {
        self.spreads
            .last()
            .expect("a run measures before its first step")
    }
}

/// The two runs of the experiment, on the same pairs, initial weights and draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// How many expert pairs the runs drew from.
    pub pairs: usize,
    /// Both sides drawn from the expert's pairs.
    pub expert: Trace,
    /// The policy side with random actions.
    pub control: Trace,
}

/// Runs both sides of the experiment on the pairs of `demos` ([`expert_pairs`]).
///
/// # Panics
/// If `demos` holds no pairs, or `config.model` is unusable ([`EnergyModel::try_new`] says why).
pub fn experiment(demos: &Demonstrations, config: &EquilibriumConfig) -> Equilibrium {
    let pairs = expert_pairs(demos, config);
    Equilibrium {
        pairs: pairs.len(),
        expert: run(&pairs, PolicySide::Expert, config),
        control: run(&pairs, PolicySide::RandomActions, config),
    }
}

/// The pairs of `demos` the experiment trains on: one in `config.thinning` of each episode,
/// from a random offset ([`Demonstrations::thinned_pairs`]).
pub fn expert_pairs(demos: &Demonstrations, config: &EquilibriumConfig) -> Pairs {
    let mut rng = nn::Rng::seed_from_u64(envs_core::derive_seed(config.seed, 3));
    demos.thinned_pairs(config.thinning.max(1), &mut rng)
}

/// One run of the experiment with the policy side drawn from `side`.
///
/// # Panics
/// As [`experiment`].
pub fn run(pairs: &Pairs, side: PolicySide, config: &EquilibriumConfig) -> Trace {
    assert!(!pairs.is_empty(), "the experiment needs expert pairs");
    let (od, ad) = (pairs.obs_dim, pairs.act_dim);
    let mut expert = pairs_matrix(&pairs.obs, &pairs.acts, od, ad);
    let mut policy = match side {
        PolicySide::Expert => expert.clone(),
        PolicySide::RandomActions => {
            let mut rng = nn::Rng::seed_from_u64(envs_core::derive_seed(config.seed, 2));
            let acts: Vec<f32> = (0..pairs.acts.len())
                .map(|_| rng.random_range(-1.0f32..=1.0))
                .collect();
            pairs_matrix(&pairs.obs, &acts, od, ad)
        }
    };
    let mut normalizer = Normalizer::new(od + ad, NormalizerConfig::default());
    normalizer.update(expert.as_ref());
    normalizer.normalize(expert.as_mut());
    normalizer.normalize(policy.as_mut());

    // The reward form plays no part in the margin loss.
    let mut model = EnergyModel::new(
        od + ad,
        &config.model,
        RewardMap::SoftHinge,
        envs_core::derive_seed(config.seed, 0),
    );
    let mut rng = nn::Rng::seed_from_u64(envs_core::derive_seed(config.seed, 1));
    let (mb, width, n) = (config.minibatch, od + ad, expert.nrows());
    let (mut exp, mut pol) = (Mat::<f32>::zeros(mb, width), Mat::<f32>::zeros(mb, width));
    // EB-GAIL's loss ignores the log-probabilities.
    let log_prob = vec![0.0f32; mb];
    let margin = f64::from(config.model.margin);
    let every = config.measure_every.max(1);
    let mut trace = Trace {
        side,
        margin,
        losses: Vec::with_capacity(config.updates),
        spreads: vec![spread(&model, expert.as_ref(), policy.as_ref(), 0, margin)],
    };
    for step in 1..=config.updates {
        // One draw per side per row, as the driver interleaves them; both sets hold `n` rows,
        // so the control draws the same rows as the run it controls.
        for r in 0..mb {
            let (i, k) = (rng.random_range(0..n), rng.random_range(0..n));
            for j in 0..width {
                pol[(r, j)] = policy[(i, j)];
                exp[(r, j)] = expert[(k, j)];
            }
        }
        let stats = model.update(&RewardBatch {
            policy: pol.as_ref(),
            expert: exp.as_ref(),
            policy_log_prob: &log_prob,
            expert_log_prob: &log_prob,
            demo_log_prob: None,
            triples: None,
        });
        trace.losses.push(stats.loss);
        if step % every == 0 || step == config.updates {
            let s = spread(&model, expert.as_ref(), policy.as_ref(), step, margin);
            trace.spreads.push(s);
        }
    }
    trace
}

/// `D` on every expert pair after `update` steps, and the loss on all pairs of both sides.
fn spread(
    model: &EnergyModel,
    expert: MatRef<'_, f32>,
    policy: MatRef<'_, f32>,
    update: usize,
    margin: f64,
) -> EnergySpread {
    let mut d: Vec<f64> = model.energy(expert).into_iter().map(f64::from).collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let std = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    let above_margin = d.iter().filter(|&&x| x > margin).count() as f64 / n;
    let value = model.loss(expert, policy);
    d.sort_by(f64::total_cmp);
    EnergySpread {
        update,
        mean,
        std,
        p05: quantile(&d, 0.05),
        p95: quantile(&d, 0.95),
        above_margin,
        value,
    }
}

/// The `q` quantile of sorted values, interpolated linearly between the nearest ranks.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_ranks() {
        let v = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 0.0);
        assert_eq!(quantile(&v, 0.5), 2.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert!((quantile(&v, 0.05) - 0.2).abs() < 1e-12);
    }
}
