//! The plan of a grid: every (learner, seed) run of every cell, each matched against the run
//! file already on disk ([`Stale`] says why one cannot stand for it), the cells checked and
//! prepared for running (their experts, demonstrations and overrides), the plan as a sweep
//! announces it and as `compare plan` prints it, and the [`Shard`]s a grid splits into.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result};
use envs::{Env, EnvSpec, Fnv};
use imitation::{Expert, write_atomically};

use crate::learner_config::{
    self, LearnerConfig, TaskDefaults, check_overrides, learner_config, relevant_overrides,
};
use crate::learners::LearnerName;
use crate::overrides::Override;
use crate::run_file::{RUN_FORMAT, RunResult, declared_format, expert_fingerprint};
use crate::settings::{Cell, SweepSettings};

/// One (learner, seed) run of a cell, finished or not.
pub(crate) struct PlannedRun {
    pub(crate) cell: usize,
    pub(crate) learner: LearnerName,
    pub(crate) seed: u64,
    pub(crate) path: PathBuf,
    /// The learner's config, built once per cell and learner and shared by its seeds: it is
    /// both what a finished run must match (as JSON) and what an unfinished one is built from.
    pub(crate) learner_config: Arc<LearnerConfig>,
    pub(crate) config: Arc<serde_json::Value>,
    /// BC's config where the run starts from BC's policy ([`RunResult::warm_start_config`]).
    pub(crate) warm_start_config: Option<Arc<serde_json::Value>>,
    pub(crate) done: Option<RunResult>,
    /// Why the file at `path`, if there is one and it is not reusable, will be replaced.
    replaces: Option<Stale>,
}

impl PlannedRun {
    /// What the run is, as far as its numbers go: a checkpoint ([`crate::checkpoint`])
    /// resumes a planned run only if this is the same, as a run file must hold the same to be
    /// reused ([`read_run`]). The sweep's learner list and seed count do not shape a run, nor
    /// do `--set` flags addressed to other learners.
    pub(crate) fn checkpoint_identity(&self, settings: &SweepSettings, expert_id: &str) -> String {
        let settings = SweepSettings {
            learners: Vec::new(),
            seeds: 0,
            overrides: relevant_overrides(settings, self.learner)
                .into_iter()
                .map(String::from)
                .collect(),
            ..settings.clone()
        };
        serde_json::json!({
            "expert": expert_id,
            "learner": self.learner,
            "seed": self.seed,
            "settings": settings,
            "config": *self.config,
            "warm_start_config": self.warm_start_config.as_deref(),
        })
        .to_string()
    }

    /// The run's file, if another process has finished the run since it was planned (two
    /// sweeps over one folder, [`crate::claim`]).
    pub(crate) fn finished_elsewhere(
        &self,
        settings: &SweepSettings,
        expert_id: &str,
    ) -> Option<RunResult> {
        let wanted = Wanted {
            settings,
            learner: self.learner,
            seed: self.seed,
            config: &self.config,
            warm_start_config: self.warm_start_config.as_deref(),
            expert_id,
        };
        match read_run(&self.path, &wanted) {
            OnDisk::Finished(run) => Some(*run),
            _ => None,
        }
    }
}

/// Why a run file on disk cannot stand for a planned run, which is then run again and
/// replaces it (the plan says how many and why before anything runs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stale {
    /// Not a run file (truncated, not JSON of a run, or a field outside its range: see
    /// [`RunResult::from_json`]).
    Unreadable,
    /// Written by an older version, in another run-file format. (A newer format is never
    /// replaced: [`prepare`] refuses it.)
    OlderFormat,
    /// Holds another run than its path names: another task, dataset size, learner or seed
    /// (a file copied or moved by hand; reusing it would count that run twice).
    OtherRun,
    /// Scored against an expert whose files have changed since.
    OtherExpert,
    /// Made with another budget, warm start, evaluation schedule or dataset size.
    OtherSettings,
    /// Made with other `--set` flags for its learner (or BC's, when warm-started from it).
    OtherOverrides,
    /// Made with another learner config (a default has changed since).
    OtherConfig,
}

