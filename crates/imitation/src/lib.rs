//! The shared imitation-learning core of ebgail-rs.
//!
//! - [`Demonstrations`]: expert trajectories in a numpy-readable `.npz`, with the protocol's
//!   operations (first N trajectories, thinning, train/validation split).
//! - [`npz`]: the small `.npz` reader and writer behind it.
//! - [`evaluate`] and [`scaled_score`]: the protocol's scoring (50 deterministic episodes on
//!   held-out seeds; expert = 1, random = 0), and [`PolicySnapshot`], a policy with its
//!   observation statistics, as experts are saved.

mod demonstrations;
mod evaluation;
mod expert;
pub mod npz;

pub use demonstrations::{DemoError, Demonstrations, Pairs};
pub use evaluation::{
    ActionMode, EVALUATION_EPISODES, EVALUATION_SEED, Episode, EvalStats, PolicySnapshot, evaluate,
    evaluate_random, run_episode, scaled_score,
};
pub use expert::{Expert, ExpertError, ExpertMeta, ReturnSummary, TrainingRecord};

use std::path::Path;

/// Writes `bytes` to `path` through a temporary sibling and a rename, so that readers (and a
/// rerun after a kill) only ever see a complete file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
