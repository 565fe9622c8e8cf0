//! Selection evaluations: is a candidate policy an expert, and how good is it.

use anyhow::Result;
use envs::BoxedEnv;
use imitation::{Episode, PolicySnapshot, run_episode};
use nn::ActionMode;

use crate::mean;
use crate::recipe::{Judge, Recipe};

/// Seeds of the evaluations that pick the best policy during training; distinct from the final
/// evaluation's, so the reported return is not the maximum of noisy estimates.
const SELECTION_SEED: u64 = 3_000_000;

/// Episodes of the screening stage of a selection evaluation.
const SCREEN_EPISODES: usize = 10;

/// One selection evaluation.
pub(crate) struct Selection {
    /// The deterministic policy (what is scored) and the stochastic one (what the
    /// demonstrations are sampled from) both met the criterion.
    pub solved: bool,
    /// Mean return of the deterministic episodes run.
    pub deterministic_mean: f64,
    /// How many deterministic episodes that mean is over.
    pub deterministic_episodes: usize,
    /// Mean return of the stochastic episodes, when they were run.
    pub stochastic_mean: Option<f64>,
}

/// Evaluates a candidate expert in stages, each run only when the previous one met the
/// criterion: `SCREEN_EPISODES` deterministic episodes, then the rest of the recipe's
/// `selection_episodes`, then as many stochastic ones. Most candidates fail the screen, so a
/// basic task's 50-episode check (ten times an iteration's own 5,000 steps, in both modes) is
/// paid only by candidates that may pass it.
pub(crate) fn select(
    snapshot: &PolicySnapshot,
    make: impl Fn() -> BoxedEnv + Sync + Copy,
    recipe: &Recipe,
) -> Result<Selection> {
    let criterion = &recipe.criterion;
    let tail = criterion.tail();
    let screen = recipe.selection_episodes.min(SCREEN_EPISODES);
    let (mut episodes, mut tails) =
        run_episodes(snapshot, make, 0..screen, ActionMode::Deterministic, tail)?;
    let mut solved = criterion.holds(&episodes, &tails);
    if solved && screen < recipe.selection_episodes {
        let (more, more_tails) = run_episodes(
            snapshot,
            make,
            screen..recipe.selection_episodes,
            ActionMode::Deterministic,
            tail,
        )?;
        episodes.extend(more);
        tails.extend(more_tails);
        solved = criterion.holds(&episodes, &tails);
    }
    let mut stochastic_mean = None;
    if solved {
        let (noisy, noisy_tails) = run_episodes(
            snapshot,
            make,
            0..recipe.selection_episodes,
            ActionMode::Stochastic,
            tail,
        )?;
        stochastic_mean = Some(mean(noisy.iter().map(|e| e.ret)));
        solved = criterion.holds(&noisy, &noisy_tails);
    }
    Ok(Selection {
        solved,
        deterministic_mean: mean(episodes.iter().map(|e| e.ret)),
        deterministic_episodes: episodes.len(),
        stochastic_mean,
    })
}

/// Selection episodes `indices` (seeds `SELECTION_SEED + i`), with the mean reward of each
/// episode's last `tail` steps.
fn run_episodes(
    snapshot: &PolicySnapshot,
    make: impl Fn() -> BoxedEnv + Sync,
    indices: std::ops::Range<usize>,
    mode: ActionMode,
    tail: usize,
) -> Result<(Vec<Episode>, Vec<f64>)> {
    run_episodes_from(snapshot, make, SELECTION_SEED, indices, mode, tail)
}

/// Episodes with seeds `first_seed + i` for `i` in `indices`, with the mean reward of each
/// episode's last `tail` steps.
pub(crate) fn run_episodes_from(
    snapshot: &PolicySnapshot,
    make: impl Fn() -> BoxedEnv + Sync,
    first_seed: u64,
    indices: std::ops::Range<usize>,
    mode: ActionMode,
    tail: usize,
) -> Result<(Vec<Episode>, Vec<f64>)> {
    use rayon::prelude::*;
    let runs: Vec<(Episode, f64)> = (indices.start as u64..indices.end as u64)
        .into_par_iter()
        .map(|i| {
            let mut env = make();
            let mut rewards = Vec::new();
            let ep = run_episode(snapshot, &mut env, first_seed + i, mode, |_, _, r| {
                rewards.push(r)
            })?;
            let last = &rewards[rewards.len().saturating_sub(tail)..];
            let tail_mean = mean(last.iter().map(|&r| f64::from(r)));
            Ok((ep, tail_mean))
        })
        .collect::<Result<_, envs::EnvError>>()?;
    Ok(runs.into_iter().unzip())
}
