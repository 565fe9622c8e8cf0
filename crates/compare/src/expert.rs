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

/// Reads the checkpoint at `path`, if there is one, and checks it as `nn::io::load` checks its
/// files: every network's weights fit its layer sizes, every value is finite and in its domain,
/// and the networks fit `spec`'s task. Without this a corrupted checkpoint loads and then panics
/// in nn's shape asserts at the first forward pass.
///
/// # Errors
/// If the file exists but cannot be read, is not a checkpoint, or is inconsistent; the message
/// names the file.
fn read_checkpoint(path: &Path, spec: &EnvSpec) -> Result<Option<Checkpoint>> {
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(e)
                .with_context(|| format!("{}: cannot read the checkpoint", path.display()));
        }
    };
    let c: Checkpoint = serde_json::from_slice(&bytes).with_context(|| {
        format!(
            "{}: unreadable checkpoint; delete it to start over",
            path.display()
        )
    })?;
    c.validate(spec).map_err(|what| {
        anyhow::anyhow!(
            "{}: inconsistent checkpoint: {what}; delete it to start over",
            path.display()
        )
    })?;
    Ok(Some(c))
}

/// More steps than any run takes (a million a second for 285 years); a larger count is
/// corruption, and would overflow as training adds to it.
const MAX_ENV_STEPS: u64 = 1 << 53;

/// The value function's parts as `trpo::ValueFunction` serialises them; its fields are private
/// to trpo, so the checkpoint's JSON is read a second time into this to check them.
#[derive(Deserialize)]
struct ValueParts {
    net: nn::Mlp,
    targets: nn::Normalizer,
    optimizer: nn::Adam,
}

impl Checkpoint {
    fn validate(&self, spec: &EnvSpec) -> Result<(), String> {
        if self.wall_seconds.is_nan() || self.wall_seconds < 0.0 {
            return Err(format!(
                "wall_seconds is {}, expected a non-negative number of seconds",
                self.wall_seconds
            ));
        }
        if self.env_steps > MAX_ENV_STEPS {
            return Err(format!(
                "env_steps is {}, more than any run takes (2^53)",
                self.env_steps
            ));
        }
        if self.solved_streak > self.iteration {
            return Err(format!(
                "solved_streak {} is longer than the {} iterations run",
                self.solved_streak, self.iteration
            ));
        }
        let snapshot = PolicySnapshot {
            policy: self.agent.policy.clone(),
            obs_normalizer: self.agent.obs_normalizer.clone(),
        };
        check_snapshot(&snapshot, spec).map_err(|e| format!("agent: {e}"))?;
        check_value(&self.agent.value, spec.obs_dim).map_err(|e| format!("agent: {e}"))?;
        if let Some((_, _, best)) = &self.best {
            check_snapshot(best, spec).map_err(|e| format!("selection-best policy: {e}"))?;
        }
        Ok(())
    }
}

/// Checks a policy with its normaliser as `PolicySnapshot`'s file loader does, and its sizes
/// against the task's.
fn check_snapshot(s: &PolicySnapshot, spec: &EnvSpec) -> Result<(), String> {
    use nn::Persist;
    s.policy.validate().map_err(|e| format!("policy: {e}"))?;
    s.obs_normalizer
        .validate()
        .map_err(|e| format!("observation normaliser: {e}"))?;
    let (obs, act, norm) = (
        s.policy.obs_dim(),
        s.policy.act_dim(),
        s.obs_normalizer.dim(),
    );
    if (obs, act, norm) != (spec.obs_dim, spec.act_dim, spec.obs_dim) {
        return Err(format!(
            "policy maps {obs} observations to {act} actions (normaliser: {norm}), task `{}` has {} and {}",
            spec.name, spec.obs_dim, spec.act_dim
        ));
    }
    Ok(())
}

fn check_value(value: &trpo::ValueFunction, obs_dim: usize) -> Result<(), String> {
    use nn::Persist;
    let parts: ValueParts = serde_json::to_value(value)
        .and_then(serde_json::from_value)
        .map_err(|e| format!("value function: {e}"))?;
    parts
        .net
        .validate()
        .map_err(|e| format!("value network: {e}"))?;
    let (inputs, outputs) = (parts.net.input_dim(), parts.net.output_dim());
    if (inputs, outputs) != (obs_dim, 1) {
        return Err(format!(
            "value network maps {inputs} inputs to {outputs}, expected {obs_dim} to 1"
        ));
    }
    parts
        .targets
        .validate()
        .map_err(|e| format!("value targets' normaliser: {e}"))?;
    if parts.targets.dim() != 1 {
        return Err(format!(
            "value targets' normaliser has {} dimensions, expected 1",
            parts.targets.dim()
        ));
    }
    let adam = &parts.optimizer;
    adam.validate()
        .map_err(|e| format!("value optimiser: {e}"))?;
    if adam.num_params() != parts.net.num_params() {
        return Err(format!(
            "value optimiser holds moments of {} parameters, the value network has {}",
            adam.num_params(),
            parts.net.num_params()
        ));
    }
    Ok(())
}

