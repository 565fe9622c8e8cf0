//! How fast a run learned, read from the learning curve it already records.
//!
//! A grid run at a fraction of GAIL's budget (ours are a fifth to a fifteenth of it on most
//! tasks) compares how fast each learner learns as much as where it ends, so the final score
//! is reported beside two measures of speed:
//! - **steps to expert level**: the environment steps of the first curve point from which the
//!   scaled score stays at or above [`EXPERT_LEVEL`] to the end of the run. A run that never
//!   does is *censored* at its budget: it is known only to need more.
//! - **area under the curve**: the mean scaled score over the curve's evaluation points, which
//!   are evenly spaced in steps, so it is the normalised area under the learning curve (1 for a
//!   run at expert level from its first point).
//!
//! Between two learners of one comparison, `P(X reaches expert level sooner than Y)` is the
//! Mann-Whitney statistic over their runs: a run that reached it beats one that did not or did
//! later, and two censored runs tie (count half). It is computed as the probability of
//! improvement of [`sooner_key`]s, which order runs that way.

use serde::{Deserialize, Serialize};

/// The scaled score that counts as expert level (the expert is 1, the random policy 0).
pub const EXPERT_LEVEL: f64 = 0.9;

/// The speed of a learner's runs in one comparison, one entry per seed in the order of the
/// summary's scores. Learners without a learning curve (BC takes no environment steps) have
/// none.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Speed {
    /// Environment steps at which the run reached expert level to stay; None if it never did
    /// (censored at the budget).
    pub steps_to_expert: Vec<Option<u64>>,
    /// Mean scaled score over the curve's points.
    pub auc: Vec<f64>,
}

impl Speed {
    /// The speed of runs with these curves, or None if any curve is empty.
    pub fn of<'a>(curves: impl IntoIterator<Item = &'a [(u64, f64)]>) -> Option<Self> {
        let mut speed = Speed::default();
        for curve in curves {
            speed.auc.push(area_under(curve)?);
            speed.steps_to_expert.push(steps_to_expert(curve));
        }
        (!speed.auc.is_empty()).then_some(speed)
    }

    /// Steps to expert level as a fraction of `budget`, censored runs counted at the budget
    /// (1): a lower bound on how long they need, so an IQM of these understates the slow
    /// learners' times.
    pub fn budget_fractions(&self, budget: u64) -> Vec<f64> {
        self.steps_to_expert
            .iter()
            .map(|s| s.map_or(1.0, |s| s as f64 / budget.max(1) as f64))
            .collect()
    }

    /// The runs that reached expert level.
    pub fn reached(&self) -> usize {
        self.steps_to_expert.iter().filter(|s| s.is_some()).count()
    }

    /// [`sooner_key`] of every run.
    pub fn sooner_keys(&self, budget: u64) -> Vec<f64> {
        self.steps_to_expert
            .iter()
            .map(|&s| sooner_key(s, budget))
            .collect()
    }
}

/// The first step count from which every point of `curve` is at or above [`EXPERT_LEVEL`];
/// None if the last point is below it (or the curve is empty).
pub fn steps_to_expert(curve: &[(u64, f64)]) -> Option<u64> {
    let below = curve.iter().rposition(|&(_, score)| score < EXPERT_LEVEL);
    match below {
        None => curve.first().map(|p| p.0),
        Some(i) => curve.get(i + 1).map(|p| p.0),
    }
}

/// The mean scaled score over the points of `curve`; None for an empty curve.
pub fn area_under(curve: &[(u64, f64)]) -> Option<f64> {
    (!curve.is_empty()).then(|| curve.iter().map(|p| p.1).sum::<f64>() / curve.len() as f64)
}

/// A number that is larger the sooner a run reached expert level: minus its steps as a
/// fraction of `budget`, and -2 (below any run that reached it within the budget) for a
/// censored run, so that censored runs tie with each other.
pub fn sooner_key(steps: Option<u64>, budget: u64) -> f64 {
    steps.map_or(-2.0, |s| -(s as f64) / budget.max(1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expert_level_counts_only_when_the_curve_stays_there() {
        let curve = [(10, 0.2), (20, 0.95), (30, 0.85), (40, 0.91), (50, 0.99)];
        // 0.95 at 20 does not count: the run fell back to 0.85 at 30.
        assert_eq!(steps_to_expert(&curve), Some(40));
        assert_eq!(steps_to_expert(&curve[..3]), None, "ends below: censored");
        assert_eq!(steps_to_expert(&[(10, 0.9), (20, 1.0)]), Some(10));
        assert_eq!(steps_to_expert(&[]), None);
        assert!((area_under(&curve).unwrap() - 0.78).abs() < 1e-12);
        assert_eq!(area_under(&[]), None);
    }

    #[test]
    fn sooner_keys_order_runs_and_tie_the_censored_ones() {
        let budget = 100;
        let early = sooner_key(Some(10), budget);
        let late = sooner_key(Some(100), budget);
        let never = sooner_key(None, budget);
        assert!(early > late && late > never);
        assert_eq!(never, sooner_key(None, budget));
        // Two learners: ours reached expert level at 10 and 50 steps, theirs at 50 and never.
        // Of the four pairs ours is sooner in three and ties in one: 3.5 / 4.
        let ours = Speed::of([&[(10, 0.95)][..], &[(10, 0.1), (50, 0.92)][..]]).unwrap();
        let theirs = Speed::of([&[(10, 0.5), (50, 0.95)][..], &[(50, 0.3)][..]]).unwrap();
        let p = stats::probability_of_improvement(
            &[ours.sooner_keys(budget)],
            &[theirs.sooner_keys(budget)],
        );
        assert!((p - 3.5 / 4.0).abs() < 1e-12, "{p}");
        assert_eq!((ours.reached(), theirs.reached()), (2, 1));
        assert_eq!(theirs.budget_fractions(budget), [0.5, 1.0]);
    }
}
