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
    /// The physics engine and its version when it is not rapier (`mujoco 4.2.0`); rapier
    /// experts have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics: Option<String>,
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

/// Relative gap below which the expert's and the random policy's mean returns are the same
/// number up to rounding. Rewards are `f32` (a relative rounding of 6e-8 each), so returns that
/// agree to 1e-6 of their size (or of 1, for returns near 0) are not told apart.
const ROUNDING: f64 = 1e-6;

/// What is wrong with an expert's and the random policy's mean returns as the 1 and the 0 of the
/// scaled score, if anything.
fn returns_problem(expert: f64, random: f64) -> Option<&'static str> {
    let gap = expert - random;
    if !gap.is_finite() {
        Some("minus the random return overflows")
    } else if gap <= 0.0 {
        Some("is not above the random return")
    } else if gap <= ROUNDING * expert.abs().max(random.abs()).max(1.0) {
        Some("is within rounding of the random return")
    } else {
        None
    }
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
        let (expert, random) = (meta.expert.mean, meta.random.mean);
        if let Some(problem) = returns_problem(expert, random) {
            return Err(meta_err(format!(
                "expert return {expert:?} {problem} {random:?}: the scaled score \
                 (return - random) / (expert - random) would be meaningless; retrain with \
                 `cargo run --release -p compare -- expert --task {}`",
                spec.name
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

#[cfg(test)]
mod tests {
    use super::*;
    use envs_core::TaskFamily;

    fn cartpole() -> EnvSpec {
        EnvSpec {
            name: "cartpole",
            family: TaskFamily::Basic,
            obs_dim: 4,
            act_dim: 1,
            action_scale: vec![10.0],
            horizon: 5000,
            control_dt: 0.02,
        }
    }

    /// A copy of the committed cart-pole expert under `name`, with `edit` applied to its
    /// `meta.json`.
    fn edited_expert(name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> PathBuf {
        let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experts/cartpole");
        let dir = std::env::temp_dir().join(format!("ebgail-expert-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for file in ["policy.json", "demos.npz"] {
            std::fs::copy(committed.join(file), dir.join(file)).unwrap();
        }
        let text = std::fs::read_to_string(committed.join("meta.json")).unwrap();
        let mut meta: serde_json::Value = serde_json::from_str(&text).unwrap();
        edit(&mut meta);
        std::fs::write(dir.join("meta.json"), meta.to_string()).unwrap();
        dir
    }

    #[test]
    fn the_committed_copy_loads() {
        let dir = edited_expert("unchanged", |_| {});
        let expert = Expert::load(&dir, &cartpole()).unwrap();
        assert_eq!(expert.meta.expert.mean, 4999.993942565918);
    }

    #[test]
    fn an_expert_within_rounding_of_the_random_policy_is_refused() {
        // The scaled score divides by expert - random: a gap of rounding error turns every
        // learner's return into a score in the millions.
        let dir = edited_expert("rounding", |m| {
            m["expert"]["mean"] = 78.36370004653931.into();
            m["random"]["mean"] = 78.3637.into();
        });
        let e = Expert::load(&dir, &cartpole()).unwrap_err().to_string();
        assert!(
            e.contains(&dir.join("meta.json").display().to_string()),
            "{e}"
        );
        assert!(
            e.contains(
                "expert return 78.36370004653931 is within rounding of the random return 78.3637"
            ),
            "{e}"
        );
        // A real gap, however small a fraction of the returns, is kept.
        let dir = edited_expert("small-gap", |m| {
            m["expert"]["mean"] = 1000.01.into();
            m["random"]["mean"] = 1000.0.into();
        });
        assert!(Expert::load(&dir, &cartpole()).is_ok());
    }

    #[test]
    fn returns_whose_gap_overflows_are_refused() {
        // Both finite, but expert - random is infinite: every scaled score would be 0.
        let dir = edited_expert("overflow", |m| {
            m["expert"]["mean"] = 1.5e308.into();
            m["random"]["mean"] = (-1.5e308).into();
        });
        let e = Expert::load(&dir, &cartpole()).unwrap_err().to_string();
        assert!(e.contains("meta.json") && e.contains("1.5e308"), "{e}");
    }

    #[test]
    fn a_return_beyond_f64_is_a_parse_error_naming_the_file() {
        let dir = edited_expert("huge", |_| {});
        let path = dir.join("meta.json");
        let text = std::fs::read_to_string(&path).unwrap();
        let text = text.replacen("\"mean\":4999.993942565918", "\"mean\":1e400", 1);
        assert!(text.contains("1e400"));
        std::fs::write(&path, text).unwrap();
        let e = Expert::load(&dir, &cartpole()).unwrap_err().to_string();
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains("not valid expert metadata"), "{e}");
    }

    #[test]
    fn an_unreadable_meta_json_names_the_file() {
        let dir = edited_expert("unreadable", |_| {});
        let path = dir.join("meta.json");
        std::fs::write(&path, [0xFF, 0xFE, b'{']).unwrap();
        let e = Expert::load(&dir, &cartpole()).unwrap_err().to_string();
        assert!(e.contains(&path.display().to_string()), "{e}");
    }
}
