//! The paper's comparison: every learner on the same demonstrations with the same environment
//! budget over several seeds, scored as `(R - R_random) / (R_expert - R_random)`, for each
//! dataset size of a grid (the x axis of the paper's Figure 2).
//!
//! A grid is a list of [`Cell`]s, one per (task, number of expert trajectories), each with its
//! own directory `trajectories-N/`. Each finished run is written at once to
//! `trajectories-N/runs/LEARNER-seedK.json` (atomically), so a killed sweep loses only the run
//! in flight and a rerun skips what is done: a run is reused by any later grid whose settings
//! shape it the same way (task, dataset size, budget, warm start, its learner's config).
//! Each cell's `summary.json`, `summary.csv` and figures `scores.svg`/`.png` and
//! `curves.svg`/`.png` are rewritten at the end; [`crate::grid`] combines the cells.
//!
//! This module runs a grid's plan ([`crate::plan`]) one run at a time, or one shard's share of
//! it, under a progress bar that weighs each run by its estimated cost ([`crate::cost`]). With
//! a [`StopBy`] time it starts no run that its estimate says would still be running then, so
//! that a job with a wall-time limit (a cluster's, a working day's) loses no run in flight.
//! Every run of a learner that takes checkpoints is saved every few minutes as well
//! ([`crate::checkpoint`]; `--checkpoint-every`), so that one killed in flight resumes where
//! it was saved, with the numbers it would have had unstopped.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use anyhow::{Context, Result};
use imitation::{EVALUATION_EPISODES, EVALUATION_SEED, LearnerContext, evaluate, write_atomically};
use indicatif::{ProgressBar, ProgressStyle};
use nn::ActionMode;

use crate::checkpoint::{self, Progress, RunCheckpoint};
use crate::claim::{self, Claimed};
use crate::grid::write_cell;
use crate::learner_config::build;
use crate::learners::LearnerName;
use crate::plan::{PlannedRun, ReadyCell, Shard, cost_model, prepare, print_plan};
use crate::run_file::{RUN_FORMAT, RunResult, RunTime, cpu_model, process_cpu_seconds};
use crate::settings::{Cell, SweepSettings};
use crate::summary::{Summary, summarize};

/// The time by which a sweep is to have stopped (`--stop-by`): it starts a run only if the
/// run's estimated CPU time ([`crate::cost`]) ends before it, and passes over the others,
/// which a later sweep runs. The estimate is of one thread on an idle core; on a loaded
/// machine a run takes longer, so the time given should leave a margin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StopBy(pub SystemTime);

impl std::str::FromStr for StopBy {
    type Err = String;

    /// A duration from now (`2h30m`, `90min`, `45s`) or a UTC time in RFC 3339
    /// (`2026-12-24T17:00:00Z`).
    fn from_str(text: &str) -> Result<Self, String> {
        if let Ok(d) = humantime::parse_duration(text) {
            return SystemTime::now()
                .checked_add(d)
                .map(StopBy)
                .ok_or_else(|| format!("{text} from now is past the clock's range"));
        }
        humantime::parse_rfc3339(text).map(StopBy).map_err(|_| {
            format!(
                "{text:?} is neither a duration from now (`2h30m`, `45min`) nor a UTC time \
                 (`2026-12-24T17:00:00Z`)"
            )
        })
    }
}

/// How often a sweep saves a run in flight (`--checkpoint-every`): a duration, or `off`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CheckpointEvery(pub Option<Duration>);

impl std::str::FromStr for CheckpointEvery {
    type Err = String;

    /// A duration (`5min`, `30s`; `0s` after every iteration) or `off`.
    fn from_str(text: &str) -> Result<Self, String> {
        if text == "off" {
            return Ok(Self(None));
        }
        humantime::parse_duration(text)
            .map(|d| Self(Some(d)))
            .map_err(|_| format!("{text:?} is neither a duration (`5min`, `30s`) nor `off`"))
    }
}

