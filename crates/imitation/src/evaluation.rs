//! Scoring a policy: mean true return over deterministic episodes on held-out seeds, and the
//! paper's scaled score.

use envs_core::Env;
use faer::Mat;

use nn::{ActionMode, GaussianPolicy, MlpCache, Normalizer, Persist};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// First seed of evaluation episodes; episode `i` resets with `EVALUATION_SEED + i`. Training
/// runs seed their environments through `envs_core::derive_seed` from small master seeds, so
/// evaluation never replays a training episode's reset.
pub const EVALUATION_SEED: u64 = 1_000_000;

/// Episodes per evaluation (the protocol: 50).
pub const EVALUATION_EPISODES: usize = 50;

/// A policy together with the observation statistics it was trained with: what gets scored,
/// saved as an expert, and loaded back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicySnapshot {
    /// The Gaussian policy acting on normalised observations.
    pub policy: GaussianPolicy,
    /// Normalises raw observations before the policy sees them (frozen in a snapshot).
    pub obs_normalizer: Normalizer,
}

impl Persist for PolicySnapshot {
    const KIND: &'static str = "policy_snapshot";

    fn validate(&self) -> Result<(), String> {
        self.policy.validate()?;
        self.obs_normalizer.validate()?;
        if self.policy.obs_dim() != self.obs_normalizer.dim() {
            return Err(format!(
                "policy takes {} observation values but the normaliser has {}",
                self.policy.obs_dim(),
                self.obs_normalizer.dim()
            ));
        }
        Ok(())
    }
}

/// How a policy fared over a set of episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalStats {
    /// Mean undiscounted true return.
    pub mean_return: f64,
    /// Population standard deviation of the returns.
    pub std_return: f64,
    /// Every episode's return, in seed order.
    pub returns: Vec<f64>,
    /// Every episode's length in control steps.
    pub lengths: Vec<usize>,
    /// Whether each episode ended by termination (failure, or success on goal tasks).
    pub terminated: Vec<bool>,
}

/// One finished episode.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Undiscounted true return.
    pub ret: f64,
    /// Control steps.
    pub length: usize,
    /// Ended by termination rather than the time limit.
    pub terminated: bool,
    /// The observation it ended in.
    pub final_obs: Vec<f32>,
}

impl EvalStats {
    /// Summarises finished episodes.
    pub fn from_episodes(episodes: &[Episode]) -> Self {
        let n = episodes.len().max(1) as f64;
        let mean_return = episodes.iter().map(|e| e.ret).sum::<f64>() / n;
        let var = episodes
            .iter()
            .map(|e| (e.ret - mean_return).powi(2))
            .sum::<f64>()
            / n;
        Self {
            mean_return,
            std_return: var.sqrt(),
            returns: episodes.iter().map(|e| e.ret).collect(),
            lengths: episodes.iter().map(|e| e.length).collect(),
            terminated: episodes.iter().map(|e| e.terminated).collect(),
        }
    }
}

/// Runs `episodes` full episodes of `snapshot` in environments from `make_env`; episode `i`
/// resets with seed `first_seed + i` (wrapping past `u64::MAX`). Episodes run in parallel;
/// results do not depend on the thread count.
///
/// # Errors
/// Propagates an environment error (only possible if the policy produced a non-finite action).
pub fn evaluate<E: Env>(
    snapshot: &PolicySnapshot,
    make_env: impl Fn() -> E + Sync,
    episodes: usize,
    first_seed: u64,
    mode: ActionMode,
) -> Result<EvalStats, envs_core::EnvError> {
    over_seeds(episodes, first_seed, |seed| {
        run_episode(snapshot, &mut make_env(), seed, mode, |_, _, _| {})
    })
}

