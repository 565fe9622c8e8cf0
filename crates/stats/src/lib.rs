//! Interval estimates for comparing learners over few seeds, after Agarwal et al. 2021, "Deep
//! reinforcement learning at the edge of the statistical precipice" (NeurIPS), as implemented by
//! the Python library `rliable`.
//!
//! With 5 seeds, "mean ± std" cannot support "A beats B": the spread of 5 runs says little about
//! where the mean of the next 5 would fall, and one outlier seed moves the mean. The paper
//! recommends instead:
//! - the interquartile mean ([`iqm`], [`aggregate_iqm`]): the mean of the middle 50% of all runs
//!   across tasks, robust to outlier seeds yet less noisy than the median;
//! - the probability of improvement ([`probability_of_improvement`]): the chance that a run of X
//!   beats a run of Y on the same task, averaged over tasks;
//! - stratified bootstrap confidence intervals for both ([`Bootstrap`]): runs are resampled within
//!   each task, never across, so the interval reflects the uncertainty of having few seeds on a
//!   fixed set of tasks.
//!
//! Scores come as [`Strata`]: one `Vec` per task (or per (task, dataset size) cell), each holding
//! one score per run. Unlike rliable's `runs x tasks` matrix, tasks may have different numbers of
//! runs.

mod bootstrap;
mod error;
mod point;

pub use bootstrap::{Bootstrap, Interval};
pub use error::StatsError;
pub use point::{aggregate_iqm, iqm, percentile, probability_of_improvement};

/// Scores of one learner: one `Vec` per stratum (a task, or a (task, dataset size) cell), each
/// holding one score per run (seed). Strata may have different lengths; the checked functions
/// ([`Bootstrap`]'s) require each to hold at least one score.
pub type Strata = [Vec<f64>];
