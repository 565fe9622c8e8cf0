//! Point estimates: the interquartile mean, the probability of improvement, and numpy's
//! percentile.
//!
//! These functions take any data and never panic; on input they cannot summarise (no scores, an
//! empty stratum, strata counts that differ) they return NaN, as numpy and scipy do. The
//! [`Bootstrap`](crate::Bootstrap) methods check their input and return a
//! [`StatsError`](crate::StatsError) instead.

use crate::Strata;

/// Interquartile mean: the mean of the middle 50% of `scores`, robust to outlier runs.
///
/// Exactly `scipy.stats.trim_mean(scores, proportiontocut=0.25)`: sort, cut `floor(n / 4)`
/// scores from each end, average the rest. With fewer than 4 scores nothing is cut and this is
/// the plain mean. NaN when `scores` is empty.
pub fn iqm(scores: &[f64]) -> f64 {
    let mut sorted = scores.to_vec();
    iqm_of_scratch(&mut sorted)
}

/// IQM over all runs of all strata, rliable's `metrics.aggregate_iqm`
/// (`scipy.stats.trim_mean(scores, proportiontocut=0.25, axis=None)`): the strata are flattened,
/// not averaged, so a stratum with more runs weighs more. NaN when there are no scores.
pub fn aggregate_iqm(strata: &Strata) -> f64 {
    let mut scratch = Vec::new();
    aggregate_iqm_with(strata, &mut scratch)
}

/// [`aggregate_iqm`] using `scratch` for the flattened scores, so that a bootstrap loop calling
/// it allocates nothing once `scratch` has grown.
pub(crate) fn aggregate_iqm_with(strata: &Strata, scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    for stratum in strata {
        scratch.extend_from_slice(stratum);
    }
    iqm_of_scratch(scratch)
}

