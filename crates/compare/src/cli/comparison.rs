//! The comparison as a typed call: what `compare --task ...` runs, for callers that are not a
//! command line (the Python binding's `ebgail_rs.compare`).
//!
//! A [`Comparison`] holds the comparison's flags as Rust values; [`run_comparison`] checks them
//! as the command's parser does, then runs the very sweep the command runs (the same grid, run
//! files, summaries and figures, so the same numbers to the bit) and returns the combined
//! summary instead of leaving the caller to read `OUT/summary.json` back.

use std::path::PathBuf;

use anyhow::{Context, Result, ensure};

use super::{SweepArgs, run_sweeps};
use crate::learners::LearnerName;
use crate::run::StopBy;
use crate::run_file::MAX_SEEDS;
use crate::settings::WarmStart;
use crate::summary::GridSummary;

/// The tasks of a comparison.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Tasks {
    /// Every task with an expert (`--task all`); tasks without one are skipped and named.
    All,
    /// These registered names (each once), compared in the paper's order.
    Named(Vec<String>),
}

/// A comparison's flags: each field is the `compare` flag of the same name, and `None` (or
/// empty, or `false`) keeps the command's default.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// `--task`.
    pub tasks: Tasks,
    /// `--learners`.
    pub learners: Option<Vec<LearnerName>>,
    /// `--seeds`: seeds `0..N`, 1 to [`MAX_SEEDS`].
    pub seeds: Option<u64>,
    /// `--trajectories`: positive dataset sizes, each its own comparison.
    pub trajectories: Option<Vec<usize>>,
    /// `--budget`: environment steps per run, at least 1.
    pub budget: Option<u64>,
    /// `--out` (default `results/TASK`, or `results` for several tasks).
    pub out: Option<PathBuf>,
    /// `--threads`: rollout workers, 1 to 1024 (default: every core). Results do not depend
    /// on it.
    pub threads: Option<usize>,
    /// `--quick`.
    pub quick: bool,
    /// `--warm-start`.
    pub warm_start: Option<WarmStart>,
    /// `--set LEARNER.FIELD=VALUE`, in order.
    pub overrides: Vec<String>,
    /// `--stop-by`: start no run that would not end by then (by its estimated CPU time).
    pub stop_by: Option<StopBy>,
    /// `--experts`: the folder of one folder per expert.
    pub experts: PathBuf,
}

impl Comparison {
    /// A comparison of `tasks` with every other flag at the command's default.
    pub fn new(tasks: Tasks) -> Self {
        Self {
            tasks,
            learners: None,
            seeds: None,
            trajectories: None,
            budget: None,
            out: None,
            threads: None,
            quick: false,
            warm_start: None,
            overrides: Vec::new(),
            stop_by: None,
            experts: experts::default_experts_dir(),
        }
    }

    /// The checks the command's parser makes on its flags, each naming the field: a value the
    /// command line would refuse is refused here before anything runs.
    ///
    /// # Errors
    /// The first value out of its range, or an unknown task.
    pub fn check(&self) -> Result<()> {
        if let Tasks::Named(names) = &self.tasks {
            ensure!(!names.is_empty(), "task: no task named");
            for name in names {
                // A comma would split one name into several on the way to the sweep.
                ensure!(!name.contains(','), "task: `{name}` is not a task name");
                envs::make(name).context("task")?;
            }
        }
        if let Some(seeds) = self.seeds {
            ensure!(
                (1..=MAX_SEEDS).contains(&seeds),
                "seeds={seeds}: from 1 to {MAX_SEEDS}"
            );
        }
        if let Some(budget) = self.budget {
            ensure!(budget >= 1, "budget={budget}: at least 1 environment step");
        }
        if let Some(sizes) = &self.trajectories {
            ensure!(
                !sizes.is_empty() && !sizes.contains(&0),
                "trajectories={sizes:?}: positive counts, e.g. [1, 4, 7, 10]"
            );
        }
        if let Some(threads) = self.threads {
            ensure!(
                (1..=1024).contains(&threads),
                "threads={threads}: from 1 to 1024"
            );
        }
        Ok(())
    }
}

/// Runs (or resumes) the comparison exactly as `compare` with the same flags does, writing the
/// same files, and returns its combined summary (what `OUT/summary.json` holds).
///
/// # Errors
/// A refused value ([`Comparison::check`]), and anything the command fails on.
pub fn run_comparison(comparison: &Comparison) -> Result<GridSummary> {
    comparison.check()?;
    let task = match &comparison.tasks {
        Tasks::All => "all".to_owned(),
        Tasks::Named(names) => names.join(","),
    };
    let sweep = SweepArgs {
        task: Some(task),
        learners: comparison.learners.clone(),
        seeds: comparison.seeds,
        trajectories: comparison.trajectories.clone(),
        budget: comparison.budget,
        out: comparison.out.clone(),
        warm_start: comparison.warm_start,
        overrides: comparison.overrides.clone(),
        shard: None,
        stop_by: comparison.stop_by,
        checkpoint_every: None,
        quick: comparison.quick,
        experts: comparison.experts.clone(),
        costs_from: Vec::new(),
    };
    // A pool of its own, as the command makes for `--threads`.
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = comparison.threads {
        pool = pool.num_threads(threads);
    }
    let pool = pool
        .build()
        .context("setting up the thread pool for threads")?;
    let summary = pool.install(|| run_sweeps(&sweep))?;
    Ok(summary.expect("a sweep without a shard returns its summary"))
}
