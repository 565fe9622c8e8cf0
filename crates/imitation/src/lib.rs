//! The shared imitation-learning core of ebgail-rs.
//!
//! - [`Demonstrations`]: expert trajectories in a numpy-readable `.npz`, with the protocol's
//!   operations (first N trajectories, thinning, train/validation split).
//! - [`npz`]: the small `.npz` reader and writer behind it.
//! - [`evaluate`] and [`scaled_score`]: the protocol's scoring (50 deterministic episodes on
//!   held-out seeds; expert = 1, random = 0), and [`PolicySnapshot`], a policy with its
//!   observation statistics, as experts are saved.
//! - [`Learner`]: the one trait of BC, GCL, GAIL and EB-GAIL; [`Adversarial`]: the loop the
//!   last three share, around their [`RewardModel`], built from a [`RewardModelConfig`] by
//!   [`adversarial_learner`].

mod adversarial;
mod demonstrations;
mod evaluation;
mod expert;
mod learner;
pub mod npz;
mod reward_network;

pub use adversarial::{
    AbsorbingWeight, Adversarial, AdversarialConfig, DemoLogProb, InputNormalization, RewardBatch,
    RewardForm, RewardMaps, RewardModel, Triples, absorbing_pairs_matrix, absorbing_state_value,
    pairs_matrix,
};
pub use demonstrations::{ACTION_LIMIT, DemoError, Demonstrations, Pairs};
pub use evaluation::{
    EVALUATION_EPISODES, EVALUATION_SEED, Episode, EvalStats, PolicySnapshot, evaluate,
    evaluate_random, run_episode, run_episode_with, scaled_score,
};
pub use expert::{Expert, ExpertError, ExpertMeta, ReturnSummary, TrainingRecord};
pub use learner::{
    IterationReport, Learner, LearnerContext, LearnerError, RewardModelStats, SupervisedStats,
    TimeSpent,
};
pub use reward_network::{RewardModelConfig, adversarial_learner, check_network, reward_network};

use std::path::Path;

/// Writes `bytes` to `path` through a temporary sibling and a rename, so that readers (and a
/// rerun after a kill) only ever see a complete file.
///
/// The temporary name is unique to the writing process and call (`NAME.PID-K.tmp`), so that
/// several processes writing into one directory (two sweeps, or the shards of one on a shared
/// file system) never write into each other's temporary file; a failed write removes its own.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static WRITES: AtomicU64 = AtomicU64::new(0);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(
        ".{}-{}.tmp",
        std::process::id(),
        WRITES.fetch_add(1, Ordering::Relaxed)
    ));
    let written = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}