/// Sorts `scores` in place and returns their IQM.
fn iqm_of_scratch(scores: &mut [f64]) -> f64 {
    scores.sort_unstable_by(f64::total_cmp);
    let cut = scores.len() / 4; // int(0.25 * n) in scipy, exact for every n
    mean(&scores[cut..scores.len() - cut])
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Probability that a run of X beats a run of Y, averaged over strata: rliable's
/// `metrics.probability_of_improvement`.
///
/// Within stratum m, `P(X_m > Y_m)` counts all pairs `(x_i, y_j)`: 1 when `x_i > y_j`, 1/2 for a
/// tie, divided by the number of pairs. This is the Mann-Whitney U statistic of x over `m n`,
/// which is what rliable computes with `scipy.stats.mannwhitneyu(x, y, alternative='greater')`.
/// Hence `P(X > Y) + P(Y > X) = 1`, and identical scores give 1/2. NaN when the strata counts
/// differ, there are no strata, or a stratum is empty.
pub fn probability_of_improvement(x: &Strata, y: &Strata) -> f64 {
    if x.len() != y.len() {
        return f64::NAN;
    }
    let total: f64 = x
        .iter()
        .zip(y)
        .map(|(x, y)| improvement_in_stratum(x, y))
        .sum();
    total / x.len() as f64
}

/// `P(X > Y)` within one stratum, over all `x.len() * y.len()` pairs, ties counting 1/2.
pub(crate) fn improvement_in_stratum(x: &[f64], y: &[f64]) -> f64 {
    let mut wins = 0.0;
    for &xi in x {
        for &yj in y {
            if xi > yj {
                wins += 1.0;
            } else if xi == yj {
                wins += 0.5;
            }
        }
    }
    wins / (x.len() * y.len()) as f64
}

/// The `q`-th percentile (`0 <= q <= 100`) of `sorted`, which must be sorted ascending: numpy's
/// `np.percentile(a, q)` with its default `method='linear'`.
///
/// The virtual index is `h = (n - 1) q / 100`; the result interpolates linearly between
/// `sorted[floor(h)]` and the next score, in numpy's form (from the upper neighbour when the
/// weight is at least 1/2) so that it matches numpy to the last bit on typical inputs. `None` when
/// `sorted` is empty or `q` is outside `[0, 100]`.
pub fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() || !(0.0..=100.0).contains(&q) {
        return None;
    }
    let last = sorted.len() - 1;
    let h = last as f64 * (q / 100.0);
    let below = h.floor();
    let i = below as usize;
    if i >= last {
        return Some(sorted[last]);
    }
    let (a, b, t) = (sorted[i], sorted[i + 1], h - below);
    let gap = b - a;
    Some(if t >= 0.5 {
        b - gap * (1.0 - t)
    } else {
        a + gap * t
    })
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    use super::*;

    #[test]
    fn iqm_of_one_to_eight_is_the_mean_of_three_to_six() {
        let scores = [8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0];
        assert_eq!(iqm(&scores), 4.5); // floor(8 / 4) = 2 cut per end: mean(3, 4, 5, 6)
    }

    #[test]
    fn iqm_cuts_floor_of_a_quarter_from_each_end() {
        // n = 5 cuts 1 per end: mean(2, 3, 4), whatever the outliers.
        assert_eq!(iqm(&[100.0, 2.0, 3.0, 4.0, -50.0]), 3.0);
        // n = 10 cuts 2 per end: mean(3..=8) = 5.5, the outliers 1000 and 2000 gone.
        let ten = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 1000.0, 2000.0];
        assert_eq!(iqm(&ten), (3.0 + 4.0 + 5.0 + 6.0 + 7.0 + 8.0) / 6.0);
        // n = 4 cuts 1 per end: mean(2, 3).
        assert_eq!(iqm(&[1.0, 2.0, 3.0, 10.0]), 2.5);
    }

    #[test]
    fn iqm_of_up_to_three_scores_is_the_plain_mean() {
        assert_eq!(iqm(&[7.0]), 7.0);
        assert_eq!(iqm(&[1.0, 4.0]), 2.5);
        assert_eq!(iqm(&[1.0, 2.0, 9.0]), 4.0); // floor(0.75) = 0: nothing cut
        assert!(iqm(&[]).is_nan());
    }

    #[test]
    fn aggregate_iqm_flattens_the_strata() {
        // Flattened: 1..=8, IQM 4.5. Averaging per-stratum IQMs would give (2 + 6.5) / 2 = 4.25.
        let strata = vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0, 7.0, 8.0]];
        assert_eq!(aggregate_iqm(&strata), 4.5);
    }

    #[test]
    fn probability_of_improvement_counts_ties_as_half() {
        // x = [1, 2, 3] vs y = [2, 2]: pairs (1,2)(1,2) lose, (2,2)(2,2) tie, (3,2)(3,2) win:
        // (0 + 0 + 0.5 + 0.5 + 1 + 1) / 6 = 1/2.
        let x = vec![vec![1.0, 2.0, 3.0]];
        let y = vec![vec![2.0, 2.0]];
        assert_eq!(probability_of_improvement(&x, &y), 0.5);
        // x = [3, 4] vs y = [1, 3, 5]: 3 beats 1, ties 3, loses to 5 (1.5); 4 beats 1 and 3 (2):
        // 3.5 / 6.
        let x = vec![vec![3.0, 4.0]];
        let y = vec![vec![1.0, 3.0, 5.0]];
        assert_eq!(probability_of_improvement(&x, &y), 3.5 / 6.0);
    }

    #[test]
    fn probability_of_improvement_averages_strata_unweighted() {
        // Stratum 0: 3.5 / 6 as above. Stratum 1: one run each, x wins: 1. Mean: (7/12 + 1) / 2.
        let x = vec![vec![3.0, 4.0], vec![10.0]];
        let y = vec![vec![1.0, 3.0, 5.0], vec![0.0]];
        assert_eq!(probability_of_improvement(&x, &y), (3.5 / 6.0 + 1.0) / 2.0);
        assert!((probability_of_improvement(&x, &y) - 19.0 / 24.0).abs() < 1e-15);
        // Mismatched strata counts cannot be compared.
        assert!(probability_of_improvement(&x, &y[..1]).is_nan());
    }

    #[test]
    fn probability_of_x_over_y_and_y_over_x_sum_to_one() {
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        for _ in 0..200 {
            let strata = rng.random_range(1..4);
            // Small integers so that ties are frequent.
            let draw = |rng: &mut Pcg64Mcg| -> Vec<Vec<f64>> {
                (0..strata)
                    .map(|_| {
                        let runs = rng.random_range(1..7);
                        (0..runs)
                            .map(|_| f64::from(rng.random_range(0..4u8)))
                            .collect()
                    })
                    .collect()
            };
            let (x, y) = (draw(&mut rng), draw(&mut rng));
            let sum = probability_of_improvement(&x, &y) + probability_of_improvement(&y, &x);
            assert!(
                (sum - 1.0).abs() < 1e-12,
                "P(X>Y) + P(Y>X) = {sum} for {x:?} vs {y:?}"
            );
            assert_eq!(probability_of_improvement(&x, &x), 0.5);
        }
    }

    #[test]
    fn percentile_matches_numpy_linear_interpolation() {
        // Values from numpy 2.4: np.percentile([1, 2, 3, 4], [2.5, 50, 97.5, 0, 100]).
        let a = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&a, 2.5), Some(1.075)); // h = 3 * 0.025 = 0.075
        assert_eq!(percentile(&a, 50.0), Some(2.5));
        assert_eq!(percentile(&a, 97.5), Some(3.925)); // h = 2.925, from the upper neighbour
        assert_eq!(percentile(&a, 0.0), Some(1.0));
        assert_eq!(percentile(&a, 100.0), Some(4.0));
        // np.percentile([0, 10], 30) = 3; one value is every percentile.
        assert_eq!(percentile(&[0.0, 10.0], 30.0), Some(3.0));
        assert_eq!(percentile(&[5.0], 2.5), Some(5.0));
        assert_eq!(percentile(&[], 50.0), None);
        assert_eq!(percentile(&a, 101.0), None);
        assert_eq!(percentile(&a, f64::NAN), None);
    }
}
