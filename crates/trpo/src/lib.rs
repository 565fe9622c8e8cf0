//! Trust region policy optimisation (Schulman et al. 2015): the policy step of every adversarial
//! learner (Algorithm 1, step 5 of the EB-GAIL paper) and the trainer of the experts.
//!
//! The pieces, each testable on its own: [`gae`] (advantages with distinct termination and
//! truncation), [`conjugate_gradient`] (returns its residual), [`backtracking_line_search`]
//! (accepts a step only when the KL bound holds and the surrogate improved), the exact
//! Fisher-vector product ([`nn::FisherOperator`]), the value baseline ([`ValueFunction`]), and
//! [`collect`] for batched sampling over a [`envs_core::VecEnv`]. [`trpo_step`] puts them
//! together; [`true_reward_iteration`] is one iteration of plain RL on the task's own reward.

mod cg;
mod gae;
mod line_search;
mod rollout;
mod update;
mod value;

pub use cg::{CgSolution, conjugate_gradient, dot};
pub use gae::{Advantages, Boundary, gae, standardize};
pub use line_search::{LineSearchOutcome, backtracking_line_search};
pub use rollout::{Rollouts, collect};
pub use update::{
    Agent, TrpoConfig, TrpoSeconds, TrpoStats, check_policy, trpo_step, trpo_step_timed,
};
pub use value::{ValueConfig, ValueFunction};

use envs_core::{Env, EnvError, VecEnv};

/// Environment steps each copy takes so that `envs` together take at least `total` steps.
pub fn steps_per_env<E: Env>(envs: &VecEnv<E>, total: usize) -> usize {
    total.div_ceil(envs.num_envs()).max(1)
}

/// One iteration of TRPO on the task's true reward: sample at least `steps` environment steps,
/// then update. Returns the statistics and the batch (whose `finished` episodes carry the true
/// returns).
///
/// # Errors
/// If the environment rejects an action (a policy gone non-finite).
pub fn true_reward_iteration<E: Env>(
    agent: &mut Agent,
    envs: &mut VecEnv<E>,
    config: &TrpoConfig,
    steps: usize,
    rng: &mut nn::Rng,
) -> Result<(TrpoStats, Rollouts), EnvError> {
    let per_env = steps_per_env(envs, steps);
    let batch = collect(
        envs,
        &agent.policy,
        &agent.obs_normalizer,
        per_env,
        nn::ActionMode::Stochastic,
        rng,
    )?;
    let stats = trpo_step(agent, &batch, &batch.rewards, config, rng);
    Ok((stats, batch))
}
