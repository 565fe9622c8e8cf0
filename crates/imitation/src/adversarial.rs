//! The adversarial driver shared by GAIL, EB-GAIL and GCL: they differ only in the reward model
//! they plug in.
//!
//! One iteration (EB-GAIL's Algorithm 1; GAIL's and GCL's loops have the same shape):
//! ```text
//! rollouts = sample(policy, steps_per_iteration)                // step 2
//! repeat reward_updates times:                                  // steps 3-4
//!     reward_model.update(64 policy pairs, 64 expert pairs)     // same batch size per side
//! rewards = reward_model.reward(rollouts)                       // relabel
//! trpo_step(policy, rollouts, rewards)                          // step 5
//! ```
//! Reward models see state-action pairs normalised by running statistics that start from the
//! expert data and fold in every policy batch ([`InputNormalization::Running`], the default);
//! frozen expert statistics ([`InputNormalization::Expert`]) made every off-expert state of the
//! double pendulum a clipped outlier, and EB-GAIL reached a scaled score of 0.07 there instead of
//! 1.0 (60 iterations, seed 0, 10 trajectories).

use envs_core::{Env, TaskFamily, VecEnv};
use faer::{Mat, MatRef};
use nn::{Normalizer, NormalizerConfig};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use trpo::{Agent, Rollouts, TrpoConfig, collect, steps_per_env, trpo_step};

use crate::{
    IterationReport, Learner, LearnerContext, LearnerError, Pairs, PolicySnapshot, RewardModelStats,
};

/// A learned reward: what GAIL, EB-GAIL and GCL each supply.
pub trait RewardModel: Send {
    /// Learner name (`gail`, `ebgail`, `gcl`).
    fn name(&self) -> &'static str;

    /// One update on equally sized minibatches of normalised `(s, a)` rows from the policy and
    /// from the expert, with each row's log-probability under the current policy (GCL's
    /// importance weights need them; the others ignore them).
    fn update(&mut self, batch: &RewardBatch<'_>) -> RewardModelStats;

    /// The reward of each normalised `(s, a)` row, as the policy should maximise it.
    fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32>;
}

/// The two sides of one reward-model update.
pub struct RewardBatch<'a> {
    /// Policy pairs, one per row.
    pub policy: MatRef<'a, f32>,
    /// Expert pairs, as many rows as `policy`.
    pub expert: MatRef<'a, f32>,
    /// `log pi(a|s)` of each policy row under the current policy.
    pub policy_log_prob: &'a [f32],
    /// `log pi(a|s)` of each expert row under the current policy.
    pub expert_log_prob: &'a [f32],
    /// `log q_demo(a|s)` of each policy row and of each expert row under a fixed estimate of
    /// the demonstrations' density, when the learner was given one
    /// ([`Adversarial::set_demo_density`]; GCL's importance weights).
    pub demo_log_prob: Option<DemoLogProb<'a>>,
}

/// Each row's log-density under the fixed estimate of the demonstrations' policy.
#[derive(Clone, Copy)]
pub struct DemoLogProb<'a> {
    /// One per policy row.
    pub policy: &'a [f32],
    /// One per expert row.
    pub expert: &'a [f32],
}

impl RewardBatch<'_> {
    /// Both sides in one matrix, expert rows first, for a single forward pass.
    pub fn stacked(&self) -> Mat<f32> {
        let mut out = Mat::new();
        self.stack_into(&mut out);
        out
    }

    /// [`RewardBatch::stacked`] into `out`, resized as needed (no allocation when the batch
    /// sizes repeat, as every minibatch of an iteration does).
    pub fn stack_into(&self, out: &mut Mat<f32>) {
        let (ne, np, width) = (
            self.expert.nrows(),
            self.policy.nrows(),
            self.expert.ncols(),
        );
        out.resize_with(ne + np, width, |_, _| 0.0);
        for j in 0..width {
            let col = out
                .col_mut(j)
                .try_as_col_major_mut()
                .expect("a Mat's columns are contiguous")
                .as_slice_mut();
            let (top, bottom) = col.split_at_mut(ne);
            for (i, v) in top.iter_mut().enumerate() {
                *v = self.expert[(i, j)];
            }
            for (i, v) in bottom.iter_mut().enumerate() {
                *v = self.policy[(i, j)];
            }
        }
    }
}