/// How a sweep paces its runs, which changes no result: the time to have stopped by, and how
/// often a run in flight is saved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pacing {
    /// Start no run that would still be running then (`--stop-by`).
    pub stop_by: Option<StopBy>,
    /// Save a run in flight this often, at the end of an iteration (`--checkpoint-every`);
    /// None saves none. Zero saves after every iteration.
    pub checkpoint_every: Option<Duration>,
}

impl Default for Pacing {
    /// No deadline, a checkpoint every [`CHECKPOINT_EVERY`].
    fn default() -> Self {
        Self {
            stop_by: None,
            checkpoint_every: Some(CHECKPOINT_EVERY),
        }
    }
}

/// How often a run in flight is saved by default: a killed run loses at most this much work,
/// and a Humanoid checkpoint (a few megabytes, a few milliseconds to write) costs nothing at
/// this rate.
pub const CHECKPOINT_EVERY: Duration = Duration::from_secs(5 * 60);

/// Runs (or resumes) every comparison of a grid, one run at a time, and writes each cell's
/// results. Everything a run needs (the expert, enough demonstrations, the overrides, a
/// writable output directory) is checked for every cell before the first run starts, and the
/// plan (runs, finished runs, estimated CPU-hours) is printed first. Costs are estimated from
/// the cells' finished runs and those in `costs_from`. Runs that would end after `stop_by`
/// are passed over (and missing from the summaries); runs are checkpointed as `pacing` says.
pub fn run_grid(
    cells: &[Cell],
    experts_dir: &Path,
    costs_from: &[PathBuf],
    pacing: Pacing,
) -> Result<Vec<Summary>> {
    let costs = cost_model(cells, costs_from)?;
    let (ready, mut plan) = prepare(cells, experts_dir, true)?;
    print_plan(cells, &plan, &costs);
    execute(cells, &ready, &mut plan, &costs, pacing)?;
    let mut summaries = Vec::with_capacity(cells.len());
    for (index, cell) in cells.iter().enumerate() {
        let results: Vec<RunResult> = plan
            .iter()
            .filter(|r| r.cell == index)
            .filter_map(|r| r.done.clone())
            .collect();
        let summary = summarize(&cell.settings, &ready[index].expert.meta, &results);
        write_cell(cell, &summary, &results)?;
        summaries.push(summary);
    }
    Ok(summaries)
}

/// Runs one shard's share of a grid (see [`Shard`]) and writes only run files: with many
/// shards writing into one directory, the summaries come afterwards from `compare report`.
///
/// # Errors
/// As [`run_grid`].
pub fn run_shard(
    cells: &[Cell],
    experts_dir: &Path,
    shard: Shard,
    costs_from: &[PathBuf],
    pacing: Pacing,
) -> Result<()> {
    let costs = cost_model(cells, costs_from)?;
    let (ready, plan) = prepare(cells, experts_dir, true)?;
    let total = plan.len();
    let mut mine: Vec<PlannedRun> = plan
        .into_iter()
        .enumerate()
        .filter(|(index, _)| index % shard.count == shard.index)
        .map(|(_, run)| run)
        .collect();
    print!("shard {}/{} of {total} runs: ", shard.index, shard.count);
    print_plan(cells, &mine, &costs);
    execute(cells, &ready, &mut mine, &costs, pacing)?;
    println!(
        "shard {}/{}: done; merge the shards with `compare report DIR`",
        shard.index, shard.count
    );
    Ok(())
}

