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
//! With [`AdversarialConfig::policy_steps_per_reward_update`] = k > 1 (default 1), steps 3-4
//! run only on iterations 0, k, 2k, ...: the policy takes k steps on each reward, as OpenAI
//! baselines' GAIL does with `g_step = 3` and as Finn et al.'s GCL does with its inner policy
//! optimisation. The reward's input statistics fold in a policy batch only on those iterations
//! too, so the reward the k steps climb is one fixed function.
//! Reward models see state-action pairs normalised by running statistics that start from the
//! expert data and fold in every policy batch ([`InputNormalization::Running`], the default):
//! frozen expert statistics ([`InputNormalization::Expert`]) make every off-expert state of a
//! task whose expert states are tightly bunched a clipped outlier, which flattens the reward
//! (measured on the double pendulum in `docs/lab-notes.md`).
//!
//! The policy step is [`trpo`]'s, with the config's `trpo.entropy_coef`: 0 by default, so the
//! paper's entropy term `lambda H(pi)` of Algorithm 1 step 5 is off for every learner (GAIL's
//! code has none either; `docs/defaults.md` measures 0.01 against it).
//!
//! ## Absorbing states
//! On a task that can terminate, a learned reward's sign is a bias of its own: positive
//! everywhere, it pays the policy to stay alive; negative everywhere, to end early, whatever the
//! expert does. So each reward model's `Auto` form has chosen the sign from whether the
//! demonstrations mostly terminate. With [`AdversarialConfig::absorbing`] (off by default) the
//! driver instead follows Kostrikov et al., "Discriminator-Actor-Critic" (ICLR 2019): an episode
//! that terminates (not one cut by the time limit) goes on in an absorbing state, whose reward
//! the reward model learns like any pair's, so it is the model that says whether ending pays.
//! - Every reward-model row gains an indicator column, `[s | a | 0]` for real pairs and
//!   `[0 | 0 | 1]` for the absorbing pair (s and a zero in raw units). The `s` and `a` columns are
//!   normalised as without absorbing states, by statistics of the real pairs only (the zeros of
//!   absorbing rows would drag them); the indicator column is never normalised: 0 and 1 are
//!   already unit-scale, while statistics of a column that is almost all 0 would blow its 1s up
//!   to the clip.
//! - Each demonstration that ended by termination adds one absorbing row to the expert pairs,
//!   whatever the thinning, and each terminated episode of a policy batch one to the policy pairs
//!   (DAC: one absorbing transition per terminal one). Thinning keeps one expert step in
//!   `expert_thinning` but every absorbing row, so where the policy terminates as often as the
//!   expert, the expert side holds about `expert_thinning` times the policy side's share of
//!   absorbing rows, and the reward model rates the absorbing state as expert-like: a bonus for
//!   ending where the demonstrations end, none where they never do. Absorbing rows'
//!   log-densities, which only GCL's importance weights use, are those of the zero state and
//!   action: the absorbing state is a point with no density of its own, and this keeps every
//!   row on one code path.
//! - Minibatches draw each side's rows uniformly by default, so an absorbing row weighs one
//!   step. On a batch that seldom terminates (one absorbing row among 5,000) few minibatches
//!   hold it, and the absorbing state's reward stays where the untrained network put it, while
//!   the bootstrap below multiplies it by `1 / (1 - gamma)`. [`AbsorbingWeight::Tail`] weighs
//!   each absorbing row as that many steps instead (`docs/defaults.md` measures both).
//! - A terminated step bootstraps from the absorbing state's value `r_abs / (1 - gamma)`
//!   ([`absorbing_state_value`]), `r_abs` being the reward of the absorbing pair, relabelled
//!   with the batch, instead of from 0. The tail is infinite, not cut at the task's horizon,
//!   because a time limit bootstraps from the value of the state it cuts: an episode that
//!   survives is valued as going on forever, and an absorbing tail cut at the horizon would lose
//!   `gamma^n r_abs / (1 - gamma)` against it, a bias for survival when `r_abs > 0`. With the
//!   infinite tail, a reward model that pays every pair alike (the equilibrium) makes ending
//!   neither pay nor cost (`trpo`'s test
//!   `with_one_reward_everywhere_termination_neither_pays_nor_costs`).
//! - With absorbing states, `Auto` reward forms resolve as for demonstrations that do not
//!   terminate ([`AdversarialConfig::resolve_auto`]).

use envs_core::{BoxedEnv, EnvSpec, TaskFamily, VecEnv};
use faer::{Mat, MatRef};
use nn::check::{self, ConfigError};
use nn::{Normalizer, NormalizerConfig};
use rand::Rng;
use serde::{Deserialize, Serialize};
use trpo::{Agent, Boundary, Rollouts, TrpoConfig, collect, steps_per_env, trpo_step_timed};

use crate::{
    Demonstrations, IterationReport, Learner, LearnerContext, LearnerError, Pairs, PolicySnapshot,
    RewardModelStats, TimeSpent,
};

/// A learned reward: what GAIL, EB-GAIL and GCL each supply.
pub trait RewardModel: Send {
    /// Learner name (`gail`, `ebgail`, `gcl`).
    fn name(&self) -> &'static str;

    /// One update on equally sized minibatches of normalised `(s, a)` rows (with absorbing
    /// states `(s, a, indicator)`; see the module docs) from the policy and from the expert,
    /// with each row's log-probability under the current policy (GCL's importance weights need
    /// them; the others ignore them).
    fn update(&mut self, batch: &RewardBatch<'_>) -> RewardModelStats;

    /// The reward of each normalised row (as [`RewardModel::update`] sees them), as the policy
    /// should maximise it.
    fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32>;

    /// The model's own output on each normalised row, before it becomes a reward: EB-GAIL's
    /// energy D, GAIL's probability that a pair is the policy's, GCL's cost. The diagnostics
    /// of every iteration report its mean and spread on each side. Default: the reward, for a
    /// model whose output is its reward.
    fn score(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
        self.reward(inputs)
    }

    /// How many runs of three consecutive steps per side each update wants
    /// ([`RewardBatch::triples`], for terms on how the reward changes along a trajectory, such
    /// as GCL's local-constancy regulariser). Default 0: none are drawn, and the driver's
    /// random draws are those of a model without them.
    fn triples_per_update(&self) -> usize {
        0
    }

    /// What the model has learned so far (its network and optimiser), for a run's
    /// checkpoint. Default None: a model that cannot be saved, whose runs are not
    /// checkpointed.
    fn state(&self) -> Option<nn::TrainerState> {
        None
    }

    /// Continues from `state`, taken by [`RewardModel::state`] of a model built the same way.
    ///
    /// # Errors
    /// If `state` does not fit the model (the message says how).
    fn restore(&mut self, state: nn::TrainerState) -> Result<(), String> {
        let _ = state;
        Err(format!("{} cannot be restored", self.name()))
    }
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
    /// Runs of three consecutive steps of one episode, when the model asks for them
    /// ([`RewardModel::triples_per_update`]).
    pub triples: Option<Triples<'a>>,
}

/// Runs of three consecutive steps `t - 1, t, t + 1` of single episodes, normalised like the
/// other rows: with `n` runs, rows `i`, `n + i` and `2n + i` of a side are one run's three
/// pairs. A side whose episodes are all shorter than three steps has no rows.
#[derive(Clone, Copy)]
pub struct Triples<'a> {
    /// From the policy's batch.
    pub policy: MatRef<'a, f32>,
    /// From the demonstrations, unthinned (thinning would leave no consecutive steps).
    pub expert: MatRef<'a, f32>,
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
    /// The demonstration step: the expert side keeps one pair in this many of each trajectory
    /// ([`LearnerContext::demonstration_pairs`], the same pairs BC trains on). Default the
    /// family's ([`TaskFamily::demonstration_step`]: 5 basic, 20 locomotion); the harness sets
    /// the task's own ([`envs_core::TaskProtocol::demonstration_step`], cart-pole 10).
    pub expert_thinning: usize,
    /// Statistics that normalise the reward model's `(s, a)` inputs.
    pub input_normalization: InputNormalization,
    /// Absorbing states after termination (Kostrikov et al. 2019; see the module docs).
    /// Default false. Left out of the serialised config while false, so that the configs
    /// recorded with earlier runs read back equal and those runs stay reusable.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub absorbing: bool,
    /// How often the reward model's minibatches draw absorbing rows (with `absorbing` on).
    /// Default [`AbsorbingWeight::OneStep`]. Left out of the serialised config while default,
    /// as `absorbing` is.
    #[serde(default, skip_serializing_if = "AbsorbingWeight::is_one_step")]
    pub absorbing_weight: AbsorbingWeight,
    /// Policy steps per reward-model update (see the module docs). Default 1: the paper's
    /// Algorithm 1 alternates one of each. Left out of the serialised config while 1, as
    /// `absorbing` is.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub policy_steps_per_reward_update: usize,
    /// The policy step.
    pub trpo: TrpoConfig,
}

fn one() -> usize {
    1
}

/// What one absorbing row weighs against one real step when the reward model's minibatches
/// are drawn ([`AdversarialConfig::absorbing_weight`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum AbsorbingWeight {
    /// The same as a step: minibatches draw uniformly over a side's rows, as DAC's replay
    /// buffer holds one absorbing transition per terminal one. On a batch whose episodes seldom
    /// terminate, few minibatches hold the absorbing row at all.
    #[default]
    OneStep,
    /// As many steps as the policy step counts the absorbing state for: `1 / (1 - gamma)` (200
    /// at the default gamma), the discounted length of the infinite tail it is valued as.
    /// On the expert side divided by `expert_thinning`, since each kept expert step stands for
    /// that many. The reward model then sees each side's absorbing state as often as the
    /// side's discounted occupancy holds it.
    Tail,
}

impl AbsorbingWeight {
    fn is_one_step(&self) -> bool {
        *self == AbsorbingWeight::OneStep
    }
}

