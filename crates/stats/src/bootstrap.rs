//! Stratified bootstrap confidence intervals, rliable's `library.get_interval_estimates` with
//! the percentile method.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::point::{aggregate_iqm_with, percentile, probability_of_improvement};
use crate::{StatsError, Strata};

/// A point estimate with its confidence interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The statistic on the original data.
    pub point: f64,
    /// Lower bound: the `(1 - confidence) / 2` percentile of the statistic over the resamples.
    pub lo: f64,
    /// Upper bound: the `(1 + confidence) / 2` percentile of the statistic over the resamples.
    pub hi: f64,
}

/// Settings of a stratified bootstrap: how many resamples, the interval's coverage, the seed.
///
/// Every resample draws, within each stratum independently, as many runs as the stratum has,
/// with replacement (rliable's `StratifiedBootstrap`, with `task_bootstrap=False`); strata are
/// never mixed, so the interval is the uncertainty due to the runs on a fixed set of tasks. The
/// interval is the percentile one (arch's `conf_int(method='percentile')`, numpy's linear
/// percentiles), as in rliable's `get_interval_estimates(..., method='percentile')`.
///
/// The same settings on the same scores give bitwise the same intervals. The draws come from
/// [`Pcg64Mcg`], so they differ from rliable's numpy stream: intervals agree with rliable's up to
/// Monte Carlo noise, not bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bootstrap {
    /// Number of resamples. Default 10 000: on 5 runs x 3 tasks the endpoints of a 95% interval
    /// then move by 1-3% of its width between seeds. rliable defaults to 50 000.
    pub resamples: usize,
    /// Coverage of the two-sided interval, strictly between 0 and 1. Default 0.95.
    pub confidence: f64,
    /// Seed of the resampling generator. Default 0.
    pub seed: u64,
}

impl Default for Bootstrap {
    fn default() -> Self {
        Self {
            resamples: 10_000,
            confidence: 0.95,
            seed: 0,
        }
    }
}

impl Bootstrap {
    /// Stratified bootstrap interval of `statistic` over one learner's `strata`.
    ///
    /// `point` is `statistic(strata)`; `lo` and `hi` are the percentiles of `statistic` over
    /// `resamples` stratified resamples (`np.percentile(..., [2.5, 97.5])` at 95%). The resample
    /// handed to `statistic` has the shape of `strata` and is one buffer reused throughout, so
    /// this allocates nothing per resample beyond what `statistic` does.
    ///
    /// Cost: `resamples x` (total runs) random draws, plus `resamples` calls of `statistic`.
    ///
    /// # Errors
    /// No strata, an empty stratum, a NaN or infinite score, invalid settings, or `statistic`
    /// returning NaN.
    pub fn interval(
        &self,
        strata: &Strata,
        mut statistic: impl FnMut(&Strata) -> f64,
    ) -> Result<Interval, StatsError> {
        self.check()?;
        check_scores("scores", strata)?;
        let point = statistic(strata);
        let mut rng = Pcg64Mcg::seed_from_u64(self.seed);
        let mut resample = strata.to_vec();
        let mut values = Vec::with_capacity(self.resamples);
        for _ in 0..self.resamples {
            resample_into(&mut rng, strata, &mut resample);
            values.push(statistic(&resample));
        }
        self.percentile_interval(point, values)
    }

    /// Aggregate IQM ([`aggregate_iqm`](crate::aggregate_iqm)) with its stratified bootstrap
    /// interval: rliable's `get_interval_estimates(scores, metrics.aggregate_iqm)`.
    ///
    /// Cost: `resamples x N log N` for `N` runs in total (each resample is sorted).
    ///
    /// # Errors
    /// As [`Bootstrap::interval`].
    pub fn iqm(&self, strata: &Strata) -> Result<Interval, StatsError> {
        let mut scratch = Vec::new();
        self.interval(strata, |resample| {
            aggregate_iqm_with(resample, &mut scratch)
        })
    }

    /// Probability of improvement of X over Y
    /// ([`probability_of_improvement`](crate::probability_of_improvement)) with its interval:
    /// x's and y's runs are resampled independently, each within its own strata (rliable's
    /// `StratifiedIndependentBootstrap`, as in `get_interval_estimates({..: [x, y]},
    /// metrics.probability_of_improvement)`). x and y may have different numbers of runs.
    ///
    /// Cost: `resamples x sum over strata of (runs of x) (runs of y)` comparisons.
    ///
    /// # Errors
    /// As [`Bootstrap::interval`], for either learner, or x and y having different numbers of
    /// strata.
    pub fn probability_of_improvement(
        &self,
        x: &Strata,
        y: &Strata,
    ) -> Result<Interval, StatsError> {
        self.check()?;
        check_scores("x", x)?;
        check_scores("y", y)?;
        if x.len() != y.len() {
            return Err(StatsError::StrataMismatch {
                x: x.len(),
                y: y.len(),
            });
        }
        let point = probability_of_improvement(x, y);
        let mut rng = Pcg64Mcg::seed_from_u64(self.seed);
        let (mut x_resample, mut y_resample) = (x.to_vec(), y.to_vec());
        let mut values = Vec::with_capacity(self.resamples);
        for _ in 0..self.resamples {
            resample_into(&mut rng, x, &mut x_resample);
            resample_into(&mut rng, y, &mut y_resample);
            values.push(probability_of_improvement(&x_resample, &y_resample));
        }
        self.percentile_interval(point, values)
    }