/// Runs every unfinished run of `plan` (that fits before `stop_by`), one at a time, writing
/// each as it finishes.
fn execute(
    cells: &[Cell],
    ready: &[ReadyCell],
    plan: &mut [PlannedRun],
    costs: &crate::cost::CostModel,
    pacing: Pacing,
) -> Result<()> {
    let stop_by = pacing.stop_by;
    // The bar counts estimated CPU milliseconds, so that its ETA weighs an Ant step above a
    // cart-pole step and a BC run at its own few seconds.
    let work = RunWork::of_plan(cells, plan, costs);
    let work_of = |k: usize| work[k];
    let total: f64 = (0..plan.len())
        .filter(|&k| plan[k].done.is_none())
        .map(|k| work_of(k).total_ms(cells[plan[k].cell].settings.budget))
        .sum();
    let bar = ProgressBar::new((total as u64).max(1));
    bar.set_style(
        ProgressStyle::with_template(
            "[{elapsed_precise}] {wide_bar} {percent}% of the estimated CPU time, ETA {eta}",
        )
        .expect("valid template"),
    );
    let mut finished_ms = 0.0;
    let mut passed_over = Vec::new();
    let mut held = Vec::new();
    for (k, run) in plan.iter_mut().enumerate() {
        if run.done.is_some() {
            continue;
        }
        let (cell, ready) = (&cells[run.cell], &ready[run.cell]);
        let estimate_ms = work_of(k).total_ms(cell.settings.budget);
        // Another sweep over the same folder may be training the run, or have finished it
        // since the plan was made.
        let mut claim = match claim::claim(&run.path)
            .with_context(|| format!("claiming {}", claim::path_of(&run.path).display()))?
        {
            Claimed::Mine(claim) => claim,
            Claimed::Held(holder) => {
                held.push(format!("{} ({holder})", describe(ready, cell, run)));
                take_off_bar(&bar, estimate_ms);
                continue;
            }
        };
        if let Some(result) = run.finished_elsewhere(&cell.settings, &ready.expert_id) {
            bar.suspend(|| println!("{}: finished by another sweep", describe(ready, cell, run)));
            take_off_bar(&bar, estimate_ms);
            run.done = Some(result);
            continue;
        }
        // A run to resume has only the rest of its steps to go.
        let mut remaining_ms = estimate_ms;
        if pacing.checkpoint_every.is_some() {
            let budget = cell.settings.budget.max(1);
            if let Some(saved) = checkpoint::saved_steps(&checkpoint::path_of(&run.path)) {
                remaining_ms *= 1.0 - saved.min(budget) as f64 / budget as f64;
            }
        }
        if let Some(StopBy(by)) = stop_by {
            // An estimate past what a time can hold (from a hand-edited run file's CPU time,
            // say) does not fit either.
            let ends = Duration::try_from_secs_f64(remaining_ms / 1e3)
                .ok()
                .and_then(|d| SystemTime::now().checked_add(d));
            if ends.is_none_or(|ends| ends > by) {
                passed_over.push(format!(
                    "{} (about {:.0} s)",
                    describe(ready, cell, run),
                    remaining_ms / 1e3
                ));
                take_off_bar(&bar, estimate_ms);
                continue;
            }
        }
        let per_step = work_of(k).ms_per_step;
        let saving = pacing.checkpoint_every.map(|every| Saving {
            every,
            path: checkpoint::path_of(&run.path),
            identity: run.checkpoint_identity(&cell.settings, &ready.expert_id),
        });
        let result = train_and_score(
            cell,
            ready,
            run,
            &bar,
            per_step,
            saving.as_ref(),
            &mut |_, _| {
                claim.refresh();
                Ok(())
            },
        )?;
        finished_ms += estimate_ms;
        bar.set_position(finished_ms as u64);
        bar.suspend(|| {
            println!(
                "{}: scaled score {:.3} (return {:.1}) in {:.0} s",
                describe(ready, cell, run),
                result.final_score,
                result.final_return,
                result.wall_seconds
            )
        });
        record(run, &result, saving.as_ref(), &bar)?;
        run.done = Some(result);
        drop(claim);
    }
    bar.finish_and_clear();
    if !held.is_empty() {
        println!(
            "left {} run(s) that other sweeps are training (`compare report` merges them once \
             they end): {}",
            held.len(),
            held.join(", ")
        );
    }
    if !passed_over.is_empty() {
        println!(
            "passed over {} run(s) that would not end by --stop-by (left for a later sweep): {}",
            passed_over.len(),
            passed_over.join(", ")
        );
    }
    Ok(())
}

