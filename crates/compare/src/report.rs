//! `compare report DIR...`: the summaries, tables and figures of finished runs, from their run
//! files alone, merged from one or several result directories (the shards of a sweep, or the
//! blocks of the Figure-2 grid run one after another into one directory).
//!
//! A result directory is a task's (`DIR/trajectories-N/runs/`) or a grid's
//! (`DIR/TASK/trajectories-N/runs/`). Two files for the same run (task, dataset size, learner,
//! seed) are one run if they agree on its settings, config and results; if they disagree the
//! report refuses, naming both. Within a comparison every run must share the settings that
//! shape a run (budget, warm start, evaluation schedule); a learner's missing seeds are listed.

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
        let mut files: Vec<PathBuf> = std::fs::read_dir(&runs)
            .with_context(|| format!("reading {}", runs.display()))?
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        files.sort();
        all.extend(files);
    }
    Ok(all)
}

/// Merges the run files under `dirs` and writes every comparison's summary and figures, each
/// task's grid and the combined grid under `out` (in the layout a sweep writes: `out/TASK/`
/// for several tasks, `out/` itself for one). Returns the combined summary.
///
/// # Errors
/// No run files; an unreadable run file; two files for one run that disagree; runs of one
/// comparison made with different settings; a task without an expert in `experts_dir`.
pub fn report(dirs: &[PathBuf], experts_dir: &Path, out: &Path) -> Result<GridSummary> {
    // (task, trajectories) -> (learner, seed) -> the run; learners sort in the order results
    // are shown.
    let mut cells: BTreeMap<(usize, usize), BTreeMap<(LearnerName, u64), Found>> = BTreeMap::new();
    let order = envs::task_names();
    let task_index = |t: &str| order.iter().position(|o| *o == t).unwrap_or(order.len());
    let mut names: BTreeMap<usize, String> = BTreeMap::new();
    for dir in dirs {
        for path in run_files(dir)? {
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            let run = RunResult::from_json(&bytes)
                .with_context(|| format!("run file {}", path.display()))?;
            let t = task_index(&run.settings.task);
            names.insert(t, run.settings.task.clone());
            let cell = cells.entry((t, run.settings.trajectories)).or_default();
            match cell.get(&(run.learner, run.seed)) {
                Some(other) => same_run(other, &path, &run)?,
                None => {
                    cell.insert((run.learner, run.seed), Found { path, run });
                }
            }
        }
    }
    if cells.is_empty() {
        bail!(
            "no run files under {} (expected DIR/trajectories-N/runs/*.json or \
             DIR/TASK/trajectories-N/runs/*.json)",
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    // Runs that today's defaults would not make again are not this version's results: leave
    // them out (a sweep reruns them) and say so.
    let mut left_out: Vec<LeftOut> = Vec::new();
    let mut defaults: BTreeMap<String, TaskDefaults> = BTreeMap::new();
    for ((t, trajectories), runs) in cells.iter_mut() {
        let task = &names[t];
        if !defaults.contains_key(task) {
            defaults.insert(task.clone(), TaskDefaults::of(task)?);
        }
        let task_defaults = defaults[task];
        let stale: Vec<(LearnerName, u64)> = runs
            .iter()
            .filter(|(_, f)| is_older_config(&f.run, task_defaults))
            .map(|(&key, _)| key)
            .collect();
        for key in stale {
            runs.remove(&key);
            match left_out
                .iter_mut()
                .find(|l| l.task == *task && l.trajectories == *trajectories && l.learner == key.0)
            {
                Some(l) => l.runs += 1,
                None => left_out.push(LeftOut {
                    task: task.clone(),
                    trajectories: *trajectories,
                    learner: key.0,
                    runs: 1,
                    why: "older config".to_owned(),
                }),
            }
        }
    }
    cells.retain(|_, runs| !runs.is_empty());
    let several = names.len() > 1;
    let mut tasks: Vec<TaskGrid> = Vec::new();
    let mut missing = Vec::new();
    let mut metas: BTreeMap<String, (imitation::ExpertMeta, String)> = BTreeMap::new();
    for ((t, trajectories), runs) in &cells {
        let task = &names[t];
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
        let mut learners: Vec<LearnerName> = runs.keys().map(|&(l, _)| l).collect();
        learners.dedup();
        let seeds = runs.keys().map(|(_, s)| s + 1).max().unwrap_or(0);
        for &learner in &learners {
            for seed in 0..seeds {
                if !runs.contains_key(&(learner, seed)) {
                    missing.push(format!(
                        "{task} ({trajectories} traj.) {learner} seed {seed}"
                    ));
                }
            }
        }
        let settings = SweepSettings {
            learners,
            seeds,
            overrides: Vec::new(),
            ..first.run.settings.clone()
        };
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
        grid::write_cell(&cell, &summary, &results)?;
        print_table(&summary);
        match tasks.last_mut() {
            Some(grid) if grid.task == *task => grid.sizes.push(summary),
            _ => tasks.push(TaskGrid {
                task: task.clone(),
                sizes: vec![summary],
            }),
        }
    }
    if several {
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
    if !left_out.is_empty() {
        println!(
            "{} runs left out, made with a learner config that today's defaults no longer give \
             (a sweep reruns them):",
            left_out.iter().map(|l| l.runs).sum::<usize>()
        );
        for l in &left_out {
            println!(
                "  {} ({} traj.) {}: {} runs",
                l.task, l.trajectories, l.learner, l.runs
            );
        }
    }
    if missing.is_empty() {
        println!("no runs missing");
    } else {
        println!("{} runs missing:", missing.len());
        for m in &missing {
            println!("  {m}");
        }
    }
    Ok(combined)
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
/// results (wall and CPU time may differ).
fn same_run(a: &Found, path: &Path, b: &RunResult) -> Result<()> {
    let key = |r: &RunResult| {
        let mut v = serde_json::to_value(r).expect("a run serialises");
        let o = v.as_object_mut().expect("a run is an object");
        for volatile in ["wall_seconds", "cpu_seconds", "threads", "time_spent"] {
            o.remove(volatile);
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

/// A run is reported only if it was scored against the expert the report scores with: of
/// this version's format, with the current expert files' fingerprint.
fn check_scored_against(found: &Found, expert_id: &str, experts_dir: &Path) -> Result<()> {
    let (path, run) = (found.path.display(), &found.run);
    if run.format != run_file::RUN_FORMAT {
        bail!(
            "{path}: a run file of format {} (this compare reads format {}); `compare migrate \
             DIR` brings format-1 files whose scores agree with the current expert to format \
             {}, or delete it and rerun",
            run.format,
            run_file::RUN_FORMAT,
            run_file::RUN_FORMAT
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