impl Stale {
    fn describe(self) -> &'static str {
        match self {
            Stale::Unreadable => "unreadable",
            Stale::OlderFormat => "written by an older compare (an older run-file format)",
            Stale::OtherRun => {
                "holds another run than its name and folder say (another task, dataset size, \
                 learner or seed)"
            }
            Stale::OtherExpert => "scored against an expert whose files have changed",
            Stale::OtherSettings => "made with another budget, warm start or evaluation schedule",
            Stale::OtherOverrides => "made with other --set flags",
            Stale::OtherConfig => "made with another learner config (a default changed)",
        }
    }
}

/// A cell checked and ready: its expert, demonstrations and parsed overrides.
pub(crate) struct ReadyCell {
    pub(crate) spec: EnvSpec,
    pub(crate) expert: Arc<Expert>,
    /// [`expert_fingerprint`] of the expert's files, recorded with every run.
    pub(crate) expert_id: String,
    /// The cell's demonstrations; only when prepared for running.
    pub(crate) demos: Option<imitation::Demonstrations>,
    pub(crate) overrides: Vec<Override>,
}

/// One of `count` shards of a grid: the runs whose index in the plan is `index` mod `count`.
///
/// Round-robin by index rather than balanced by estimated cost: the assignment must be the same
/// in every shard process and after any restart, and a cost estimate changes as runs finish.
/// The plan lists each comparison's runs learner by learner and seed by seed, so consecutive
/// runs (the seeds of one learner, of similar cost) land on different shards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let form = || {
            format!(
                "`{text}`: expected K/N with 0 <= K < N, e.g. 3/8 (Slurm: $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(form)?;
        let (index, count) = (
            k.trim().parse::<usize>().map_err(|_| form())?,
            n.trim().parse::<usize>().map_err(|_| form())?,
        );
        if count == 0 || index >= count {
            return Err(form());
        }
        Ok(Self { index, count })
    }
}

/// How `compare plan` prints a grid's runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PlanFormat {
    /// One JSON object per run, then one with the totals.
    Json,
    /// The number of runs alone.
    Count,
}

/// Prints the runs of a grid without running anything or creating a directory: each run's
/// identity (task, learner, seed, dataset size, budget, a fingerprint of its learner config),
/// whether it is finished, its estimated CPU seconds and, for a run killed in flight, the steps
/// its checkpoint was saved at; then the total.
///
/// # Errors
/// As [`run_grid`](crate::run::run_grid)'s checks.
pub fn print_runs(
    cells: &[Cell],
    experts_dir: &Path,
    format: PlanFormat,
    costs_from: &[PathBuf],
) -> Result<()> {
    let costs = cost_model(cells, costs_from)?;
    if format == PlanFormat::Count {
        // Counted, not listed: any grid the flags allow has a count, however large.
        ready_cells(cells, experts_dir, false)?;
        println!("{}", run_count(cells));
        return Ok(());
    }
    let (_, plan) = prepare(cells, experts_dir, false)?;
    let mut total = 0.0;
    let mut unknown = 0;
    for (index, run) in plan.iter().enumerate() {
        let s = &cells[run.cell].settings;
        let estimate = costs.run_seconds(&s.task, run.learner, s.budget);
        if run.done.is_none() {
            match estimate {
                Some(e) => total += e,
                None => unknown += 1,
            }
        }
        println!(
            "{}",
            serde_json::json!({
                "index": index,
                "task": s.task,
                "learner": run.learner,
                "seed": run.seed,
                "trajectories": s.trajectories,
                "budget": s.budget,
                "config": fingerprint(&run.config),
                "finished": run.done.is_some(),
                "replaces": run.replaces.map(Stale::describe),
                "estimated_cpu_seconds": estimate,
                // The steps a checkpoint left by a run killed in flight was saved at.
                "checkpoint_steps": run
                    .done
                    .is_none()
                    .then(|| crate::checkpoint::saved_steps(&crate::checkpoint::path_of(&run.path)))
                    .flatten(),
                // The live process training it now, if another sweep is.
                "claimed_by": run
                    .done
                    .is_none()
                    .then(|| crate::claim::live_holder(&run.path).map(|h| h.to_string()))
                    .flatten(),
            })
        );
    }
    println!(
        "{}",
        serde_json::json!({
            "runs": plan.len(),
            "finished": plan.iter().filter(|r| r.done.is_some()).count(),
            "estimated_cpu_hours_to_run": total / 3600.0,
            "runs_without_an_estimate": unknown,
        })
    );
    Ok(())
}

