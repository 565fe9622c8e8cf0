//! What a comparison runs: the settings every run of one comparison shares
//! ([`SweepSettings`], recorded in each run file), the learner list checked, and the
//! [`Cell`]s of a grid with their output directories.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use envs::{EnvSpec, StartingPolicy};
use serde::{Deserialize, Serialize};

use crate::learners::LearnerName;

/// Options of one sweep over one task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSettings {
    /// Task name.
    pub task: String,
    /// Learners to run.
    pub learners: Vec<LearnerName>,
    /// Seeds `0..seeds`.
    pub seeds: u64,
    /// Expert trajectories given to every learner.
    pub trajectories: usize,
    /// Environment steps per learner run.
    pub budget: u64,
    /// Iterations between learning-curve points.
    pub eval_every: usize,
    /// Episodes per learning-curve point (the final score always uses 50).
    pub curve_episodes: usize,
    /// Where the adversarial learners' policies start (BC uses no environment steps, so the
    /// budget is unchanged). Runs written before this setting existed started from scratch.
    #[serde(default)]
    pub warm_start: WarmStart,
    /// `--set LEARNER.FIELD=VALUE` changes to the learners' default configs, as given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<String>,
}

/// The starting policy of the adversarial learners (GCL, GAIL, EB-GAIL and their variants).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum WarmStart {
    /// A randomly initialised policy, as in the paper's Algorithm 1.
    #[default]
    None,
    /// The policy behavioural cloning fits to the same demonstrations with the run's seed (the
    /// `bc` learner's result), as OpenAI baselines' GAIL does with `--pretrained`.
    Bc,
}

impl SweepSettings {
    /// The protocol's defaults for a task ([`envs::protocol`]): its one-size comparison's
    /// dataset size, its budget and its starting policy, 5 seeds.
    ///
    /// # Errors
    /// [`envs::EnvError::UnknownTask`] for a task without a protocol.
    pub fn defaults(spec: &EnvSpec) -> Result<Self, envs::EnvError> {
        let protocol = envs::protocol(spec.name)?;
        Ok(Self {
            task: spec.name.to_owned(),
            learners: LearnerName::DEFAULT.to_vec(),
            seeds: 5,
            trajectories: protocol.default_trajectories,
            budget: protocol.budget,
            eval_every: 5,
            curve_episodes: 10,
            warm_start: match protocol.start {
                StartingPolicy::Random => WarmStart::None,
                StartingPolicy::Cloned => WarmStart::Bc,
            },
            overrides: Vec::new(),
        })
    }
}

/// `--learners`, checked: each learner once.
///
/// # Errors
/// A learner named twice (it would count twice in every mean).
pub fn learner_list(names: &[LearnerName]) -> Result<Vec<LearnerName>> {
    for (k, n) in names.iter().enumerate() {
        if names[..k].contains(n) {
            bail!("--learners names `{n}` twice; each learner runs once per seed");
        }
    }
    Ok(names.to_vec())
}

/// One comparison of a grid: one task at one dataset size, written under `out`
/// (`OUT/trajectories-N`, or `OUT/TASK/trajectories-N` for several tasks).
#[derive(Clone, Debug)]
pub struct Cell {
    /// What every run of the comparison shares.
    pub settings: SweepSettings,
    /// Its output directory.
    pub out: PathBuf,
}

/// The directory of one dataset size inside a task's output directory.
pub fn cell_dir(task_out: &Path, trajectories: usize) -> PathBuf {
    task_out.join(format!("trajectories-{trajectories}"))
}

/// The default output directory for a task.
pub fn default_out(task: &str) -> PathBuf {
    PathBuf::from("results").join(task)
}