/// Writes a finished run's file, then removes its checkpoint: the run file holds everything
/// now, and a checkpoint left behind would only be refused later as a finished run's.
fn record(
    run: &PlannedRun,
    result: &RunResult,
    saving: Option<&Saving>,
    bar: &ProgressBar,
) -> Result<()> {
    write_atomically(&run.path, &result.to_json()?)
        .with_context(|| format!("writing {}", run.path.display()))?;
    if let Some(saving) = saving {
        match std::fs::remove_file(&saving.path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => bar.suspend(|| {
                eprintln!(
                    "{}: cannot remove the checkpoint: {e}",
                    saving.path.display()
                )
            }),
        }
    }
    Ok(())
}

/// A run as the sweep's messages name it.
fn describe(ready: &ReadyCell, cell: &Cell, run: &PlannedRun) -> String {
    format!(
        "{} ({} traj.) {} seed {}",
        ready.spec.name, cell.settings.trajectories, run.learner, run.seed
    )
}

/// Takes a run this sweep will not train off the progress bar's total.
fn take_off_bar(bar: &ProgressBar, estimate_ms: f64) {
    bar.set_length(
        bar.length()
            .unwrap_or(0)
            .saturating_sub(estimate_ms as u64)
            .max(1),
    );
}

/// Trains the run a run file records once more, from the same settings, expert, seed and
/// config, showing `observe` the learner after every iteration, and checks that it is the
/// recorded run: the same learning curve and final return, bit for bit. This is how a
/// committed run is looked inside (its reward model at any iteration, say) without saving
/// every model with every run: the runs are deterministic, so the run file is enough.
///
/// # Errors
/// A run whose config today's defaults no longer give, or whose expert files changed (it is
/// not this version's to retrain); a retrained run that differs from the file (another
/// machine's floating-point paths, or a change that altered training); what a sweep's run
/// can fail with.
pub fn retrain(
    recorded: &RunResult,
    experts_dir: &Path,
    observe: &mut Observer<'_>,
) -> Result<RunResult> {
    let scratch = std::env::temp_dir().join(format!(
        "compare-retrain-{}-{}",
        std::process::id(),
        recorded.seed
    ));
    let cell = Cell {
        settings: SweepSettings {
            learners: vec![recorded.learner],
            seeds: recorded.seed + 1,
            ..recorded.settings.clone()
        },
        out: scratch.clone(),
    };
    let retrained = (|| {
        let cells = [cell];
        let (ready, plan) = prepare(&cells, experts_dir, true)?;
        let run = plan
            .iter()
            .find(|r| r.seed == recorded.seed)
            .context("the plan holds the run")?;
        if recorded.expert != ready[0].expert_id {
            anyhow::bail!(
                "it was scored against other expert files (fingerprint {}) than {}'s ({})",
                recorded.expert,
                experts_dir.join(&recorded.settings.task).display(),
                ready[0].expert_id
            );
        }
        if recorded.config.as_ref() != Some(&*run.config) {
            anyhow::bail!("it was made with a learner config today's defaults no longer give");
        }
        let bar = ProgressBar::hidden();
        // From the start, never from a checkpoint: the point is to watch every iteration.
        train_and_score(&cells[0], &ready[0], run, &bar, 0.0, None, observe)
    })();
    let _ = std::fs::remove_dir_all(&scratch);
    let retrained = retrained?;
    let same_curve = retrained.curve.len() == recorded.curve.len()
        && retrained
            .curve
            .iter()
            .zip(&recorded.curve)
            .all(|(a, b)| a.0 == b.0 && a.1.to_bits() == b.1.to_bits());
    if !same_curve || retrained.final_return.to_bits() != recorded.final_return.to_bits() {
        anyhow::bail!(
            "retrained, it is not the recorded run: final return {} against the file's {} \
             (another CPU's floating-point paths, or a change since that altered training)",
            retrained.final_return,
            recorded.final_return
        );
    }
    Ok(retrained)
}

