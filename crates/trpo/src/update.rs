//! One TRPO iteration (Schulman et al. 2015, Algorithm "single path", with GAE).

use faer::{Mat, MatRef};
use nn::check::{self, ConfigError};
use nn::{
    FisherOperator, GaussianPolicy, GaussianPolicyConfig, MlpCache, Normalizer, NormalizerConfig,
};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::Boundary;
use crate::rollout::Rollouts;
use crate::value::{ValueConfig, ValueFunction};
use crate::{Advantages, backtracking_line_search, conjugate_gradient, dot, gae, standardize};

/// TRPO's hyperparameters. Defaults are those of GAIL's code (Ho & Ermon 2016), which the
/// EB-GAIL paper's protocol follows (`docs/tasks.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrpoConfig {
    /// Bound on the mean KL(old || new) of one step. Default 0.01.
    pub max_kl: f64,
    /// The line search accepts a step whose measured KL is at most `kl_slack * max_kl`.
    /// Default 1.5, as OpenAI baselines' TRPO: the full step is scaled so that the *quadratic*
    /// model of the KL equals `max_kl`, its measured KL often comes out a few percent above it,
    /// and a strict bound then halves those steps (`ARCHITECTURE.md`, "Decisions and why").
    pub kl_slack: f64,
    /// Conjugate-gradient iterations for the natural gradient. Default 10.
    pub cg_iterations: usize,
    /// CG stops early once the squared residual is below this. Default 1e-10.
    pub cg_residual_tol: f64,
    /// Added to the Fisher matrix's diagonal (`F + damping I`). Default 0.1.
    pub damping: f32,
    /// Fraction of the batch used for Fisher-vector products (the gradient always uses all of
    /// it). Default 1.0; 0.2 makes CG about five times cheaper on 50,000-step batches with
    /// little change in the step (OpenAI baselines' `cg` subsampling).
    pub fisher_fraction: f64,
    /// Discount. Default 0.995.
    pub gamma: f64,
    /// GAE's lambda. Default 0.97.
    pub lambda: f64,
    /// Weight of the policy's entropy in the objective (the paper's `lambda H(pi)`, Algorithm 1
    /// step 5, entering with the sign that rewards exploration). Default 0.0, as in GAIL's
    /// TRPO, and every learner keeps it: `docs/defaults.md` measures 0.01 against it.
    pub entropy_coef: f64,
    /// Step shrink factor of the line search. Default 0.5.
    pub line_search_shrink: f64,
    /// Candidate steps tried by the line search. Default 10.
    pub line_search_steps: usize,
    /// Standardise advantages over the batch. Default true.
    pub standardize_advantages: bool,
    /// Policy network hidden widths. Default `[100, 100]` (the paper, section 4.3).
    pub policy_hidden: Vec<usize>,
    /// Initial log standard deviation of the policy. Default 0.0 (std 1 in `[-1, 1]` units).
    pub init_log_std: f32,
    /// The value function.
    pub value: ValueConfig,
}

impl TrpoConfig {
    /// Checks every field, naming the first one outside its range.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field (`value.*` for the value function's).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::positive("max_kl", self.max_kl)?;
        check::positive("kl_slack", self.kl_slack)?;
        check::at_least_one("cg_iterations", self.cg_iterations)?;
        check::non_negative("cg_residual_tol", self.cg_residual_tol)?;
        check::non_negative("damping", self.damping)?;
        check::fraction("fisher_fraction", self.fisher_fraction)?;
        check::unit_interval("gamma", self.gamma)?;
        check::unit_interval("lambda", self.lambda)?;
        check::non_negative("entropy_coef", self.entropy_coef)?;
        check::open_unit_interval("line_search_shrink", self.line_search_shrink)?;
        check::at_least_one("line_search_steps", self.line_search_steps)?;
        check::widths("policy_hidden", &self.policy_hidden)?;
        check::finite("init_log_std", self.init_log_std)?;
        self.value.validate().map_err(|e| e.within("value"))
    }
}

impl Default for TrpoConfig {
    fn default() -> Self {
        Self {
            max_kl: 0.01,
            kl_slack: 1.5,
            cg_iterations: 10,
            cg_residual_tol: 1e-10,
            damping: 0.1,
            fisher_fraction: 1.0,
            gamma: 0.995,
            lambda: 0.97,
            entropy_coef: 0.0,
            line_search_shrink: 0.5,
            line_search_steps: 10,
            standardize_advantages: true,
            policy_hidden: vec![100, 100],
            init_log_std: 0.0,
            value: ValueConfig::default(),
        }
    }
}

