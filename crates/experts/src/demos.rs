//! Demonstrations: recorded from an expert policy with consecutive seeds, keeping only the
//! episodes that meet the task's criterion.

use anyhow::{Context, Result};
use envs::{BoxedEnv, Env, EnvSpec, ExpertCriterion};
use imitation::{Demonstrations, PolicySnapshot, run_episode};
use nn::ActionMode;

use crate::mean;
use crate::recipe::Judge;

/// Seeds of the demonstration episodes: the `k`-th sampled episode (rejected ones included) resets
/// with `DEMO_SEED + k`, so a recorded episode can be replayed (the Python binding does, for the
/// final observations `demos.npz` does not store).
pub const DEMO_SEED: u64 = 2_000_000;

/// The first `episodes` demonstrations of `expert`. Beyond the committed ones (the humanoids
/// commit 25; GAIL's protocol gives them up to 240) they are recorded here, in memory, from the
/// committed policy with the same consecutive seeds and rejection that recorded the committed
/// ones, so the result is what a larger committed file would hold: the re-recorded first
/// episodes are checked bit for bit against the committed ones. Recording is deterministic
/// (seeded episodes of a fixed policy), so every sweep and shard gets the same data; keeping it
/// out of the repository keeps large generated files out of git (240 Humanoid episodes are 58 MB).
///
/// # Errors
/// If the recorded first episodes differ from the committed ones (the expert or the task's
/// dynamics changed), or too many sampled episodes miss the task's criterion.
pub fn demonstrations(
    expert: &imitation::Expert,
    spec: &EnvSpec,
    episodes: usize,
) -> Result<Demonstrations> {
    let have = expert.demos.num_episodes();
    if episodes <= have {
        return Ok(expert.demos.first_episodes(episodes)?);
    }
    let name = spec.name;
    // Checked once, so that the factory below cannot fail.
    envs::make(name).with_context(|| format!("{name}: cannot record demonstrations"))?;
    let make = || envs::make(name).expect("task exists");
    let (demos, _) = record_demos(
        &expert.snapshot,
        make,
        episodes,
        &envs::protocol(name)?.expert,
    )?;
    anyhow::ensure!(
        demos.first_episodes(have)? == expert.demos,
        "{name}: re-recording the committed expert's {have} demonstrations gave other episodes, \
         so the expert or the task's dynamics changed; cannot extend them to {episodes}"
    );
    Ok(demos)
}

/// `episodes` full episodes sampled from the stochastic expert, from consecutive seeds, keeping
/// only episodes that meet the task's criterion (a swing-up that was not brought up, or a
/// cart-pole that fell, is no demonstration). Returns them and the number rejected; gives up
/// after `4 * episodes` attempts.
pub(crate) fn record_demos(
    snapshot: &PolicySnapshot,
    make: impl Fn() -> BoxedEnv,
    episodes: usize,
    criterion: &ExpertCriterion,
) -> Result<(Demonstrations, usize)> {
    let spec = make().spec().clone();
    let mut d = Demonstrations::empty(spec.obs_dim, spec.act_dim);
    let mut rejected = 0;
    for i in 0..(4 * episodes) as u64 {
        if d.num_episodes() == episodes {
            break;
        }
        let mut env = make();
        let (mut obs, mut acts, mut rews) = (Vec::new(), Vec::new(), Vec::new());
        let ep = run_episode(
            snapshot,
            &mut env,
            DEMO_SEED + i,
            ActionMode::Stochastic,
            |o, a, r| {
                obs.extend_from_slice(o);
                acts.extend_from_slice(a);
                rews.push(r);
            },
        )?;
        let tail = &rews[rews.len().saturating_sub(criterion.tail())..];
        if !criterion.episode_ok(&ep, mean(tail.iter().map(|&r| f64::from(r)))) {
            rejected += 1;
            continue;
        }
        d.episode_starts.push(d.rews.len());
        d.episode_terminated.push(ep.terminated);
        d.obs.extend_from_slice(&obs);
        d.acts.extend_from_slice(&acts);
        d.rews.extend_from_slice(&rews);
    }
    anyhow::ensure!(
        d.num_episodes() == episodes,
        "{}: only {} of {} sampled expert episodes met the criterion; train longer (--iterations)",
        spec.name,
        d.num_episodes(),
        4 * episodes
    );
    Ok((d, rejected))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::default_experts_dir;

    /// Beyond the committed demonstrations, more are recorded from the committed policy, and
    /// the first ones re-recorded are exactly the committed ones (the check that guards every
    /// humanoid dataset larger than the 25 committed).
    #[test]
    fn demonstrations_beyond_the_committed_ones_extend_them_exactly() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let dir = default_experts_dir().join("cartpole");
        let expert = imitation::Expert::load(&dir, &spec).unwrap();
        let have = expert.demos.num_episodes();
        let more = demonstrations(&expert, &spec, have + 2).unwrap();
        assert_eq!(more.num_episodes(), have + 2);
        assert_eq!(more.first_episodes(have).unwrap(), expert.demos);
        assert_eq!(
            demonstrations(&expert, &spec, 3).unwrap(),
            expert.demos.first_episodes(3).unwrap()
        );
    }
}