/// Settings of the adversarial loop itself (the reward models have their own).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdversarialConfig {
    /// Minibatch size per side. Default 64 (the paper, Appendix A.2).
    pub minibatch: usize,
    /// Reward-model minibatch updates per iteration. Default 10: GAIL's code took a single
    /// step on the whole batch; with the paper's minibatch of 64 a few steps per iteration keep
    /// the reward model about as strong (too strong a discriminator gives no signal).
    pub reward_updates: usize,
    /// Keep every k-th expert step (GAIL's protocol): default 5 on basic tasks, 20 on
    /// locomotion.
    pub expert_thinning: usize,
    /// Statistics that normalise the reward model's `(s, a)` inputs.
    pub input_normalization: InputNormalization,
    /// The policy step.
    pub trpo: TrpoConfig,
}

/// How reward-model inputs are normalised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InputNormalization {
    /// Frozen statistics of the expert pairs. Where the expert's states are tightly bunched
    /// (a balanced pendulum) nearly every policy state lands many standard deviations out and
    /// is clipped, which flattens the reward.
    Expert,
    /// Statistics of the expert pairs merged with every policy batch seen so far (what
    /// HumanCompatibleAI `imitation` does with its running normaliser).
    Running,
}

impl AdversarialConfig {
    /// Defaults for a task family.
    pub fn for_family(family: TaskFamily) -> Self {
        Self {
            minibatch: 64,
            reward_updates: 10,
            input_normalization: InputNormalization::Running,
            expert_thinning: match family {
                TaskFamily::Basic => 5,
                TaskFamily::Locomotion => 20,
            },
            trpo: TrpoConfig {
                fisher_fraction: if family == TaskFamily::Locomotion {
                    0.2
                } else {
                    1.0
                },
                ..TrpoConfig::default()
            },
        }
    }
}

/// Checks the settings GAIL's and GCL's reward networks share (step size, hidden widths, the
/// adversarial loop), naming the first unusable one.
///
/// # Errors
/// [`LearnerError::Config`] for `learner`, naming the field and the fix.
pub fn validate_reward_network(
    learner: &'static str,
    hidden: &[usize],
    lr: f32,
    adversarial: &AdversarialConfig,
) -> Result<(), LearnerError> {
    let bad = |reason: String| Err(LearnerError::Config { learner, reason });
    if !(lr.is_finite() && lr > 0.0) {
        return bad(format!("lr must be positive and finite, got {lr}"));
    }
    if hidden.contains(&0) {
        return bad(format!(
            "hidden layer widths must be positive, got {hidden:?}"
        ));
    }
    if adversarial.minibatch == 0 {
        return bad("adversarial.minibatch must be at least 1 (the paper: 64)".into());
    }
    if adversarial.reward_updates == 0 {
        return bad("adversarial.reward_updates must be at least 1 (default 10)".into());
    }
    Ok(())
}

/// An adversarial imitation learner: the shared loop around one [`RewardModel`].
pub struct Adversarial<R> {
    reward_model: R,
    config: AdversarialConfig,
    agent: Agent,
    envs: VecEnv<Box<dyn Env>>,
    expert: Pairs,
    /// Raw `[s | a]` rows of the expert pairs.
    expert_raw: Mat<f32>,
    input_normalizer: Normalizer,
    /// A fixed estimate of the demonstrations' policy, whose densities each reward-model
    /// update receives ([`RewardBatch::demo_log_prob`]).
    demo_density: Option<PolicySnapshot>,
    steps_per_env: usize,
    rng: nn::Rng,
}

impl<R: RewardModel> Adversarial<R> {
    /// Builds the learner for `ctx` around `reward_model`.
    ///
    /// # Errors
    /// [`LearnerError::Config`] if the demonstrations are empty or a setting is zero.
    pub fn new(
        reward_model: R,
        config: AdversarialConfig,
        ctx: &LearnerContext,
    ) -> Result<Self, LearnerError> {
        let name = reward_model.name();
        let bad = |reason: String| LearnerError::Config {
            learner: name,
            reason,
        };
        if config.minibatch == 0 || config.expert_thinning == 0 {
            return Err(bad(
                "minibatch and expert_thinning must be at least 1".into()
            ));
        }
        let mut rng = nn::Rng::seed_from_u64(envs_core::derive_seed(ctx.seed, 1));
        let expert = ctx.demos.thinned_pairs(config.expert_thinning, &mut rng);
        if expert.is_empty() {
            return Err(bad("the demonstrations hold no state-action pairs".into()));
        }
        let raw = pairs_matrix(&expert.obs, &expert.acts, expert.obs_dim, expert.act_dim);
        let mut input_normalizer = Normalizer::new(raw.ncols(), NormalizerConfig::default());
        input_normalizer.update(raw.as_ref());
        if config.input_normalization == InputNormalization::Expert {
            input_normalizer.freeze();
        }

        let make = ctx.make_env.clone();
        let envs = VecEnv::new(
            ctx.num_envs,
            envs_core::derive_seed(ctx.seed, 2),
            move || make(),
        );
        let agent = Agent::new(
            ctx.spec.obs_dim,
            ctx.spec.act_dim,
            &config.trpo,
            envs_core::derive_seed(ctx.seed, 3),
        );
        Ok(Self {
            steps_per_env: steps_per_env(&envs, ctx.steps_per_iteration),
            reward_model,
            config,
            agent,
            envs,
            expert,
            expert_raw: raw,
            input_normalizer,
            demo_density: None,
            rng,
        })
    }