/// What one TRPO iteration did; the same names appear in logs and JSON.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrpoStats {
    /// Mean KL(old || new) of the accepted step (0 if rejected).
    pub kl: f64,
    /// Surrogate improvement of the accepted step (0 if rejected).
    pub surrogate_gain: f64,
    /// Improvement the linear model predicted for the full step.
    pub expected_gain: f64,
    /// Policy entropy after the step (nats).
    pub entropy: f64,
    /// Conjugate-gradient residual norm.
    pub cg_residual: f64,
    /// Candidate steps the line search evaluated.
    pub line_search_steps: usize,
    /// Whether a step was accepted; when false the policy is unchanged.
    pub accepted: bool,
    /// Value function's mean squared error on this batch's targets, before fitting.
    pub value_loss: f64,
    /// Mean of the rewards the step optimised (true or relabelled).
    pub mean_reward: f64,
}

/// Wall seconds of one TRPO iteration by part, kept apart from [`TrpoStats`], whose contents
/// are deterministic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrpoSeconds {
    /// The baseline's values of the batch and GAE.
    pub advantages: f64,
    /// The surrogate's gradient and the conjugate-gradient solve (its Fisher-vector products).
    pub natural_gradient: f64,
    /// The line search: a surrogate and a KL per candidate step.
    pub line_search: f64,
    /// The value function's refit and the observation statistics' update: the wall seconds
    /// they added to the step. The refit runs beside the natural gradient and the line search,
    /// so on one thread this is all of it and on two only what they did not hide.
    pub value_fit: f64,
}

impl TrpoSeconds {
    /// Adds `other` part by part.
    pub fn add(&mut self, other: &TrpoSeconds) {
        self.advantages += other.advantages;
        self.natural_gradient += other.natural_gradient;
        self.line_search += other.line_search;
        self.value_fit += other.value_fit;
    }
}

/// A policy with its observation normaliser and value baseline: everything TRPO updates.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Agent {
    /// The Gaussian policy, acting on normalised observations.
    pub policy: GaussianPolicy,
    /// Running statistics of raw observations, updated after each iteration.
    pub obs_normalizer: Normalizer,
    /// The GAE baseline.
    pub value: ValueFunction,
}

/// Checks a policy and its observation normaliser read from a file as nn's loader checks
/// them, and that they fit a task of `obs_dim` observations and `act_dim` actions.
///
/// # Errors
/// What is wrong, naming the part.
pub fn check_policy(
    policy: &GaussianPolicy,
    obs_normalizer: &Normalizer,
    obs_dim: usize,
    act_dim: usize,
) -> Result<(), String> {
    use nn::Persist;
    policy.validate().map_err(|e| format!("policy: {e}"))?;
    obs_normalizer
        .validate()
        .map_err(|e| format!("observation normaliser: {e}"))?;
    let (obs, act, norm) = (policy.obs_dim(), policy.act_dim(), obs_normalizer.dim());
    if (obs, act, norm) != (obs_dim, act_dim, obs_dim) {
        return Err(format!(
            "policy maps {obs} observations to {act} actions (normaliser: {norm}), the task has \
             {obs_dim} and {act_dim}"
        ));
    }
    Ok(())
}

impl Agent {
    /// Checks an agent read from a file (a checkpoint): its policy and normaliser
    /// ([`check_policy`]) and its value function ([`ValueFunction::check`]) for a task of
    /// `obs_dim` observations and `act_dim` actions.
    ///
    /// # Errors
    /// What is wrong, naming the part.
    pub fn check(&self, obs_dim: usize, act_dim: usize) -> Result<(), String> {
        check_policy(&self.policy, &self.obs_normalizer, obs_dim, act_dim)?;
        self.value.check(obs_dim)
    }

    /// A fresh agent for a task with these dimensions.
    ///
    /// # Panics
    /// If `config` is unusable ([`Agent::try_new`] says why).
    pub fn new(obs_dim: usize, act_dim: usize, config: &TrpoConfig, seed: u64) -> Self {
        Self::try_new(obs_dim, act_dim, config, seed).unwrap_or_else(|e| panic!("Agent::new: {e}"))
    }

