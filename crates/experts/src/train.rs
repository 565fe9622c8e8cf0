//! Training one expert: TRPO on the true reward (after DAgger where the task has a teacher),
//! checkpointed every iteration, then the files of `experts/TASK/`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use envs::{Env, EnvSpec, VecEnv, derive_seed};
use imitation::{
    EVALUATION_EPISODES, EVALUATION_SEED, EvalStats, ExpertMeta, PolicySnapshot, ReturnSummary,
    TrainingRecord, evaluate_random, write_atomically,
};
use nn::ActionMode;
use rand::SeedableRng;
use trpo::{Agent, true_reward_iteration};

use crate::checkpoint::{Checkpoint, read_checkpoint};
use crate::dagger::{DaggerConfig, distill};
use crate::demos::record_demos;
use crate::mean;
use crate::recipe::{Judge, Recipe};
use crate::select::{run_episodes_from, select};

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

/// How [`train_expert`] runs, and what it records about the run.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    /// Master seed: the agent's initial weights, DAgger's episodes, and the environments of a
    /// run that starts (or resumes) at iteration `i` (`derive_seed(seed, i)`).
    pub seed: u64,
    /// Train with TRPO from scratch even where `envs::teacher` has a teacher to distil.
    pub force_trpo: bool,
    /// The directory of experts: this one is written to `experts_dir/TASK/`.
    pub experts_dir: PathBuf,
    /// The command that asked for the expert, recorded in `meta.json`.
    pub command: String,
}