/// FNV-1a (64 bits) of a learner config's JSON text, as 16 hex digits: equal configs, equal
/// fingerprints (serde_json writes an object's keys sorted).
fn fingerprint(config: &serde_json::Value) -> String {
    let mut hash = Fnv::default();
    hash.bytes(config.to_string().as_bytes());
    format!("{:016x}", hash.finish())
}

/// The most runs one sweep or plan lists: 54 times the full Figure 2 at 10 seeds (1,840
/// runs). Each planned run is held in memory with its path and its file's verdict, so a grid
/// of millions (`--task all --seeds 100000`, 18.4M runs) would exhaust memory before the
/// first run; `compare plan --format count` counts any grid without listing it.
pub const MAX_PLANNED_RUNS: u64 = 100_000;

/// How many runs the grid of `cells` has: each cell's learners times its seeds.
pub(crate) fn run_count(cells: &[Cell]) -> u64 {
    cells
        .iter()
        .map(|c| c.settings.learners.len() as u64 * c.settings.seeds)
        .sum()
}

/// Checks every cell (its overrides, expert, dataset size and budget) and lists its runs,
/// finished or not. To run them (`for_running`), also makes each output directory and gets the
/// demonstrations, recording those beyond the committed ones ([`experts::demonstrations`]).
///
/// # Errors
/// A cell that does not check out, or a grid of more than [`MAX_PLANNED_RUNS`] runs.
pub(crate) fn prepare(
    cells: &[Cell],
    experts_dir: &Path,
    for_running: bool,
) -> Result<(Vec<ReadyCell>, Vec<PlannedRun>)> {
    let runs = run_count(cells);
    if runs > MAX_PLANNED_RUNS {
        let seeds = cells.iter().map(|c| c.settings.seeds).max().unwrap_or(0);
        anyhow::bail!(
            "the grid has {runs} runs ({} comparisons, their learners times --seeds {seeds}), \
             more than the {MAX_PLANNED_RUNS} one sweep or plan lists: run it in parts (fewer \
             tasks, dataset sizes or --seeds at a time); `compare plan --format count` counts it",
            cells.len()
        );
    }
    let ready = ready_cells(cells, experts_dir, for_running)?;
    let plan = list_runs(cells, &ready)?;
    Ok((ready, plan))
}