    /// [`Agent::new`] for a config that may be unusable: the agent is trained by [`trpo_step`]
    /// with `config`, so the whole config is checked ([`TrpoConfig::validate`]).
    ///
    /// # Errors
    /// [`ConfigError`] naming the field of `config`, or `obs_dim` or `act_dim` if 0.
    pub fn try_new(
        obs_dim: usize,
        act_dim: usize,
        config: &TrpoConfig,
        seed: u64,
    ) -> Result<Self, ConfigError> {
        check::at_least_one("obs_dim", obs_dim)?;
        check::at_least_one("act_dim", act_dim)?;
        config.validate()?;
        let mut rng = nn::Rng::seed_from_u64(seed);
        let mut pc = GaussianPolicyConfig::new(obs_dim, act_dim);
        pc.hidden = config.policy_hidden.clone();
        pc.init_log_std = config.init_log_std;
        Ok(Self {
            policy: GaussianPolicy::try_new(&pc, &mut rng)?,
            obs_normalizer: Normalizer::new(obs_dim, NormalizerConfig::default()),
            value: ValueFunction::try_new(obs_dim, &config.value, &mut rng)
                .map_err(|e| e.within("value"))?,
        })
    }
}

/// One TRPO iteration on `batch` with per-step `rewards` (the true ones, or a learner's).
///
/// 1. Values of every state and of every cut episode's last state; GAE advantages (standardised).
/// 2. Policy gradient `g` of the surrogate `mean(ratio * A) + entropy_coef * H` at the old policy.
/// 3. Natural direction `x = F^-1 g` by conjugate gradient on the exact Fisher-vector product.
/// 4. Full step `x * sqrt(2 max_kl / x^T F x)`, then the backtracking line search.
/// 5. Value function refit (beside steps 2-4, which do not need it); observation statistics
///    updated with this batch.
///
/// # Panics
/// If `rewards` does not have one entry per step.
pub fn trpo_step(
    agent: &mut Agent,
    batch: &Rollouts,
    rewards: &[f32],
    config: &TrpoConfig,
    rng: &mut nn::Rng,
) -> TrpoStats {
    trpo_step_timed(agent, batch, rewards, None, config, rng).0
}

/// [`trpo_step`] where a terminated episode does not end at value 0 but goes on in a state
/// worth `terminal_value`, which its last step bootstraps from like a cut episode from its last
/// state's value (the absorbing state of Kostrikov et al. 2019, whose learned reward the
/// imitation driver turns into this value; `None` is the task's own MDP), also returning where
/// its time went.
///
/// # Panics
/// If `rewards` does not have one entry per step.
pub fn trpo_step_timed(
    agent: &mut Agent,
    batch: &Rollouts,
    rewards: &[f32],
    terminal_value: Option<f32>,
    config: &TrpoConfig,
    rng: &mut nn::Rng,
) -> (TrpoStats, TrpoSeconds) {
    let mut seconds = TrpoSeconds::default();
    let mut clock = std::time::Instant::now();
    let mut lap = || {
        let now = std::time::Instant::now();
        let elapsed = (now - clock).as_secs_f64();
        clock = now;
        elapsed
    };
    assert_eq!(rewards.len(), batch.len(), "trpo_step: one reward per step");
    let n = batch.len();
    let obs = batch.normalized_obs(&agent.obs_normalizer);
    let acts = batch.acts_mat();

    // 1. Advantages.
    let adv = batch_advantages(agent, batch, obs.as_ref(), rewards, terminal_value, config);
    let mut advantages = adv.advantages;
    if config.standardize_advantages {
        standardize(&mut advantages);
    }
    seconds.advantages = lap();

    // Steps 2-4 read and move the policy, step 5 refits the baseline: neither needs the
    // other, so they run side by side. On two threads the refit (one long chain of small Adam
    // steps) then hides behind the policy step's batched passes. Only the refit draws from
    // `rng`, so the numbers are the same as running them in turn.
    let Agent { policy, value, .. } = &mut *agent;
    let ((mut stats, policy_seconds), value_loss) = rayon::join(
        || policy_step(policy, obs.as_ref(), acts.as_ref(), &advantages, config),
        || value.fit(obs.as_ref(), &adv.returns, rng),
    );
    stats.value_loss = value_loss;
    stats.mean_reward = rewards.iter().map(|&r| f64::from(r)).sum::<f64>() / n.max(1) as f64;
    seconds.natural_gradient = policy_seconds.natural_gradient;
    seconds.line_search = policy_seconds.line_search;

    // 5. Observation statistics for the next iteration.
    let raw = nn::rows_to_mat(&batch.obs, batch.obs_dim, None);
    agent.obs_normalizer.update(raw.as_ref());
    // The refit's part is the wall time it added beyond the policy step: all of it on one
    // thread, what the policy step did not hide on two.
    let policy_part = seconds.natural_gradient + seconds.line_search;
    seconds.value_fit = (lap() - policy_part).max(0.0);
    (stats, seconds)
}

