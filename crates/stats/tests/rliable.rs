//! Agreement with rliable itself on two fixed score matrices.
//!
//! The reference numbers were printed by `scripts/rliable-reference.py` with rliable 1.2.0
//! (arch 7.2.0, numpy 2.4.6, scipy 1.17.1). The tests do not need Python.

use stats::{Bootstrap, Interval, aggregate_iqm, probability_of_improvement};

/// The script's `X` (5 runs x 3 tasks), transposed: one `Vec` per task.
fn x() -> Vec<Vec<f64>> {
    vec![
        vec![0.95, 0.88, 0.91, 0.99, 0.72],
        vec![0.80, 0.75, 0.40, 0.83, 0.79],
        vec![1.02, 0.97, 1.05, 0.93, 1.00],
    ]
}

/// The script's `Y`, transposed. It ties X at 0.88 on task 0 and at 1.00 on task 2.
fn y() -> Vec<Vec<f64>> {
    vec![
        vec![0.90, 0.88, 0.60, 0.93, 0.80],
        vec![0.60, 0.81, 0.55, 0.62, 0.58],
        vec![0.98, 0.70, 0.95, 1.01, 1.00],
    ]
}

#[test]
fn matches_rliable_point_estimates() {
    // `metrics.aggregate_iqm(X)`, `metrics.aggregate_iqm(Y)`,
    // `metrics.probability_of_improvement(X, Y)`.
    assert!((aggregate_iqm(&x()) - 0.8944444444444445).abs() < 1e-12);
    assert!((aggregate_iqm(&y()) - 0.798888888888889).abs() < 1e-12);
    assert!((probability_of_improvement(&x(), &y()) - 0.68).abs() < 1e-12);
}

/// rliable's 95% percentile intervals, `get_interval_estimates(..., reps=10000)` after
/// `np.random.seed(0)`, against ours with the same number of resamples and our own generator.
///
/// The streams differ, so the endpoints agree only up to Monte Carlo noise. The script measures
/// it: rliable's own endpoints move by at most 0.0022 (IQM) and 0.013 (P: two steps of the 1/150
/// lattice it lives on here) between numpy seeds 1 to 5; ours differ from rliable's by at most
/// 0.0056 and 0.013. The tolerance, 3% of the range of the estimate (0.65, the range of the
/// scores, for the IQM: 0.0195; 1 for P: 0.03), leaves twice that margin, and still fails an
/// unstratified bootstrap, whose IQM endpoints are 0.033 to 0.037 away from rliable's (5% would
/// let that through for X). The confidence level is tested exactly in the unit tests instead.
#[test]
fn matches_rliable_intervals() {
    let ours = Bootstrap {
        resamples: 10_000,
        ..Bootstrap::default()
    };
    let score_range = 1.05 - 0.40;
    let cases = [
        (
            "iqm(X)",
            ours.iqm(&x()).unwrap(),
            [0.8455555555555555, 0.9277777777777777],
            score_range,
        ),
        (
            "iqm(Y)",
            ours.iqm(&y()).unwrap(),
            [0.7133333333333334, 0.8788888888888889],
            score_range,
        ),
        (
            "P(X > Y)",
            ours.probability_of_improvement(&x(), &y()).unwrap(),
            [0.4666666666666666, 0.88],
            1.0,
        ),
    ];
    for (name, Interval { lo, hi, .. }, [rliable_lo, rliable_hi], range) in cases {
        let tolerance = 0.03 * range;
        assert!(
            (lo - rliable_lo).abs() < tolerance && (hi - rliable_hi).abs() < tolerance,
            "{name}: ours [{lo}, {hi}], rliable's [{rliable_lo}, {rliable_hi}], tolerance {tolerance}"
        );
    }
}
