//! `compare expert --task NAME`: train an expert with TRPO on the true reward, then write its
//! policy, demonstrations and measured returns to `experts/NAME/`.
//!
//! The run checkpoints its agent after every iteration (`experts/NAME/checkpoint.json`, not
//! committed), so a killed run resumes where it stopped; a resumed run reseeds its
//! environments from the iteration it resumes at, so it is reproducible but not bitwise equal to
//! an uninterrupted one; `meta.json` lists the iterations it resumed at
//! (`training.resumed_at`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use envs::{BoxedEnv, Env, EnvSpec, TaskFamily, VecEnv, derive_seed};
use imitation::{
    ActionMode, Demonstrations, EVALUATION_EPISODES, EVALUATION_SEED, Episode, EvalStats,
    ExpertMeta, PolicySnapshot, ReturnSummary, TrainingRecord, evaluate_random, run_episode,
    write_atomically,
};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use trpo::{Agent, TrpoConfig, true_reward_iteration};

/// Seeds of the evaluations that pick the best policy during training; distinct from the final
/// evaluation's, so the reported return is not the maximum of noisy estimates.
const SELECTION_SEED: u64 = 3_000_000;
/// Seeds of the demonstration episodes: the `k`-th sampled episode (rejected ones included) resets
/// with `DEMO_SEED + k`, so a recorded episode can be replayed (the Python binding does, for the
/// final observations `demos.npz` does not store).
pub const DEMO_SEED: u64 = 2_000_000;

/// What "solved" means for a task (issue: experts must be good, not merely better than random).
#[derive(Clone, Copy, Debug)]
pub enum Criterion {
    /// At least this fraction of episodes run to the time limit.
    FullHorizon(f64),
    /// Every episode ends at the goal: observation component `index` at least `goal`.
    ReachGoal {
        /// Observation component holding the position.
        index: usize,
        /// Goal position.
        goal: f32,
    },
    /// At least `full_horizon` of the episodes run to the time limit and the mean return is at
    /// least `min_mean_return` (a robot that walks, not one that stands still).
    Walks {
        /// Fraction of episodes that must not terminate.
        full_horizon: f64,
        /// Threshold on the mean return over the episodes.
        min_mean_return: f64,
    },
    /// Every episode runs to the limit and its mean reward over the last `steps` steps is at
    /// least `min_mean_reward` (a swing-up brought up and held).
    Held {
        /// Steps at the end of the episode.
        steps: usize,
        /// Threshold on their mean reward.
        min_mean_reward: f64,
    },
}

impl Criterion {
    fn describe(&self) -> String {
        match self {
            Criterion::FullHorizon(f) => format!(
                "at least {:.0}% of episodes run to the time limit",
                f * 100.0
            ),
            Criterion::Walks {
                full_horizon,
                min_mean_return,
            } => format!(
                "at least {:.0}% of episodes run to the time limit and the mean return is at least {min_mean_return}",
                full_horizon * 100.0
            ),
            Criterion::ReachGoal { index, goal } => {
                format!("every episode reaches the goal (obs[{index}] >= {goal})")
            }
            Criterion::Held {
                steps,
                min_mean_reward,
            } => {
                format!(
                    "every episode runs to the limit with mean reward >= {min_mean_reward} over its last {steps} steps"
                )
            }
        }
    }

    /// Whether one episode is a success under this criterion.
    fn episode_ok(&self, episode: &Episode, tail_mean: f64) -> bool {
        match *self {
            Criterion::FullHorizon(_) | Criterion::Walks { .. } => !episode.terminated,
            Criterion::ReachGoal { index, goal } => {
                episode.terminated && episode.final_obs[index] >= goal
            }
            Criterion::Held {
                min_mean_reward, ..
            } => !episode.terminated && tail_mean >= min_mean_reward,
        }
    }