/// Checks every cell (its overrides, expert, dataset size and budget) and readies it: its
/// expert and fingerprint, its parsed overrides, and to run it (`for_running`) its output
/// directory and demonstrations.
pub(crate) fn ready_cells(
    cells: &[Cell],
    experts_dir: &Path,
    for_running: bool,
) -> Result<Vec<ReadyCell>> {
    type Loaded = (
        String,
        Arc<Expert>,
        String,
        Option<Arc<imitation::Demonstrations>>,
    );
    let mut experts: Vec<Loaded> = Vec::new();
    let mut ready = Vec::with_capacity(cells.len());
    for cell in cells {
        let settings = &cell.settings;
        let overrides = check_overrides(settings)?;
        let spec = envs::make(&settings.task)
            .with_context(|| format!("--task {}", settings.task))?
            .spec()
            .clone();
        let found = experts.iter().find(|(t, ..)| *t == settings.task);
        let (expert, expert_id, all_demos) = match found {
            Some((_, e, id, d)) => (e.clone(), id.clone(), d.clone()),
            None => {
                let dir = experts_dir.join(spec.name);
                let e = Arc::new(Expert::load(&dir, &spec)?);
                let id = expert_fingerprint(&dir)?;
                // The largest dataset size any cell of this task asks for, recorded once.
                let largest = cells
                    .iter()
                    .filter(|c| c.settings.task == settings.task)
                    .map(|c| c.settings.trajectories)
                    .max()
                    .unwrap_or(settings.trajectories);
                // Beyond the committed demonstrations a sweep records more from the expert's
                // policy, up to the protocol's largest dataset; beyond both, nothing.
                let protocol = envs::protocol(spec.name)?.largest_dataset();
                let committed = e.demos.num_episodes();
                let limit = committed.max(protocol);
                if largest > limit {
                    let recorded = if protocol > committed {
                        format!(
                            ": demos.npz holds {committed}, and up to {protocol} (the protocol's \
                             largest dataset) are recorded from the expert's policy"
                        )
                    } else {
                        format!(" (the expert's demos.npz holds {committed})")
                    };
                    anyhow::bail!(
                        "{}: --trajectories {largest}: choose 1..={limit}{recorded}",
                        spec.name
                    );
                }
                let d = if for_running {
                    Some(Arc::new(experts::demonstrations(&e, &spec, largest)?))
                } else {
                    None
                };
                experts.push((settings.task.clone(), e.clone(), id.clone(), d.clone()));
                (e, id, d)
            }
        };
        let demos = all_demos
            .map(|d| d.first_episodes(settings.trajectories))
            .transpose()
            .with_context(|| format!("{}: --trajectories {}", spec.name, settings.trajectories))?;
        anyhow::ensure!(
            settings.budget > 0,
            "--budget must be a positive number of environment steps"
        );
        let runs_dir = cell.out.join("runs");
        if for_running {
            std::fs::create_dir_all(&runs_dir)
                .with_context(|| format!("creating the output directory {}", runs_dir.display()))?;
            // A directory that exists but takes no files would otherwise fail the first run's
            // write, after it has trained.
            // One name per process: shards of a grid probe the same directory at once.
            let probe = runs_dir.join(format!(".writable-{}", std::process::id()));
            write_atomically(&probe, b"")
                .and_then(|()| std::fs::remove_file(&probe))
                .with_context(|| format!("--out: cannot write in {}", runs_dir.display()))?;
        }
        ready.push(ReadyCell {
            spec,
            expert,
            expert_id,
            demos,
            overrides,
        });
    }
    Ok(ready)
}

/// Every (learner, seed) run of every readied cell, each with its run file's verdict (see
/// [`read_run`]).
fn list_runs(cells: &[Cell], ready: &[ReadyCell]) -> Result<Vec<PlannedRun>> {
    let mut plan = Vec::new();
    for (index, (cell, ready)) in cells.iter().zip(ready).enumerate() {
        let settings = &cell.settings;
        let (overrides, expert_id) = (&ready.overrides, &ready.expert_id);
        let runs_dir = cell.out.join("runs");
        for &learner in &settings.learners {
            let task = TaskDefaults::of(ready.spec.name)?;
            let built = learner_config(learner, task, overrides)?;
            let config = Arc::new(serde_json::to_value(&built)?);
            let warm_start_config =
                learner_config::warm_start_json(learner, task, settings.warm_start, overrides)?
                    .map(Arc::new);
            let built = Arc::new(built);
            for seed in 0..settings.seeds {
                let path = runs_dir.join(format!("{learner}-seed{seed}.json"));
                let wanted = Wanted {
                    settings,
                    learner,
                    seed,
                    config: &config,
                    warm_start_config: warm_start_config.as_deref(),
                    expert_id,
                };
                let (done, replaces) = match read_run(&path, &wanted) {
                    OnDisk::Nothing => (None, None),
                    OnDisk::Finished(run) => (Some(*run), None),
                    OnDisk::Stale(why) => (None, Some(why)),
                    OnDisk::Newer(format) => anyhow::bail!(
                        "{}: a run file of format {format}, newer than the format {RUN_FORMAT} \
                         this compare writes; it is never overwritten: run the newer compare \
                         that wrote it, or move the file away",
                        path.display()
                    ),
                };
                plan.push(PlannedRun {
                    cell: index,
                    learner,
                    seed,
                    path,
                    learner_config: built.clone(),
                    config: config.clone(),
                    warm_start_config: warm_start_config.clone(),
                    done,
                    replaces,
                });
            }
        }
    }
    Ok(plan)
}

