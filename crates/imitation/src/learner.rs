//! The one trait every learner implements, and what the harness hands it.

use envs_core::{EnvFactory, EnvSpec};
use serde::{Deserialize, Serialize};
use trpo::TrpoStats;

use crate::{Demonstrations, Pairs, PolicySnapshot};

/// Everything a learner may use: the task, the demonstrations it imitates, its seed, and the
/// sampling protocol. Nothing here reveals the task's true reward to the learner (the
/// environment computes it, and learners ignore it except in reports).
#[derive(Clone)]
pub struct LearnerContext {
    /// The task's spec.
    pub spec: EnvSpec,
    /// The expert trajectories to imitate (already cut to the protocol's count, unthinned).
    pub demos: Demonstrations,
    /// Master seed of this run: networks, sampling and environments derive from it.
    pub seed: u64,
    /// Environment steps per iteration (the protocol: 5,000 basic, 50,000 locomotion).
    pub steps_per_iteration: usize,
    /// Environment copies sampled in parallel.
    pub num_envs: usize,
    /// Makes checked copies of the task (`envs::factory`).
    pub make_env: EnvFactory,
}

impl LearnerContext {
    /// A context with the protocol's sampling settings for the task's family
    /// ([`envs_core::TaskFamily::sampling`]).
    pub fn with_protocol(
        spec: EnvSpec,
        demos: Demonstrations,
        seed: u64,
        make_env: EnvFactory,
    ) -> Self {
        let envs_core::Sampling {
            steps_per_iteration,
            num_envs,
        } = spec.family.sampling();
        Self {
            spec,
            demos,
            seed,
            steps_per_iteration,
            num_envs,
            make_env,
        }
    }

    /// The demonstration pairs a learner of this run trains on, one definition for all four
    /// (GAIL's pipeline subsamples every algorithm's data, behavioural cloning included): one
    /// pair in `step` of each trajectory from a random offset
    /// ([`Demonstrations::thinned_pairs`]). The offsets are the first draws of the run's data
    /// stream, seeded `derive_seed(seed, 1)`, which comes back for the learner's later draws
    /// (BC's 70/30 split and epochs; the adversarial minibatches). So for one seed and step,
    /// BC's training and validation pairs together are the adversarial learners' expert pairs.
    pub fn demonstration_pairs(&self, step: usize) -> (Pairs, nn::Rng) {
        use rand::SeedableRng;
        let mut rng = nn::Rng::seed_from_u64(envs_core::derive_seed(self.seed, 1));
        let pairs = self.demos.thinned_pairs(step, &mut rng);
        (pairs, rng)
    }
}

/// Statistics of a reward model's update, in the names the logs and JSON use.
///
/// A model's own [`crate::RewardModel::update`] fills the scores from its minibatch; the
/// adversarial driver then replaces them by the scores of the whole iteration: every pair of
/// the policy's batch and every expert pair, under the model after the iteration's update
/// ([`crate::RewardModel::score`]), which is what a diagnostic of the model wants to see.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RewardModelStats {
    /// The model's training loss on the last minibatch pair.
    pub loss: f64,
    /// Mean score of expert pairs (EB-GAIL: the energy D; GAIL: D, the probability "policy",
    /// on a minibatch and its logit over the whole iteration; GCL: the cost).
    pub expert_score: f64,
    /// Standard deviation of the expert pairs' scores (0 where only the mean was measured).
    #[serde(default)]
    pub expert_score_std: f64,
    /// Mean score of policy pairs.
    pub policy_score: f64,
    /// Standard deviation of the policy pairs' scores.
    #[serde(default)]
    pub policy_score_std: f64,
    /// Mean reward given to the policy's batch after relabelling.
    pub mean_reward: f64,
}

/// Statistics of a supervised epoch (BC).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SupervisedStats {
    /// Mean training loss of the epoch.
    pub train_loss: f64,
    /// Validation loss after the epoch.
    pub validation_loss: f64,
    /// Lowest validation loss so far (the scored snapshot's).
    pub best_validation_loss: f64,
}