    /// Whether a set of episodes meets the criterion.
    fn holds(&self, episodes: &[Episode], tail_means: &[f64]) -> bool {
        let ok = episodes
            .iter()
            .zip(tail_means)
            .filter(|(e, t)| self.episode_ok(e, **t))
            .count();
        let needed = match *self {
            Criterion::FullHorizon(f)
            | Criterion::Walks {
                full_horizon: f, ..
            } => f,
            _ => 1.0,
        };
        let walks = match *self {
            Criterion::Walks {
                min_mean_return, ..
            } => {
                episodes.iter().map(|e| e.ret).sum::<f64>()
                    >= min_mean_return * episodes.len() as f64
            }
            _ => true,
        };
        walks && ok as f64 >= needed * episodes.len() as f64
    }

    fn tail(&self) -> usize {
        match *self {
            Criterion::Held { steps, .. } => steps,
            _ => 1,
        }
    }
}

/// How an expert is trained for one task.
#[derive(Clone, Debug)]
pub struct Recipe {
    /// Environment copies sampled in parallel.
    pub num_envs: usize,
    /// Environment steps per TRPO iteration (the protocol: 5,000 basic, 50,000 locomotion).
    pub steps_per_iteration: usize,
    /// Upper bound on iterations.
    pub max_iterations: usize,
    /// Iterations between selection evaluations.
    pub eval_every: usize,
    /// Episodes per selection evaluation (each in both action modes).
    pub selection_episodes: usize,
    /// Stop once this many consecutive selection evaluations met the criterion (basic tasks:
    /// one lucky evaluation is not a robust expert); `None` trains to `max_iterations` and keeps
    /// the best policy that meets it.
    pub stop_after_solved_streak: Option<usize>,
    /// Demonstration trajectories to record (10 basic, 25 locomotion).
    pub demo_episodes: usize,
    /// When the expert is good enough.
    pub criterion: Criterion,
    /// TRPO settings.
    pub trpo: TrpoConfig,
}

/// The recipe for `spec`'s task.
pub fn recipe(spec: &EnvSpec) -> Recipe {
    let criterion = match spec.name {
        "mountain-car" => Criterion::ReachGoal {
            index: 0,
            goal: 0.6,
        },
        // Reward cos(theta): upright is 1.
        "cartpole-swingup" => Criterion::Held {
            steps: 100,
            min_mean_reward: 0.95,
        },
        // Reward minus the tip's distance to the upright target (2 m away when hanging).
        "acrobot" => Criterion::Held {
            steps: 100,
            min_mean_reward: -0.3,
        },
        // Moving forward at about 0.5 m/s on average over 1000 steps on top of the alive bonus
        // (1 per step for Hopper, Walker, Ant; 5 for the humanoids, whose forward term is
        // weighted 1.25), and 0.04 m/s for the slow Swimmer.
        "hopper" | "walker" | "ant" => Criterion::Walks {
            full_horizon: 0.9,
            min_mean_return: 1500.0,
        },
        "half-cheetah" => Criterion::Walks {
            full_horizon: 0.9,
            min_mean_return: 1000.0,
        },
        "swimmer" => Criterion::Walks {
            full_horizon: 0.9,
            min_mean_return: 40.0,
        },
        "humanoid" | "simple-humanoid" => Criterion::Walks {
            full_horizon: 0.9,
            min_mean_return: 5600.0,
        },
        _ if spec.family == TaskFamily::Locomotion => Criterion::FullHorizon(0.9),
        _ => Criterion::FullHorizon(1.0),
    };
    match spec.family {
        TaskFamily::Basic => Recipe {
            num_envs: 10,
            steps_per_iteration: 5_000,
            max_iterations: 300,
            eval_every: 2,
            // As many as the final evaluation: "every episode" must hold on 50, not on 10.
            selection_episodes: 50,
            stop_after_solved_streak: Some(3),
            demo_episodes: 10,
            criterion,
            trpo: TrpoConfig::default(),
        },
        TaskFamily::Locomotion => Recipe {
            num_envs: 50,
            steps_per_iteration: 50_000,
            max_iterations: 500,
            eval_every: 5,
            selection_episodes: 10,
            stop_after_solved_streak: None,
            demo_episodes: 25,
            criterion,
            trpo: TrpoConfig {
                fisher_fraction: 0.2,
                ..TrpoConfig::default()
            },
        },
    }
}

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    iteration: usize,
    env_steps: u64,
    wall_seconds: f64,
    agent: Agent,
    /// The best selection evaluation so far: (met the criterion, mean return, policy).
    best: Option<(bool, f64, PolicySnapshot)>,
    /// Consecutive selection evaluations that met the criterion.
    solved_streak: usize,
    /// How the agent was initialised when not from scratch ([`TrainingRecord::method`]).
    #[serde(default)]
    method: Option<String>,
    /// Iterations at which training resumed from this file ([`TrainingRecord::resumed_at`]).
    #[serde(default)]
    resumed_at: Vec<usize>,
}

