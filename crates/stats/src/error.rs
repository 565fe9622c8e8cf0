//! Why an interval could not be estimated.

/// Why an interval could not be estimated: the scores or the bootstrap settings are unusable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// A learner has no strata at all.
    #[error("the scores of {learner} have no strata; pass one Vec of run scores per task")]
    NoStrata {
        /// Which argument: `"scores"`, `"x"` or `"y"`.
        learner: &'static str,
    },
    /// A stratum holds no run, so it cannot be resampled.
    #[error("stratum {stratum} of {learner} has no runs; drop it or add its runs")]
    EmptyStratum {
        /// Which argument: `"scores"`, `"x"` or `"y"`.
        learner: &'static str,
        /// Index of the stratum.
        stratum: usize,
    },
    /// A score is NaN or infinite (a diverged or unfinished run, most likely).
    #[error("score {value} at stratum {stratum}, run {run} of {learner} is not a finite number")]
    NotFinite {
        /// Which argument: `"scores"`, `"x"` or `"y"`.
        learner: &'static str,
        /// Index of the stratum.
        stratum: usize,
        /// Index of the run within the stratum.
        run: usize,
        /// The offending value (NaN or ±inf).
        value: f64,
    },
    /// The two learners compared were not scored on the same number of strata.
    #[error("x has {x} strata but y has {y}; compare the learners on the same tasks")]
    StrataMismatch {
        /// Number of strata of x.
        x: usize,
        /// Number of strata of y.
        y: usize,
    },
    /// The statistic returned NaN, on the original data or on a resample.
    #[error("the statistic returned NaN{}", match .resample {
        Some(i) => format!(" on resample {i}"),
        None => " on the original data".to_owned(),
    })]
    NaNStatistic {
        /// The resample it happened on, `None` for the original data.
        resample: Option<usize>,
    },
    /// `Bootstrap::resamples` is zero.
    #[error("Bootstrap::resamples is 0; use at least a few thousand (rliable's default is 50000)")]
    NoResamples,
    /// `Bootstrap::confidence` is not strictly between 0 and 1.
    #[error("Bootstrap::confidence is {0}; it must lie strictly between 0 and 1 (e.g. 0.95)")]
    Confidence(f64),
}
