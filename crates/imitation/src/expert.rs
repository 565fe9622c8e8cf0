//! A trained expert as committed under `experts/<task>/`: its policy, its demonstrations, and
//! the measured returns that anchor the scaled score.
//!
//! | file | content |
//! |---|---|
//! | `policy.json` | [`PolicySnapshot`] (nn's versioned envelope) |
//! | `demos.npz` | [`Demonstrations`], numpy-readable |
//! | `meta.json` | [`ExpertMeta`] |

use std::path::{Path, PathBuf};

use envs_core::EnvSpec;
use serde::{Deserialize, Serialize};

use crate::{DemoError, Demonstrations, EvalStats, PolicySnapshot};

/// Mean and spread of returns over a number of episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReturnSummary {
    /// Mean undiscounted return.
    pub mean: f64,
    /// Population standard deviation.
    pub std: f64,
    /// Episodes measured.
    pub episodes: usize,
    /// Fraction of episodes that ran to the time limit (did not terminate).
    pub full_horizon_fraction: f64,
    /// First reset seed; episode `i` used `first_seed + i`.
    pub first_seed: u64,
    /// Every episode's return, in seed order (so a short re-evaluation can be compared).
    pub returns: Vec<f64>,
}

impl ReturnSummary {
    /// Summarises an evaluation that started at `first_seed`.
    pub fn from_eval(eval: &EvalStats, first_seed: u64) -> Self {
        let n = eval.returns.len();
        Self {
            mean: eval.mean_return,
            std: eval.std_return,
            episodes: n,
            full_horizon_fraction: eval.terminated.iter().filter(|&&t| !t).count() as f64
                / n.max(1) as f64,
            first_seed,
            returns: eval.returns.clone(),
        }
    }
}

/// How an expert was trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    /// TRPO iterations run.
    pub iterations: usize,
    /// Environment steps sampled for training.
    pub env_steps: u64,
    /// Wall-clock seconds of training (evaluations included).
    pub wall_seconds: f64,
    /// Master seed of the training run.
    pub seed: u64,
    /// Rayon threads used.
    pub threads: usize,
    /// The command that produced the expert.
    pub command: String,
    /// `git describe --always --dirty` of the tree the command ran in.
    pub commit: String,
    /// How the policy was obtained when not by TRPO on the true reward (absent: TRPO).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// Iterations at which training was resumed from its checkpoint (absent: never
    /// interrupted). Resuming re-seeds the environments, so the command reproduces these
    /// numbers only when interrupted at the same iterations.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resumed_at: Vec<usize>,
}

/// `experts/<task>/meta.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExpertMeta {
    /// Task name.
    pub task: String,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// The expert over [`crate::EVALUATION_EPISODES`] deterministic episodes: the 1 of the
    /// scaled score.
    pub expert: ReturnSummary,
    /// The uniform-random policy over as many episodes: the 0 of the scaled score.
    pub random: ReturnSummary,
    /// Returns of the demonstration episodes (sampled from the stochastic expert).
    pub demo_returns: Vec<f64>,
    /// Sampled episodes discarded because they missed the criterion (e.g. a fall).
    pub rejected_demos: usize,
    /// The task's success criterion and whether the expert met it.
    pub criterion: String,
    /// Whether the criterion held on the evaluation episodes.
    pub solved: bool,
    /// Provenance.
    pub training: TrainingRecord,
}

/// Why an expert could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ExpertError {
    /// No expert directory for the task.
    #[error(
        "{dir}: no expert for task `{task}`; train one with `cargo run --release -p compare -- expert --task {task}`"
    )]
    Missing {
        /// Where it was looked for.
        dir: PathBuf,
        /// The task.
        task: String,
    },
    /// `meta.json` is unreadable or describes another task.
    #[error("{path}: {reason}")]
    Meta {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// `policy.json` failed to load.
    #[error(transparent)]
    Policy(#[from] nn::NnError),
    /// `demos.npz` failed to load.
    #[error(transparent)]
    Demos(#[from] DemoError),
}

/// Everything under `experts/<task>/`.
#[derive(Clone, Debug)]
pub struct Expert {
    /// The expert policy.
    pub snapshot: PolicySnapshot,
    /// Its demonstrations (unthinned, full episodes).
    pub demos: Demonstrations,
    /// Measured returns and provenance.
    pub meta: ExpertMeta,
}

impl Expert {
    /// Whether `dir` holds an expert at all (its `meta.json`); [`Expert::load`] says what is
    /// wrong with one that is there.
    pub fn is_present(dir: &Path) -> bool {
        dir.join("meta.json").exists()
    }

    /// Loads and cross-checks the expert in `dir` against `spec`.
    ///
    /// # Errors
    /// [`ExpertError`] naming the file and what does not match.
    pub fn load(dir: &Path, spec: &EnvSpec) -> Result<Expert, ExpertError> {
        if !Self::is_present(dir) {
            return Err(ExpertError::Missing {
                dir: dir.to_owned(),
                task: spec.name.to_owned(),
            });
        }
        let meta_path = dir.join("meta.json");
        let meta_err = |reason: String| ExpertError::Meta {
            path: meta_path.clone(),
            reason,
        };
        let text = std::fs::read_to_string(&meta_path).map_err(|e| meta_err(e.to_string()))?;
        let meta: ExpertMeta = serde_json::from_str(&text)
            .map_err(|e| meta_err(format!("not valid expert metadata: {e}")))?;
        if meta.task != spec.name || meta.obs_dim != spec.obs_dim || meta.act_dim != spec.act_dim {
            return Err(meta_err(format!(
                "describes task `{}` ({} obs, {} act) but task `{}` has {} obs, {} act; retrain with `cargo run --release -p compare -- expert --task {}`",
                meta.task,
                meta.obs_dim,
                meta.act_dim,
                spec.name,
                spec.obs_dim,
                spec.act_dim,
                spec.name
            )));
        }
        if meta.expert.mean.partial_cmp(&meta.random.mean) != Some(std::cmp::Ordering::Greater) {
            return Err(meta_err(format!(
                "expert return {} is not above the random return {}: the scaled score would be meaningless",
                meta.expert.mean, meta.random.mean
            )));
        }
        let policy_path = dir.join("policy.json");
        let snapshot: PolicySnapshot = nn::io::load(&policy_path)?;
        if snapshot.policy.obs_dim() != spec.obs_dim || snapshot.policy.act_dim() != spec.act_dim {
            return Err(ExpertError::Meta {
                path: policy_path,
                reason: format!(
                    "policy maps {} observations to {} actions, task `{}` has {} and {}",
                    snapshot.policy.obs_dim(),
                    snapshot.policy.act_dim(),
                    spec.name,
                    spec.obs_dim,
                    spec.act_dim
                ),
            });
        }
        let demos = Demonstrations::load(&dir.join("demos.npz"), spec)?;
        Ok(Expert {
            snapshot,
            demos,
            meta,
        })
    }

    /// The scaled score of a return on this expert's task.
    pub fn scaled_score(&self, ret: f64) -> f64 {
        crate::scaled_score(ret, self.meta.random.mean, self.meta.expert.mean)
    }
}