/// A run's estimated CPU milliseconds: per environment step, plus once per run (BC, which
/// takes no steps); `measured` is false for a task and learner with no finished run yet.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RunWork {
    ms_per_step: f64,
    ms_per_run: f64,
    measured: bool,
}

impl RunWork {
    fn of(costs: &crate::cost::CostModel, settings: &SweepSettings, learner: LearnerName) -> Self {
        let budget = settings.budget.max(1);
        let seconds = costs.run_seconds(&settings.task, learner, budget);
        match (learner.takes_env_steps(), seconds) {
            (false, Some(s)) => RunWork {
                ms_per_step: 0.0,
                ms_per_run: 1e3 * s,
                measured: true,
            },
            (true, Some(s)) => RunWork {
                ms_per_step: 1e3 * s / budget as f64,
                ms_per_run: 0.0,
                measured: true,
            },
            (_, None) => RunWork {
                ms_per_step: 0.0,
                ms_per_run: 0.0,
                measured: false,
            },
        }
    }

    /// The estimated work of each of `plan`'s runs, from the measured cost of its task and
    /// learner (per step; BC per run); unmeasured ones at [`RunWork::fallback`], or a second
    /// for an unmeasured BC run.
    fn of_plan(
        cells: &[Cell],
        plan: &[PlannedRun],
        costs: &crate::cost::CostModel,
    ) -> Vec<RunWork> {
        let measured: Vec<RunWork> = plan
            .iter()
            .map(|r| RunWork::of(costs, &cells[r.cell].settings, r.learner))
            .collect();
        let fallback = RunWork::fallback(&measured);
        measured
            .iter()
            .zip(plan)
            .map(|(w, r)| match (w.measured, r.learner.takes_env_steps()) {
                (true, _) => *w,
                (false, false) => RunWork {
                    ms_per_step: 0.0,
                    ms_per_run: 1e3,
                    measured: false,
                },
                (false, true) => fallback,
            })
            .collect()
    }

    /// For runs of tasks not yet measured: the mean per-step cost of the measured ones, or a
    /// millisecond per step if none is.
    fn fallback(all: &[RunWork]) -> RunWork {
        let stepped: Vec<f64> = all
            .iter()
            .filter(|w| w.measured && w.ms_per_step > 0.0)
            .map(|w| w.ms_per_step)
            .collect();
        let ms_per_step = if stepped.is_empty() {
            1.0
        } else {
            stepped.iter().sum::<f64>() / stepped.len() as f64
        };
        RunWork {
            ms_per_step,
            ms_per_run: 0.0,
            measured: false,
        }
    }

    fn total_ms(self, budget: u64) -> f64 {
        self.ms_per_run + self.ms_per_step * budget as f64
    }
}

/// What a caller sees of a run after each of its iterations: the number of iterations so far
/// and the learner, to look at and not to change (training goes on with it).
pub type Observer<'a> = dyn FnMut(usize, &dyn imitation::Learner) -> Result<()> + 'a;

/// Where and how often a run in flight is saved, and what it is
/// ([`PlannedRun::checkpoint_identity`]).
struct Saving {
    every: Duration,
    path: PathBuf,
    identity: String,
}