/// Draws reward-model rows from one side's rows: `real` real ones, then `absorbing` absorbing
/// ones that each weigh `weight` real ones.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RowSampler {
    real: usize,
    absorbing: usize,
    weight: f64,
}

impl RowSampler {
    fn draw(&self, rng: &mut nn::Rng) -> usize {
        if self.weight == 1.0 || self.absorbing == 0 || self.real == 0 {
            // Uniform over the rows, one draw: the stream every earlier run was made with.
            return rng.random_range(0..self.real + self.absorbing);
        }
        let tail = self.weight * self.absorbing as f64;
        if rng.random::<f64>() * (self.real as f64 + tail) < tail {
            self.real + rng.random_range(0..self.absorbing)
        } else {
            rng.random_range(0..self.real)
        }
    }
}

fn is_one(k: &usize) -> bool {
    *k == 1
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
            absorbing: false,
            absorbing_weight: AbsorbingWeight::OneStep,
            policy_steps_per_reward_update: 1,
            expert_thinning: family.demonstration_step(),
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

    /// Width of the reward model's input rows on `spec`'s task: `s` and `a`, and the absorbing
    /// indicator when absorbing states are on.
    pub fn reward_input_dim(&self, spec: &EnvSpec) -> usize {
        spec.obs_dim + spec.act_dim + usize::from(self.absorbing)
    }

    /// Whether a reward model's `Auto` form should take its never-positive variant, the one
    /// that pays for ending episodes: where most demonstrations end by termination (ending is
    /// what the expert does), unless absorbing states are on. With them every episode goes on
    /// (in the absorbing state) as one that does not terminate, and the learned reward of the
    /// absorbing state, not the sign of the reward, decides whether ending pays; so the form
    /// for demonstrations that do not terminate is the one to use.
    pub fn auto_reward_pays_for_ending(&self, demos: &Demonstrations) -> bool {
        !self.absorbing && demos.mostly_terminated()
    }

    /// The reward map of `form`: its own, or if it is `Auto` the one
    /// [`AdversarialConfig::auto_reward_pays_for_ending`] picks for these demonstrations (the
    /// one rule GAIL, EB-GAIL and GCL resolve `Auto` by).
    pub fn resolve_auto<M: RewardMaps>(&self, form: RewardForm<M>, demos: &Demonstrations) -> M {
        match form {
            RewardForm::Fixed(map) => map,
            RewardForm::Auto if self.auto_reward_pays_for_ending(demos) => M::PAYS_FOR_ENDING,
            RewardForm::Auto => M::PAYS_FOR_LIVING,
        }
    }

    /// Checks every field, naming the first one outside its range (`trpo.*` for the policy
    /// step's).
    ///
    /// # Errors
    /// [`ConfigError`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::at_least_one("minibatch", self.minibatch)?;
        check::at_least_one("reward_updates", self.reward_updates)?;
        check::at_least_one(
            "policy_steps_per_reward_update",
            self.policy_steps_per_reward_update,
        )?;
        check::at_least_one("expert_thinning", self.expert_thinning)?;
        self.trpo.validate().map_err(|e| e.within("trpo"))?;
        if !self.absorbing && self.absorbing_weight != AbsorbingWeight::OneStep {
            return Err(ConfigError::new(
                "absorbing_weight",
                "left at OneStep unless absorbing is true (there are no absorbing rows to weigh)",
                format!("{:?}", self.absorbing_weight),
            ));
        }
        // The absorbing state's value is r_abs / (1 - gamma).
        if self.absorbing && self.trpo.gamma >= 1.0 {
            return Err(ConfigError::new(
                "trpo.gamma",
                "below 1 with absorbing states (the absorbing state is worth r / (1 - gamma))",
                self.trpo.gamma,
            ));
        }
        Ok(())
    }
}

/// The reward maps of one reward model (every way it turns its output into the policy's
/// reward), with the two that `Auto` chooses between.
pub trait RewardMaps: Copy + PartialEq + std::fmt::Debug {
    /// What `Auto` becomes where ending episodes should pay: a never-positive reward.
    const PAYS_FOR_ENDING: Self;
    /// What `Auto` becomes elsewhere: a never-negative reward, so staying alive never costs.
    const PAYS_FOR_LIVING: Self;
}

/// A reward form as a learner's config states it: one of its model's maps, or `Auto`, which
/// [`AdversarialConfig::resolve_auto`] resolves from the demonstrations. A model holds a map,
/// so an unresolved form cannot reach it. Written as `"Auto"` or as the map's own name
/// (`"reward": "Paper"`), the spelling of a plain enum of all of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RewardForm<M> {
    /// Chosen from the demonstrations (see [`AdversarialConfig::resolve_auto`]).
    Auto,
    /// This map.
    Fixed(M),
}

impl<M: Serialize> Serialize for RewardForm<M> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            RewardForm::Auto => serializer.serialize_unit_variant("RewardForm", 0, "Auto"),
            RewardForm::Fixed(map) => map.serialize(serializer),
        }
    }
}

impl<'de, M: serde::de::DeserializeOwned> Deserialize<'de> for RewardForm<M> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::{Error, IntoDeserializer, value};
        let name = String::deserialize(deserializer)?;
        if name == "Auto" {
            return Ok(RewardForm::Auto);
        }
        let map: Result<M, value::Error> = M::deserialize(name.as_str().into_deserializer());
        map.map(RewardForm::Fixed)
            .map_err(|e| D::Error::custom(format!("{e}, or `Auto`")))
    }
}

/// An adversarial imitation learner: the shared loop around one [`RewardModel`].
pub struct Adversarial<R> {
    reward_model: R,
    config: AdversarialConfig,
    agent: Agent,
    envs: VecEnv<BoxedEnv>,
    /// The thinned expert pairs, then with absorbing states one zero pair (the absorbing state
    /// and action in raw units) per demonstration that ended by termination.
    expert: Pairs,
    /// Raw rows of the expert pairs, as the reward model sees them before normalisation:
    /// `[s | a]`, or with absorbing states `[s | a | 0]` and then `[0 | 0 | 1]` per absorbing
    /// pair.
    expert_raw: Mat<f32>,
    /// How many of the expert pairs (the last ones) are absorbing.
    expert_absorbing: usize,
    /// Statistics of the real pairs' `s` and `a` columns (never of the indicator column, never
    /// of absorbing pairs).
    input_normalizer: Normalizer,
    /// A fixed estimate of the demonstrations' policy, whose densities each reward-model
    /// update receives ([`RewardBatch::demo_log_prob`]).
    demo_density: Option<PolicySnapshot>,
    steps_per_env: usize,
    rng: nn::Rng,
    /// Wall seconds per part of training so far ([`Learner::time_spent`]).
    time_spent: TimeSpent,
    /// Iterations trained so far.
    iterations: usize,
    /// The statistics of the last reward-model update, reported again by the iterations
    /// that do not update it.
    last_update: RewardModelStats,
    /// Every demonstration step's raw reward-model row and the steps that can centre a run
    /// of three, when the model asks for runs ([`RewardModel::triples_per_update`]).
    expert_steps: Option<ConsecutiveSteps>,
}

/// What [`Adversarial`]'s training changes, saved by [`Learner::checkpoint`]; the rest of the
/// learner (the expert pairs, the demonstration density, the config) is rebuilt from the
/// context as it was at the start.
#[derive(Serialize, Deserialize)]
struct AdversarialState {
    agent: Agent,
    reward_model: nn::TrainerState,
    envs: envs_core::VecEnvState,
    input_normalizer: Normalizer,
    rng: nn::Rng,
    time_spent: TimeSpent,
    iterations: usize,
    last_update: RewardModelStats,
}

/// Raw reward-model rows of whole episodes, and the rows `t` whose `t - 1` and `t + 1` are
/// steps of the same episode.
struct ConsecutiveSteps {
    raw: Mat<f32>,
    centres: Vec<usize>,
}

impl ConsecutiveSteps {
    fn of(config: &AdversarialConfig, demos: &Demonstrations) -> Self {
        let (od, ad) = (demos.obs_dim, demos.act_dim);
        let raw = raw_inputs(config, &demos.obs, &demos.acts, od, ad, 0);
        let centres = (0..demos.num_episodes())
            .flat_map(|e| {
                let steps = demos.episode(e);
                steps.start + 1..steps.end.saturating_sub(1)
            })
            .collect();
        Self { raw, centres }
    }
}

/// The rows `t` of `batch` whose `t - 1` and `t + 1` are steps of the same episode.
fn triple_centres(batch: &Rollouts) -> Vec<usize> {
    let continues = |i: usize| batch.boundaries[i] == Boundary::Continues;
    (1..batch.len().saturating_sub(1))
        .filter(|&i| continues(i - 1) && continues(i))
        .collect()
}

/// `n` runs of three rows of `rows` centred on rows drawn from `centres` by `rng`, laid out as
/// [`Triples`] says, into `out`; no rows if there are no centres.
fn draw_triples(
    rows: MatRef<'_, f32>,
    centres: &[usize],
    n: usize,
    rng: &mut nn::Rng,
    out: &mut Mat<f32>,
) {
    let n = if centres.is_empty() { 0 } else { n };
    out.resize_with(3 * n, rows.ncols(), |_, _| 0.0);
    for r in 0..n {
        let t = centres[rng.random_range(0..centres.len())];
        for (k, step) in [t - 1, t, t + 1].into_iter().enumerate() {
            for j in 0..rows.ncols() {
                out[(k * n + r, j)] = rows[(step, j)];
            }
        }
    }
}