/// What one call of [`Learner::train_iteration`] did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IterationReport {
    /// Environment steps sampled in this iteration (counted against the budget).
    pub env_steps: u64,
    /// The learner has converged and further iterations would change nothing (BC's early stop).
    pub finished: bool,
    /// The policy step, for learners that take one.
    pub policy: Option<TrpoStats>,
    /// The reward model's update, for adversarial learners.
    pub reward_model: Option<RewardModelStats>,
    /// The supervised epoch, for BC.
    pub supervised: Option<SupervisedStats>,
    /// Mean true return of the training episodes that finished in this iteration (reported,
    /// never used by the learner).
    pub train_return: Option<f64>,
}

/// Why a learner could not go on.
#[derive(Debug, thiserror::Error)]
pub enum LearnerError {
    /// The environment rejected an action (a policy gone non-finite).
    #[error("{learner}: {source}")]
    Env {
        /// The learner.
        learner: &'static str,
        /// The environment's error.
        source: envs_core::EnvError,
    },
    /// A configuration value is unusable.
    #[error("{learner}: {reason}")]
    Config {
        /// The learner.
        learner: &'static str,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// A checkpoint does not fit this learner ([`Learner::resume`]).
    #[error("{learner}: cannot resume from the checkpoint: {reason}")]
    Checkpoint {
        /// The learner.
        learner: &'static str,
        /// What does not fit.
        reason: String,
    },
}

/// An imitation learner: BC, GCL, GAIL and EB-GAIL all implement this.
///
/// Each learner is built by its own crate from a config struct and a [`LearnerContext`]; the
/// harness then calls [`Learner::train_iteration`] until the environment budget is spent (or the
/// learner reports `finished`) and scores [`Learner::snapshot`].
pub trait Learner: Send {
    /// Short name used in results (`bc`, `gcl`, `gail`, `ebgail`).
    fn name(&self) -> &'static str;

    /// One iteration of training.
    ///
    /// # Errors
    /// [`LearnerError`] if training cannot continue.
    fn train_iteration(&mut self) -> Result<IterationReport, LearnerError>;

    /// The policy to score now, with the observation statistics it expects.
    fn snapshot(&self) -> PolicySnapshot;

    /// The learned reward model's own output ([`crate::RewardModel::score`]: EB-GAIL's energy,
    /// GAIL's logit, GCL's cost) on raw pairs, row-major `obs` and `acts` of one row per pair,
    /// for learners that learn one (BC does not: None). For pictures of the model; training
    /// never calls it.
    fn reward_scores(&self, obs: &[f32], acts: &[f32]) -> Option<Vec<f32>> {
        let _ = (obs, acts);
        None
    }

    /// Everything training has changed so far, from which [`Learner::resume`] continues the
    /// run in another process exactly as this one would go on: the same numbers to the bit.
    /// None for a learner whose runs are not checkpointed (BC's take seconds). Taken between
    /// iterations, as JSON text (not a `serde_json::Value`, whose numbers cannot hold a
    /// random generator's 128-bit state).
    fn checkpoint(&self) -> Option<String> {
        None
    }

    /// Continues from `checkpoint`, taken by [`Learner::checkpoint`] of a learner built from
    /// the same context and config (the caller checks that; this checks that the state fits).
    ///
    /// # Errors
    /// [`LearnerError::Checkpoint`] if the learner takes no checkpoints or this one does not
    /// fit it; the learner is then as it was built, or part-restored: build it anew.
    fn resume(&mut self, checkpoint: &str) -> Result<(), LearnerError> {
        let _ = checkpoint;
        Err(LearnerError::Checkpoint {
            learner: self.name(),
            reason: "this learner takes no checkpoints".into(),
        })
    }

    /// Wall seconds spent so far in each part of training, for learners that measure them
    /// (the adversarial driver does; what it costs is recorded with every run).
    fn time_spent(&self) -> Option<TimeSpent> {
        None
    }
}

/// Wall seconds of training by part, summed over the iterations so far. Kept out of
/// [`IterationReport`], whose contents are deterministic.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimeSpent {
    /// Stepping the environments during collection.
    pub physics: f64,
    /// The rest of collection: the policy's forward passes and sampling, bookkeeping.
    pub policy: f64,
    /// Reward-model (discriminator, energy model, cost) updates.
    pub reward_model: f64,
    /// Relabelling the batch with the learned reward.
    pub relabel: f64,
    /// The policy step: advantages, the value fit, conjugate gradient and the line search.
    pub trpo: f64,
    /// `trpo` by part (absent from runs recorded before it was split).
    #[serde(default)]
    pub trpo_parts: trpo::TrpoSeconds,
}
