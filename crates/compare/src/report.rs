//! `compare report DIR...`: the summaries, tables and figures of finished runs, from their run
//! files alone, merged from one or several result directories (the shards of a sweep, or the
//! blocks of the Figure-2 grid run one after another into one directory).
//!
//! A result directory is a task's (`DIR/trajectories-N/runs/`) or a grid's
//! (`DIR/TASK/trajectories-N/runs/`). Every run file must sit where its content says (task,
//! dataset size, learner and seed). Two files for the same run are one run if they agree on
//! its settings, config and results; if they disagree the report refuses, naming both. Within
//! a comparison every run must share the settings that shape a run (budget, warm start,
//! evaluation schedule), and every run of one learner its config. Missing runs are counted
//! against the plan the run files record (the learners and seed count of their sweeps).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use envs::Env;

use crate::grid;
use crate::learner_config::{self, TaskDefaults};
use crate::learners::LearnerName;
use crate::run_file::{self, RunResult};
use crate::settings::{self, Cell, SweepSettings};
use crate::summary::{GridSummary, LeftOut, TaskGrid, print_table, summarize};

/// One run file, read.
struct Found {
    path: PathBuf,
    run: RunResult,
}

/// Every `trajectories-N/runs/` directory at most two levels below `dir`.
fn runs_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    let entries = |d: &Path| -> Result<Vec<PathBuf>> {
        let read = std::fs::read_dir(d).with_context(|| format!("reading {}", d.display()))?;
        let mut out: Vec<PathBuf> = read.flatten().map(|e| e.path()).collect();
        out.sort();
        Ok(out)
    };
    let is_cell = |p: &Path| {
        p.file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with("trajectories-"))
            && p.join("runs").is_dir()
    };
    for child in entries(dir)? {
        if is_cell(&child) {
            found.push(child.join("runs"));
        } else if child.is_dir() {
            for grandchild in entries(&child)? {
                if is_cell(&grandchild) {
                    found.push(grandchild.join("runs"));
                }
            }
        }
    }
    Ok(found)
}

/// Every run file (`runs/*.json`) under `dir`, laid out as [`runs_dirs`] finds them, in order.
pub(crate) fn run_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut all = Vec::new();
    for runs in runs_dirs(dir)? {
        all.extend(json_files_in(&runs)?);
    }
    Ok(all)
}

/// The `*.json` files directly in `dir`, in name order (so that whatever reads them in turn,
/// sums included, does not depend on the order the file system lists them in).
pub(crate) fn json_files_in(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    Ok(files)
}

/// What a report writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Written {
    /// Every comparison's summary and figures, each task's grid and the combined grid, in the
    /// layout a sweep writes.
    Everything,
    /// The combined grid's files alone, at the top of the output folder: a reading across
    /// reports that already exist, without copies of them.
    CombinedOnly,
}

/// Which budgets a report lets stand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Budgets {
    /// Each comparison's own (one per comparison); runs at a budget other than their task's
    /// protocol budget are left out only in a comparison being rerun at it, part way.
    AsRun,
    /// The task's protocol budget alone: every other run that takes environment steps is left
    /// out. For a grid that stands for the protocol (Figure 2's): after a task's budget
    /// changed, its old runs are not this version's results, and no table or verdict should
    /// count them before they are rerun.
    Protocol,
}