/// The plan, before anything runs: runs in all, finished, and the CPU-hours still to go,
/// estimated from the measured cost of finished runs of the same task and learner.
pub(crate) fn print_plan(cells: &[Cell], plan: &[PlannedRun], costs: &crate::cost::CostModel) {
    let finished = plan.iter().filter(|r| r.done.is_some()).count();
    let pending = plan.iter().filter(|r| r.done.is_none()).map(|r| {
        let s = &cells[r.cell].settings;
        (s.task.as_str(), r.learner, s.budget)
    });
    let estimate = costs.estimate(pending);
    let tasks: Vec<&str> = {
        let mut t: Vec<&str> = cells.iter().map(|c| c.settings.task.as_str()).collect();
        t.dedup();
        t
    };
    println!(
        "plan: {} runs over {} comparisons ({}), {finished} finished, {} to run; {}",
        plan.len(),
        cells.len(),
        tasks.join(", "),
        plan.len() - finished,
        estimate.describe()
    );
    for (why, count) in replacements(plan) {
        println!(
            "  {count} run file(s) will be run again and replaced: {}",
            why.describe()
        );
    }
    // Runs killed in flight that left a checkpoint (a sweep checks that it is theirs).
    let (mut resumable, mut saved, mut budgets) = (0, 0u64, 0u64);
    for run in plan.iter().filter(|r| r.done.is_none()) {
        let path = crate::checkpoint::path_of(&run.path);
        if let Some(steps) = crate::checkpoint::saved_steps(&path) {
            let budget = cells[run.cell].settings.budget;
            resumable += 1;
            saved += steps.min(budget);
            budgets += budget;
        }
    }
    if resumable > 0 {
        println!(
            "  {resumable} of them left a checkpoint, {:.0}% of their steps done (a sweep \
             resumes them, the estimate counts them whole)",
            100.0 * saved as f64 / budgets.max(1) as f64
        );
    }
    let in_flight = plan
        .iter()
        .filter(|r| r.done.is_none() && crate::claim::live_holder(&r.path).is_some())
        .count();
    if in_flight > 0 {
        println!(
            "  {in_flight} of them are being trained by other sweeps now (claimed; a sweep \
             passes over them)"
        );
    }
}

/// How many of the plan's run files will be replaced, by reason.
fn replacements(plan: &[PlannedRun]) -> Vec<(Stale, usize)> {
    let mut counts: std::collections::BTreeMap<Stale, usize> = Default::default();
    for why in plan.iter().filter_map(|r| r.replaces) {
        *counts.entry(why).or_default() += 1;
    }
    counts.into_iter().collect()
}

/// The measured costs of every finished run in the grid's task directories (all their dataset
/// sizes) and under `extra` directories (a task's, `DIR/trajectories-N/`, a grid's,
/// `DIR/TASK/trajectories-N/`, or one level above, such as `docs/results`: short calibration
/// runs of tasks the grid has not run yet).
///
/// # Errors
/// An `extra` directory (a `--costs-from` flag) that is missing, a file, or holds no run file
/// or one that does not read: the caller asked for its costs, so they must be there. (The
/// grid's own run files that do not read are the plan's to replace, and price nothing.)
pub(crate) fn cost_model(cells: &[Cell], extra: &[PathBuf]) -> Result<crate::cost::CostModel> {
    let mut task_dirs: Vec<PathBuf> = cells
        .iter()
        .filter_map(|c| c.out.parent().map(Path::to_path_buf))
        .collect();
    for dir in extra {
        task_dirs.extend(lent_task_dirs(dir)?);
    }
    task_dirs.sort();
    task_dirs.dedup();
    Ok(crate::cost::CostModel::from_runs(
        task_dirs.iter().flat_map(|d| crate::cost::runs_under(d)),
    ))
}