/// Trains an expert for `task` by `recipe`, evaluates it and writes
/// `experts_dir/TASK/{policy.json, demos.npz, meta.json}`; returns what `meta.json` holds.
///
/// Where the task has a teacher (and `force_trpo` is off), DAgger distils it first; a student
/// that meets the criterion is the expert, one that does not is TRPO's starting point. TRPO
/// checkpoints after every iteration (`checkpoint.json` beside the files) and resumes from an
/// existing checkpoint; a resumed run reseeds its environments from the iteration it resumes
/// at, so it is reproducible but not bitwise equal to an uninterrupted one. The checkpoint is
/// deleted once the expert meets the criterion and kept otherwise, so that a rerun with more
/// iterations continues.
///
/// # Errors
/// An unknown task or an invalid recipe (naming the field), an unreadable or inconsistent
/// checkpoint (naming the file), a diverging environment, too few sampled demonstrations that
/// meet the criterion, or a file that cannot be written.
pub fn train_expert(task: &str, recipe: &Recipe, options: &TrainOptions) -> Result<ExpertMeta> {
    let probe = envs::make(task).with_context(|| format!("{task}: cannot train an expert"))?;
    let spec = probe.spec().clone();
    recipe
        .validate(&spec)
        .with_context(|| format!("{task}: invalid expert recipe"))?;
    let dir = options.experts_dir.join(spec.name);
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
                agent: Agent::new(spec.obs_dim, spec.act_dim, &recipe.trpo, options.seed),
                best: None,
                solved_streak: 0,
                method: None,
                resumed_at: Vec::new(),
            };
            if let Some(teacher) = envs::teacher(spec.name).filter(|_| !options.force_trpo) {
                let config = DaggerConfig::default();
                let distilled = distill(&spec, recipe, teacher.as_ref(), &config, options.seed)?;
                let method = format!(
                    "DAgger ({} rounds of {} episodes, BC student) from the model-based teacher `envs::teacher(\"{}\")`",
                    distilled.rounds, config.episodes_per_round, spec.name
                );
                if distilled.solved {
                    let training = TrainingRecord {
                        iterations: distilled.rounds,
                        env_steps: distilled.env_steps,
                        wall_seconds: distilled.wall_seconds,
                        seed: options.seed,
                        threads: rayon::current_num_threads(),
                        command: options.command.clone(),
                        commit: git_describe(),
                        method: Some(method),
                        resumed_at: Vec::new(),
                        physics: envs::physics_engine(spec.name),
                    };
                    return finish(&spec, recipe, &distilled.snapshot, training, &dir);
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
    let env_seed = derive_seed(options.seed, state.iteration as u64);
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
            let selection = select(&snapshot, make, recipe)?;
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
        seed: options.seed,
        threads: rayon::current_num_threads(),
        command: options.command.clone(),
        commit: git_describe(),
        method: state.method.clone(),
        resumed_at: state.resumed_at.clone(),
        physics: envs::physics_engine(spec.name),
    };
    let meta = finish(&spec, recipe, &snapshot, training, &dir)?;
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

/// The policy an agent acts with, its observation statistics frozen (as an expert keeps them).
pub(crate) fn snapshot_of(agent: &Agent) -> PolicySnapshot {
    let mut obs_normalizer = agent.obs_normalizer.clone();
    obs_normalizer.freeze();
    PolicySnapshot {
        policy: agent.policy.clone(),
        obs_normalizer,
    }
}

/// The commit the run's working directory is at (`unknown` outside a git checkout).
fn git_describe() -> String {
    std::process::Command::new("git")
        .args(["describe", "--always", "--dirty"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_else(|| "unknown".to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::default_experts_dir;
    use crate::recipe::recipe;
    use envs::ExpertCriterion;

    /// An empty scratch directory for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("experts-train-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn cartpole_spec() -> EnvSpec {
        envs::make("cartpole").unwrap().spec().clone()
    }

    fn committed_dir() -> PathBuf {
        default_experts_dir().join("cartpole")
    }

    /// Writes into `experts_dir/cartpole/` the checkpoint the committed cart-pole expert's run
    /// stopped at (16 iterations, 80,000 steps, `meta.json`'s training record), its agent
    /// holding the committed policy; returns the committed expert.
    fn committed_checkpoint(experts_dir: &Path) -> imitation::Expert {
        let spec = cartpole_spec();
        let expert = imitation::Expert::load(&committed_dir(), &spec).unwrap();
        let training = &expert.meta.training;
        assert_eq!((training.iterations, training.env_steps), (16, 80_000));
        let mut agent = Agent::new(4, 1, &recipe(&spec).unwrap().trpo, 0);
        agent.policy = expert.snapshot.policy.clone();
        agent.obs_normalizer = expert.snapshot.obs_normalizer.clone();
        let c = Checkpoint {
            iteration: training.iterations,
            env_steps: training.env_steps,
            wall_seconds: 1.0,
            agent,
            best: None,
            solved_streak: 0,
            method: None,
            resumed_at: Vec::new(),
        };
        let dir = experts_dir.join("cartpole");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("checkpoint.json"), serde_json::to_vec(&c).unwrap()).unwrap();
        expert
    }

    fn options(experts_dir: &Path) -> TrainOptions {
        TrainOptions {
            seed: 0,
            force_trpo: false,
            experts_dir: experts_dir.to_owned(),
            command: "a test".into(),
        }
    }

    /// From a checkpoint of the committed cart-pole expert at its last iteration, the pipeline
    /// trains nothing and writes that expert's files again: the same `policy.json` and
    /// `demos.npz` byte for byte, and the same evaluation, random baseline and demonstration
    /// returns in `meta.json`. So evaluation, demonstration recording with rejection and the
    /// writers are what made the committed files.
    #[test]
    fn finishing_at_the_committed_experts_checkpoint_rewrites_its_files_bit_for_bit() {
        let experts_dir = scratch("finish");
        let committed = committed_checkpoint(&experts_dir);
        let mut r = recipe(&cartpole_spec()).unwrap();
        r.max_iterations = 16;
        let meta = train_expert("cartpole", &r, &options(&experts_dir)).unwrap();
        let dir = experts_dir.join("cartpole");
        for file in ["policy.json", "demos.npz"] {
            let written = std::fs::read(dir.join(file)).unwrap();
            assert!(
                written == std::fs::read(committed_dir().join(file)).unwrap(),
                "{file} differs from the committed one"
            );
        }
        let want = &committed.meta;
        assert_eq!(meta.expert, want.expert);
        assert_eq!(meta.random, want.random);
        assert_eq!(meta.demo_returns, want.demo_returns);
        assert_eq!(
            (meta.rejected_demos, &meta.criterion, meta.solved),
            (want.rejected_demos, &want.criterion, true)
        );
        let t = &meta.training;
        assert_eq!((t.iterations, t.env_steps), (16, 80_000));
        assert!(t.resumed_at.is_empty(), "finishing trains nothing");
        assert_eq!(t.command, "a test");
        assert!(
            !dir.join("checkpoint.json").exists(),
            "a solved expert's checkpoint is deleted"
        );
    }

    /// A run resumed from a checkpoint trains on from it: one more iteration of its batch,
    /// recorded as a resumption, and the files it writes load as an expert whose metadata is
    /// what the run returned.
    #[test]
    fn a_resumed_run_trains_on_from_its_checkpoint_and_records_it() {
        let experts_dir = scratch("resume");
        committed_checkpoint(&experts_dir);
        let spec = cartpole_spec();
        let mut r = recipe(&spec).unwrap();
        r.max_iterations = 17;
        r.num_envs = 2;
        r.steps_per_iteration = 1_000;
        r.selection_episodes = 2;
        r.demo_episodes = 2;
        let meta = train_expert("cartpole", &r, &options(&experts_dir)).unwrap();
        let t = &meta.training;
        assert_eq!((t.iterations, t.env_steps), (17, 81_000));
        assert_eq!(t.resumed_at, vec![16]);
        assert!(
            t.wall_seconds >= 1.0,
            "the clock goes on from the checkpoint's"
        );
        let dir = experts_dir.join("cartpole");
        assert_eq!(dir.join("checkpoint.json").exists(), !meta.solved);
        let written = imitation::Expert::load(&dir, &spec).unwrap();
        assert_eq!(written.meta, meta);
        assert_eq!(written.demos.num_episodes(), 2);
    }

    /// A recipe that cannot run is refused before anything is read or written, naming the
    /// field; so is a task that does not exist.
    #[test]
    fn an_invalid_recipe_or_task_is_refused_naming_it() {
        let experts_dir = scratch("invalid");
        let mut r = recipe(&cartpole_spec()).unwrap();
        r.eval_every = 0;
        let e = format!(
            "{:#}",
            train_expert("cartpole", &r, &options(&experts_dir)).unwrap_err()
        );
        assert!(e.contains("eval_every must be at least 1, got 0"), "{e}");
        r.eval_every = 2;
        r.steps_per_iteration = 9;
        let e = format!(
            "{:#}",
            train_expert("cartpole", &r, &options(&experts_dir)).unwrap_err()
        );
        assert!(
            e.contains("steps_per_iteration must be at least num_envs (10"),
            "{e}"
        );
        r.steps_per_iteration = 5_000;
        r.criterion = ExpertCriterion::ReachGoal {
            index: 4,
            goal: 0.6,
        };
        let e = format!(
            "{:#}",
            train_expert("cartpole", &r, &options(&experts_dir)).unwrap_err()
        );
        assert!(
            e.contains("criterion.index must be below the task's 4"),
            "{e}"
        );
        let e = format!(
            "{:#}",
            train_expert("no-such-task", &r, &options(&experts_dir)).unwrap_err()
        );
        assert!(e.contains("no-such-task"), "{e}");
        assert_eq!(std::fs::read_dir(&experts_dir).unwrap().count(), 0);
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
}