/// Merges the run files under `dirs` and writes every comparison's summary and figures, each
/// task's grid and the combined grid under `out` (in the layout a sweep writes: `out/TASK/`
/// for several tasks, `out/` itself for one), or only the combined grid (`written`). Returns
/// the combined summary.
///
/// What it merges and refuses (`docs/cluster.md`, "What a report merges"): every run file
/// must sit where its content says (its task's folder, its dataset size's `trajectories-N/`,
/// the name `LEARNER-seedK.json` of its own learner and seed); the runs of one comparison
/// must share its budget, warm start and evaluation schedule, and the runs of one learner in
/// it one config; runs of a config that today's defaults no longer give are left out and
/// listed, and so are, with [`Budgets::Protocol`], runs at another budget than their task's
/// protocol budget. Missing runs are counted against the plan the run files record: every
/// learner any of a comparison's sweeps named, every seed below the largest seed count they
/// ran with.
///
/// # Errors
/// No run files; `out` among run files; an unreadable or misplaced run file; two files for
/// one run that disagree; runs of one comparison made with different settings, or of one
/// learner with different configs; a task without an expert in `experts_dir`.
pub fn report(
    dirs: &[PathBuf],
    experts_dir: &Path,
    out: &Path,
    written: Written,
    budgets: Budgets,
) -> Result<GridSummary> {
    refuse_output_among_run_files(out)?;
    let mut found = read_cells(dirs)?;
    let left_out = leave_out_older_configs(&mut found, budgets)?;
    let several = found.names.len() > 1;
    let mut tasks: Vec<TaskGrid> = Vec::new();
    let mut missing = Vec::new();
    let mut seed_counts = Vec::new();
    let mut metas: BTreeMap<String, (imitation::ExpertMeta, String)> = BTreeMap::new();
    for ((t, trajectories), runs) in &found.cells {
        let task = &found.names[t];
        // One load per task, not per dataset size (a humanoid's demonstrations are large).
        let (meta, expert_id) = match metas.get(task) {
            Some(loaded) => loaded,
            None => {
                let spec = envs::make(task)?.spec().clone();
                let dir = experts_dir.join(task);
                let meta = imitation::Expert::load(&dir, &spec)?.meta;
                let id = run_file::expert_fingerprint(&dir)?;
                metas.entry(task.clone()).or_insert((meta, id))
            }
        };
        // The comparison's settings are those of a learner that takes environment steps where
        // there is one: BC's runs are the same under any budget (see `read_run`).
        let first = runs
            .values()
            .find(|f| f.run.shaping_budget().is_some())
            .or_else(|| runs.values().next())
            .expect("a cell has a run");
        for found in runs.values() {
            check_scored_against(found, expert_id, experts_dir)?;
            check_shaped_alike(first, found)?;
        }
        check_one_config_per_learner(runs)?;
        let plan = planned_runs(runs);
        missing.extend(plan.missing(runs, &format!("{task} ({trajectories} traj.)")));
        seed_counts.extend(plan.disagreement(&format!("{task} ({trajectories} traj.)")));
        let mut learners: Vec<LearnerName> = runs.keys().map(|&(l, _)| l).collect();
        learners.dedup();
        let mut settings = SweepSettings {
            learners,
            seeds: runs.keys().map(|(_, s)| s + 1).max().unwrap_or(0),
            overrides: Vec::new(),
            ..first.run.settings.clone()
        };
        if budgets == Budgets::Protocol {
            // Every run left takes the protocol's steps, or none (BC, which any budget gives
            // alike), so the comparison's budget is the protocol's even where only BC is left.
            settings.budget = envs::protocol(task)?.budget;
        }
        let results: Vec<RunResult> = runs.values().map(|f| f.run.clone()).collect();
        let summary = summarize(&settings, meta, &results);
        let task_out = if several {
            out.join(task)
        } else {
            out.to_owned()
        };
        let cell = Cell {
            settings,
            out: settings::cell_dir(&task_out, *trajectories),
        };
        if written == Written::Everything {
            grid::write_cell(&cell, &summary, &results)?;
        }
        print_table(&summary);
        match tasks.last_mut() {
            Some(grid) if grid.task == *task => grid.sizes.push(summary),
            _ => tasks.push(TaskGrid {
                task: task.clone(),
                sizes: vec![summary],
            }),
        }
    }
    if several && written == Written::Everything {
        for task in &tasks {
            let own: Vec<LeftOut> = left_out
                .iter()
                .filter(|l| l.task == task.task)
                .cloned()
                .collect();
            grid::write_grid(&out.join(&task.task), vec![task.clone()], own)?;
        }
    }
    let combined = grid::write_grid(out, tasks, left_out.clone())?;
    grid::print_aggregate(&combined.aggregate);
    print_left_out(&left_out);
    print_missing(&missing, &seed_counts);
    Ok(combined)
}