/// The task directories under a `--costs-from` directory, down to three levels
/// (`docs/results/calibration/TASK/`), once every run file in them has been read.
fn lent_task_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let flag = format!("--costs-from {}", dir.display());
    if !dir.exists() {
        anyhow::bail!("{flag}: no such folder");
    }
    if !dir.is_dir() {
        anyhow::bail!("{flag}: a file, not a folder of results");
    }
    // Directories that are not a task's hold no `trajectories-N/` and add nothing.
    fn below(dir: &Path, depth: usize, found: &mut Vec<PathBuf>) {
        found.push(dir.to_owned());
        if depth == 0 {
            return;
        }
        if let Ok(children) = std::fs::read_dir(dir) {
            for child in children.flatten().map(|e| e.path()).filter(|p| p.is_dir()) {
                below(&child, depth - 1, found);
            }
        }
    }
    let mut task_dirs = Vec::new();
    below(dir, 3, &mut task_dirs);
    let mut files = 0;
    for path in task_dirs
        .iter()
        .flat_map(|d| crate::cost::run_paths_under(d))
    {
        let bytes =
            std::fs::read(&path).with_context(|| format!("{flag}: reading {}", path.display()))?;
        RunResult::from_json(&bytes)
            .with_context(|| format!("{flag}: run file {}", path.display()))?;
        files += 1;
    }
    anyhow::ensure!(
        files > 0,
        "{flag}: no run files (expected DIR/trajectories-N/runs/*.json, up to three levels \
         below it)"
    );
    Ok(task_dirs)
}

/// What is on disk for a planned run.
enum OnDisk {
    Nothing,
    Finished(Box<RunResult>),
    Stale(Stale),
    /// A run file of a newer format than this version's, which it must not overwrite.
    Newer(u32),
}

/// The planned run a run file must hold to stand for it.
struct Wanted<'a> {
    settings: &'a SweepSettings,
    learner: LearnerName,
    seed: u64,
    /// The learner's config, as run files record it.
    config: &'a serde_json::Value,
    /// BC's config, for a run started from BC's policy.
    warm_start_config: Option<&'a serde_json::Value>,
    /// [`expert_fingerprint`] of the expert the run is scored against.
    expert_id: &'a str,
}