    /// Gives every reward-model update the log-density of its rows under `snapshot` (a policy
    /// fitted to the demonstrations, such as behavioural cloning's), with the snapshot's own
    /// observation statistics.
    ///
    /// # Errors
    /// [`LearnerError::Config`] if the snapshot's dimensions differ from the task's.
    pub fn set_demo_density(&mut self, snapshot: PolicySnapshot) -> Result<(), LearnerError> {
        let (obs_dim, act_dim) = (self.expert.obs_dim, self.expert.act_dim);
        let sizes = snapshot.policy.mean_net().sizes();
        let (ours, theirs) = ((obs_dim, act_dim), (sizes[0], sizes[sizes.len() - 1]));
        if ours != theirs {
            return Err(LearnerError::Config {
                learner: self.reward_model.name(),
                reason: format!(
                    "the demonstrations' density maps {} observations to {} actions; the \
                     task has {obs_dim} and {act_dim}",
                    theirs.0, theirs.1
                ),
            });
        }
        self.demo_density = Some(snapshot);
        Ok(())
    }

    /// Continues from `snapshot`'s policy (behavioural cloning's, say) instead of the random
    /// initial one. Its observation statistics come along frozen: they are what the policy's
    /// weights were fitted to, and moving them would change the function being refined.
    ///
    /// # Errors
    /// [`LearnerError::Config`] if the snapshot's architecture differs from the learner's
    /// policy (TRPO's `policy_hidden` and the task's dimensions).
    pub fn warm_start(&mut self, snapshot: &PolicySnapshot) -> Result<(), LearnerError> {
        let (ours, theirs) = (self.agent.policy.mean_net(), snapshot.policy.mean_net());
        if ours.sizes() != theirs.sizes() || ours.activation() != theirs.activation() {
            return Err(LearnerError::Config {
                learner: self.reward_model.name(),
                reason: format!(
                    "cannot warm-start from a policy of layer sizes {:?} ({:?}): this learner's \
                     policy is {:?} ({:?}); set trpo.policy_hidden to match",
                    theirs.sizes(),
                    theirs.activation(),
                    ours.sizes(),
                    ours.activation()
                ),
            });
        }
        self.agent.policy = snapshot.policy.clone();
        self.agent.obs_normalizer = snapshot.obs_normalizer.clone();
        self.agent.obs_normalizer.freeze();
        Ok(())
    }

    /// The reward model, e.g. to inspect its energies in a test.
    pub fn reward_model(&self) -> &R {
        &self.reward_model
    }

    /// Normalised `(s, a)` rows of a batch of rollouts (first folding the batch into the
    /// running statistics, unless they are frozen).
    fn policy_inputs(&mut self, batch: &Rollouts) -> Mat<f32> {
        let mut m = pairs_matrix(&batch.obs, &batch.acts, batch.obs_dim, batch.act_dim);
        self.input_normalizer.update(m.as_ref());
        self.input_normalizer.normalize(m.as_mut());
        m
    }