impl Checkpoint {
    /// Records that training continues from this checkpoint. Finishing without training
    /// (`--iterations` at or below the checkpoint's) changes no number, so it does not count.
    fn note_resumption(&mut self, max_iterations: usize) {
        if self.iteration < max_iterations {
            self.resumed_at.push(self.iteration);
        }
    }
}

/// Options of `compare expert`.
pub struct ExpertArgs {
    /// Task name.
    pub task: String,
    /// Master seed.
    pub seed: u64,
    /// Override of the recipe's iteration bound.
    pub max_iterations: Option<usize>,
    /// Override of the recipe's entropy bonus.
    pub entropy_coef: Option<f64>,
    /// Override of the recipe's environment steps per iteration.
    pub steps_per_iteration: Option<usize>,
    /// Use TRPO even where the task has a teacher to distil.
    pub force_trpo: bool,
    /// Where `experts/` lives.
    pub experts_dir: PathBuf,
    /// The command line, for the metadata.
    pub command: String,
}

/// Trains, evaluates and writes one expert.
pub fn train_expert(args: &ExpertArgs) -> Result<ExpertMeta> {
    let probe = envs::make(&args.task).with_context(|| format!("--task {}", args.task))?;
    let spec = probe.spec().clone();
    let mut recipe = recipe(&spec);
    if let Some(n) = args.max_iterations {
        anyhow::ensure!(n > 0, "--iterations must be at least 1");
        recipe.max_iterations = n;
    }
    if let Some(c) = args.entropy_coef {
        anyhow::ensure!(
            c.is_finite() && c >= 0.0,
            "--entropy-coef must be a non-negative number"
        );
        recipe.trpo.entropy_coef = c;
    }
    if let Some(n) = args.steps_per_iteration {
        anyhow::ensure!(
            n >= recipe.num_envs,
            "--batch must be at least {} (one step per environment copy)",
            recipe.num_envs
        );
        recipe.steps_per_iteration = n;
    }
    let dir = args.experts_dir.join(spec.name);
    let make = || envs::make(spec.name).expect("task exists");
    let checkpoint_path = dir.join("checkpoint.json");

    let mut state = match std::fs::read(&checkpoint_path) {
        Ok(bytes) => {
            let mut c: Checkpoint = serde_json::from_slice(&bytes).with_context(|| {
                format!(
                    "{}: unreadable checkpoint; delete it to start over",
                    checkpoint_path.display()
                )
            })?;
            eprintln!("{}: resuming at iteration {}", spec.name, c.iteration);
            c.note_resumption(recipe.max_iterations);
            c
        }
        Err(_) => {
            let mut start = Checkpoint {
                iteration: 0,
                env_steps: 0,
                wall_seconds: 0.0,
                agent: Agent::new(spec.obs_dim, spec.act_dim, &recipe.trpo, args.seed),
                best: None,
                solved_streak: 0,
                method: None,
                resumed_at: Vec::new(),
            };
            if let Some(teacher) = envs::teacher(spec.name).filter(|_| !args.force_trpo) {
                let config = crate::distill::DaggerConfig::default();
                let distilled =
                    crate::distill::distill(&spec, &recipe, teacher.as_ref(), &config, args.seed)?;
                let method = format!(
                    "DAgger ({} rounds of {} episodes, BC student) from the model-based teacher `envs::teacher(\"{}\")`",
                    distilled.rounds, config.episodes_per_round, spec.name
                );
                if distilled.solved {
                    let training = TrainingRecord {
                        iterations: distilled.rounds,
                        env_steps: distilled.env_steps,
                        wall_seconds: distilled.wall_seconds,
                        seed: args.seed,
                        threads: rayon::current_num_threads(),
                        command: args.command.clone(),
                        commit: git_describe(),
                        method: Some(method),
                        resumed_at: Vec::new(),
                    };
                    return finish(&spec, &recipe, &distilled.snapshot, training, &dir);
                }
                // The student falls short: fine-tune it with TRPO on the true reward, keeping
                // its (frozen) input statistics so that its inputs keep their meaning.
                eprintln!(
                    "{}: the DAgger student misses the criterion; TRPO from it",
                    spec.name
                );
                start.agent.policy = distilled.snapshot.policy;
                start.agent.obs_normalizer = distilled.snapshot.obs_normalizer;
                start.env_steps = distilled.env_steps;
                start.wall_seconds = distilled.wall_seconds;
                start.method = Some(method + ", then TRPO on the true reward from the student");
            }
            start
        }
    };
    let started = Instant::now() - std::time::Duration::from_secs_f64(state.wall_seconds);
    let env_seed = derive_seed(args.seed, state.iteration as u64);
    let mut envs = VecEnv::new(recipe.num_envs, env_seed, make);
    let mut rng = nn::Rng::seed_from_u64(env_seed);

    while state.iteration < recipe.max_iterations {
        let (stats, batch) = true_reward_iteration(
            &mut state.agent,
            &mut envs,
            &recipe.trpo,
            recipe.steps_per_iteration,
            &mut rng,
        )?;
        state.iteration += 1;
        state.env_steps += batch.len() as u64;
        let train_return = mean(batch.finished.iter().map(|e| e.episode_return));
        let mut line = format!(
            "{} it {:>4} steps {:>9} train return {:>9.2} kl {:.4} entropy {:>6.3} {}",
            spec.name,
            state.iteration,
            state.env_steps,
            train_return,
            stats.kl,
            stats.entropy,
            if stats.accepted {
                ""
            } else {
                "(step rejected)"
            }
        );
        if state.iteration % recipe.eval_every == 0 || state.iteration == recipe.max_iterations {
            let snapshot = snapshot_of(&state.agent);
            let selection = select(&snapshot, make, &recipe)?;
            let (solved, eval_mean) = (selection.solved, selection.deterministic_mean);
            line += &format!(
                " | eval {eval_mean:>9.2} ({} ep){}{}",
                selection.deterministic_episodes,
                match selection.stochastic_mean {
                    Some(m) => format!(" sampled {m:>9.2}"),
                    None => String::new(),
                },
                if solved { " solved" } else { "" }
            );
            // Prefer policies that meet the criterion, then higher returns.
            state.solved_streak = if solved { state.solved_streak + 1 } else { 0 };
            let better = state
                .best
                .as_ref()
                .is_none_or(|(best_solved, best, _)| (solved, eval_mean) > (*best_solved, *best));
            // When stopping on a streak, the expert is the policy that ended it.
            if better || (solved && recipe.stop_after_solved_streak.is_some()) {
                state.best = Some((solved, eval_mean, snapshot));
            }
        }
        eprintln!("{line}");
        state.wall_seconds = started.elapsed().as_secs_f64();
        write_atomically(&checkpoint_path, &serde_json::to_vec(&state)?)
            .with_context(|| format!("writing {}", checkpoint_path.display()))?;
        if recipe
            .stop_after_solved_streak
            .is_some_and(|streak| state.solved_streak >= streak)
        {
            break;
        }
    }

    let snapshot = match state.best.take() {
        Some((_, _, s)) => s,
        None => snapshot_of(&state.agent),
    };
    let training = TrainingRecord {
        iterations: state.iteration,
        env_steps: state.env_steps,
        wall_seconds: state.wall_seconds,
        seed: args.seed,
        threads: rayon::current_num_threads(),
        command: args.command.clone(),
        commit: git_describe(),
        method: state.method.clone(),
        resumed_at: state.resumed_at.clone(),
    };
    let meta = finish(&spec, &recipe, &snapshot, training, &dir)?;
    // An expert that misses its criterion keeps its checkpoint, so that a rerun with a larger
    // `--iterations` continues the training instead of starting over.
    if meta.solved {
        let _ = std::fs::remove_file(&checkpoint_path);
    }
    Ok(meta)
}