impl<R: RewardModel> Adversarial<R> {
    /// Builds the learner for `ctx` around `reward_model`.
    ///
    /// # Errors
    /// [`LearnerError::Config`] if the demonstrations are empty or a setting is out of range
    /// ([`AdversarialConfig::validate`]; the field is named as in the learner's config,
    /// `adversarial.*`).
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
        config
            .validate()
            .map_err(|e| bad(e.within("adversarial").to_string()))?;
        let (mut expert, rng) = ctx.demonstration_pairs(config.expert_thinning);
        if expert.is_empty() {
            return Err(bad("the demonstrations hold no state-action pairs".into()));
        }
        // One absorbing pair per demonstration that ended by termination, kept whatever the
        // thinning: the termination is a single event, not one of many near-duplicate steps.
        let absorbing = if config.absorbing {
            ctx.demos.episode_terminated.iter().filter(|&&t| t).count()
        } else {
            0
        };
        let (real, od, ad) = (expert.len(), expert.obs_dim, expert.act_dim);
        let raw = raw_inputs(&config, &expert.obs, &expert.acts, od, ad, absorbing);
        let mut input_normalizer = Normalizer::new(od + ad, NormalizerConfig::default());
        input_normalizer.update(raw.as_ref().submatrix(0, 0, real, od + ad));
        if config.input_normalization == InputNormalization::Expert {
            input_normalizer.freeze();
        }
        expert.obs.resize((real + absorbing) * od, 0.0);
        expert.acts.resize((real + absorbing) * ad, 0.0);
        let expert_steps = (reward_model.triples_per_update() > 0)
            .then(|| ConsecutiveSteps::of(&config, &ctx.demos));

