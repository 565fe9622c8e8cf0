//! Expert generation: how `experts/<task>/` (`policy.json`, `demos.npz`, `meta.json`) is made,
//! and how more demonstrations than the committed ones are recorded from it.
//!
//! ```text
//! recipe(task)                      // budget, selection, demonstrations, criterion, TRPO
//! if envs::teacher(task) has one:   // a model-based controller (today the acrobot's)
//!     student = distill(teacher)    // DAgger with a BC student
//!     solved? -> finish(student)
//!     else TRPO starts from the student
//! repeat TRPO on the true reward, checkpointing every iteration:
//!     every `eval_every` iterations: select(policy) against the criterion, keep the best
//!     stop after `stop_after_solved_streak` solved evaluations in a row
//! finish(best): evaluate, measure the random policy, record_demos with rejection, write files
//! ```
//! [`train_expert`] runs it (`compare expert --task NAME` is a thin command line over it);
//! [`demonstrations`] extends a committed expert's demonstrations with the same seeds and
//! rejection. The learners never see this crate: they read the files through
//! [`imitation::Expert`].
//!
//! **Why DAgger is here and not beside the compared learners.** DAgger (Ross, Gordon and
//! Bagnell 2011) is an imitation learner, but an *interactive* one: it asks a teacher for the
//! action at every state its student visits. The comparison gives every learner the same fixed
//! demonstrations file and no oracle (the paper's setting, and what
//! [`imitation::LearnerContext`] holds), so DAgger cannot be one of the compared learners
//! without changing the protocol. Here it is one way of making an expert: its student goes
//! through the same [`Recipe`], selection and criterion as a TRPO expert, may be fine-tuned by
//! TRPO, and is written like one. Its learning step is the BC learner itself (`bc::fit`), so
//! what lives here is only the data-aggregation loop and the teacher's labelling. Were DAgger
//! ever compared (with the teacher as its oracle), it would become an `imitation::Learner` in
//! `baselines/`, and this crate would call it.

mod checkpoint;
mod dagger;
mod demos;
mod recipe;
mod select;
mod train;

use std::path::{Path, PathBuf};

pub use dagger::{DaggerConfig, Distilled, distill};
pub use demos::{DEMO_SEED, demonstrations};
pub use recipe::{Recipe, recipe};
pub use train::{TrainOptions, train_expert};

/// The default `experts/` directory: the workspace's, wherever the binary is run from.
pub fn default_experts_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experts")
}

/// The mean of `xs`, NaN when there are none (an evaluation of no episodes has no mean).
fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// The file mutations of imitation's loader properties (one file, two crates).
#[cfg(test)]
#[path = "../../imitation/tests/common/mutations.rs"]
mod mutations;