/// Evaluates the chosen expert policy against the criterion and the random policy, records its
/// demonstrations, and writes `dir/{policy.json, demos.npz, meta.json}`.
fn finish(
    spec: &EnvSpec,
    recipe: &Recipe,
    snapshot: &PolicySnapshot,
    training: TrainingRecord,
    dir: &Path,
) -> Result<ExpertMeta> {
    let make = || envs::make(spec.name).expect("task exists");
    let (final_eps, final_tails) = run_episodes_from(
        snapshot,
        make,
        EVALUATION_SEED,
        0..EVALUATION_EPISODES,
        ActionMode::Deterministic,
        recipe.criterion.tail(),
    )?;
    let expert_eval = EvalStats::from_episodes(&final_eps);
    let solved = recipe.criterion.holds(&final_eps, &final_tails);
    let random_eval = evaluate_random(make, EVALUATION_EPISODES, EVALUATION_SEED)?;
    let (demos, rejected_demos) =
        record_demos(snapshot, make, recipe.demo_episodes, &recipe.criterion)?;

    let meta = ExpertMeta {
        task: spec.name.to_owned(),
        obs_dim: spec.obs_dim,
        act_dim: spec.act_dim,
        expert: ReturnSummary::from_eval(&expert_eval, EVALUATION_SEED),
        random: ReturnSummary::from_eval(&random_eval, EVALUATION_SEED),
        demo_returns: demos.episode_returns(),
        rejected_demos,
        criterion: recipe.criterion.describe(),
        solved,
        training,
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    nn::io::save(snapshot, dir.join("policy.json"))?;
    demos.save(&dir.join("demos.npz"))?;
    write_atomically(
        &dir.join("meta.json"),
        serde_json::to_string_pretty(&meta)?.as_bytes(),
    )?;
    Ok(meta)
}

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
    let make = || envs::make(name).expect("task exists");
    let (demos, _) = record_demos(&expert.snapshot, make, episodes, &recipe(spec).criterion)?;
    anyhow::ensure!(
        demos.first_episodes(have)? == expert.demos,
        "{name}: re-recording the committed expert's {have} demonstrations gave other episodes, \
         so the expert or the task's dynamics changed; cannot extend them to {episodes}"
    );
    Ok(demos)
}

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