/// The statistics of `episodes` episodes run in parallel by `run(seed)`, episode `i` with seed
/// `first_seed + i` (wrapping past `u64::MAX`), in seed order whatever the thread count.
fn over_seeds(
    episodes: usize,
    first_seed: u64,
    run: impl Fn(u64) -> Result<Episode, envs_core::EnvError> + Sync,
) -> Result<EvalStats, envs_core::EnvError> {
    let runs = (0..episodes as u64)
        .into_par_iter()
        .map(|i| run(first_seed.wrapping_add(i)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(EvalStats::from_episodes(&runs))
}

/// Runs one episode of `snapshot` from `seed`, calling `record(obs, action, reward)` for every
/// step (raw observation before the step, the action given to the environment). Stochastic
/// actions come from a generator seeded from `seed`.
///
/// # Errors
/// Propagates an environment error.
pub fn run_episode<E: Env>(
    snapshot: &PolicySnapshot,
    env: &mut E,
    seed: u64,
    mode: ActionMode,
    record: impl FnMut(&[f32], &[f32], f32),
) -> Result<Episode, envs_core::EnvError> {
    let mut x = Mat::<f32>::zeros(1, env.spec().obs_dim);
    let mut cache = MlpCache::new();
    let mut rng = nn::Rng::seed_from_u64(seed ^ 0x5EED_0FAC_7100);
    let act = |obs: &[f32], action: &mut [f32]| {
        for (j, &o) in obs.iter().enumerate() {
            x[(0, j)] = o;
        }
        snapshot.obs_normalizer.normalize(x.as_mut());
        let sampled;
        let chosen = match mode {
            ActionMode::Deterministic => snapshot.policy.mean_action_with(x.as_ref(), &mut cache),
            ActionMode::Stochastic => {
                sampled = snapshot
                    .policy
                    .sample_with(x.as_ref(), &mut rng, &mut cache);
                sampled.as_ref()
            }
        };
        for (j, a) in action.iter_mut().enumerate() {
            *a = chosen[(0, j)];
        }
    };
    run_episode_with(env, seed, act, record)
}

/// Runs one episode from `seed` whatever chooses the actions: `act(obs, action)` writes the
/// action for the raw observation `obs`, and `record(obs, action, reward)` sees every step (the
/// observation before the step, the action given to the environment). The loop behind the
/// policy's, the random policy's and DAgger's teacher's episodes.
///
/// # Errors
/// Propagates an environment error.
pub fn run_episode_with<E: Env>(
    env: &mut E,
    seed: u64,
    mut act: impl FnMut(&[f32], &mut [f32]),
    mut record: impl FnMut(&[f32], &[f32], f32),
) -> Result<Episode, envs_core::EnvError> {
    let spec = env.spec();
    let horizon = spec.horizon;
    let mut obs = vec![0.0f32; spec.obs_dim];
    let mut next = vec![0.0f32; spec.obs_dim];
    let mut action = vec![0.0f32; spec.act_dim];
    env.reset(seed, &mut obs);
    let (mut total, mut length) = (0.0f64, 0usize);
    loop {
        act(&obs, &mut action);
        let step = env.step(&action, &mut next)?;
        record(&obs, &action, step.reward);
        total += f64::from(step.reward);
        length += 1;
        std::mem::swap(&mut obs, &mut next);
        // The horizon ends the episode even for an env without the time limit of `Checked`,
        // which would otherwise loop forever on a task that never terminates (the swimmer).
        if step.done() || length >= horizon {
            return Ok(Episode {
                ret: total,
                length,
                terminated: step.terminated,
                final_obs: obs,
            });
        }
    }
}

/// Runs `episodes` episodes with actions uniform in `[-1, 1]` (the 0 of the scaled score);
/// episode `i` resets with `first_seed + i` (wrapping past `u64::MAX`) and draws its actions
/// from a generator seeded from the same number.
///
/// # Errors
/// Propagates an environment error (none is expected: the actions are valid).
pub fn evaluate_random<E: Env>(
    make_env: impl Fn() -> E + Sync,
    episodes: usize,
    first_seed: u64,
) -> Result<EvalStats, envs_core::EnvError> {
    over_seeds(episodes, first_seed, |seed| {
        let mut rng = nn::Rng::seed_from_u64(seed ^ 0xA5A5_A5A5);
        let uniform = |_: &[f32], action: &mut [f32]| {
            for a in action {
                *a = rng.random_range(-1.0..=1.0);
            }
        };
        run_episode_with(&mut make_env(), seed, uniform, |_, _, _| {})
    })
}

/// The paper's scaled score: `(R - R_random) / (R_expert - R_random)`, so the expert scores 1
/// and the uniform-random policy 0.
pub fn scaled_score(ret: f64, random_return: f64, expert_return: f64) -> f64 {
    (ret - random_return) / (expert_return - random_return)
}

#[cfg(test)]
mod tests {
    use super::*;
    use envs_core::{EnvSpec, Step, TaskFamily};

    /// A raw task that never ends on its own (no `Checked` time limit around it).
    struct Endless(EnvSpec);

    impl Env for Endless {
        fn spec(&self) -> &EnvSpec {
            &self.0
        }
        fn reset(&mut self, _seed: u64, obs: &mut [f32]) {
            obs.fill(0.0);
        }
        fn step(&mut self, _action: &[f32], obs: &mut [f32]) -> Result<Step, envs_core::EnvError> {
            obs.fill(0.0);
            Ok(Step {
                reward: 1.0,
                terminated: false,
                truncated: false,
                diverged: false,
            })
        }
    }

    #[test]
    fn an_env_without_a_time_limit_still_ends_at_its_horizon() {
        let spec = EnvSpec {
            name: "endless",
            family: TaskFamily::Basic,
            obs_dim: 2,
            act_dim: 1,
            action_scale: vec![1.0],
            horizon: 37,
            control_dt: 0.05,
        };
        let stats = evaluate_random(|| Endless(spec.clone()), 3, 0).unwrap();
        assert_eq!(stats.lengths, vec![37; 3]);
        assert_eq!(stats.mean_return, 37.0);
    }
}