/// Trains one learner for the cell's budget and scores its final policy, showing `observe`
/// the learner after every iteration. With `saving`, the run resumes from its checkpoint if
/// it has one that fits, and saves one as often as `saving` says.
fn train_and_score(
    cell: &Cell,
    ready: &ReadyCell,
    run: &PlannedRun,
    bar: &ProgressBar,
    bar_ms_per_step: f64,
    saving: Option<&Saving>,
    observe: &mut Observer<'_>,
) -> Result<RunResult> {
    let seed = run.seed;
    let settings = &cell.settings;
    let task = ready.spec.name;
    let physics = envs::physics_engine(task);
    let make_env = envs::factory(task)?;
    let ctx = LearnerContext::with_protocol(
        ready.spec.clone(),
        ready.demos.clone().expect("cells are prepared for running"),
        seed,
        make_env.clone(),
    );
    let (started, cpu_started) = (Instant::now(), process_cpu_seconds());
    let mut learner = build(
        (*run.learner_config).clone(),
        &ctx,
        settings.warm_start,
        &ready.overrides,
    )?;
    // With the time spent by the processes that trained the run before this one.
    let mut progress = Progress::default();
    if let Some(saving) = saving {
        if let Some(saved) = resume(saving, &mut *learner) {
            progress = saved;
            bar.inc((progress.env_steps as f64 * bar_ms_per_step) as u64);
            bar.suspend(|| {
                println!(
                    "{task} ({} traj.) {} seed {seed}: resumed at iteration {} ({} steps) from {}",
                    settings.trajectories,
                    run.learner,
                    progress.iterations,
                    progress.env_steps,
                    saving.path.display()
                )
            });
        } else if saving.path.exists() {
            // Refused, and the learner may be part-restored: the run starts afresh.
            learner = build(
                (*run.learner_config).clone(),
                &ctx,
                settings.warm_start,
                &ready.overrides,
            )?;
        }
    }
    let (wall_before, cpu_before) = (progress.wall_seconds, progress.cpu_seconds);
    let so_far = |progress: &Progress| Progress {
        wall_seconds: wall_before + started.elapsed().as_secs_f64(),
        cpu_seconds: cpu_before + process_cpu_seconds() - cpu_started,
        ..progress.clone()
    };
    let mut last_saved = Instant::now();
    while progress.env_steps < settings.budget {
        let report = learner.train_iteration()?;
        progress.env_steps += report.env_steps;
        progress.iterations += 1;
        progress.diagnostics.push(progress.env_steps, &report);
        observe(progress.iterations, &*learner)?;
        bar.inc((report.env_steps as f64 * bar_ms_per_step) as u64);
        if progress.iterations % settings.eval_every == 0 || report.finished {
            let evaluating = Instant::now();
            let eval = evaluate(
                &learner.snapshot(),
                &*make_env,
                settings.curve_episodes,
                EVALUATION_SEED,
                ActionMode::Deterministic,
            )?;
            let score = ready.expert.scaled_score(eval.mean_return);
            progress.curve.push((progress.env_steps, score));
            progress.evaluation_seconds += evaluating.elapsed().as_secs_f64();
        }
        if report.finished {
            break;
        }
        if let Some(saving) = saving.filter(|s| last_saved.elapsed() >= s.every) {
            save(saving, &*learner, so_far(&progress))?;
            last_saved = Instant::now();
        }
    }
    let evaluating = Instant::now();
    let eval = evaluate(
        &learner.snapshot(),
        &*make_env,
        EVALUATION_EPISODES,
        EVALUATION_SEED,
        ActionMode::Deterministic,
    )?;
    progress.evaluation_seconds += evaluating.elapsed().as_secs_f64();
    let progress = so_far(&progress);
    Ok(RunResult {
        format: RUN_FORMAT,
        expert: ready.expert_id.clone(),
        learner: run.learner,
        seed,
        settings: settings.clone(),
        final_return: eval.mean_return,
        final_score: ready.expert.scaled_score(eval.mean_return),
        env_steps: progress.env_steps,
        iterations: progress.iterations,
        wall_seconds: progress.wall_seconds,
        cpu_seconds: Some(progress.cpu_seconds),
        threads: Some(rayon::current_num_threads()),
        physics_build: physics.is_none().then_some(envs::PHYSICS_BUILD),
        physics,
        cpu: cpu_model(),
        time_spent: Some(RunTime {
            training: learner.time_spent().unwrap_or_default(),
            evaluation: progress.evaluation_seconds,
        }),
        curve: progress.curve,
        config: Some((*run.config).clone()),
        diagnostics: Some(progress.diagnostics),
        warm_start_config: run.warm_start_config.as_deref().cloned(),
        resumed_at: progress.resumed_at,
    })
}