/// The run files found, by comparison: (task's place in the paper's order, dataset size) ->
/// (learner, seed) -> the run, learners in the order results are shown.
struct FoundCells {
    cells: BTreeMap<(usize, usize), BTreeMap<(LearnerName, u64), Found>>,
    /// Each task's name by its place.
    names: BTreeMap<usize, String>,
}

/// Reads every run file under `dirs`, each checked against the place it was found in
/// ([`check_placed`]) and against any other file for the same run ([`same_run`]).
fn read_cells(dirs: &[PathBuf]) -> Result<FoundCells> {
    let order = envs::task_names();
    let task_index = |t: &str| order.iter().position(|o| *o == t).unwrap_or(order.len());
    let mut found = FoundCells {
        cells: BTreeMap::new(),
        names: BTreeMap::new(),
    };
    let mut folder_tasks = BTreeMap::new();
    for dir in dirs {
        for path in run_files(dir)? {
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            let run = RunResult::from_json(&bytes)
                .with_context(|| format!("run file {}", path.display()))?;
            check_placed(&path, &run, &mut folder_tasks)?;
            let t = task_index(&run.settings.task);
            found.names.insert(t, run.settings.task.clone());
            let cell = found
                .cells
                .entry((t, run.settings.trajectories))
                .or_default();
            match cell.get(&(run.learner, run.seed)) {
                Some(other) => same_run(other, &path, &run)?,
                None => {
                    cell.insert((run.learner, run.seed), Found { path, run });
                }
            }
        }
    }
    if found.cells.is_empty() {
        bail!(
            "no run files under {} (expected DIR/trajectories-N/runs/*.json or \
             DIR/TASK/trajectories-N/runs/*.json)",
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(found)
}

/// A run file must be where a sweep writes it, `TASK_DIR/trajectories-N/runs/LEARNER-seedK.json`,
/// or it would be reported as what its content says while its place says otherwise: a copy of
/// seed 0's file named for seed 1 would count seed 0 twice, a run in the wrong size's folder
/// would join another comparison, another task's run in a task's folder would make it a grid
/// of two. A task's folder holds one task's runs, and if it is named for a task, that task's
/// (`folder_tasks` records each folder's task as found, with the file it was found in).
fn check_placed(
    path: &Path,
    run: &RunResult,
    folder_tasks: &mut BTreeMap<PathBuf, (String, PathBuf)>,
) -> Result<()> {
    let (task, trajectories) = (&run.settings.task, run.settings.trajectories);
    let name = format!("{}-seed{}.json", run.learner, run.seed);
    if path.file_name().is_none_or(|n| n.to_string_lossy() != name) {
        bail!(
            "{}: holds {} seed {}, whose run file is named {name}: a sweep names each file \
             for its run, so this one is a copy or was renamed; rename or remove it",
            path.display(),
            run.learner,
            run.seed
        );
    }
    let size_dir = path.parent().and_then(Path::parent).unwrap_or(path);
    let size = size_dir.file_name().unwrap_or_default().to_string_lossy();
    if size != format!("trajectories-{trajectories}") {
        bail!(
            "{}: in {size}/ but holds a run with {trajectories} trajectories ({task}): move it \
             to trajectories-{trajectories}/ or remove it",
            path.display()
        );
    }
    let task_dir = size_dir.parent().unwrap_or(size_dir).to_owned();
    let folder = task_dir.file_name().unwrap_or_default().to_string_lossy();
    if envs::task_names().contains(&folder.as_ref()) && folder != *task {
        bail!(
            "{}: a {task} run in a folder named for {folder}: move it to a {task} folder or \
             remove it",
            path.display()
        );
    }
    match folder_tasks.get(&task_dir) {
        Some((other, seen_in)) if other != task => bail!(
            "{}: a {task} run in {}, which holds {other} runs ({}): one task per folder (a \
             grid keeps each task in DIR/TASK/)",
            path.display(),
            task_dir.display(),
            seen_in.display()
        ),
        Some(_) => {}
        None => {
            folder_tasks.insert(task_dir, (task.clone(), path.to_owned()));
        }
    }
    Ok(())
}

/// `compare report` writes `summary.json` and friends into `out`: among the run files of a
/// `trajectories-N/runs/` folder every later report would read them as run files and fail.
fn refuse_output_among_run_files(out: &Path) -> Result<()> {
    let absolute = std::path::absolute(out).unwrap_or_else(|_| out.to_owned());
    let among_runs = absolute.ancestors().any(|dir| {
        let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned());
        name(dir).as_deref() == Some("runs")
            && dir
                .parent()
                .and_then(name)
                .is_some_and(|n| n.starts_with("trajectories-"))
    });
    if among_runs {
        bail!(
            "report --to {}: inside a trajectories-N/runs/ folder, where the report's own \
             files would be read as run files by every later report; write it elsewhere",
            out.display()
        );
    }
    Ok(())
}

/// Leaves out the runs that today's defaults would not make again: they are not this
/// version's results (a sweep reruns them). Those are runs of an older learner config, and the
/// runs at a budget other than the task's protocol budget: with [`Budgets::Protocol`] all of
/// them, else only in a comparison whose runs were made under several budgets one of which is
/// the protocol's (a rerun after the budget changed, part way). Returns them by comparison and
/// learner, and drops the comparisons left without runs.
fn leave_out_older_configs(found: &mut FoundCells, budgets: Budgets) -> Result<Vec<LeftOut>> {
    let mut left_out: Vec<LeftOut> = Vec::new();
    let mut defaults: BTreeMap<String, (TaskDefaults, u64)> = BTreeMap::new();
    for ((t, trajectories), runs) in found.cells.iter_mut() {
        let task = &found.names[t];
        if !defaults.contains_key(task) {
            let budget = envs::protocol(task)
                .with_context(|| format!("task {task}"))?
                .budget;
            defaults.insert(task.clone(), (TaskDefaults::of(task)?, budget));
        }
        let (task_defaults, protocol_budget) = defaults[task];
        let made_under: std::collections::BTreeSet<u64> = runs
            .values()
            .filter_map(|f| f.run.shaping_budget())
            .collect();
        let protocol_budget_only = budgets == Budgets::Protocol
            || (made_under.len() > 1 && made_under.contains(&protocol_budget));
        let stale: Vec<((LearnerName, u64), &str)> = runs
            .iter()
            .filter_map(|(&key, f)| {
                if is_older_config(&f.run, task_defaults) {
                    Some((key, "older config"))
                } else if protocol_budget_only
                    && f.run.shaping_budget().is_some_and(|b| b != protocol_budget)
                {
                    Some((key, "older budget"))
                } else {
                    None
                }
            })
            .collect();
        for (key, why) in stale {
            runs.remove(&key);
            match left_out.iter_mut().find(|l| {
                l.task == *task
                    && l.trajectories == *trajectories
                    && l.learner == key.0
                    && l.why == why
            }) {
                Some(l) => l.runs += 1,
                None => left_out.push(LeftOut {
                    task: task.clone(),
                    trajectories: *trajectories,
                    learner: key.0,
                    runs: 1,
                    why: why.to_owned(),
                }),
            }
        }
    }
    found.cells.retain(|_, runs| !runs.is_empty());
    Ok(left_out)
}

/// The runs a comparison's run files say were planned: every learner that any of the sweeps
/// that made them ran, every seed below the largest seed count among them. A sweep records its
/// plan in each of its run files (`settings.learners`, `settings.seeds`), so a shard that
/// never ran, even the last one, leaves its runs missing from a plan its siblings recorded.
struct PlannedRuns {
    learners: std::collections::BTreeSet<LearnerName>,
    seeds: u64,
    /// Each seed count the runs record, with a file that records it.
    seed_counts: BTreeMap<u64, PathBuf>,
}

fn planned_runs(runs: &BTreeMap<(LearnerName, u64), Found>) -> PlannedRuns {
    let mut plan = PlannedRuns {
        learners: Default::default(),
        seeds: 0,
        seed_counts: BTreeMap::new(),
    };
    for ((learner, _), found) in runs {
        let s = &found.run.settings;
        plan.learners.insert(*learner);
        plan.learners.extend(&s.learners);
        plan.seeds = plan.seeds.max(s.seeds);
        plan.seed_counts
            .entry(s.seeds)
            .or_insert_with(|| found.path.clone());
    }
    plan
}

impl PlannedRuns {
    /// One line per learner with planned runs not among `runs`, naming their seeds as ranges
    /// (`gail seeds 5-9`), and how many runs that is.
    fn missing(
        &self,
        runs: &BTreeMap<(LearnerName, u64), Found>,
        comparison: &str,
    ) -> Vec<(String, u64)> {
        let mut lines = Vec::new();
        for &learner in &self.learners {
            let absent: Vec<u64> = (0..self.seeds)
                .filter(|&seed| !runs.contains_key(&(learner, seed)))
                .collect();
            if absent.is_empty() {
                continue;
            }
            let which = if absent.len() == 1 { "seed" } else { "seeds" };
            lines.push((
                format!("{comparison} {learner} {which} {}", ranges(&absent)),
                absent.len() as u64,
            ));
        }
        lines
    }

    /// A line naming the seed counts and a file of each, if the comparison's runs come from
    /// sweeps of different seed counts.
    fn disagreement(&self, comparison: &str) -> Option<String> {
        if self.seed_counts.len() < 2 {
            return None;
        }
        let files: Vec<String> = self
            .seed_counts
            .iter()
            .map(|(n, path)| format!("{n} in {}", path.display()))
            .collect();
        Some(format!("{comparison}: --seeds {}", files.join(", ")))
    }
}

/// Sorted seeds as ranges: `[2, 5, 6, 7]` as `2, 5-7`.
fn ranges(seeds: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < seeds.len() {
        let start = seeds[k];
        while k + 1 < seeds.len() && seeds[k + 1] == seeds[k] + 1 {
            k += 1;
        }
        parts.push(if seeds[k] == start {
            start.to_string()
        } else {
            format!("{start}-{}", seeds[k])
        });
        k += 1;
    }
    parts.join(", ")
}

fn print_left_out(left_out: &[LeftOut]) {
    if left_out.is_empty() {
        return;
    }
    println!(
        "{} runs left out, made with a learner config that today's defaults no longer give \
         (a sweep reruns them):",
        left_out.iter().map(|l| l.runs).sum::<usize>()
    );
    for l in left_out {
        println!(
            "  {} ({} traj.) {}: {} runs",
            l.task, l.trajectories, l.learner, l.runs
        );
    }
}

/// The missing runs, and the comparisons whose runs disagree on the plan's seed count: shards
/// of one grid run with different `--seeds` split different plans, so some runs may have run
/// twice and others never; a sweep widened later (more seeds) is the harmless case.
fn print_missing(missing: &[(String, u64)], seed_counts: &[String]) {
    let count: u64 = missing.iter().map(|(_, n)| n).sum();
    if count == 0 {
        println!("no runs missing");
    } else {
        println!("{count} runs missing:");
        for (line, _) in missing {
            println!("  {line}");
        }
    }
    if !seed_counts.is_empty() {
        println!(
            "{} comparisons hold runs of sweeps with different --seeds, and are counted up to the \
             largest (shards of one grid run with different --seeds split different plans: \
             some runs may have run twice and others never):",
            seed_counts.len()
        );
        for line in seed_counts {
            println!("  {line}");
        }
    }
}

/// Whether `run` was made with a learner config that today's defaults, with the run's own
/// `--set` flags, no longer give: its own config or, for a run started from BC's policy, BC's.
/// A run written before configs were recorded, or whose flags no longer parse, cannot be told
/// apart and stands.
fn is_older_config(run: &RunResult, task: TaskDefaults) -> bool {
    let Some(recorded) = &run.config else {
        return false;
    };
    let Ok(flags) = run
        .settings
        .overrides
        .iter()
        .map(|t| crate::overrides::parse(t))
        .collect::<Result<Vec<_>>>()
    else {
        return false;
    };
    let current = learner_config::learner_config(run.learner, task, &flags)
        .and_then(|c| Ok(serde_json::to_value(c)?));
    let warm = learner_config::warm_start_json(run.learner, task, run.settings.warm_start, &flags);
    match (current, warm) {
        (Ok(current), Ok(warm)) => *recorded != current || run.warm_start_config != warm,
        _ => false,
    }
}

/// Two files for one run must be the same run: same settings that shape it, same config, same
/// results (what the machine measured may differ: [`run_file::MEASURED_FIELDS`]).
fn same_run(a: &Found, path: &Path, b: &RunResult) -> Result<()> {
    let key = |r: &RunResult| {
        let mut v = serde_json::to_value(r).expect("a run serialises");
        let o = v.as_object_mut().expect("a run is an object");
        for measured in run_file::MEASURED_FIELDS {
            o.remove(measured);
        }
        let settings = o["settings"]
            .as_object_mut()
            .expect("settings are an object");
        // The sweep that made a run does not shape it (see `read_run`).
        for sweep_only in ["learners", "seeds", "overrides"] {
            settings.remove(sweep_only);
        }
        v
    };
    if key(&a.run) != key(b) {
        bail!(
            "{} and {} are the same run ({} with {} trajectories, {} seed {}) with different \
             settings, configs or results; remove the one that is stale",
            a.path.display(),
            path.display(),
            b.settings.task,
            b.settings.trajectories,
            b.learner,
            b.seed
        );
    }
    Ok(())
}

/// The runs of one learner in one comparison must share one config: their own `--set`
/// flags (and BC's, for runs started from BC's policy) and, where recorded, the configs they
/// were built from. A comparison reports one result per learner, so runs of two configs
/// (a shard run with other flags into the same folder) would be averaged into one cell that
/// neither config earned. They are refused rather than kept apart: a learner shown twice in
/// one comparison has no place in the tables or in the aggregate across comparisons, and a
/// config of its own belongs in a folder of its own (`--out`), where a report keeps it apart.
fn check_one_config_per_learner(runs: &BTreeMap<(LearnerName, u64), Found>) -> Result<()> {
    let mut first: BTreeMap<LearnerName, &Found> = BTreeMap::new();
    for ((learner, _), found) in runs {
        let Some(one) = first.get(learner) else {
            first.insert(*learner, found);
            continue;
        };
        let (a, b) = (&one.run, &found.run);
        let flags_a = learner_config::relevant_overrides(&a.settings, *learner);
        let flags_b = learner_config::relevant_overrides(&b.settings, *learner);
        let differs = |x: &Option<serde_json::Value>, y: &Option<serde_json::Value>| matches!((x, y), (Some(x), Some(y)) if x != y);
        let how = if flags_a != flags_b {
            let said = |flags: &[&str]| match flags {
                [] => "none".to_owned(),
                f => f
                    .iter()
                    .map(|t| format!("`{t}`"))
                    .collect::<Vec<_>>()
                    .join(" "),
            };
            Some(format!(
                "--set flags {} and {}",
                said(&flags_a),
                said(&flags_b)
            ))
        } else if differs(&a.config, &b.config) {
            let (x, y) = (a.config.as_ref(), b.config.as_ref());
            Some(first_difference(
                x.expect("recorded"),
                y.expect("recorded"),
                "",
            ))
        } else if differs(&a.warm_start_config, &b.warm_start_config) {
            let (x, y) = (a.warm_start_config.as_ref(), b.warm_start_config.as_ref());
            let field = first_difference(x.expect("recorded"), y.expect("recorded"), "");
            Some(format!("the BC config they started from: {field}"))
        } else {
            None
        };
        if let Some(how) = how {
            bail!(
                "{} and {} are {learner} runs of one comparison ({} with {} trajectories) made \
                 with different configs ({how}); a comparison has one config per learner, so \
                 they are not merged: report each config's runs from a folder of its own, or \
                 remove the runs you do not mean",
                one.path.display(),
                found.path.display(),
                b.settings.task,
                b.settings.trajectories
            );
        }
    }
    Ok(())
}

/// The first field in which two configs differ, with both values: `adversarial.reward_updates
/// is 10 in one and 2 in the other`.
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> String {
    use serde_json::Value;
    if let (Value::Object(x), Value::Object(y)) = (a, b) {
        let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
        for key in keys {
            let path = if at.is_empty() {
                key.clone()
            } else {
                format!("{at}.{key}")
            };
            match (x.get(key), y.get(key)) {
                (Some(v), Some(w)) if v == w => {}
                (Some(v), Some(w)) => return first_difference(v, w, &path),
                (v, w) => {
                    let shown =
                        |v: Option<&Value>| v.map_or("left out".to_owned(), Value::to_string);
                    return format!(
                        "{path} is {} in one and {} in the other",
                        shown(v),
                        shown(w)
                    );
                }
            }
        }
    }
    let path = if at.is_empty() { "the config" } else { at };
    format!("{path} is {a} in one and {b} in the other")
}

/// A run is reported only if it was scored against the expert the report scores with: of
/// a format that records its expert, with the current expert files' fingerprint.
fn check_scored_against(found: &Found, expert_id: &str, experts_dir: &Path) -> Result<()> {
    let (path, run) = (found.path.display(), &found.run);
    if !run.records_its_expert() {
        bail!(
            "{path}: a run file of format {} (this compare reports formats {} to {}); \
             `compare migrate DIR` brings format-1 files whose scores agree with the current \
             expert to format {}, or delete it and rerun",
            run.format,
            run_file::FIRST_SCORED_FORMAT,
            run_file::RUN_FORMAT,
            run_file::FIRST_SCORED_FORMAT
        );
    }
    if run.expert != expert_id {
        bail!(
            "{path}: scored against another expert (fingerprint {}) than the one in {} ({}); \
             its score would be printed beside the new expert's return: delete it and rerun",
            run.expert,
            experts_dir.join(&run.settings.task).display(),
            expert_id
        );
    }
    Ok(())
}

/// Every run of a comparison must share the settings that shape a run; BC's runs, which take
/// no environment steps, may have any budget.
fn check_shaped_alike(first: &Found, other: &Found) -> Result<()> {
    let schedule = |s: &SweepSettings| (s.eval_every, s.curve_episodes, s.warm_start);
    let (a, b) = (&first.run, &other.run);
    let budgets_differ = match (a.shaping_budget(), b.shaping_budget()) {
        (Some(x), Some(y)) => x != y,
        _ => false,
    };
    if budgets_differ || schedule(&a.settings) != schedule(&b.settings) {
        bail!(
            "{} and {} are runs of one comparison with different budgets, warm starts or \
             evaluation schedules; a comparison needs them alike",
            first.path.display(),
            other.path.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn committed(path: &str) -> RunResult {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        RunResult::from_json(&std::fs::read(root.join(path)).unwrap()).unwrap()
    }

    /// A comparison being rerun after its task's budget changed: the runs at the old budget
    /// are left out (listed as an older budget) while some runs have the protocol's; a
    /// comparison whose budgets disagree with none of them the protocol's stays refused, and
    /// one made at a single other budget stands, but for a report of the protocol's budgets
    /// alone, which leaves out all of its runs (and BC's, which take no steps, stand).
    #[test]
    fn runs_at_an_older_budget_are_left_out_of_a_comparison_being_rerun() {
        let gail = committed("docs/results/figure2/walker/trajectories-25/runs/gail-seed1.json");
        let protocol = envs::protocol("walker").unwrap().budget;
        let at = |budget: u64, seed: u64| {
            let mut run = gail.clone();
            run.settings.budget = budget;
            run.seed = seed;
            let found = Found {
                path: PathBuf::from(format!("gail-seed{seed}.json")),
                run,
            };
            ((LearnerName::Gail, seed), found)
        };
        let cells = |runs: Vec<((LearnerName, u64), Found)>| FoundCells {
            cells: [((0, 25), runs.into_iter().collect())].into(),
            names: [(0, "walker".to_owned())].into(),
        };
        for budgets in [Budgets::AsRun, Budgets::Protocol] {
            let mut rerun = cells(vec![at(protocol, 0), at(protocol / 5, 1)]);
            let left_out = leave_out_older_configs(&mut rerun, budgets).unwrap();
            assert_eq!(left_out.len(), 1);
            assert_eq!(
                (left_out[0].runs, left_out[0].why.as_str()),
                (1, "older budget")
            );
            assert_eq!(rerun.cells[&(0, 25)].len(), 1);
        }
        let mut mixed = cells(vec![at(protocol / 2, 0), at(protocol / 5, 1)]);
        assert!(
            leave_out_older_configs(&mut mixed, Budgets::AsRun)
                .unwrap()
                .is_empty()
        );
        assert_eq!(mixed.cells[&(0, 25)].len(), 2);

        let bc = || {
            let ((_, seed), mut found) = at(protocol / 5, 2);
            found.run.learner = LearnerName::Bc;
            found.run.config = None;
            ((LearnerName::Bc, seed), found)
        };
        let superseded = || cells(vec![at(protocol / 5, 0), at(protocol / 5, 1), bc()]);
        let mut as_run = superseded();
        assert!(
            leave_out_older_configs(&mut as_run, Budgets::AsRun)
                .unwrap()
                .is_empty()
        );
        assert_eq!(as_run.cells[&(0, 25)].len(), 3);
        let mut at_protocol = superseded();
        let left_out = leave_out_older_configs(&mut at_protocol, Budgets::Protocol).unwrap();
        assert_eq!(
            (left_out.len(), left_out[0].runs, left_out[0].why.as_str()),
            (1, 2, "older budget")
        );
        let standing: Vec<_> = at_protocol.cells[&(0, 25)].keys().copied().collect();
        assert_eq!(standing, vec![(LearnerName::Bc, 2)]);
    }

    /// A committed Walker GAIL run stands; the same run with one field of its config changed
    /// does not, and neither does a GCL run whose density was fitted to every pair (the
    /// default before every learner's data was subsampled).
    #[test]
    fn a_run_of_an_older_config_is_told_apart_from_a_current_one() {
        let walker = TaskDefaults::of("walker").unwrap();
        let gail = committed("docs/results/figure2/walker/trajectories-25/runs/gail-seed1.json");
        assert!(!is_older_config(&gail, walker));
        let mut changed = gail.clone();
        changed.config.as_mut().unwrap()["adversarial"]["minibatch"] = 65.into();
        assert!(is_older_config(&changed, walker));
        let mut density = gail.clone();
        density.learner = LearnerName::Gcl;
        density.config = Some(learner_config::config_json(LearnerName::Gcl, walker, &[]).unwrap());
        assert!(!is_older_config(&density, walker));
        density.config.as_mut().unwrap()["demo_density"] = "BehaviouralCloning".into();
        assert!(is_older_config(&density, walker));
        // Without a recorded config (runs from before configs were recorded) a run stands.
        let unrecorded = RunResult {
            config: None,
            ..changed
        };
        assert!(!is_older_config(&unrecorded, walker));
    }
}
