//! A run's state while it trains, saved every few minutes beside its run file
//! (`runs/LEARNER-seedK.checkpoint`), so that a run killed in flight (a job's wall-time limit,
//! a machine switched off) resumes where it was last saved instead of from the start, and ends
//! with the numbers it would have had if never stopped, to the bit: the learner saves
//! everything its training changes ([`imitation::Learner::checkpoint`]), and its environments
//! are rebuilt by replaying each copy's current episode ([`envs::VecEnv::state`]).
//!
//! A checkpoint resumes only the run it was saved from: the same expert files, task, dataset
//! size, learner, seed, settings that shape a run and learner config, as a run file must match
//! to be reused. One that does not (a default changed since, a broken file) is reported and
//! the run starts from the beginning, overwriting it. The file is removed once the run file is
//! written, and never committed (`.gitignore`).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;

use crate::diagnostics::Diagnostics;

/// More steps than any run takes; a larger count is damage.
const MAX_ENV_STEPS: u64 = 1 << 53;

/// The checkpoint format this build writes and resumes from.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// The checkpoint file of the run whose run file is `run_path` (`ebgail-seed3.json` ->
/// `ebgail-seed3.checkpoint`): not a `.json`, so that nothing reading run files takes it for
/// one.
pub fn path_of(run_path: &Path) -> PathBuf {
    run_path.with_extension("checkpoint")
}

/// A run's own progress, which its run file is made from: steps, curve, statistics and time
/// so far. The times are those of every process that trained the run up to this one.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Progress {
    /// Environment steps trained.
    pub env_steps: u64,
    /// Iterations trained.
    pub iterations: usize,
    /// The learning curve.
    pub curve: Vec<(u64, f64)>,
    /// Every iteration's statistics.
    pub diagnostics: Diagnostics,
    /// Seconds spent evaluating (the curve's points).
    pub evaluation_seconds: f64,
    /// Wall seconds.
    pub wall_seconds: f64,
    /// CPU seconds.
    pub cpu_seconds: f64,
    /// The iterations at which the run resumed from a checkpoint, in order.
    pub resumed_at: Vec<usize>,
}

/// How far a run had got when it was saved: the harness's side ([`Progress`]) and the
/// learner's, which only the learner reads.
#[derive(Serialize, Deserialize)]
pub struct RunCheckpoint {
    /// [`CHECKPOINT_FORMAT`] of the build that wrote it.
    pub format: u32,
    /// What the run is (`PlannedRun::checkpoint_identity` of the plan).
    pub identity: String,
    /// The run's progress when saved.
    pub progress: Progress,
    /// [`imitation::Learner::checkpoint`], kept as the text the learner wrote.
    pub learner: Box<RawValue>,
}

/// The environment steps a checkpoint at `path` was saved at, if there is one that reads as a
/// checkpoint (whichever run it is of): what is left of a run to resume is priced by it.
pub fn saved_steps(path: &Path) -> Option<u64> {
    #[derive(Deserialize)]
    struct Steps {
        env_steps: u64,
    }
    #[derive(Deserialize)]
    struct Saved {
        progress: Steps,
    }
    let bytes = std::fs::read(path).ok()?;
    let saved: Saved = serde_json::from_slice(&bytes).ok()?;
    Some(saved.progress.env_steps)
}

/// The checkpoint at `path` for the run of `identity`, if there is one.
///
/// # Errors
/// Why it cannot resume this run, naming the file (to print before starting afresh): it
/// cannot be read, is not a checkpoint of this format, is another run's, or holds a count,
/// time, curve or diagnostics out of line. The learner's part is checked by the learner.
pub fn read(path: &Path, identity: &str) -> Result<Option<RunCheckpoint>, String> {
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: cannot read it: {e}", path.display())),
    };
    let checkpoint: RunCheckpoint = serde_json::from_slice(&bytes).map_err(|e| {
        format!(
            "{}: not a checkpoint this build reads (damaged, or written by another version of compare): {e}",
            path.display()
        )
    })?;
    let progress = &checkpoint.progress;
    if checkpoint.format != CHECKPOINT_FORMAT {
        return Err(format!(
            "{}: checkpoint format {}, this build resumes format {CHECKPOINT_FORMAT}",
            path.display(),
            checkpoint.format
        ));
    }
    if progress.env_steps > MAX_ENV_STEPS {
        return Err(format!(
            "{}: {} environment steps, more than any run takes (2^53)",
            path.display(),
            progress.env_steps
        ));
    }
    if checkpoint.identity != identity {
        return Err(format!(
            "{}: saved from another run (other expert files, settings or learner config)",
            path.display()
        ));
    }
    let times = [
        progress.evaluation_seconds,
        progress.wall_seconds,
        progress.cpu_seconds,
    ];
    if times.iter().any(|t| !(0.0..1e12).contains(t)) {
        return Err(format!(
            "{}: a time out of range: {times:?}",
            path.display()
        ));
    }
    let resumed_in_order = progress.resumed_at.windows(2).all(|w| w[0] < w[1])
        && progress
            .resumed_at
            .last()
            .is_none_or(|&last| last <= progress.iterations);
    if !resumed_in_order {
        return Err(format!(
            "{}: resumptions at {:?} of a run at iteration {}",
            path.display(),
            progress.resumed_at,
            progress.iterations
        ));
    }
    progress
        .diagnostics
        .check(progress.iterations, progress.env_steps)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let curve_in_order = progress.curve.windows(2).all(|w| w[0].0 <= w[1].0)
        && progress
            .curve
            .iter()
            .all(|&(steps, score)| steps <= progress.env_steps && score.is_finite());
    if !curve_in_order {
        return Err(format!(
            "{}: a curve point out of order or past the run's {} steps",
            path.display(),
            progress.env_steps
        ));
    }
    Ok(Some(checkpoint))
}