/// Steps 2-4 of [`trpo_step`]: the natural gradient of the surrogate at `policy` and the line
/// search along it, which leaves `policy` at the accepted step. Returns the step's statistics
/// (all but the value loss and the mean reward) and the seconds of the two parts.
fn policy_step(
    policy: &mut GaussianPolicy,
    obs: MatRef<'_, f32>,
    acts: MatRef<'_, f32>,
    advantages: &[f32],
    config: &TrpoConfig,
) -> (TrpoStats, TrpoSeconds) {
    let mut seconds = TrpoSeconds::default();
    let started = std::time::Instant::now();
    let n = obs.nrows();

    // 2. Gradient of the surrogate at the old policy (ratio = 1 there).
    let old = policy.clone();
    // The old policy's means serve its log-probabilities, the surrogate before the step and
    // every candidate's KL; computed once, they are what each of those recomputed before.
    let old_means = old.mean_net().predict(obs);
    let old_logp = old.log_prob_of_means(old_means.as_ref(), acts);
    let weights: Vec<f32> = advantages.iter().map(|&a| a / n as f32).collect();
    let mut g = vec![0.0f32; old.num_params()];
    let mut cache = MlpCache::new();
    old.grad_weighted_log_prob(obs, acts, &weights, &mut g, &mut cache);
    let mean_params = old.mean_net().num_params();
    for gl in &mut g[mean_params..] {
        // dH/dl_j = 1 for a diagonal Gaussian.
        *gl += config.entropy_coef as f32;
    }
    // The surrogate of a policy whose log-probabilities of the batch's actions are `logp`.
    let surrogate = |policy: &GaussianPolicy, logp: &[f32]| -> f64 {
        let s: f64 = logp
            .iter()
            .zip(&old_logp)
            .zip(advantages)
            .map(|((&l, &lo), &a)| f64::from(l - lo).exp() * f64::from(a))
            .sum::<f64>()
            / n as f64;
        s + config.entropy_coef * f64::from(policy.entropy())
    };
    let surrogate_before = surrogate(&old, &old_logp);

    // 3. Natural gradient direction.
    let fisher_obs = subsample_rows(obs, config.fisher_fraction);
    let mut fisher = FisherOperator::new(&old, fisher_obs.as_ref(), config.damping);
    let cg = conjugate_gradient(
        |v, out| fisher.apply(v, out),
        &g,
        config.cg_iterations,
        config.cg_residual_tol,
    );
    let mut fx = vec![0.0f32; g.len()];
    fisher.apply(&cg.x, &mut fx);
    let x_f_x = dot(&cg.x, &fx);
    seconds.natural_gradient = started.elapsed().as_secs_f64();

    // 4. Scale to the trust region and search along the step.
    let mut stats = TrpoStats {
        cg_residual: cg.residual_norm,
        ..TrpoStats::default()
    };
    if x_f_x.is_finite() && x_f_x > 0.0 {
        let scale = (2.0 * config.max_kl / x_f_x).sqrt();
        let full_step: Vec<f32> =
            cg.x.iter()
                .map(|&v| (f64::from(v) * scale) as f32)
                .collect();
        stats.expected_gain = dot(&g, &full_step);
        let mut params = old.params();
        let mut candidate = old.clone();
        let outcome = backtracking_line_search(
            &mut params,
            &full_step,
            surrogate_before,
            config.max_kl * config.kl_slack,
            config.line_search_shrink,
            config.line_search_steps,
            |p| {
                candidate.set_params(p);
                let means = candidate.mean_net().predict(obs);
                let logp = candidate.log_prob_of_means(means.as_ref(), acts);
                let kl = old.kl_of_means(&candidate, old_means.as_ref(), means.as_ref());
                (surrogate(&candidate, &logp), f64::from(kl))
            },
        );
        policy.set_params(&params);
        stats.accepted = outcome.accepted;
        stats.kl = outcome.kl;
        stats.surrogate_gain = outcome.surrogate_gain;
        stats.line_search_steps = outcome.candidates;
    }
    stats.entropy = f64::from(policy.entropy());
    seconds.line_search = started.elapsed().as_secs_f64() - seconds.natural_gradient;
    (stats, seconds)
}