        let make = ctx.make_env.clone();
        // Resumable: each copy keeps its episode's actions, so a checkpoint can save it.
        let envs = VecEnv::new(
            ctx.num_envs,
            envs_core::derive_seed(ctx.seed, 2),
            move || make(),
        )
        .resumable();
        let agent = Agent::try_new(
            ctx.spec.obs_dim,
            ctx.spec.act_dim,
            &config.trpo,
            envs_core::derive_seed(ctx.seed, 3),
        )
        // The config is valid by now, so only the task's dimensions can be refused here.
        .map_err(|e| bad(e.to_string()))?;
        Ok(Self {
            steps_per_env: steps_per_env(&envs, ctx.steps_per_iteration),
            reward_model,
            config,
            agent,
            envs,
            expert,
            expert_raw: raw,
            expert_absorbing: absorbing,
            input_normalizer,
            demo_density: None,
            rng,
            time_spent: TimeSpent::default(),
            iterations: 0,
            last_update: RewardModelStats::default(),
            expert_steps,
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

    /// The expert's state-action pairs the reward model trains on, without absorbing rows
    /// ([`LearnerContext::demonstration_pairs`] at `expert_thinning`).
    pub fn expert_pairs(&self) -> Pairs {
        let real = self.expert.len() - self.expert_absorbing;
        let (od, ad) = (self.expert.obs_dim, self.expert.act_dim);
        Pairs {
            obs_dim: od,
            act_dim: ad,
            obs: self.expert.obs[..real * od].to_vec(),
            acts: self.expert.acts[..real * ad].to_vec(),
        }
    }

    /// The demonstrations' density given by [`Adversarial::set_demo_density`], if any.
    pub fn demo_density(&self) -> Option<&PolicySnapshot> {
        self.demo_density.as_ref()
    }

    /// One iteration's batch: the current policy, sampling, over every copy.
    fn collect_batch(&mut self) -> Result<Rollouts, LearnerError> {
        collect(
            &mut self.envs,
            &self.agent.policy,
            &self.agent.obs_normalizer,
            self.steps_per_env,
            nn::ActionMode::Stochastic,
            &mut self.rng,
        )
        .map_err(|source| LearnerError::Env {
            learner: self.reward_model.name(),
            source,
        })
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

    /// Normalised reward-model rows of a batch of rollouts, one per step, then with absorbing
    /// states one absorbing row per terminated episode (first folding the steps into the
    /// running statistics, unless they are frozen).
    /// The batch's reward-model rows, normalised; `fold_in` first merges their statistics into
    /// the running ones.
    fn policy_inputs(&mut self, batch: &Rollouts, fold_in: bool) -> Mat<f32> {
        let (od, ad) = (batch.obs_dim, batch.act_dim);
        let absorbing = if self.config.absorbing {
            let terminated = |b: &&Boundary| **b == Boundary::Terminated;
            batch.boundaries.iter().filter(terminated).count()
        } else {
            0
        };
        let mut m = raw_inputs(&self.config, &batch.obs, &batch.acts, od, ad, absorbing);
        if fold_in {
            self.input_normalizer
                .update(m.as_ref().submatrix(0, 0, batch.len(), od + ad));
        }
        self.input_normalizer
            .normalize(m.as_mut().subcols_mut(0, od + ad));
        m
    }

    /// The reward of each of the batch's `steps` rows of `inputs`, and what a terminated
    /// episode bootstraps from: the absorbing state's value when `inputs` holds absorbing rows
    /// (after the steps), else nothing (value 0).
    fn relabel(&self, inputs: MatRef<'_, f32>, steps: usize) -> (Vec<f32>, Option<f32>) {
        // One pass over all rows, absorbing ones included: GCL's batch-shifted rewards depend
        // on the whole relabelled batch. Absorbing rows are identical, so any one is r_abs.
        let mut rewards = self.reward_model.reward(inputs);
        let terminal_value = rewards
            .get(steps)
            .map(|&r_abs| absorbing_state_value(r_abs, self.config.trpo.gamma));
        rewards.truncate(steps);
        (rewards, terminal_value)
    }

    /// The samplers of the policy side's rows (`steps` real, then `absorbing`) and of the
    /// expert pairs, weighing absorbing rows as the config says.
    fn row_samplers(&self, steps: usize, absorbing: usize) -> (RowSampler, RowSampler) {
        let tail = match self.config.absorbing_weight {
            AbsorbingWeight::OneStep => None,
            AbsorbingWeight::Tail => Some(1.0 / (1.0 - self.config.trpo.gamma)),
        };
        let policy = RowSampler {
            real: steps,
            absorbing,
            weight: tail.unwrap_or(1.0),
        };
        let expert = RowSampler {
            real: self.expert.len() - self.expert_absorbing,
            absorbing: self.expert_absorbing,
            weight: tail.map_or(1.0, |w| w / self.config.expert_thinning as f64),
        };
        (policy, expert)
    }

    /// The scores' mean and spread on every real pair of the policy's batch (the first
    /// `steps` rows of `inputs`) and on every real expert pair, under the model as it is now.
    /// Absorbing rows are left out: one point each, they would mostly measure how often
    /// episodes end.
    fn score_both_sides(
        &self,
        stats: &mut RewardModelStats,
        inputs: MatRef<'_, f32>,
        steps: usize,
    ) {
        let real_expert = self.expert.len() - self.expert_absorbing;
        let mut expert = self.expert_raw.as_ref().subrows(0, real_expert).to_owned();
        let normalized = self.input_normalizer.dim();
        self.input_normalizer
            .normalize(expert.as_mut().subcols_mut(0, normalized));
        let policy = self.reward_model.score(inputs.subrows(0, steps));
        let expert = self.reward_model.score(expert.as_ref());
        (stats.policy_score, stats.policy_score_std) = mean_and_std(&policy);
        (stats.expert_score, stats.expert_score_std) = mean_and_std(&expert);
    }

    fn update_reward_model(
        &mut self,
        batch: &Rollouts,
        inputs: MatRef<'_, f32>,
    ) -> RewardModelStats {
        let mb = self.config.minibatch;
        let width = inputs.ncols();
        let normalized = self.input_normalizer.dim();
        let (od, ad, steps) = (batch.obs_dim, batch.act_dim, batch.len());
        let mut pol = Mat::<f32>::zeros(mb, width);
        let mut exp = Mat::<f32>::zeros(mb, width);
        let mut pol_obs = Mat::<f32>::zeros(mb, od);
        let mut pol_act = Mat::<f32>::zeros(mb, ad);
        let mut exp_obs = Mat::<f32>::zeros(mb, od);
        let mut exp_act = Mat::<f32>::zeros(mb, ad);
        // The same observations under the demonstration density's own statistics.
        let (mut demo_pol_obs, mut demo_exp_obs) = (Mat::<f32>::zeros(mb, od), Mat::zeros(mb, od));
        let mut stats = RewardModelStats::default();
        let triples = self.reward_model.triples_per_update();
        // `expert_steps` is kept exactly when the model asks for runs.
        let policy_centres = match &self.expert_steps {
            Some(_) => triple_centres(batch),
            None => Vec::new(),
        };
        let (mut pol_triples, mut exp_triples) = (Mat::<f32>::new(), Mat::<f32>::new());
        let (policy_rows, expert_rows) = self.row_samplers(steps, inputs.nrows() - steps);
        for _ in 0..self.config.reward_updates {
            for r in 0..mb {
                let i = policy_rows.draw(&mut self.rng);
                let k = expert_rows.draw(&mut self.rng);
                for j in 0..width {
                    pol[(r, j)] = inputs[(i, j)];
                    exp[(r, j)] = self.expert_raw[(k, j)];
                }
                // Policy rows past the batch's steps are absorbing pairs: zero state and action.
                let real = i < steps;
                for j in 0..od {
                    pol_obs[(r, j)] = if real { batch.obs[i * od + j] } else { 0.0 };
                    exp_obs[(r, j)] = self.expert.obs[k * od + j];
                }
                for j in 0..ad {
                    pol_act[(r, j)] = if real { batch.acts[i * ad + j] } else { 0.0 };
                    exp_act[(r, j)] = self.expert.acts[k * ad + j];
                }
            }
            self.input_normalizer
                .normalize(exp.as_mut().subcols_mut(0, normalized));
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
            if let Some(steps) = &self.expert_steps {
                let rng = &mut self.rng;
                draw_triples(inputs, &policy_centres, triples, rng, &mut pol_triples);
                draw_triples(
                    steps.raw.as_ref(),
                    &steps.centres,
                    triples,
                    rng,
                    &mut exp_triples,
                );
                self.input_normalizer
                    .normalize(exp_triples.as_mut().subcols_mut(0, normalized));
            }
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
                triples: self.expert_steps.as_ref().map(|_| Triples {
                    policy: pol_triples.as_ref(),
                    expert: exp_triples.as_ref(),
                }),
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
        let mut clock = std::time::Instant::now();
        let mut lap = || {
            let seconds = clock.elapsed().as_secs_f64();
            clock = std::time::Instant::now();
            seconds
        };
        let batch = self.collect_batch()?;
        let collection = lap();
        self.time_spent.physics += batch.physics_seconds;
        self.time_spent.policy += collection - batch.physics_seconds;
        let update = self
            .iterations
            .is_multiple_of(self.config.policy_steps_per_reward_update);
        self.iterations += 1;
        let inputs = self.policy_inputs(&batch, update);
        if update {
            self.last_update = self.update_reward_model(&batch, inputs.as_ref());
        }
        let mut reward_stats = self.last_update;
        self.score_both_sides(&mut reward_stats, inputs.as_ref(), batch.len());
        self.time_spent.reward_model += lap();
        let (rewards, terminal_value) = self.relabel(inputs.as_ref(), batch.len());
        self.time_spent.relabel += lap();
        reward_stats.mean_reward =
            rewards.iter().map(|&r| f64::from(r)).sum::<f64>() / rewards.len().max(1) as f64;
        let (policy, trpo_parts) = trpo_step_timed(
            &mut self.agent,
            &batch,
            &rewards,
            terminal_value,
            &self.config.trpo,
            &mut self.rng,
        );
        self.time_spent.trpo += lap();
        self.time_spent.trpo_parts.add(&trpo_parts);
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

    fn time_spent(&self) -> Option<TimeSpent> {
        Some(self.time_spent)
    }

    fn checkpoint(&self) -> Option<String> {
        let state = AdversarialState {
            agent: self.agent.clone(),
            reward_model: self.reward_model.state()?,
            envs: self.envs.state()?,
            input_normalizer: self.input_normalizer.clone(),
            rng: self.rng.clone(),
            time_spent: self.time_spent,
            iterations: self.iterations,
            last_update: self.last_update,
        };
        // Every field is plain numbers and vectors, which serde_json always encodes (a
        // non-finite value becomes null, and resuming refuses it).
        serde_json::to_string(&state).ok()
    }

    fn resume(&mut self, checkpoint: &str) -> Result<(), LearnerError> {
        let learner = self.name();
        let refuse = |reason: String| LearnerError::Checkpoint { learner, reason };
        let state: AdversarialState =
            serde_json::from_str(checkpoint).map_err(|e| refuse(e.to_string()))?;
        let fits = |what: &str, saved: usize, built: usize| {
            (saved == built)
                .then_some(())
                .ok_or_else(|| refuse(format!("{what}: {saved} saved, {built} built")))
        };
        let (obs_dim, act_dim) = (self.envs.spec().obs_dim, self.envs.spec().act_dim);
        state.agent.check(obs_dim, act_dim).map_err(&refuse)?;
        let (policy, built) = (&state.agent.policy, &self.agent.policy);
        fits("policy parameters", policy.num_params(), built.num_params())?;
        let inputs = (&state.input_normalizer, &self.input_normalizer);
        fits(
            "reward-model input statistics",
            inputs.0.dim(),
            inputs.1.dim(),
        )?;
        nn::Persist::validate(inputs.0)
            .map_err(|e| refuse(format!("reward-model input statistics: {e}")))?;
        self.reward_model
            .restore(state.reward_model)
            .map_err(|e| refuse(format!("reward model: {e}")))?;
        self.envs
            .restore(&state.envs)
            .map_err(|e| refuse(e.to_string()))?;
        self.agent = state.agent;
        self.input_normalizer = state.input_normalizer;
        self.rng = state.rng;
        self.time_spent = state.time_spent;
        self.iterations = state.iterations;
        self.last_update = state.last_update;
        Ok(())
    }

    fn reward_scores(&self, obs: &[f32], acts: &[f32]) -> Option<Vec<f32>> {
        let (od, ad) = (self.expert.obs_dim, self.expert.act_dim);
        // Real pairs, never absorbing: the indicator column (if any) stays 0.
        let mut rows = raw_inputs(&self.config, obs, acts, od, ad, 0);
        self.input_normalizer
            .normalize(rows.as_mut().subcols_mut(0, od + ad));
        Some(self.reward_model.score(rows.as_ref()))
    }
}

/// Mean and (population) standard deviation, summed in f64; (0, 0) for no values.
fn mean_and_std(x: &[f32]) -> (f64, f64) {
    if x.is_empty() {
        return (0.0, 0.0);
    }
    let n = x.len() as f64;
    let mean = x.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = x
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    (mean, var.sqrt())
}

/// The value of the absorbing state when every step in it earns `reward`:
/// `reward / (1 - gamma)`, the discounted sum of an episode that never ends (see the module docs
/// for why the tail is not cut at the task's horizon).
pub fn absorbing_state_value(reward: f32, gamma: f64) -> f32 {
    (f64::from(reward) / (1.0 - gamma)) as f32
}

/// Raw reward-model rows of these pairs as `config` wants them: [`pairs_matrix`] without
/// absorbing states, [`absorbing_pairs_matrix`] with `absorbing` absorbing rows with them.
fn raw_inputs(
    config: &AdversarialConfig,
    obs: &[f32],
    acts: &[f32],
    obs_dim: usize,
    act_dim: usize,
    absorbing: usize,
) -> Mat<f32> {
    if config.absorbing {
        absorbing_pairs_matrix(obs, acts, obs_dim, act_dim, absorbing)
    } else {
        pairs_matrix(obs, acts, obs_dim, act_dim)
    }
}

/// `[s | a | 0]` rows from row-major observations and actions, then `absorbing` rows of the
/// absorbing pair `[0 | 0 | 1]`: the reward model's raw inputs with absorbing states.
pub fn absorbing_pairs_matrix(
    obs: &[f32],
    acts: &[f32],
    obs_dim: usize,
    act_dim: usize,
    absorbing: usize,
) -> Mat<f32> {
    let n = obs.len() / obs_dim.max(1);
    let width = obs_dim + act_dim;
    Mat::from_fn(n + absorbing, width + 1, |i, j| {
        if j == width {
            if i < n { 0.0 } else { 1.0 }
        } else if i >= n {
            0.0
        } else if j < obs_dim {
            obs[i * obs_dim + j]
        } else {
            acts[i * act_dim + j - obs_dim]
        }
    })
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

#[cfg(test)]
mod tests {
    use envs_core::Env;

    use super::*;
    use rand::SeedableRng;

    /// Pays `base + per_indicator * (last input)`, learning nothing: with absorbing states and
    /// [`PROBE`], 1 for a real row and 3 for an absorbing one.
    struct Probe {
        base: f32,
        per_indicator: f32,
    }

    const PROBE: Probe = Probe {
        base: 1.0,
        per_indicator: 2.0,
    };

    impl RewardModel for Probe {
        fn name(&self) -> &'static str {
            "probe"
        }
        fn update(&mut self, _: &RewardBatch<'_>) -> RewardModelStats {
            RewardModelStats::default()
        }
        fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
            let last = inputs.ncols() - 1;
            (0..inputs.nrows())
                .map(|i| self.base + self.per_indicator * inputs[(i, last)])
                .collect()
        }
    }

    /// Counts its updates, reports the count as its loss and pays 1 everywhere.
    struct Counting {
        updates: usize,
    }

    impl RewardModel for Counting {
        fn name(&self) -> &'static str {
            "counting"
        }
        fn update(&mut self, _: &RewardBatch<'_>) -> RewardModelStats {
            self.updates += 1;
            RewardModelStats {
                loss: self.updates as f64,
                ..RewardModelStats::default()
            }
        }
        fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
            vec![1.0; inputs.nrows()]
        }
    }

    /// With 3 policy steps per reward update, the model takes its 10 minibatch updates and the
    /// input statistics take in the policy's batch on iterations 0, 3 and 6 only; the
    /// iterations in between report the last update's statistics.
    #[test]
    fn with_three_policy_steps_per_update_the_reward_changes_every_third_iteration() {
        let config = AdversarialConfig {
            policy_steps_per_reward_update: 3,
            ..AdversarialConfig::for_family(TaskFamily::Basic)
        };
        let mut learner =
            Adversarial::new(Counting { updates: 0 }, config, &context([false; 3])).unwrap();
        let (mut updates, mut folded_in, mut losses) = (vec![], vec![], vec![]);
        for _ in 0..7 {
            let count = learner.input_normalizer.count();
            let report = learner.train_iteration().unwrap();
            updates.push(learner.reward_model.updates);
            folded_in.push(learner.input_normalizer.count() > count);
            losses.push(report.reward_model.unwrap().loss);
        }
        assert_eq!(updates, [10, 10, 10, 20, 20, 20, 30]);
        assert_eq!(folded_in, [true, false, false, true, false, false, true]);
        assert_eq!(losses, [10.0, 10.0, 10.0, 20.0, 20.0, 20.0, 30.0]);
    }

    /// 1 (the paper's alternation) is the default and is left out of the serialised config,
    /// so the configs of runs recorded before the option keep their fingerprints; another
    /// value is written and read back; 0 is refused by name.
    #[test]
    fn policy_steps_per_reward_update_defaults_to_one_and_is_written_only_when_not_one() {
        let config = AdversarialConfig::for_family(TaskFamily::Locomotion);
        assert_eq!(config.policy_steps_per_reward_update, 1);
        let json = serde_json::to_value(&config).unwrap();
        assert!(
            json.get("policy_steps_per_reward_update").is_none(),
            "{json}"
        );
        let three = AdversarialConfig {
            policy_steps_per_reward_update: 3,
            ..config.clone()
        };
        let json = serde_json::to_value(&three).unwrap();
        assert_eq!(json["policy_steps_per_reward_update"], 3);
        assert_eq!(
            serde_json::from_value::<AdversarialConfig>(json).unwrap(),
            three
        );
        let zero = AdversarialConfig {
            policy_steps_per_reward_update: 0,
            ..config
        };
        let err = zero.validate().unwrap_err().to_string();
        assert!(err.contains("policy_steps_per_reward_update"), "{err}");
    }

    /// Cart-pole-shaped demonstrations (4 observations, 1 action): episodes of 12, 10 and 8
    /// steps, step `i` observing `(i, i + 0.5, -i, 1)` and acting `i / 10`; which of them
    /// terminated is `terminated`.
    fn demos(terminated: [bool; 3]) -> Demonstrations {
        demos_shaped(4, 1, terminated)
    }

    /// [`demos`] for `od` observations and `ad` actions: observation component `j` of step `i`
    /// is that of cart-pole's pattern `j % 4` plus `j / 4`, action component `j` is `i / 10 + j`,
    /// so that no two components of a step are alike.
    fn demos_shaped(od: usize, ad: usize, terminated: [bool; 3]) -> Demonstrations {
        let n = 30;
        let pattern = |i: usize, j: usize| {
            let i = i as f32;
            [i, i + 0.5, -i, 1.0][j % 4] + (j / 4) as f32
        };
        Demonstrations {
            obs_dim: od,
            act_dim: ad,
            obs: (0..n)
                .flat_map(|i| (0..od).map(move |j| pattern(i, j)))
                .collect(),
            acts: (0..n)
                .flat_map(|i| (0..ad).map(move |j| i as f32 / 10.0 + j as f32))
                .collect(),
            rews: vec![1.0; n],
            episode_starts: vec![0, 12, 22],
            episode_terminated: terminated.to_vec(),
        }
    }

    const SEED: u64 = 11;

    /// Cart-pole with `demos(terminated)`, 40 steps per iteration on 2 copies.
    fn context(terminated: [bool; 3]) -> LearnerContext {
        context_of("cartpole", terminated)
    }

    /// `task` with [`demos_shaped`] demonstrations of its shape, 40 steps per iteration on 2
    /// copies.
    fn context_of(task: &'static str, terminated: [bool; 3]) -> LearnerContext {
        let spec = envs::make(task).unwrap().spec().clone();
        LearnerContext {
            demos: demos_shaped(spec.obs_dim, spec.act_dim, terminated),
            spec,
            seed: SEED,
            steps_per_iteration: 40,
            num_envs: 2,
            make_env: envs::factory(task).unwrap(),
        }
    }

    fn learner<R: RewardModel>(model: R, terminated: [bool; 3], absorbing: bool) -> Adversarial<R> {
        learner_on("cartpole", model, terminated, absorbing)
    }

    fn learner_on<R: RewardModel>(
        task: &'static str,
        model: R,
        terminated: [bool; 3],
        absorbing: bool,
    ) -> Adversarial<R> {
        let config = AdversarialConfig {
            absorbing,
            ..AdversarialConfig::for_family(TaskFamily::Basic)
        };
        Adversarial::new(model, config, &context_of(task, terminated)).unwrap()
    }

    fn probe_learner(terminated: [bool; 3], absorbing: bool) -> Adversarial<Probe> {
        learner(PROBE, terminated, absorbing)
    }

    /// The expert pairs the driver thins from `demos(terminated)` (its first draws).
    fn thinned(terminated: [bool; 3]) -> Pairs {
        let mut rng = nn::Rng::seed_from_u64(envs_core::derive_seed(SEED, 1));
        demos(terminated).thinned_pairs(5, &mut rng)
    }

    fn row(m: &Mat<f32>, i: usize) -> Vec<f32> {
        (0..m.ncols()).map(|j| m[(i, j)]).collect()
    }

    #[test]
    fn absorbing_is_off_by_default_and_absent_from_the_serialised_config() {
        let config = AdversarialConfig::for_family(TaskFamily::Basic);
        assert!(!config.absorbing);
        let json = serde_json::to_value(&config).unwrap();
        assert!(json.get("absorbing").is_none(), "{json}");
        // A config recorded before the option (cart-pole swing-up, entropy 0.01) reads back
        // and serialises to the same JSON, so its runs stay reusable.
        let recorded: serde_json::Value = serde_json::from_str(RECORDED).unwrap();
        let read: AdversarialConfig = serde_json::from_value(recorded.clone()).unwrap();
        assert!(!read.absorbing);
        assert_eq!(serde_json::to_value(&read).unwrap(), recorded);
        let on = AdversarialConfig {
            absorbing: true,
            ..config
        };
        let json = serde_json::to_value(&on).unwrap();
        assert_eq!(json["absorbing"], serde_json::Value::Bool(true));
        assert_eq!(
            serde_json::from_value::<AdversarialConfig>(json).unwrap(),
            on
        );
    }

    const RECORDED: &str = r#"{"expert_thinning":5,"input_normalization":"Running","minibatch":64,"reward_updates":10,"trpo":{"cg_iterations":10,"cg_residual_tol":1e-10,"damping":0.10000000149011612,"entropy_coef":0.01,"fisher_fraction":1.0,"gamma":0.995,"init_log_std":0.0,"kl_slack":1.5,"lambda":0.97,"line_search_shrink":0.5,"line_search_steps":10,"max_kl":0.01,"policy_hidden":[100,100],"standardize_advantages":true,"value":{"epochs":5,"hidden":[100,100],"lr":0.0010000000474974513,"minibatch":64}}}"#;

    /// Two of three demonstrations terminated: the expert rows are the thinned pairs with
    /// indicator 0, then two absorbing rows, zero but for the indicator, in raw units (and
    /// zero pairs for their log-densities); the input statistics are the real pairs' alone.
    #[test]
    fn each_terminated_demonstration_adds_one_absorbing_expert_row() {
        let terminated = [true, false, true];
        let learner = probe_learner(terminated, true);
        let real = thinned(terminated);
        let n = real.len();
        assert!(n >= 5, "{n} thinned pairs");
        assert_eq!(learner.expert_raw.shape(), (n + 2, 6));
        assert_eq!(learner.expert.len(), n + 2);
        for i in 0..n {
            let mut want = real.obs[i * 4..(i + 1) * 4].to_vec();
            want.extend_from_slice(&[real.acts[i], 0.0]);
            assert_eq!(row(&learner.expert_raw, i), want, "row {i}");
        }
        for i in n..n + 2 {
            assert_eq!(row(&learner.expert_raw, i), [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        }
        assert!(learner.expert.obs[n * 4..].iter().all(|&x| x == 0.0));
        assert_eq!(learner.expert.acts[n..], [0.0, 0.0]);
        let mut stats = Normalizer::new(5, NormalizerConfig::default());
        stats.update(pairs_matrix(&real.obs, &real.acts, 4, 1).as_ref());
        assert_eq!(learner.input_normalizer.count(), n as f64);
        assert_eq!(learner.input_normalizer.mean(), stats.mean());
        assert_eq!(learner.input_normalizer.var(), stats.var());
    }

    #[test]
    fn time_limited_demonstrations_add_no_absorbing_rows() {
        let terminated = [false; 3];
        let learner = probe_learner(terminated, true);
        let n = thinned(terminated).len();
        assert_eq!(learner.expert_raw.shape(), (n, 6));
        assert!((0..n).all(|i| learner.expert_raw[(i, 5)] == 0.0));
        // Without absorbing states, terminated demonstrations add nothing either.
        let terminated = [true, false, true];
        let off = probe_learner(terminated, false);
        assert_eq!(off.expert_raw.shape(), (thinned(terminated).len(), 5));
    }

    /// A policy batch of two terminated episodes and two cut ones (7 steps).
    fn batch() -> Rollouts {
        batch_shaped(4, 1)
    }

    /// Seven steps of `od` observations and `ad` actions ending as: continues, continues,
    /// terminated, cut, terminated, continues, cut.
    fn batch_shaped(od: usize, ad: usize) -> Rollouts {
        use Boundary::{Continues, Cut, Terminated};
        Rollouts {
            obs_dim: od,
            act_dim: ad,
            obs: (0..7 * od).map(|i| (i % 5) as f32 - 2.0).collect(),
            acts: (0..7 * ad).map(|i| i as f32 / (7 * ad) as f32).collect(),
            rewards: vec![0.0; 7],
            boundaries: vec![
                Continues,
                Continues,
                Terminated,
                Cut(0),
                Terminated,
                Continues,
                Cut(1),
            ],
            cut_obs: vec![0.0; 2 * od],
            finished: Vec::new(),
            physics_seconds: 0.0,
        }
    }

    /// In [`batch`] only row 1 has a step of its own episode on either side (rows 0-2 are one
    /// episode; 3 and 4 end alone; 5-6 is two steps); the demonstrations of 12, 10 and 8 steps
    /// centre runs on every step but their first and last.
    #[test]
    fn runs_of_three_are_centred_only_inside_episodes() {
        assert_eq!(triple_centres(&batch()), [1]);
        let config = AdversarialConfig::for_family(TaskFamily::Basic);
        let steps = ConsecutiveSteps::of(&config, &demos([true, false, true]));
        let expected: Vec<usize> = (1..11).chain(13..21).chain(23..29).collect();
        assert_eq!(steps.centres, expected);
        assert_eq!(steps.raw.shape(), (30, 5));
    }

    /// Each run is rows `t - 1, t, t + 1` of one drawn centre, at `i`, `n + i` and `2n + i`;
    /// with no centre there are no rows.
    #[test]
    fn drawn_triples_are_laid_out_run_by_run() {
        let rows = Mat::from_fn(30, 2, |i, j| (i * 10 + j) as f32);
        let mut rng = nn::Rng::seed_from_u64(3);
        let mut out = Mat::new();
        draw_triples(rows.as_ref(), &[5, 20], 3, &mut rng, &mut out);
        assert_eq!(out.shape(), (9, 2));
        for i in 0..3 {
            let t = out[(3 + i, 0)] as usize / 10;
            assert!(t == 5 || t == 20, "centre {t}");
            assert_eq!(row(&out, i), row(&rows, t - 1));
            assert_eq!(row(&out, 3 + i), row(&rows, t));
            assert_eq!(row(&out, 6 + i), row(&rows, t + 1));
        }
        draw_triples(rows.as_ref(), &[], 3, &mut rng, &mut out);
        assert_eq!(out.shape(), (0, 2));
    }

    /// Records the runs of three it is given.
    struct WantsTriples {
        seen: Vec<(usize, usize, Vec<f32>)>,
    }

    impl RewardModel for WantsTriples {
        fn name(&self) -> &'static str {
            "wants-triples"
        }
        fn update(&mut self, batch: &RewardBatch<'_>) -> RewardModelStats {
            let t = batch.triples.expect("asked for triples");
            let first_column = (0..t.expert.nrows()).map(|i| t.expert[(i, 0)]).collect();
            self.seen
                .push((t.policy.nrows(), t.expert.nrows(), first_column));
            RewardModelStats::default()
        }
        fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
            vec![1.0; inputs.nrows()]
        }
        fn triples_per_update(&self) -> usize {
            4
        }
    }

    /// A model that asks for 4 runs gets 12 rows a side in each of its 10 updates, and each
    /// expert run is three consecutive demonstration steps: the first observation, `i` at step
    /// `i` of the demonstrations, is normalised by one affine map, so its three values are
    /// equally spaced and rising. For a model that does not ask, the driver keeps no
    /// demonstration steps and draws no runs.
    #[test]
    fn a_model_that_asks_for_runs_of_three_gets_consecutive_steps() {
        let config = AdversarialConfig::for_family(TaskFamily::Basic);
        let model = WantsTriples { seen: Vec::new() };
        let mut learner = Adversarial::new(model, config, &context([false; 3])).unwrap();
        learner.train_iteration().unwrap();
        let seen = &learner.reward_model.seen;
        assert_eq!(seen.len(), 10);
        for (policy_rows, expert_rows, x) in seen {
            assert_eq!((*policy_rows, *expert_rows), (12, 12));
            for i in 0..4 {
                let (a, b, c) = (x[i], x[4 + i], x[8 + i]);
                assert!(b > a && ((c - b) - (b - a)).abs() < 1e-4, "{a} {b} {c}");
            }
        }
        assert!(learner.expert_steps.is_some());
        let plain = Adversarial::new(
            Counting { updates: 0 },
            AdversarialConfig::for_family(TaskFamily::Basic),
            &context([false; 3]),
        )
        .unwrap();
        assert!(plain.expert_steps.is_none());
    }

    /// Each terminated episode adds one absorbing row after the steps: indicator exactly 1
    /// (never normalised), `s` and `a` the raw zeros normalised like any row; the running
    /// statistics take in the 7 real steps only.
    #[test]
    fn each_terminated_policy_episode_adds_one_absorbing_row() {
        let mut learner = probe_learner([true, false, true], true);
        let before = learner.input_normalizer.clone();
        let batch = batch();
        let inputs = learner.policy_inputs(&batch, true);
        assert_eq!(inputs.shape(), (9, 6));
        let mut steps = before;
        steps.update(pairs_matrix(&batch.obs, &batch.acts, 4, 1).as_ref());
        assert_eq!(learner.input_normalizer.count(), steps.count());
        assert_eq!(learner.input_normalizer.mean(), steps.mean());
        let mut zero = Mat::<f32>::zeros(1, 5);
        learner.input_normalizer.normalize(zero.as_mut());
        let mut absorbing = row(&zero, 0);
        absorbing.push(1.0);
        assert!(absorbing[..5].iter().any(|&x| x != 0.0), "{absorbing:?}");
        for i in 7..9 {
            assert_eq!(row(&inputs, i), absorbing, "row {i}");
        }
        assert!((0..7).all(|i| inputs[(i, 5)] == 0.0));
        // Without absorbing states the rows are the steps alone, `[s | a]`.
        let mut off = probe_learner([true, false, true], false);
        assert_eq!(off.policy_inputs(&batch, true).shape(), (7, 5));
    }

    /// The probe pays 1 per step and 3 in the absorbing state, so a terminated episode
    /// bootstraps from 3 / (1 - 0.995) = 600; a batch with no termination has no such value.
    #[test]
    fn relabelling_gives_the_steps_rewards_and_the_absorbing_state_value() {
        let mut learner = probe_learner([true, false, true], true);
        let batch = batch();
        let inputs = learner.policy_inputs(&batch, true);
        let (rewards, terminal) = learner.relabel(inputs.as_ref(), batch.len());
        assert_eq!(rewards, vec![1.0; 7]);
        assert_eq!(terminal, Some(600.0));
        assert_eq!(absorbing_state_value(3.0, 0.995), 600.0);
        let mut cut = batch.clone();
        cut.boundaries[2] = Boundary::Cut(0);
        cut.boundaries[4] = Boundary::Cut(1);
        let inputs = learner.policy_inputs(&cut, true);
        assert_eq!(
            learner.relabel(inputs.as_ref(), cut.len()),
            (vec![1.0; 7], None)
        );
    }

    /// Whole iterations run with absorbing states on, on sampled cart-pole episodes: the
    /// random policy drops the pole within tens of steps, long before the 500-step time limit,
    /// so every episode that finishes here terminated.
    #[test]
    fn training_iterations_run_with_absorbing_states() {
        let mut learner = probe_learner([true, false, true], true);
        let mut finished = 0;
        for _ in 0..5 {
            let report = learner.train_iteration().unwrap();
            assert_eq!(report.env_steps, 40);
            assert!(report.policy.unwrap().value_loss.is_finite());
            finished += usize::from(report.train_return.is_some());
        }
        assert!(finished > 0, "no episode terminated in 5 iterations");
    }

    #[test]
    fn auto_forms_pay_for_ending_only_without_absorbing_states() {
        let config = AdversarialConfig::for_family(TaskFamily::Basic);
        let on = AdversarialConfig {
            absorbing: true,
            ..config.clone()
        };
        let (ending, living) = (demos([true, true, false]), demos([true, false, false]));
        assert!(config.auto_reward_pays_for_ending(&ending));
        assert!(!config.auto_reward_pays_for_ending(&living));
        assert!(!on.auto_reward_pays_for_ending(&ending));
        let spec = envs::make("cartpole").unwrap().spec().clone();
        assert_eq!(
            (config.reward_input_dim(&spec), on.reward_input_dim(&spec)),
            (5, 6)
        );
    }

    /// A stand-in for a reward model's maps: `true` pays for ending, `false` for living.
    impl RewardMaps for bool {
        const PAYS_FOR_ENDING: bool = true;
        const PAYS_FOR_LIVING: bool = false;
    }

    type Form = RewardForm<bool>;

    /// A form reads `"Auto"` as `Auto` and any other name as its map's (GAIL's test covers the
    /// round trip on real maps).
    #[test]
    fn a_reward_form_reads_auto_or_a_map_s_name() {
        #[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
        enum Named {
            Ending,
            Living,
        }
        let read = |text: &str| serde_json::from_str::<RewardForm<Named>>(text);
        assert_eq!(read("\"Auto\"").unwrap(), RewardForm::Auto);
        assert_eq!(
            read("\"Living\"").unwrap(),
            RewardForm::Fixed(Named::Living)
        );
        assert_eq!(
            read("\"Ending\"").unwrap(),
            RewardForm::Fixed(Named::Ending)
        );
        assert!(read("\"auto\"").is_err());
    }

    /// `Auto` takes the form that pays for ending where most demonstrations terminate (2 of 3)
    /// and the one that pays for living where most are cut by the time limit (1 of 3, or none);
    /// with absorbing states always the latter; any other form is kept as it is.
    #[test]
    fn auto_resolves_from_how_the_demonstrations_end() {
        let off = AdversarialConfig::for_family(TaskFamily::Basic);
        let on = AdversarialConfig {
            absorbing: true,
            ..off.clone()
        };
        let terminating = demos([true, true, false]);
        let time_limited = demos([true, false, false]);
        let never = demos([false; 3]);
        assert!(off.resolve_auto(Form::Auto, &terminating));
        assert!(!off.resolve_auto(Form::Auto, &time_limited));
        assert!(!off.resolve_auto(Form::Auto, &never));
        assert!(!on.resolve_auto(Form::Auto, &terminating));
        for map in [true, false] {
            for demos in [&terminating, &never] {
                assert_eq!(off.resolve_auto(Form::Fixed(map), demos), map);
                assert_eq!(on.resolve_auto(Form::Fixed(map), demos), map);
            }
        }
    }

    /// Each setting outside its range is refused by `Adversarial::new` with a config error that
    /// names it as the learner's config spells it (what `--set LEARNER.FIELD=...` takes),
    /// before any network is built: zero widths in the policy or value network no longer reach
    /// nn's panic.
    #[test]
    fn a_setting_out_of_range_is_a_config_error_naming_its_path() {
        type Edit = fn(&mut AdversarialConfig);
        let cases: [(Edit, &str); 17] = [
            (|c| c.minibatch = 0, "adversarial.minibatch"),
            (|c| c.reward_updates = 0, "adversarial.reward_updates"),
            (|c| c.expert_thinning = 0, "adversarial.expert_thinning"),
            (
                |c| c.trpo.policy_hidden = vec![0],
                "adversarial.trpo.policy_hidden",
            ),
            (
                |c| c.trpo.value.hidden = vec![0],
                "adversarial.trpo.value.hidden",
            ),
            (|c| c.trpo.value.epochs = 0, "adversarial.trpo.value.epochs"),
            (|c| c.trpo.value.lr = f32::NAN, "adversarial.trpo.value.lr"),
            (|c| c.trpo.max_kl = 0.0, "adversarial.trpo.max_kl"),
            (|c| c.trpo.max_kl = f64::INFINITY, "adversarial.trpo.max_kl"),
            (|c| c.trpo.gamma = 1.5, "adversarial.trpo.gamma"),
            (|c| c.trpo.lambda = -0.1, "adversarial.trpo.lambda"),
            (
                |c| c.trpo.cg_iterations = 0,
                "adversarial.trpo.cg_iterations",
            ),
            (
                |c| c.trpo.fisher_fraction = 0.0,
                "adversarial.trpo.fisher_fraction",
            ),
            (
                |c| c.trpo.fisher_fraction = 1.5,
                "adversarial.trpo.fisher_fraction",
            ),
            (
                |c| c.trpo.entropy_coef = f64::NAN,
                "adversarial.trpo.entropy_coef",
            ),
            (
                |c| {
                    c.absorbing = true;
                    c.trpo.gamma = 1.0;
                },
                "adversarial.trpo.gamma",
            ),
            (
                |c| c.absorbing_weight = AbsorbingWeight::Tail,
                "adversarial.absorbing_weight",
            ),
        ];
        let ctx = context([true, false, true]);
        let ok = AdversarialConfig::for_family(TaskFamily::Basic);
        assert!(ok.validate().is_ok());
        assert!(
            AdversarialConfig::for_family(TaskFamily::Locomotion)
                .validate()
                .is_ok()
        );
        for (edit, field) in cases {
            let mut config = ok.clone();
            edit(&mut config);
            let direct = config.validate().unwrap_err();
            assert_eq!(format!("adversarial.{}", direct.field), field);
            match Adversarial::new(PROBE, config, &ctx) {
                Err(LearnerError::Config { learner, reason }) => {
                    assert_eq!(learner, "probe");
                    assert!(reason.starts_with(&format!("{field} must be")), "{reason}");
                }
                Err(other) => panic!("{field}: expected a config error, got {other}"),
                Ok(_) => panic!("{field}: accepted"),
            }
        }
        // gamma = 1 is a valid discount without absorbing states.
        let mut undiscounted = ok;
        undiscounted.trpo.gamma = 1.0;
        assert!(undiscounted.validate().is_ok());
    }

    /// Both sides in one matrix, expert rows first, whatever size `out` had before.
    /// Rows are `[s | a]`, and with absorbing states `[s | a | 0]` followed by the absorbing
    /// pairs `[0 | 0 | 1]`, for two observations and two actions (so that a component's index
    /// within its step counts).
    #[test]
    fn pair_rows_hold_each_step_s_state_and_actions() {
        let obs = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let acts = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0];
        let rows = |m: Mat<f32>| -> Vec<Vec<f32>> {
            (0..m.nrows())
                .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
                .collect()
        };
        assert_eq!(
            rows(pairs_matrix(&obs, &acts, 2, 2)),
            [
                [1.0, 2.0, 10.0, 20.0],
                [3.0, 4.0, 30.0, 40.0],
                [5.0, 6.0, 50.0, 60.0]
            ]
        );
        assert_eq!(
            rows(absorbing_pairs_matrix(&obs, &acts, 2, 2, 2)),
            [
                [1.0, 2.0, 10.0, 20.0, 0.0],
                [3.0, 4.0, 30.0, 40.0, 0.0],
                [5.0, 6.0, 50.0, 60.0, 0.0],
                [0.0, 0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, 0.0, 0.0, 1.0]
            ]
        );
    }

    #[test]
    fn a_stacked_batch_is_the_expert_rows_then_the_policy_rows() {
        let expert = Mat::from_fn(2, 3, |i, j| (10 * i + j) as f32);
        let policy = Mat::from_fn(3, 3, |i, j| -((10 * i + j) as f32) - 1.0);
        let batch = RewardBatch {
            policy: policy.as_ref(),
            expert: expert.as_ref(),
            policy_log_prob: &[0.0; 3],
            expert_log_prob: &[0.0; 2],
            demo_log_prob: None,
            triples: None,
        };
        let stacked = batch.stacked();
        assert_eq!(stacked.shape(), (5, 3));
        for i in 0..2 {
            assert_eq!(row(&stacked, i), row(&expert, i));
        }
        for i in 0..3 {
            assert_eq!(row(&stacked, 2 + i), row(&policy, i));
        }
        let mut out = Mat::<f32>::zeros(7, 1);
        batch.stack_into(&mut out);
        assert_eq!(out, stacked);
    }

    /// Locomotion's defaults thin more and subsample the Fisher products (0.2); the basic
    /// tasks' use every fifth expert step and the whole batch.
    #[test]
    fn each_family_has_its_thinning_and_fisher_fraction() {
        let basic = AdversarialConfig::for_family(TaskFamily::Basic);
        let locomotion = AdversarialConfig::for_family(TaskFamily::Locomotion);
        assert_eq!(
            (basic.expert_thinning, basic.trpo.fisher_fraction),
            (5, 1.0)
        );
        assert_eq!(
            (locomotion.expert_thinning, locomotion.trpo.fisher_fraction),
            (20, 0.2)
        );
        assert_eq!((basic.minibatch, basic.reward_updates), (64, 10));
    }

    /// A warm start takes the snapshot's policy and its statistics, frozen; a policy of another
    /// architecture (other widths, or another activation) is refused naming the setting.
    #[test]
    fn a_warm_start_takes_a_policy_of_the_same_architecture_only() {
        let mut learner = probe_learner([true, false, true], false);
        // The learner goes by its reward model's name.
        assert_eq!(Learner::name(&learner), "probe");
        let mut snapshot = learner.snapshot();
        snapshot.policy.log_std_mut()[0] = -0.7;
        snapshot.obs_normalizer.unfreeze();
        learner.warm_start(&snapshot).unwrap();
        assert_eq!(learner.agent.policy.params(), snapshot.policy.params());
        assert!(learner.agent.obs_normalizer.is_frozen());
        for (hidden, activation) in [
            (vec![32], nn::Activation::Tanh),
            (vec![100, 100], nn::Activation::Relu),
        ] {
            let mut config = nn::GaussianPolicyConfig::new(4, 1);
            config.hidden = hidden;
            config.activation = activation;
            let other = PolicySnapshot {
                policy: nn::GaussianPolicy::new(&config, &mut nn::Rng::seed_from_u64(1)),
                obs_normalizer: snapshot.obs_normalizer.clone(),
            };
            match learner.warm_start(&other) {
                Err(LearnerError::Config { reason, .. }) => {
                    assert!(reason.contains("trpo.policy_hidden"), "{reason}");
                }
                other => panic!("{activation:?}: {:?}", other.is_ok()),
            }
        }
        assert_eq!(learner.agent.policy.params(), snapshot.policy.params());
    }

    /// What one reward-model update was handed.
    struct Seen {
        policy: Mat<f32>,
        expert: Mat<f32>,
        policy_log_prob: Vec<f32>,
        expert_log_prob: Vec<f32>,
        demo_log_prob: Option<(Vec<f32>, Vec<f32>)>,
    }

    /// Records every update; its loss is the number of updates so far.
    #[derive(Default)]
    struct Recorder {
        seen: Vec<Seen>,
    }

    impl RewardModel for Recorder {
        fn name(&self) -> &'static str {
            "recorder"
        }
        fn update(&mut self, batch: &RewardBatch<'_>) -> RewardModelStats {
            self.seen.push(Seen {
                policy: batch.policy.to_owned(),
                expert: batch.expert.to_owned(),
                policy_log_prob: batch.policy_log_prob.to_vec(),
                expert_log_prob: batch.expert_log_prob.to_vec(),
                demo_log_prob: batch
                    .demo_log_prob
                    .map(|d| (d.policy.to_vec(), d.expert.to_vec())),
            });
            RewardModelStats {
                loss: self.seen.len() as f64,
                ..RewardModelStats::default()
            }
        }
        fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
            vec![0.0; inputs.nrows()]
        }
    }

    /// Scores a row by its first column, so that a test can compute what it should report.
    struct FirstColumn;

    impl RewardModel for FirstColumn {
        fn name(&self) -> &'static str {
            "first-column"
        }
        fn update(&mut self, _: &RewardBatch<'_>) -> RewardModelStats {
            RewardModelStats::default()
        }
        fn reward(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
            vec![0.0; inputs.nrows()]
        }
        fn score(&self, inputs: MatRef<'_, f32>) -> Vec<f32> {
            (0..inputs.nrows()).map(|i| inputs[(i, 0)]).collect()
        }
    }

    /// The reported scores are of every real pair of each side, normalised as the model sees
    /// them: the policy's batch without its absorbing rows, and every expert pair without the
    /// absorbing ones.
    #[test]
    fn the_reported_scores_are_over_every_real_pair_of_each_side() {
        let mut learner = learner_on("cartpole", FirstColumn, [true, false, true], true);
        let (od, ad) = (learner.expert.obs_dim, learner.expert.act_dim);
        let batch = batch_shaped(od, ad);
        let inputs = learner.policy_inputs(&batch, true);
        assert!(inputs.nrows() > batch.len(), "the batch has absorbing rows");
        let mut stats = RewardModelStats::default();
        learner.score_both_sides(&mut stats, inputs.as_ref(), batch.len());
        let policy: Vec<f32> = (0..batch.len()).map(|i| inputs[(i, 0)]).collect();
        assert_eq!(
            (stats.policy_score, stats.policy_score_std),
            mean_and_std(&policy)
        );
        let real = learner.expert.len() - learner.expert_absorbing;
        assert!(learner.expert_absorbing > 0 && real > 1);
        let mut expert = learner.expert_raw.as_ref().subrows(0, real).to_owned();
        learner
            .input_normalizer
            .normalize(expert.as_mut().subcols_mut(0, od + ad));
        let expert: Vec<f32> = (0..real).map(|i| expert[(i, 0)]).collect();
        assert_eq!(
            (stats.expert_score, stats.expert_score_std),
            mean_and_std(&expert)
        );
        assert!(stats.expert_score_std > 0.0 && stats.policy_score_std > 0.0);
        assert_eq!(mean_and_std(&[1.0, 3.0]), (2.0, 1.0));
    }

    /// The index of the row of `m` that is bitwise `row`.
    fn find_row(m: MatRef<'_, f32>, row: &[f32]) -> Option<usize> {
        (0..m.nrows()).find(|&i| (0..m.ncols()).all(|j| m[(i, j)].to_bits() == row[j].to_bits()))
    }

    /// Raw `(s, a)` of the pairs `rows` picked from `obs` and `acts` (`od` and `ad` wide); a row
    /// past the pairs (an absorbing one) is the zero state and action.
    fn gathered(
        obs: &[f32],
        acts: &[f32],
        rows: &[usize],
        (od, ad): (usize, usize),
    ) -> (Mat<f32>, Mat<f32>) {
        let n = acts.len() / ad;
        let pick = |values: &[f32], width: usize| {
            Mat::from_fn(rows.len(), width, |r, j| {
                if rows[r] < n {
                    values[rows[r] * width + j]
                } else {
                    0.0
                }
            })
        };
        (pick(obs, od), pick(acts, ad))
    }

    /// `reward_updates` updates, each of `minibatch` rows per side: policy rows drawn from the
    /// batch's normalised inputs (absorbing rows included), expert rows from the normalised
    /// expert pairs, and beside every row its log-probability under the current policy and
    /// under the demonstrations' density, of that row's own raw state and action (the zero
    /// pair for an absorbing row) under each one's own observation statistics. The update
    /// returns the last update's statistics.
    #[test]
    fn every_reward_update_gets_matching_rows_and_log_probabilities() {
        // The swimmer has two actions, so that an action's index within its row counts.
        for task in ["cartpole", "swimmer"] {
            check_reward_updates(task);
        }
    }

    fn check_reward_updates(task: &'static str) {
        let mut learner = learner_on(task, Recorder::default(), [true, false, true], true);
        let (od, ad) = (learner.expert.obs_dim, learner.expert.act_dim);
        // A density unlike the policy, with observation statistics of its own.
        let mut density = learner.snapshot();
        density.policy.log_std_mut()[0] = -1.0;
        density.obs_normalizer = Normalizer::new(od, NormalizerConfig::default());
        density
            .obs_normalizer
            .update(Mat::from_fn(3, od, |i, j| (i * od + j) as f32).as_ref());
        assert!(learner.demo_density().is_none());
        learner.set_demo_density(density.clone()).unwrap();
        assert!(learner.demo_density().is_some());
        let batch = batch_shaped(od, ad);
        let inputs = learner.policy_inputs(&batch, true);
        let stats = learner.update_reward_model(&batch, inputs.as_ref());
        let (mb, updates) = (learner.config.minibatch, learner.config.reward_updates);
        assert_eq!(stats.loss, updates as f64);
        let seen = &learner.reward_model().seen;
        assert_eq!(seen.len(), updates);
        let mut expert_raw = learner.expert_raw.clone();
        learner
            .input_normalizer
            .normalize(expert_raw.as_mut().subcols_mut(0, od + ad));
        let log_prob = |snapshot: &PolicySnapshot, (obs, act): (Mat<f32>, Mat<f32>)| {
            let mut obs = obs;
            snapshot.obs_normalizer.normalize(obs.as_mut());
            snapshot.policy.log_prob(obs.as_ref(), act.as_ref())
        };
        let policy = PolicySnapshot {
            policy: learner.agent.policy.clone(),
            obs_normalizer: learner.agent.obs_normalizer.clone(),
        };
        let mut absorbing_rows = 0;
        for update in seen {
            assert_eq!((update.policy.nrows(), update.expert.nrows()), (mb, mb));
            let rows_of = |side: &Mat<f32>, from: MatRef<'_, f32>| -> Vec<usize> {
                (0..mb)
                    .map(|r| {
                        let row: Vec<f32> = (0..od + ad + 1).map(|j| side[(r, j)]).collect();
                        find_row(from, &row).expect("a row of the batch")
                    })
                    .collect()
            };
            let p = rows_of(&update.policy, inputs.as_ref());
            let e = rows_of(&update.expert, expert_raw.as_ref());
            absorbing_rows += p.iter().filter(|&&i| i >= batch.len()).count();
            let p_pairs = || gathered(&batch.obs, &batch.acts, &p, (od, ad));
            let e_pairs = || gathered(&learner.expert.obs, &learner.expert.acts, &e, (od, ad));
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&update.policy_log_prob),
                bits(&log_prob(&policy, p_pairs()))
            );
            assert_eq!(
                bits(&update.expert_log_prob),
                bits(&log_prob(&policy, e_pairs()))
            );
            let (demo_p, demo_e) = update.demo_log_prob.as_ref().expect("a density was set");
            assert_eq!(bits(demo_p), bits(&log_prob(&density, p_pairs())));
            assert_eq!(bits(demo_e), bits(&log_prob(&density, e_pairs())));
            assert_ne!(demo_p, &update.policy_log_prob);
        }
        assert!(
            absorbing_rows > 0,
            "{task}: no absorbing row drawn in {updates} updates"
        );
    }

    /// One iteration's time, split into its parts: each part is positive, they add up to no
    /// more than the iteration's own wall time (they are consecutive laps of one clock, and the
    /// physics is part of the collection lap), and the reward-model statistics carry the mean
    /// of the relabelled rewards (a model that pays 0.25 for every step) and the training return
    /// the mean of the finished episodes' true returns.
    #[test]
    fn an_iteration_s_time_parts_fit_in_its_wall_time_and_its_mean_reward_is_the_rewards() {
        let quarter = || Probe {
            base: 0.25,
            per_indicator: 0.0,
        };
        let mut one = learner(quarter(), [true, false, true], false);
        let start = std::time::Instant::now();
        let report = one.train_iteration().unwrap();
        let wall = start.elapsed().as_secs_f64();
        let t = one.time_spent().unwrap();
        let parts = [
            ("physics", t.physics),
            ("policy", t.policy),
            ("reward_model", t.reward_model),
            ("relabel", t.relabel),
            ("trpo", t.trpo),
        ];
        for (name, seconds) in parts {
            assert!(seconds > 0.0, "{name}: {seconds} s");
        }
        let sum: f64 = parts.iter().map(|(_, s)| s).sum();
        assert!(sum <= wall, "parts {sum} s, wall {wall} s: {t:?}");
        assert_eq!(report.reward_model.unwrap().mean_reward, 0.25);
        // The training return is the mean return of the episodes the iteration finished: those
        // of the same first collection by a twin learner.
        let mut twin = learner(quarter(), [true, false, true], false);
        let batch = twin.collect_batch().unwrap();
        let returns: Vec<f64> = batch.finished.iter().map(|e| e.episode_return).collect();
        assert!(returns.len() >= 2, "{returns:?}");
        let mean = returns.iter().sum::<f64>() / returns.len() as f64;
        assert_eq!(report.train_return, Some(mean));
    }

    /// With every row weighing one step, the sampler makes the one uniform draw per row that
    /// every run before `AbsorbingWeight` made, so their numbers stay reproducible.
    #[test]
    fn one_step_weights_draw_the_stream_of_earlier_runs() {
        for (real, absorbing) in [(5000, 3), (40, 0), (0, 2)] {
            let sampler = RowSampler {
                real,
                absorbing,
                weight: 1.0,
            };
            let (mut a, mut b) = (nn::Rng::seed_from_u64(5), nn::Rng::seed_from_u64(5));
            for _ in 0..1000 {
                assert_eq!(sampler.draw(&mut a), b.random_range(0..real + absorbing));
            }
        }
    }

    /// A `Tail`-weighted absorbing row is drawn in proportion to its weight (200 steps' worth
    /// against 5,000 real rows: 3.85% of draws, where one step's worth would give 0.02%), and
    /// the real rows stay uniform.
    #[test]
    fn tail_weighted_absorbing_rows_are_drawn_in_proportion_to_their_weight() {
        let sampler = RowSampler {
            real: 5000,
            absorbing: 2,
            weight: 200.0,
        };
        let mut rng = nn::Rng::seed_from_u64(9);
        let n = 200_000;
        let (mut absorbing, mut real_sum, mut seen) = (0usize, 0.0f64, [0usize; 2]);
        for _ in 0..n {
            let row = sampler.draw(&mut rng);
            if row >= 5000 {
                absorbing += 1;
                seen[row - 5000] += 1;
            } else {
                real_sum += row as f64;
            }
        }
        let p = 400.0 / 5400.0;
        let sd = (n as f64 * p * (1.0 - p)).sqrt();
        assert!(
            (absorbing as f64 - n as f64 * p).abs() < 5.0 * sd,
            "{absorbing} of {n}"
        );
        assert!(seen[0] > 0 && seen[1] > 0, "{seen:?}");
        let real_mean = real_sum / (n - absorbing) as f64;
        assert!((real_mean - 2499.5).abs() < 20.0, "{real_mean}");
    }

    /// `Tail` weighs a policy batch's absorbing rows at `1 / (1 - gamma)` steps and the expert's
    /// at that over the thinning (each kept expert step stands for `expert_thinning`); `OneStep`
    /// weighs both at one.
    #[test]
    fn tail_weights_follow_gamma_and_the_expert_thinning() {
        let mut one = learner(PROBE, [true, false, true], true);
        let (policy, expert) = one.row_samplers(40, 3);
        assert_eq!((policy.real, policy.absorbing, policy.weight), (40, 3, 1.0));
        assert_eq!(expert.absorbing, 2);
        assert_eq!(expert.real + 2, one.expert.len());
        assert_eq!(expert.weight, 1.0);
        one.config.absorbing_weight = AbsorbingWeight::Tail;
        let (policy, expert) = one.row_samplers(40, 3);
        let tail = 1.0 / (1.0 - one.config.trpo.gamma);
        assert!((tail - 200.0).abs() < 1e-9);
        assert_eq!(policy.weight, tail);
        assert_eq!(expert.weight, tail / 5.0);
    }
}