/// Wall-clock seconds of a training run that may span several processes: what the checkpoint
/// recorded plus this process's time. Not an `Instant` back-dated by the recorded seconds:
/// `Duration::from_secs_f64` panics on a negative count, and some platforms' `Instant` on one
/// longer than the uptime (a long run resumed on a freshly booted machine).
struct RunClock {
    before: f64,
    started: Instant,
}

impl RunClock {
    /// A clock that reads `before` seconds now.
    fn resume(before: f64) -> Self {
        Self {
            before,
            started: Instant::now(),
        }
    }

    fn seconds(&self) -> f64 {
        self.before + self.started.elapsed().as_secs_f64()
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

    let mut state = match read_checkpoint(&checkpoint_path, &spec)? {
        Some(mut c) => {
            eprintln!("{}: resuming at iteration {}", spec.name, c.iteration);
            c.note_resumption(recipe.max_iterations);
            c
        }
        None => {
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
    let clock = RunClock::resume(state.wall_seconds);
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
        state.wall_seconds = clock.seconds();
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

/// The file mutations of imitation's loader properties (one file, two crates).
#[cfg(test)]
#[path = "../../imitation/tests/common/mutations.rs"]
mod mutations;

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

    fn cartpole_spec() -> EnvSpec {
        envs::make("cartpole").unwrap().spec().clone()
    }

    /// A fresh cart-pole checkpoint as JSON, with a selection-best snapshot.
    fn checkpoint_json() -> serde_json::Value {
        let agent = Agent::new(4, 1, &TrpoConfig::default(), 0);
        let best = Some((true, 12.5, snapshot_of(&agent)));
        let c = Checkpoint {
            iteration: 3,
            env_steps: 15_000,
            wall_seconds: 2.5,
            agent,
            best,
            solved_streak: 1,
            method: None,
            resumed_at: Vec::new(),
        };
        serde_json::to_value(&c).unwrap()
    }

    /// Writes `json` under `name` and reads it back as a checkpoint for the cart-pole.
    fn read_back(name: &str, json: &serde_json::Value) -> (PathBuf, Result<Option<Checkpoint>>) {
        let dir = std::env::temp_dir().join(format!("compare-checkpoint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, serde_json::to_vec(json).unwrap()).unwrap();
        let read = read_checkpoint(&path, &cartpole_spec());
        (path, read)
    }

    /// Asserts that reading the checkpoint edited by `edit` fails naming the file and `what`.
    fn assert_refused(name: &str, what: &str, edit: impl FnOnce(&mut serde_json::Value)) {
        let mut json = checkpoint_json();
        edit(&mut json);
        let (path, read) = read_back(name, &json);
        let e = format!(
            "{:#}",
            read.err().expect("the checkpoint should be refused")
        );
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains(what), "expected {what:?} in: {e}");
    }

    fn drop_last(v: &mut serde_json::Value) {
        v.as_array_mut().unwrap().pop();
    }

    #[test]
    fn a_valid_checkpoint_reads_back() {
        let (_, read) = read_back("valid.json", &checkpoint_json());
        let c = read.unwrap().unwrap();
        assert_eq!((c.iteration, c.env_steps, c.solved_streak), (3, 15_000, 1));
        assert_eq!(c.wall_seconds, 2.5);
    }

    #[test]
    fn a_checkpoint_whose_weights_do_not_fit_is_refused_when_read() {
        // Each of these used to load and then panic in nn's shape asserts at the first forward
        // pass or optimiser step.
        assert_refused("policy-params.json", "policy: mean network", |j| {
            drop_last(&mut j["agent"]["policy"]["mean"]["params"])
        });
        assert_refused("policy-log-std.json", "policy: 0 log-std entries", |j| {
            drop_last(&mut j["agent"]["policy"]["log_std"])
        });
        assert_refused("normaliser.json", "observation normaliser", |j| {
            drop_last(&mut j["agent"]["obs_normalizer"]["m2"])
        });
        assert_refused("value-net.json", "value network", |j| {
            drop_last(&mut j["agent"]["value"]["net"]["params"])
        });
        assert_refused("value-optimiser.json", "value optimiser", |j| {
            drop_last(&mut j["agent"]["value"]["optimizer"]["m"]);
            drop_last(&mut j["agent"]["value"]["optimizer"]["v"]);
        });
        assert_refused("best.json", "selection-best policy", |j| {
            drop_last(&mut j["best"][2]["policy"]["mean"]["params"])
        });
    }

    #[test]
    fn a_checkpoint_of_another_task_is_refused() {
        let other = Agent::new(3, 1, &TrpoConfig::default(), 0);
        assert_refused("other-task.json", "3 observations", |j| {
            j["agent"] = serde_json::to_value(&other).unwrap()
        });
    }

    #[test]
    fn a_negative_wall_time_is_refused() {
        assert_refused("negative-wall.json", "wall_seconds", |j| {
            j["wall_seconds"] = (-5.0).into()
        });
    }

    #[test]
    fn counters_that_cannot_be_are_refused() {
        // Adding an iteration's steps to this overflowed (a panic in debug builds).
        assert_refused("env-steps.json", "env_steps", |j| {
            j["env_steps"] = u64::MAX.into()
        });
        assert_refused("streak.json", "solved_streak 4", |j| {
            j["solved_streak"] = 4.into()
        });
    }

    #[test]
    fn a_checkpoint_that_exists_but_cannot_be_read_is_an_error() {
        // A directory in its place used to be taken for "no checkpoint": training restarted
        // from scratch and then failed to write its own checkpoint.
        let path = std::env::temp_dir()
            .join(format!("compare-checkpoint-dir-{}", std::process::id()))
            .join("checkpoint.json");
        std::fs::create_dir_all(&path).unwrap();
        let e = format!(
            "{:#}",
            read_checkpoint(&path, &cartpole_spec()).err().unwrap()
        );
        assert!(e.contains(&path.display().to_string()), "{e}");
        let absent = path.with_file_name("absent.json");
        assert!(
            read_checkpoint(&absent, &cartpole_spec())
                .unwrap()
                .is_none()
        );
    }

    #[test]
    fn the_run_clock_adds_to_any_recorded_time_without_panicking() {
        // Back-dating an `Instant` by the seconds already trained panicked on a negative or NaN
        // count (`Duration::from_secs_f64`), and on some platforms on one longer than the
        // machine's uptime. `read_checkpoint` refuses the first two; the clock does not rely
        // on it.
        for before in [0.0, 2.5, 1e12, -5.0] {
            let s = RunClock::resume(before).seconds();
            assert!((before..before + 60.0).contains(&s), "{before}: {s}");
        }
        assert!(RunClock::resume(f64::NAN).seconds().is_nan());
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

/// Property tests of [`read_checkpoint`]: arbitrary bytes, and mutations of a valid checkpoint,
/// give an error naming the file or a checkpoint that the training loop can use. Cases:
/// `PROPTEST_CASES` (see `crates/imitation/tests/common/mutations.rs`).
#[cfg(test)]
mod checkpoint_proptests {
    use std::sync::OnceLock;

    use faer::Mat;
    use proptest::prelude::*;

    use super::mutations::*;
    use super::*;

    fn spec() -> EnvSpec {
        envs::make("cartpole").unwrap().spec().clone()
    }

    /// A small cart-pole checkpoint (narrow networks keep each case fast), as written.
    fn valid_bytes() -> &'static [u8] {
        static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
        BYTES.get_or_init(|| {
            let config = TrpoConfig {
                policy_hidden: vec![4],
                value: trpo::ValueConfig {
                    hidden: vec![3],
                    ..trpo::ValueConfig::default()
                },
                ..TrpoConfig::default()
            };
            let mut agent = Agent::new(4, 1, &config, 0);
            // Statistics and optimiser state as after some training.
            let obs = Mat::from_fn(8, 4, |i, j| ((i * 4 + j) as f32 * 0.3).sin());
            agent.obs_normalizer.update(obs.as_ref());
            let targets: Vec<f32> = (0..8).map(|i| i as f32 - 2.0).collect();
            agent
                .value
                .fit(obs.as_ref(), &targets, &mut nn::Rng::seed_from_u64(0));
            let best = Some((true, 12.5, snapshot_of(&agent)));
            let c = Checkpoint {
                iteration: 3,
                env_steps: 15_000,
                wall_seconds: 2.5,
                agent,
                best,
                solved_streak: 1,
                method: Some("DAgger".into()),
                resumed_at: vec![2],
            };
            serde_json::to_vec(&c).unwrap()
        })
    }

    fn path(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "compare-checkpoint-proptest-{}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// Whether every number in `json` is 0 or between 1e-10 and 1e10 in magnitude. For the
    /// value network and its optimiser state, one Adam step (lr times a bias-corrected moment
    /// over sqrt(v) + eps) cannot then overflow f32, so a non-finite weight after it is a
    /// defect; with extremes such as lr = 1e38 it is the arithmetic the file asks for, which
    /// the loader does not refuse (docs/testing.md).
    fn moderate(json: &serde_json::Value) -> bool {
        match json {
            serde_json::Value::Number(n) => n
                .as_f64()
                .is_some_and(|x| x == 0.0 || (1e-10..=1e10).contains(&x.abs())),
            serde_json::Value::Array(items) => items.iter().all(moderate),
            serde_json::Value::Object(fields) => fields.values().all(moderate),
            _ => true,
        }
    }

    /// Uses a loaded checkpoint as training does: acts, predicts values, takes an optimiser
    /// step; every stored number must be finite and every shape must fit.
    fn check(c: &Checkpoint) {
        let spec = spec();
        assert!(c.wall_seconds >= 0.0 && c.solved_streak <= c.iteration);
        let snapshots =
            std::iter::once(snapshot_of(&c.agent)).chain(c.best.iter().map(|b| b.2.clone()));
        for s in snapshots {
            assert_eq!((s.policy.obs_dim(), s.policy.act_dim()), (4, 1));
            assert!(s.policy.params().iter().all(|x| x.is_finite()));
            let mut x = Mat::from_fn(2, 4, |i, j| [0.0, 1e30, -3.5, 7.0][(i + j) % 4]);
            s.obs_normalizer.normalize(x.as_mut());
            assert!((0..2).all(|i| (0..4).all(|j| x[(i, j)].is_finite())));
            let mu = s.policy.mean_action(x.as_ref());
            assert_eq!((mu.nrows(), mu.ncols()), (2, spec.act_dim));
            let values = c.agent.value.predict(x.as_ref());
            assert_eq!(values.len(), 2);
        }
        let value = serde_json::to_value(&c.agent.value).unwrap();
        let ValueParts {
            mut net,
            mut optimizer,
            ..
        } = serde_json::from_value(value.clone()).unwrap();
        let grads = vec![0.5f32; net.num_params()];
        optimizer.step(net.params_mut(), &grads);
        if moderate(&value["net"]) && moderate(&value["optimizer"]) {
            assert!(net.params_slice().iter().all(|p| p.is_finite()));
        }
    }

    fn read(path: &Path, bytes: &[u8]) {
        std::fs::write(path, bytes).unwrap();
        match read_checkpoint(path, &spec()) {
            Ok(Some(c)) => check(&c),
            Ok(None) => panic!("an existing file read as no checkpoint"),
            Err(e) => {
                let msg = format!("{e:#}");
                assert!(msg.contains(&path.display().to_string()), "{msg}");
            }
        }
    }

    #[test]
    fn the_valid_checkpoint_reads_back_and_is_usable() {
        let p = path("valid.json");
        std::fs::write(&p, valid_bytes()).unwrap();
        let c = read_checkpoint(&p, &spec()).unwrap().unwrap();
        assert_eq!(serde_json::to_vec(&c).unwrap(), valid_bytes());
        // Else `check` would never assert the weights finite after the step.
        let value = serde_json::to_value(&c.agent.value).unwrap();
        assert!(moderate(&value["net"]) && moderate(&value["optimizer"]));
        check(&c);
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn arbitrary_bytes_are_no_checkpoint(
            bytes in proptest::collection::vec(any::<u8>(), 0..1024),
        ) {
            read(&path("arbitrary.json"), &bytes);
        }

        /// Bytes damaged, numbers swapped for hostile ones (huge, negative, out of range, not
        /// numbers), arrays (weights, moments, statistics) lengthened or shortened.
        #[test]
        fn damaged_checkpoints_are_refused_or_usable(mutations in json_file_mutations()) {
            read(&path("damaged.json"), &apply_all(valid_bytes(), &mutations));
        }
    }
}