/// The run file at `path`, if there is one, and whether it stands for the planned run: it must
/// be of a format that records its expert, hold this run (task, dataset size, learner and seed), be scored
/// against the same expert files, made with the settings that shape a run (the learner list and
/// seed count of the sweep that made it do not: a run of `--learners ebgail` counts for a later
/// sweep of all four; nor do `--set` flags addressed to other learners) and with the same
/// learner config, and where it started from BC's policy, the same BC config.
fn read_run(path: &Path, wanted: &Wanted) -> OnDisk {
    let settings = wanted.settings;
    let Ok(bytes) = std::fs::read(path) else {
        return OnDisk::Nothing;
    };
    let run = match RunResult::from_json(&bytes) {
        Ok(run) => run,
        Err(_) => match declared_format(&bytes) {
            Some(format) if format > RUN_FORMAT => return OnDisk::Newer(format),
            _ => return OnDisk::Stale(Stale::Unreadable),
        },
    };
    let this_run = run.settings.task == settings.task
        && run.settings.trajectories == settings.trajectories
        && run.learner == wanted.learner
        && run.seed == wanted.seed;
    let shaped_alike = SweepSettings {
        learners: settings.learners.clone(),
        seeds: settings.seeds,
        overrides: settings.overrides.clone(),
        budget: run.shaping_budget().unwrap_or(settings.budget),
        ..run.settings.clone()
    } == *settings;
    let stale = if !run.records_its_expert() {
        Stale::OlderFormat
    } else if !this_run {
        Stale::OtherRun
    } else if run.expert != wanted.expert_id {
        Stale::OtherExpert
    } else if !shaped_alike {
        Stale::OtherSettings
    } else if relevant_overrides(&run.settings, run.learner)
        != relevant_overrides(settings, run.learner)
    {
        Stale::OtherOverrides
    } else if run.config.as_ref() != Some(wanted.config)
        || run.warm_start_config.as_ref() != wanted.warm_start_config
    {
        Stale::OtherConfig
    } else {
        return OnDisk::Finished(Box::new(run));
    };
    OnDisk::Stale(stale)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::WarmStart;

    #[test]
    fn a_learner_s_runs_depend_on_its_own_flags_and_bc_s_when_started_from_bc() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let mut settings = SweepSettings {
            overrides: ["gail.lr=0.1", " bc.lr=0.002", "gcl.lr=0.1", "no-such.lr=1"]
                .map(String::from)
                .to_vec(),
            ..SweepSettings::defaults(&spec).unwrap()
        };
        // A flag counts for the learner `--set` applies it to (names trimmed, as it parses
        // them); one that names no learner counts for none.
        settings.warm_start = WarmStart::None;
        assert_eq!(
            relevant_overrides(&settings, LearnerName::Gail),
            ["gail.lr=0.1"]
        );
        assert_eq!(
            relevant_overrides(&settings, LearnerName::Bc),
            [" bc.lr=0.002"]
        );
        assert!(relevant_overrides(&settings, LearnerName::GailLogit).is_empty());
        settings.warm_start = WarmStart::Bc;
        assert_eq!(
            relevant_overrides(&settings, LearnerName::Gail),
            ["gail.lr=0.1", " bc.lr=0.002"]
        );
    }

    #[test]
    fn a_finished_run_is_reused_only_under_the_same_format_expert_settings_and_config() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let settings = SweepSettings::defaults(&spec).unwrap();
        let config = |lr: f32| {
            let gcl = gcl::GclConfig {
                lr,
                ..gcl::GclConfig::for_family(spec.family)
            };
            serde_json::to_value(LearnerConfig::Gcl(gcl)).unwrap()
        };
        let dir = std::env::temp_dir().join(format!("compare-reuse-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("gcl-seed0.json");
        let run = RunResult {
            format: RUN_FORMAT,
            expert: "e1".into(),
            learner: LearnerName::Gcl,
            seed: 0,
            settings: settings.clone(),
            final_return: 1.0,
            final_score: 0.5,
            env_steps: 10,
            iterations: 1,
            wall_seconds: 0.1,
            cpu_seconds: None,
            threads: None,
            physics_build: None,
            physics: None,
            cpu: None,
            time_spent: None,
            curve: Vec::new(),
            config: Some(config(1e-3)),
            diagnostics: None,
            warm_start_config: None,
            resumed_at: Vec::new(),
        };
        let write = |run: &RunResult| std::fs::write(&path, serde_json::to_vec(run).unwrap());
        let learner_verdict = |learner,
                               config: &serde_json::Value,
                               warm: Option<&serde_json::Value>,
                               expert: &str| {
            let wanted = Wanted {
                settings: &settings,
                learner,
                seed: 0,
                config,
                warm_start_config: warm,
                expert_id: expert,
            };
            match read_run(&path, &wanted) {
                OnDisk::Nothing => "nothing".to_owned(),
                OnDisk::Finished(_) => "finished".to_owned(),
                OnDisk::Stale(why) => format!("{why:?}"),
                OnDisk::Newer(format) => format!("Newer({format})"),
            }
        };
        let warm_verdict =
            |config: &serde_json::Value, warm: Option<&serde_json::Value>, expert: &str| {
                learner_verdict(LearnerName::Gcl, config, warm, expert)
            };
        let verdict = |config: &serde_json::Value, expert: &str| warm_verdict(config, None, expert);
        assert_eq!(verdict(&config(1e-3), "e1"), "nothing");
        write(&run).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "finished");
        // A run started from BC's policy is stale once BC's config (here its data) differs
        // from the one it started from, or when it recorded none.
        let bc_json = |subsample: usize| {
            serde_json::to_value(bc::BcConfig {
                subsample,
                ..bc::BcConfig::default()
            })
            .unwrap()
        };
        assert_eq!(
            warm_verdict(&config(1e-3), Some(&bc_json(10)), "e1"),
            "OtherConfig"
        );
        write(&RunResult {
            warm_start_config: Some(bc_json(10)),
            resumed_at: Vec::new(),
            ..run.clone()
        })
        .unwrap();
        assert_eq!(
            warm_verdict(&config(1e-3), Some(&bc_json(10)), "e1"),
            "finished"
        );
        assert_eq!(
            warm_verdict(&config(1e-3), Some(&bc_json(1)), "e1"),
            "OtherConfig"
        );
        write(&run).unwrap();
        // A changed default (here the cost's step size) makes the old run stale, and so does a
        // changed expert: the table would print the new expert's return beside old scores.
        assert_eq!(verdict(&config(2e-3), "e1"), "OtherConfig");
        assert_eq!(verdict(&config(1e-3), "e2"), "OtherExpert");
        let other_budget = RunResult {
            settings: SweepSettings {
                budget: settings.budget / 2,
                ..settings.clone()
            },
            ..run.clone()
        };
        write(&other_budget).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OtherSettings");
        // BC's runs take no environment steps: another budget leaves them reusable.
        write(&RunResult {
            learner: LearnerName::Bc,
            ..other_budget.clone()
        })
        .unwrap();
        assert_eq!(
            learner_verdict(LearnerName::Bc, &config(1e-3), None, "e1"),
            "finished"
        );
        // A file that holds another run than its path names (seed 0's copied over seed 1's,
        // another learner's, another dataset size's) is replaced, not counted twice.
        write(&RunResult {
            seed: 1,
            settings: SweepSettings {
                seeds: 2,
                ..settings.clone()
            },
            ..run.clone()
        })
        .unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OtherRun");
        write(&RunResult {
            learner: LearnerName::Gail,
            ..run.clone()
        })
        .unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OtherRun");
        write(&RunResult {
            settings: SweepSettings {
                trajectories: 4,
                ..settings.clone()
            },
            ..run.clone()
        })
        .unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OtherRun");
        // A file of a newer format is neither reused nor replaced.
        let mut newer = serde_json::to_value(&run).unwrap();
        newer["format"] = (RUN_FORMAT + 1).into();
        std::fs::write(&path, newer.to_string()).unwrap();
        assert_eq!(
            verdict(&config(1e-3), "e1"),
            format!("Newer({})", RUN_FORMAT + 1)
        );
        let with_flag = RunResult {
            settings: SweepSettings {
                overrides: vec!["gcl.lr=0.001".into()],
                ..settings.clone()
            },
            ..run.clone()
        };
        write(&with_flag).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OtherOverrides");
        // A file from before run-file formats (no `format`, no `expert`) is never reused, even
        // with the same config: it was scored against an expert nobody recorded.
        let mut old = serde_json::to_value(&run).unwrap();
        old.as_object_mut().unwrap().remove("format");
        old.as_object_mut().unwrap().remove("expert");
        std::fs::write(&path, old.to_string()).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OlderFormat");
        // A format-2 file (the expert recorded, no diagnostics) is reused: the grid's runs
        // made before the diagnostics need no rerun.
        write(&RunResult {
            format: crate::run_file::FIRST_SCORED_FORMAT,
            ..run.clone()
        })
        .unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "finished");
        std::fs::write(&path, &b"{\"learner\": \"gcl\", \"se"[..]).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "Unreadable");
        // So is a file that parses but holds what no run makes (a score of 1e300 would make
        // the summary's standard deviation infinite).
        write(&RunResult {
            final_score: 1e300,
            ..run.clone()
        })
        .unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "Unreadable");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