    fn update_reward_model(
        &mut self,
        batch: &Rollouts,
        inputs: MatRef<'_, f32>,
    ) -> RewardModelStats {
        let mb = self.config.minibatch;
        let width = inputs.ncols();
        let (od, ad) = (batch.obs_dim, batch.act_dim);
        let mut pol = Mat::<f32>::zeros(mb, width);
        let mut exp = Mat::<f32>::zeros(mb, width);
        let mut pol_obs = Mat::<f32>::zeros(mb, od);
        let mut pol_act = Mat::<f32>::zeros(mb, ad);
        let mut exp_obs = Mat::<f32>::zeros(mb, od);
        let mut exp_act = Mat::<f32>::zeros(mb, ad);
        // The same observations under the demonstration density's own statistics.
        let (mut demo_pol_obs, mut demo_exp_obs) = (Mat::<f32>::zeros(mb, od), Mat::zeros(mb, od));
        let mut stats = RewardModelStats::default();
        for _ in 0..self.config.reward_updates {
            for r in 0..mb {
                let i = self.rng.random_range(0..batch.len());
                let k = self.rng.random_range(0..self.expert.len());
                for j in 0..width {
                    pol[(r, j)] = inputs[(i, j)];
                    exp[(r, j)] = self.expert_raw[(k, j)];
                }
                for j in 0..od {
                    pol_obs[(r, j)] = batch.obs[i * od + j];
                    exp_obs[(r, j)] = self.expert.obs[k * od + j];
                }
                for j in 0..ad {
                    pol_act[(r, j)] = batch.acts[i * ad + j];
                    exp_act[(r, j)] = self.expert.acts[k * ad + j];
                }
            }
            self.input_normalizer.normalize(exp.as_mut());
            let demo_log_prob = self.demo_density.as_ref().map(|density| {
                let log_prob = |obs: &Mat<f32>, normalized: &mut Mat<f32>, act: &Mat<f32>| {
                    normalized.copy_from(obs);
                    density.obs_normalizer.normalize(normalized.as_mut());
                    density.policy.log_prob(normalized.as_ref(), act.as_ref())
                };
                (
                    log_prob(&pol_obs, &mut demo_pol_obs, &pol_act),
                    log_prob(&exp_obs, &mut demo_exp_obs, &exp_act),
                )
            });
            self.agent.obs_normalizer.normalize(pol_obs.as_mut());
            self.agent.obs_normalizer.normalize(exp_obs.as_mut());
            let policy_log_prob = self
                .agent
                .policy
                .log_prob(pol_obs.as_ref(), pol_act.as_ref());
            let expert_log_prob = self
                .agent
                .policy
                .log_prob(exp_obs.as_ref(), exp_act.as_ref());
            stats = self.reward_model.update(&RewardBatch {
                policy: pol.as_ref(),
                expert: exp.as_ref(),
                policy_log_prob: &policy_log_prob,
                expert_log_prob: &expert_log_prob,
                demo_log_prob: demo_log_prob
                    .as_ref()
                    .map(|(policy, expert)| DemoLogProb { policy, expert }),
            });
        }
        stats
    }
}

impl<R: RewardModel> Learner for Adversarial<R> {
    fn name(&self) -> &'static str {
        self.reward_model.name()
    }

    fn train_iteration(&mut self) -> Result<IterationReport, LearnerError> {
        let learner = self.reward_model.name();
        let batch = collect(
            &mut self.envs,
            &self.agent.policy,
            &self.agent.obs_normalizer,
            self.steps_per_env,
            false,
            &mut self.rng,
        )
        .map_err(|source| LearnerError::Env { learner, source })?;
        let inputs = self.policy_inputs(&batch);
        let mut reward_stats = self.update_reward_model(&batch, inputs.as_ref());
        let rewards = self.reward_model.reward(inputs.as_ref());
        reward_stats.mean_reward =
            rewards.iter().map(|&r| f64::from(r)).sum::<f64>() / rewards.len().max(1) as f64;
        let policy = trpo_step(
            &mut self.agent,
            &batch,
            &rewards,
            &self.config.trpo,
            &mut self.rng,
        );
        let train_return = (!batch.finished.is_empty()).then(|| {
            batch.finished.iter().map(|e| e.episode_return).sum::<f64>()
                / batch.finished.len() as f64
        });
        Ok(IterationReport {
            env_steps: batch.len() as u64,
            finished: false,
            policy: Some(policy),
            reward_model: Some(reward_stats),
            supervised: None,
            train_return,
        })
    }

    fn snapshot(&self) -> PolicySnapshot {
        let mut obs_normalizer = self.agent.obs_normalizer.clone();
        obs_normalizer.freeze();
        PolicySnapshot {
            policy: self.agent.policy.clone(),
            obs_normalizer,
        }
    }
}

/// `[s | a]` rows from row-major observations and actions.
pub fn pairs_matrix(obs: &[f32], acts: &[f32], obs_dim: usize, act_dim: usize) -> Mat<f32> {
    let n = obs.len() / obs_dim.max(1);
    Mat::from_fn(n, obs_dim + act_dim, |i, j| {
        if j < obs_dim {
            obs[i * obs_dim + j]
        } else {
            acts[i * act_dim + j - obs_dim]
        }
    })
}