/// GAE over `batch` (observations `obs`, already normalised) with the values of `agent`'s
/// baseline: a cut episode bootstraps from the value of the state it was cut in, a terminated
/// one from `terminal_value` if given, else from nothing (value 0).
fn batch_advantages(
    agent: &Agent,
    batch: &Rollouts,
    obs: MatRef<'_, f32>,
    rewards: &[f32],
    terminal_value: Option<f32>,
    config: &TrpoConfig,
) -> Advantages {
    let values = agent.value.predict(obs);
    let cut_values = if batch.cut_obs.is_empty() {
        Vec::new()
    } else {
        let cut = nn::rows_to_mat(&batch.cut_obs, batch.obs_dim, Some(&agent.obs_normalizer));
        agent.value.predict(cut.as_ref())
    };
    let ends: Vec<Boundary<f32>> = batch
        .boundaries
        .iter()
        .map(|b| match *b {
            // With absorbing states a termination leads on to the absorbing state's value.
            Boundary::Terminated => match terminal_value {
                None => Boundary::Terminated,
                Some(next_value) => Boundary::Cut(next_value),
            },
            other => other.map_cut(|k| cut_values[k]),
        })
        .collect();
    gae(rewards, &values, &ends, config.gamma, config.lambda)
}

/// Every `1/fraction`-th row (all rows when `fraction >= 1`): a deterministic, evenly spread
/// subsample, so CG sees every part of every trajectory.
fn subsample_rows(m: MatRef<'_, f32>, fraction: f64) -> Mat<f32> {
    if fraction >= 1.0 || m.nrows() < 2 {
        return m.to_owned();
    }
    let stride = (1.0 / fraction.max(1e-6)).round().max(1.0) as usize;
    let rows: Vec<usize> = (0..m.nrows()).step_by(stride).collect();
    Mat::from_fn(rows.len(), m.ncols(), |i, j| m[(rows[i], j)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use nn::rows_to_mat;

    /// Two episodes of one-dimensional states: steps 0-2 terminate, steps 3-4 are cut by the
    /// time limit in a state (0.7) whose value the baseline estimates.
    fn batch() -> Rollouts {
        Rollouts {
            obs_dim: 1,
            act_dim: 1,
            obs: vec![0.1, 0.2, 0.3, -0.4, -0.5],
            acts: vec![0.0; 5],
            rewards: vec![1.0, 2.0, 3.0, 0.0, 1.0],
            boundaries: vec![
                Boundary::Continues,
                Boundary::Continues,
                Boundary::Terminated,
                Boundary::Continues,
                Boundary::Cut(0),
            ],
            cut_obs: vec![0.7],
            finished: Vec::new(),
            physics_seconds: 0.0,
        }
    }

    fn returns(batch: &Rollouts, terminal_value: Option<f32>) -> (Vec<f32>, f64) {
        let config = TrpoConfig {
            gamma: 0.9,
            lambda: 1.0,
            ..TrpoConfig::default()
        };
        let agent = Agent::new(1, 1, &config, 5);
        let obs = batch.normalized_obs(&agent.obs_normalizer);
        let cut = rows_to_mat(&batch.cut_obs, 1, Some(&agent.obs_normalizer));
        let cut_value = f64::from(agent.value.predict(cut.as_ref())[0]);
        let adv = batch_advantages(
            &agent,
            batch,
            obs.as_ref(),
            &batch.rewards,
            terminal_value,
            &config,
        );
        (adv.returns, cut_value)
    }

    fn close(got: &[f32], want: &[f64]) {
        for (i, (&g, &w)) in got.iter().zip(want).enumerate() {
            assert!((f64::from(g) - w).abs() < 1e-5, "step {i}: {g} vs {w}");
        }
    }

    /// With lambda = 1 the value targets are discounted returns, worked by hand (gamma 0.9).
    /// The terminated episode goes on in an absorbing state worth 5 (a reward of 0.5 per step
    /// forever: 0.5 / (1 - 0.9)): G_2 = 3 + 0.9 * 5 = 7.5, G_1 = 2 + 0.9 * 7.5 = 8.75,
    /// G_0 = 1 + 0.9 * 8.75 = 8.875; without it 3, 4.7 and 5.23. The cut episode bootstraps from
    /// its last state's value V either way: G_4 = 1 + 0.9 V, G_3 = 0.9 G_4, bit for bit.
    #[test]
    fn a_terminated_episode_bootstraps_from_the_terminal_value_and_a_cut_one_is_unchanged() {
        let batch = batch();
        let (with, v) = returns(&batch, Some(5.0));
        let (without, v_again) = returns(&batch, None);
        assert_eq!(v, v_again);
        close(&with[..3], &[8.875, 8.75, 7.5]);
        close(&without[..3], &[5.23, 4.7, 3.0]);
        let g4 = 1.0 + 0.9 * v;
        close(&with[3..], &[0.9 * g4, g4]);
        assert_eq!(with[3..], without[3..]);
    }

    /// A batch of 256 one-step episodes of a 2-d task whose reward `-(a - s_0)^2` asks the mean
    /// action to follow the first observation, with actions sampled from `agent`'s policy.
    fn one_step_batch(agent: &Agent, seed: u64) -> Rollouts {
        let n = 256;
        let mut rng = nn::Rng::seed_from_u64(seed);
        let obs: Vec<f32> = (0..2 * n)
            .map(|k| ((k * 37 + 11) % 101) as f32 / 50.0 - 1.0)
            .collect();
        let m = rows_to_mat(&obs, 2, Some(&agent.obs_normalizer));
        let acts = agent.policy.sample(m.as_ref(), &mut rng);
        let acts: Vec<f32> = (0..n).map(|i| acts[(i, 0)]).collect();
        let rewards = (0..n).map(|i| -(acts[i] - obs[2 * i]).powi(2)).collect();
        Rollouts {
            obs_dim: 2,
            act_dim: 1,
            obs,
            acts,
            rewards,
            boundaries: vec![Boundary::Terminated; n],
            ..Rollouts::default()
        }
    }

    /// An agent for the one-step task under `config` (seed 7) and a batch its policy sampled
    /// (seed 8).
    fn toy(config: &TrpoConfig) -> (Agent, Rollouts) {
        let agent = Agent::new(2, 1, config, 7);
        let batch = one_step_batch(&agent, 8);
        (agent, batch)
    }

    /// One TRPO step of `agent` on `batch`'s true rewards (seed 9).
    fn step(agent: &mut Agent, batch: &Rollouts, config: &TrpoConfig) -> TrpoStats {
        trpo_step(
            agent,
            batch,
            &batch.rewards,
            config,
            &mut nn::Rng::seed_from_u64(9),
        )
    }

    fn small() -> TrpoConfig {
        TrpoConfig {
            max_kl: 1e-3,
            policy_hidden: vec![8],
            value: ValueConfig {
                hidden: vec![8],
                epochs: 1,
                ..ValueConfig::default()
            },
            ..TrpoConfig::default()
        }
    }

    /// The policy step and the value refit run side by side; on one thread or two, three steps
    /// leave the policy, the baseline and every statistic the same to the bit.
    #[test]
    fn the_overlapped_refit_gives_the_same_bits_on_one_and_two_threads() {
        let config = TrpoConfig {
            value: ValueConfig {
                epochs: 3,
                ..ValueConfig::default()
            },
            ..small()
        };
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let (mut agent, batch) = toy(&config);
                let mut rng = nn::Rng::seed_from_u64(9);
                let stats: Vec<TrpoStats> = (0..3)
                    .map(|_| trpo_step(&mut agent, &batch, &batch.rewards, &config, &mut rng))
                    .collect();
                let probe = rows_to_mat(&batch.obs, 2, Some(&agent.obs_normalizer));
                let values: Vec<u32> = agent
                    .value
                    .predict(probe.as_ref())
                    .iter()
                    .map(|v| v.to_bits())
                    .collect();
                let params: Vec<u32> = agent.policy.params().iter().map(|p| p.to_bits()).collect();
                (params, values, stats)
            })
        };
        let (one, two) = (run(1), run(2));
        assert!(one.2.iter().all(|s| s.accepted && s.value_loss > 0.0));
        assert_eq!(one.0, two.0, "policy");
        assert_eq!(one.1, two.1, "baseline");
        assert_eq!(one.2, two.2, "statistics");
    }

    /// One step on a batch: the full step's measured KL is the quadratic model's `max_kl` and
    /// its gain the linear model's (small steps of a smooth policy: within 10%), the step is
    /// taken at once, and the stats describe the new policy and the batch.
    #[test]
    fn a_step_moves_the_policy_by_max_kl_and_gains_what_the_linear_model_predicts() {
        let config = small();
        let (mut agent, batch) = toy(&config);
        let before = agent.policy.clone();
        let stats = step(&mut agent, &batch, &config);
        assert!(stats.accepted && stats.line_search_steps == 1, "{stats:?}");
        let kl = stats.kl / config.max_kl;
        let gain = stats.surrogate_gain / stats.expected_gain;
        assert!(
            (0.9..1.1).contains(&kl) && (0.9..1.1).contains(&gain),
            "{stats:?}"
        );
        // The KL reported is the new policy's from the old one on the batch's states.
        let obs = batch.normalized_obs(&Normalizer::new(2, NormalizerConfig::default()));
        let measured = f64::from(before.kl(&agent.policy, obs.as_ref()));
        assert!(
            (measured - stats.kl).abs() < 1e-9,
            "{measured} vs {}",
            stats.kl
        );
        assert_eq!(stats.entropy, f64::from(agent.policy.entropy()));
        let mean_reward = batch.rewards.iter().map(|&r| f64::from(r)).sum::<f64>() / 256.0;
        assert!((stats.mean_reward - mean_reward).abs() < 1e-12);
        // Ten CG iterations leave a residual on the 34-parameter system (0 would mean the
        // field was never filled in).
        assert!(
            stats.value_loss > 0.0 && stats.cg_residual > 0.0,
            "{stats:?}"
        );
        // The observation statistics took in the batch.
        assert_eq!(agent.obs_normalizer.count(), 256.0);
    }

    /// A KL allowance below the full step's (`kl_slack` 0.5: a measured KL of at most half of
    /// `max_kl`) halves the step once: a quarter of the KL, about `max_kl / 4`.
    #[test]
    fn the_line_search_bound_is_max_kl_times_the_slack() {
        let config = TrpoConfig {
            kl_slack: 0.5,
            ..small()
        };
        let (mut agent, batch) = toy(&config);
        let stats = step(&mut agent, &batch, &config);
        assert!(stats.accepted && stats.line_search_steps == 2, "{stats:?}");
        let kl = stats.kl / config.max_kl;
        assert!((0.22..0.28).contains(&kl), "{stats:?}");
    }

    /// With every reward equal the standardised advantages are 0: there is no direction to step
    /// in, so none is searched and the policy stays as it was, bit for bit. An entropy bonus is
    /// then the whole objective: the step raises the entropy, by about the step the KL allows.
    #[test]
    fn without_advantages_only_the_entropy_bonus_moves_the_policy() {
        let config = small();
        let (mut agent, mut batch) = toy(&config);
        // One state and one reward: the baseline's value, and so the advantage, is the same
        // for every step.
        for row in batch.obs.chunks_mut(2) {
            row.copy_from_slice(&[0.3, -0.2]);
        }
        batch.rewards = vec![0.5; batch.len()];
        let params = agent.policy.params();
        let entropy = agent.policy.entropy();
        let stats = step(&mut agent, &batch, &config);
        assert!(!stats.accepted, "{stats:?}");
        assert_eq!((stats.line_search_steps, stats.expected_gain), (0, 0.0));
        assert_eq!(agent.policy.params(), params);

        let config = TrpoConfig {
            entropy_coef: 0.01,
            ..small()
        };
        let mut agent = Agent::new(2, 1, &config, 7);
        let stats = step(&mut agent, &batch, &config);
        assert!(stats.accepted, "{stats:?}");
        // Only the log std moves (the gradient of the mean's parameters is 0, and a Gaussian's
        // Fisher matrix has no mean-log-std block): its Fisher entry is 2, so the step `dl`
        // whose damped quadratic model `(2 + damping) dl^2` is `2 max_kl` raises the entropy
        // (the log std plus a constant) by `dl`.
        let rise = f64::from(agent.policy.entropy() - entropy);
        let dl = (2.0 * config.max_kl / (2.0 + f64::from(config.damping))).sqrt();
        assert!((rise / dl - 1.0).abs() < 1e-3, "rise {rise}, step {dl}");
        assert!(
            (stats.surrogate_gain - 0.01 * rise).abs() < 1e-7,
            "{stats:?}"
        );
    }

    /// Every field out of range is refused with its name.
    #[test]
    fn every_setting_out_of_range_is_refused_naming_it() {
        let cases: Vec<(&str, TrpoConfig)> = vec![
            (
                "max_kl",
                TrpoConfig {
                    max_kl: 0.0,
                    ..small()
                },
            ),
            (
                "kl_slack",
                TrpoConfig {
                    kl_slack: -1.0,
                    ..small()
                },
            ),
            (
                "cg_iterations",
                TrpoConfig {
                    cg_iterations: 0,
                    ..small()
                },
            ),
            (
                "cg_residual_tol",
                TrpoConfig {
                    cg_residual_tol: -1e-10,
                    ..small()
                },
            ),
            (
                "damping",
                TrpoConfig {
                    damping: -0.1,
                    ..small()
                },
            ),
            (
                "fisher_fraction",
                TrpoConfig {
                    fisher_fraction: 1.5,
                    ..small()
                },
            ),
            (
                "gamma",
                TrpoConfig {
                    gamma: 1.01,
                    ..small()
                },
            ),
            (
                "lambda",
                TrpoConfig {
                    lambda: -0.1,
                    ..small()
                },
            ),
            (
                "entropy_coef",
                TrpoConfig {
                    entropy_coef: -0.01,
                    ..small()
                },
            ),
            (
                "line_search_shrink",
                TrpoConfig {
                    line_search_shrink: 1.0,
                    ..small()
                },
            ),
            (
                "line_search_steps",
                TrpoConfig {
                    line_search_steps: 0,
                    ..small()
                },
            ),
            (
                "policy_hidden",
                TrpoConfig {
                    policy_hidden: vec![8, 0],
                    ..small()
                },
            ),
            (
                "init_log_std",
                TrpoConfig {
                    init_log_std: f32::NAN,
                    ..small()
                },
            ),
            (
                "value.epochs",
                TrpoConfig {
                    value: ValueConfig {
                        epochs: 0,
                        ..ValueConfig::default()
                    },
                    ..small()
                },
            ),
        ];
        assert_eq!(small().validate(), Ok(()));
        for (field, config) in cases {
            let err = config.validate().unwrap_err();
            assert_eq!(err.field, field);
            let err = Agent::try_new(2, 1, &config, 1).err().unwrap();
            assert_eq!(err.field, field);
        }
        assert_eq!(
            Agent::try_new(0, 1, &small(), 1).err().unwrap().field,
            "obs_dim"
        );
        assert_eq!(
            Agent::try_new(2, 0, &small(), 1).err().unwrap().field,
            "act_dim"
        );
    }

    /// The Fisher subsample: every `round(1 / fraction)`-th row from the first.
    #[test]
    fn the_fisher_subsample_takes_evenly_spaced_rows() {
        let m = Mat::from_fn(10, 2, |i, j| (10 * i + j) as f32);
        let rows = |fraction: f64| {
            let s = subsample_rows(m.as_ref(), fraction);
            (0..s.nrows())
                .map(|i| s[(i, 0)] as usize / 10)
                .collect::<Vec<_>>()
        };
        assert_eq!(rows(1.0), (0..10).collect::<Vec<_>>());
        assert_eq!(rows(0.3), vec![0, 3, 6, 9]);
        assert_eq!(rows(0.5), vec![0, 2, 4, 6, 8]);
        assert_eq!(rows(0.01), vec![0]);
        let two = Mat::from_fn(2, 1, |i, _| i as f32);
        assert_eq!(subsample_rows(two.as_ref(), 0.5).nrows(), 1);
        let one = Mat::from_fn(1, 1, |_, _| 3.0f32);
        assert_eq!(subsample_rows(one.as_ref(), 0.5).nrows(), 1);
    }

    #[test]
    fn the_seconds_of_two_iterations_add_part_by_part() {
        let mut a = TrpoSeconds {
            advantages: 1.0,
            natural_gradient: 2.0,
            line_search: 3.0,
            value_fit: 4.0,
        };
        a.add(&TrpoSeconds {
            advantages: 0.5,
            natural_gradient: 0.25,
            line_search: 2.0,
            value_fit: 3.0,
        });
        assert_eq!(
            a,
            TrpoSeconds {
                advantages: 1.5,
                natural_gradient: 2.25,
                line_search: 5.0,
                value_fit: 7.0,
            }
        );
    }

    /// Why the absorbing tail is infinite (the driver's `r_abs / (1 - gamma)`): a time limit
    /// bootstraps from the value of the state it cuts, so a surviving episode is valued as if it
    /// went on forever. When every pair, the absorbing one included, earns the same reward r,
    /// ending then neither pays nor costs: every return is r / (1 - gamma), as it would be
    /// for an episode that never ends.
    #[test]
    fn with_one_reward_everywhere_termination_neither_pays_nor_costs() {
        let mut batch = batch();
        batch.rewards = vec![1.0; 5];
        let (returns, _) = returns(&batch, Some(1.0 / (1.0 - 0.9)));
        close(&returns[..3], &[10.0; 3]);
    }
}