    fn check(&self) -> Result<(), StatsError> {
        if self.resamples == 0 {
            return Err(StatsError::NoResamples);
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(StatsError::Confidence(self.confidence));
        }
        Ok(())
    }

    /// The percentile interval around `point` from the statistic's values over the resamples,
    /// as arch's two-sided `conf_int(method='percentile')`: percentiles `100 alpha` and
    /// `100 (1 - alpha)` with `alpha = (1 - confidence) / 2`.
    fn percentile_interval(
        &self,
        point: f64,
        mut values: Vec<f64>,
    ) -> Result<Interval, StatsError> {
        if point.is_nan() {
            return Err(StatsError::NaNStatistic { resample: None });
        }
        if let Some(i) = values.iter().position(|v| v.is_nan()) {
            return Err(StatsError::NaNStatistic { resample: Some(i) });
        }
        values.sort_unstable_by(f64::total_cmp);
        let alpha = (1.0 - self.confidence) / 2.0;
        let at =
            |q: f64| percentile(&values, q).expect("resamples >= 1 and 0 < q < 100 were checked");
        Ok(Interval {
            point,
            lo: at(100.0 * alpha),
            hi: at(100.0 * (1.0 - alpha)),
        })
    }
}

/// Fills `resample` (shaped like `source`) with a stratified resample of `source`: each stratum's
/// runs drawn uniformly with replacement from that stratum only.
fn resample_into(rng: &mut Pcg64Mcg, source: &Strata, resample: &mut [Vec<f64>]) {
    for (from, to) in source.iter().zip(resample) {
        for slot in to.iter_mut() {
            *slot = from[rng.random_range(0..from.len())];
        }
    }
}