fn snapshot_of(agent: &Agent) -> PolicySnapshot {
    let mut obs_normalizer = agent.obs_normalizer.clone();
    obs_normalizer.freeze();
    PolicySnapshot {
        policy: agent.policy.clone(),
        obs_normalizer,
    }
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
fn run_episodes_from(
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

/// `episodes` full episodes sampled from the stochastic expert, from consecutive seeds, keeping
/// only episodes that meet the task's criterion (a swing-up that was not brought up, or a
/// cart-pole that fell, is no demonstration). Returns them and the number rejected; gives up
/// after `4 * episodes` attempts.
fn record_demos(
    snapshot: &PolicySnapshot,
    make: impl Fn() -> BoxedEnv,
    episodes: usize,
    criterion: &Criterion,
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

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

fn git_describe() -> String {
    std::process::Command::new("git")
        .args(["describe", "--always", "--dirty"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_else(|| "unknown".to_owned())
}

/// The default `experts/` directory: the workspace's, wherever the binary is run from.
pub fn default_experts_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experts")
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn only_a_resumption_that_trains_on_is_recorded() {
        let mut c = Checkpoint {
            iteration: 195,
            env_steps: 9_750_000,
            wall_seconds: 1.0,
            agent: Agent::new(4, 1, &TrpoConfig::default(), 0),
            best: None,
            solved_streak: 0,
            method: None,
            resumed_at: vec![22],
        };
        c.note_resumption(1000);
        assert_eq!(c.resumed_at, vec![22, 195]);
        c.note_resumption(195);
        assert_eq!(
            c.resumed_at,
            vec![22, 195],
            "finishing at the checkpoint trains nothing"
        );
        // Checkpoints written before the field existed read as never resumed.
        let mut old = serde_json::to_value(&c).unwrap();
        old.as_object_mut().unwrap().remove("resumed_at");
        let read: Checkpoint = serde_json::from_value(old).unwrap();
        assert!(read.resumed_at.is_empty());
    }
}