/// The progress of the run `saving` saved, with `learner` resumed to where it was; None if
/// there is no checkpoint, or one that cannot resume the run (said on stderr; the learner may
/// then be part-restored).
fn resume(saving: &Saving, learner: &mut dyn imitation::Learner) -> Option<Progress> {
    let saved = match checkpoint::read(&saving.path, &saving.identity) {
        Ok(saved) => saved?,
        Err(reason) => {
            eprintln!("{reason}; starting the run afresh");
            return None;
        }
    };
    if let Err(e) = learner.resume(saved.learner.get()) {
        eprintln!("{}: {e}; starting the run afresh", saving.path.display());
        return None;
    }
    let mut progress = saved.progress;
    progress.resumed_at.push(progress.iterations);
    Some(progress)
}

/// Writes the checkpoint of a run at `progress` (atomically: a kill mid-write leaves the last
/// one), if the learner takes checkpoints.
fn save(saving: &Saving, learner: &dyn imitation::Learner, progress: Progress) -> Result<()> {
    let Some(state) = learner.checkpoint() else {
        return Ok(());
    };
    let saved = RunCheckpoint {
        format: checkpoint::CHECKPOINT_FORMAT,
        identity: saving.identity.clone(),
        progress,
        learner: serde_json::value::RawValue::from_string(state)?,
    };
    write_atomically(&saving.path, &serde_json::to_vec(&saved)?)
        .with_context(|| format!("writing {}", saving.path.display()))
}

#[cfg(test)]
mod tests {
    use envs::Env;

    use super::*;

    #[test]
    fn the_progress_bar_weighs_each_run_by_its_measured_cost() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let settings = SweepSettings::defaults(&spec).unwrap();
        let run = |learner: LearnerName, cpu: f64, steps: u64| RunResult {
            format: RUN_FORMAT,
            expert: String::new(),
            learner,
            seed: 0,
            settings: SweepSettings {
                budget: steps,
                ..settings.clone()
            },
            final_return: 0.0,
            final_score: 0.0,
            env_steps: steps,
            iterations: 1,
            wall_seconds: cpu,
            cpu_seconds: Some(cpu),
            threads: None,
            physics_build: None,
            physics: None,
            cpu: None,
            time_spent: None,
            curve: Vec::new(),
            config: None,
            diagnostics: None,
            warm_start_config: None,
            resumed_at: Vec::new(),
        };
        let costs = crate::cost::CostModel::from_runs([
            run(LearnerName::Bc, 2.0, 0),
            run(LearnerName::Gail, 30.0, 300_000),
        ]);
        let gail = RunWork::of(&costs, &settings, LearnerName::Gail);
        assert!((gail.ms_per_step - 0.1).abs() < 1e-12, "{gail:?}");
        assert!((gail.total_ms(settings.budget) - 30_000.0).abs() < 1e-6);
        // BC takes no steps: its bar share is its own measured time, whatever the budget.
        let bc = RunWork::of(&costs, &settings, LearnerName::Bc);
        assert_eq!((bc.ms_per_step, bc.ms_per_run), (0.0, 2_000.0));
        // A learner with no run of its own is priced at its task's other learners' cost.
        assert_eq!(RunWork::of(&costs, &settings, LearnerName::Ebgail), gail);
        let unmeasured = RunWork::of(
            &crate::cost::CostModel::default(),
            &settings,
            LearnerName::Gail,
        );
        assert!(!unmeasured.measured);
        let fallback = RunWork::fallback(&[gail, bc, unmeasured]);
        assert_eq!(fallback.ms_per_step, gail.ms_per_step);
    }
}