/// Rejects scores the bootstrap cannot use, naming the first culprit.
fn check_scores(learner: &'static str, strata: &Strata) -> Result<(), StatsError> {
    if strata.is_empty() {
        return Err(StatsError::NoStrata { learner });
    }
    for (stratum, runs) in strata.iter().enumerate() {
        if runs.is_empty() {
            return Err(StatsError::EmptyStratum { learner, stratum });
        }
        if let Some((run, &value)) = runs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StatsError::NotFinite {
                learner,
                stratum,
                run,
                value,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aggregate_iqm;

    /// Roughly standard normal scores (Irwin-Hall: the sum of 12 uniforms, minus 6).
    fn normal_scores(rng: &mut Pcg64Mcg, n: usize) -> Vec<f64> {
        (0..n)
            .map(|_| (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0)
            .collect()
    }

    fn mean_of_all(strata: &Strata) -> f64 {
        let n: usize = strata.iter().map(Vec::len).sum();
        strata.iter().flatten().sum::<f64>() / n as f64
    }

    #[test]
    fn every_x_above_every_y_gives_probability_one_with_interval_one_one() {
        let x = vec![vec![5.0, 6.0, 7.0], vec![1.0, 1.5]];
        let y = vec![vec![1.0, 2.0, 4.9], vec![0.0, 0.2, 0.9, 0.5]];
        let p = Bootstrap::default()
            .probability_of_improvement(&x, &y)
            .unwrap();
        assert_eq!(
            p,
            Interval {
                point: 1.0,
                lo: 1.0,
                hi: 1.0
            }
        );
        let q = Bootstrap::default()
            .probability_of_improvement(&y, &x)
            .unwrap();
        assert_eq!(
            q,
            Interval {
                point: 0.0,
                lo: 0.0,
                hi: 0.0
            }
        );
    }

    #[test]
    fn constant_scores_give_a_zero_width_interval_at_the_constant() {
        let strata = vec![vec![0.7; 5], vec![0.7; 3]];
        let iqm = Bootstrap::default().iqm(&strata).unwrap();
        assert_eq!(
            iqm,
            Interval {
                point: 0.7,
                lo: 0.7,
                hi: 0.7
            }
        );
        let p = Bootstrap::default()
            .probability_of_improvement(&strata, &strata)
            .unwrap();
        assert_eq!(
            p,
            Interval {
                point: 0.5,
                lo: 0.5,
                hi: 0.5
            }
        );
    }

    #[test]
    fn iqm_interval_contains_the_point_and_shrinks_like_one_over_sqrt_n() {
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        let bootstrap = Bootstrap {
            resamples: 4_000,
            ..Bootstrap::default()
        };
        let small = bootstrap.iqm(&[normal_scores(&mut rng, 10)]).unwrap();
        let large = bootstrap.iqm(&[normal_scores(&mut rng, 1000)]).unwrap();
        for ci in [small, large] {
            assert!(ci.lo < ci.point && ci.point < ci.hi, "{ci:?}");
        }
        // sqrt(1000 / 10) = 10; the band allows for the noise of a 10-run interval.
        let ratio = (small.hi - small.lo) / (large.hi - large.lo);
        assert!(
            (5.0..20.0).contains(&ratio),
            "width ratio {ratio}, expected about 10"
        );
        // The large sample's interval is about the true IQM of N(0, 1), 0.
        assert!(large.lo < 0.0 && 0.0 < large.hi, "{large:?}");
    }

    #[test]
    fn stratified_resamples_never_mix_strata() {
        // Each resample holds 4 runs of stratum A (all 0) and 4 of B (all 1): its mean is 0.5.
        let strata = vec![vec![0.0; 4], vec![1.0; 4]];
        let ci = Bootstrap::default().interval(&strata, mean_of_all).unwrap();
        assert_eq!(
            ci,
            Interval {
                point: 0.5,
                lo: 0.5,
                hi: 0.5
            }
        );
        // Pooled into one stratum, resamples mix 0s and 1s freely and the mean varies.
        let pooled = vec![strata.concat()];
        let ci = Bootstrap::default().interval(&pooled, mean_of_all).unwrap();
        assert_eq!(ci.point, 0.5);
        assert!(ci.lo <= 0.25 && ci.hi >= 0.75, "{ci:?}");
    }

    #[test]
    fn the_interval_is_at_the_requested_percentiles() {
        // Mean of 2 runs resampled from [0, 1]: 0, 1/2 and 1 with probabilities 1/4, 1/2, 1/4.
        // The 2.5% and 97.5% percentiles are 0 and 1; the 30% and 70% ones (confidence 0.4)
        // are both 1/2.
        let strata = vec![vec![0.0, 1.0]];
        let wide = Bootstrap::default().interval(&strata, mean_of_all).unwrap();
        assert_eq!(
            wide,
            Interval {
                point: 0.5,
                lo: 0.0,
                hi: 1.0
            }
        );
        let narrow = Bootstrap {
            confidence: 0.4,
            ..Bootstrap::default()
        };
        let narrow = narrow.interval(&strata, mean_of_all).unwrap();
        assert_eq!(
            narrow,
            Interval {
                point: 0.5,
                lo: 0.5,
                hi: 0.5
            }
        );
    }

    #[test]
    fn same_seed_gives_bitwise_identical_intervals() {
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        let x = vec![normal_scores(&mut rng, 5), normal_scores(&mut rng, 7)];
        let y = vec![normal_scores(&mut rng, 5), normal_scores(&mut rng, 3)];
        let run = |seed| {
            let bootstrap = Bootstrap {
                resamples: 2_000,
                seed,
                ..Bootstrap::default()
            };
            let a = bootstrap.iqm(&x).unwrap();
            let p = bootstrap.probability_of_improvement(&x, &y).unwrap();
            [a.point, a.lo, a.hi, p.point, p.lo, p.hi].map(f64::to_bits)
        };
        assert_eq!(run(1), run(1));
        assert_ne!(run(1), run(2), "the seed must drive the resampling");
        assert_eq!(
            Bootstrap::default().iqm(&x).unwrap().point,
            aggregate_iqm(&x)
        );
    }

    #[test]
    fn unusable_input_is_an_error_naming_it() {
        let b = Bootstrap::default();
        let ok = vec![vec![1.0, 2.0]];
        assert_eq!(b.iqm(&[]), Err(StatsError::NoStrata { learner: "scores" }));
        assert_eq!(
            b.iqm(&[vec![1.0], vec![]]),
            Err(StatsError::EmptyStratum {
                learner: "scores",
                stratum: 1
            })
        );
        let err = b
            .probability_of_improvement(&ok, &[vec![1.0, 3.0, f64::NAN]])
            .unwrap_err();
        assert!(
            matches!(err, StatsError::NotFinite { learner: "y", stratum: 0, run: 2, value }
                if value.is_nan()),
            "{err:?}"
        );
        assert_eq!(
            err.to_string(),
            "score NaN at stratum 0, run 2 of y is not a finite number"
        );
        assert_eq!(
            b.probability_of_improvement(&ok, &[vec![1.0], vec![2.0]]),
            Err(StatsError::StrataMismatch { x: 1, y: 2 })
        );
        assert_eq!(
            Bootstrap { resamples: 0, ..b }.iqm(&ok),
            Err(StatsError::NoResamples)
        );
        assert_eq!(
            Bootstrap {
                confidence: 1.0,
                ..b
            }
            .iqm(&ok),
            Err(StatsError::Confidence(1.0))
        );
        // The statistic is called on the data first, then on resamples 0, 1, 2, ...
        let mut calls = 0;
        let nan_on_resample_2 = |_: &Strata| {
            calls += 1;
            if calls == 4 { f64::NAN } else { 0.0 }
        };
        assert_eq!(
            b.interval(&ok, nan_on_resample_2),
            Err(StatsError::NaNStatistic { resample: Some(2) })
        );
        assert_eq!(
            b.interval(&ok, |_| f64::NAN),
            Err(StatsError::NaNStatistic { resample: None })
        );
    }
}
