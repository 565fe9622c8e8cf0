//! The summaries of finished runs, as the `summary.json` files hold them: one comparison's
//! ([`Summary`], a [`LearnerSummary`] per learner, made by [`summarize`]; also written as
//! `summary.csv` and printed as a table) and a grid's ([`GridSummary`]: every comparison of
//! every task, and the [`Aggregate`] statistics across them, which `grid::aggregate` computes).

use imitation::ExpertMeta;
use serde::{Deserialize, Serialize};

use crate::learners::LearnerName;
use crate::run_file::{RunResult, RunTime};
use crate::settings::SweepSettings;

/// The fields of a summary (at any depth) that two summaries of the same runs may differ in:
/// the mean wall time of a learner's runs and where it went, measured by the machine
/// ([`crate::run_file::MEASURED_FIELDS`] for run files). `scripts/timing_fields.py` names the
/// same for the scripts that compare summaries (a test keeps the two lists equal).
pub const MEASURED_FIELDS: [&str; 2] = ["mean_wall_seconds", "mean_time_spent"];

/// Per-learner aggregate in `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LearnerSummary {
    /// Learner name.
    pub name: LearnerName,
    /// One scaled score per seed.
    pub scores: Vec<f64>,
    /// Mean of `scores`.
    pub mean: f64,
    /// Population standard deviation of `scores`.
    pub std: f64,
    /// One raw final return per seed.
    pub returns: Vec<f64>,
    /// Mean wall seconds per run.
    pub mean_wall_seconds: f64,
    /// Mean wall seconds per run by part, over the runs that recorded them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_time_spent: Option<RunTime>,
    /// Interquartile mean of `scores` with its 95% bootstrap interval over seeds
    /// ([`stats::Bootstrap::default`]: 10,000 resamples, seeded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iqm: Option<stats::Interval>,
    /// How much the seeds' mean learning curve moved over the last fifth of the budget (its
    /// last point minus its first point at or after 80% of the budget): a learner still
    /// rising has not reached its plateau. None for learners without a curve (BC).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last_fifth_change: Option<f64>,
    /// How fast each seed learned, from its curve ([`crate::speed`]). None for learners
    /// without a curve (BC).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<crate::speed::Speed>,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// Task name.
    pub task: String,
    /// Environment steps per run.
    pub budget: u64,
    /// Expert trajectories per run.
    pub trajectories: usize,
    /// The expert's and the random policy's returns (the 1 and the 0).
    pub expert_return: f64,
    /// The random policy's return.
    pub random_return: f64,
    /// One entry per learner.
    pub learners: Vec<LearnerSummary>,
    /// P(EB-GAIL > X) on this comparison's final scores for every other learner X with runs,
    /// each with its 95% bootstrap interval over seeds ([`stats::Bootstrap::default`], as the
    /// IQMs): the per-size figure that `claims.md` gives at the largest size only. Empty
    /// without EB-GAIL runs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub improvements: Vec<Improvement>,
}

/// `summary.json` of a grid.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GridSummary {
    /// One entry per task, in the paper's order.
    pub tasks: Vec<TaskGrid>,
    /// Every learner across all tasks and dataset sizes.
    pub aggregate: Aggregate,
    /// Runs found but not reported: made with a learner config that today's defaults no
    /// longer give (a sweep reruns them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub left_out: Vec<LeftOut>,
}

/// A learner's runs in one comparison that a report left out, and why.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LeftOut {
    /// Task name.
    pub task: String,
    /// The comparison's dataset size.
    pub trajectories: usize,
    /// The learner.
    pub learner: LearnerName,
    /// How many of its runs.
    pub runs: usize,
    /// Why, in words.
    pub why: String,
}

/// One task's comparisons, one per dataset size, smallest first.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TaskGrid {
    /// Task name.
    pub task: String,
    /// Each as in `trajectories-N/summary.json`.
    pub sizes: Vec<Summary>,
}

/// The statistics across every comparison of a grid.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Aggregate {
    /// Comparisons (task, dataset size) in the grid: the strata of the bootstrap.
    pub comparisons: usize,
    /// Resamples of every bootstrap interval.
    pub resamples: usize,
    /// Their confidence level.
    pub confidence: f64,
    /// The seed of their resampling.
    pub seed: u64,
    /// Per learner, in the grid's order.
    pub learners: Vec<AggregateLearner>,
    /// P(EB-GAIL > X) for every other learner X (empty without `ebgail` in the grid).
    pub improvement: Vec<Improvement>,
    /// How fast each learner with a learning curve learned, across the grid.
    #[serde(default)]
    pub speed: Vec<AggregateSpeed>,
    /// P(EB-GAIL reaches expert level sooner than X) for every other learner X with a curve.
    #[serde(default)]
    pub sooner: Vec<Improvement>,
}

/// One learner's speed across the grid ([`crate::speed`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AggregateSpeed {
    /// Learner name.
    pub name: LearnerName,
    /// Its runs with a curve.
    pub runs: usize,
    /// Of those, the runs that reached expert level to stay.
    pub reached: usize,
    /// IQM of the area under the curve (mean scaled score over the evaluation points), with the
    /// stratified-bootstrap interval.
    pub auc: stats::Interval,
    /// IQM of the steps to expert level as a fraction of each run's budget, censored runs at 1,
    /// with the stratified-bootstrap interval.
    pub budget_to_expert: stats::Interval,
}

/// One learner across the grid.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AggregateLearner {
    /// Learner name.
    pub name: LearnerName,
    /// Comparisons it ran in.
    pub comparisons: usize,
    /// Its runs in all.
    pub runs: usize,
    /// IQM of all its scaled scores, with the stratified-bootstrap interval.
    pub iqm: stats::Interval,
}

/// The probability that a run of `learner` scores above a run of `over` on the same
/// comparison, averaged over the comparisons both ran in.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Improvement {
    /// The learner said to improve (EB-GAIL).
    pub learner: LearnerName,
    /// The learner it is compared with.
    pub over: LearnerName,
    /// Comparisons both ran in.
    pub comparisons: usize,
    /// The probability with its interval.
    pub probability: stats::Interval,
}

/// The learners of `summaries`, each once, in the order they first appear (a summary lists
/// its learners in its sweep's order).
pub(crate) fn learners_in<'a>(
    summaries: impl IntoIterator<Item = &'a Summary>,
) -> Vec<LearnerName> {
    let mut names = Vec::new();
    for l in summaries.into_iter().flat_map(|s| &s.learners) {
        if !names.contains(&l.name) {
            names.push(l.name);
        }
    }
    names
}

/// The summary of one comparison: per learner of `settings`, its runs among `results`, scored
/// against `meta`'s expert and random returns.
pub fn summarize(settings: &SweepSettings, meta: &ExpertMeta, results: &[RunResult]) -> Summary {
    let learners: Vec<LearnerSummary> = settings
        .learners
        .iter()
        .map(|&name| {
            let runs: Vec<&RunResult> = results.iter().filter(|r| r.learner == name).collect();
            let scores: Vec<f64> = runs.iter().map(|r| r.final_score).collect();
            let n = scores.len().max(1) as f64;
            let mean = scores.iter().sum::<f64>() / n;
            let std = (scores.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n).sqrt();
            LearnerSummary {
                name,
                mean,
                std,
                returns: runs.iter().map(|r| r.final_return).collect(),
                mean_wall_seconds: runs.iter().map(|r| r.wall_seconds).sum::<f64>() / n,
                iqm: stats::Bootstrap::default()
                    .iqm(std::slice::from_ref(&scores))
                    .ok(),
                last_fifth_change: last_fifth_change(&runs, settings.budget),
                // BC's curve points are its epochs, at zero environment steps: no speed.
                speed: runs
                    .iter()
                    .any(|r| r.env_steps > 0)
                    .then(|| crate::speed::Speed::of(runs.iter().map(|r| r.curve.as_slice())))
                    .flatten(),
                mean_time_spent: {
                    let timed: Vec<&RunTime> =
                        runs.iter().filter_map(|r| r.time_spent.as_ref()).collect();
                    (!timed.is_empty()).then(|| {
                        let mut mean = RunTime::default();
                        for t in &timed {
                            mean.add(t, 1.0 / timed.len() as f64);
                        }
                        mean
                    })
                },
                scores,
            }
        })
        .collect();
    Summary {
        task: settings.task.clone(),
        budget: settings.budget,
        trajectories: settings.trajectories,
        expert_return: meta.expert.mean,
        random_return: meta.random.mean,
        improvements: improvements_of_ebgail(&learners),
        learners,
    }
}

impl Summary {
    /// P(EB-GAIL > `other`) on this comparison's final scores: as `improvements` records it, or
    /// computed the same way for a summary written before that field existed. None unless both
    /// learners have scores.
    pub fn improvement_of_ebgail_over(&self, other: LearnerName) -> Option<stats::Interval> {
        self.improvements
            .iter()
            .find(|i| i.learner == LearnerName::Ebgail && i.over == other)
            .map(|i| i.probability)
            .or_else(|| ebgail_over(&self.learners, other))
    }
}

/// P(EB-GAIL > X) for each learner X of `learners` beside EB-GAIL, where both have scores.
pub(crate) fn improvements_of_ebgail(learners: &[LearnerSummary]) -> Vec<Improvement> {
    learners
        .iter()
        .filter(|l| l.name != LearnerName::Ebgail)
        .filter_map(|l| {
            Some(Improvement {
                learner: LearnerName::Ebgail,
                over: l.name,
                comparisons: 1,
                probability: ebgail_over(learners, l.name)?,
            })
        })
        .collect()
}

/// P(EB-GAIL > `other`) among `learners` with its bootstrap interval over seeds
/// ([`stats::Bootstrap::default`], seeded as the IQMs); None unless both have scores.
fn ebgail_over(learners: &[LearnerSummary], other: LearnerName) -> Option<stats::Interval> {
    let scores = |name| {
        learners
            .iter()
            .find(|l| l.name == name && !l.scores.is_empty())
            .map(|l| std::slice::from_ref(&l.scores))
    };
    stats::Bootstrap::default()
        .probability_of_improvement(scores(LearnerName::Ebgail)?, scores(other)?)
        .ok()
}

/// The seeds' mean learning curve at its last point minus at its first point at or after 80% of
/// `budget`; None without curve points there.
fn last_fifth_change(runs: &[&RunResult], budget: u64) -> Option<f64> {
    let points = mean_curve(runs);
    let start = points.iter().find(|p| p.0 * 5 >= budget * 4)?;
    let end = points.last()?;
    (end.0 > start.0).then_some(end.1 - start.1)
}

/// The mean over seeds of each learning-curve point (seeds of one learner share their
/// evaluation steps); a point is at the largest step count any seed reached for it.
pub fn mean_curve(runs: &[&RunResult]) -> Vec<(u64, f64)> {
    let longest = runs.iter().map(|r| r.curve.len()).max().unwrap_or(0);
    (0..longest)
        .map(|i| {
            let at: Vec<(u64, f64)> = runs
                .iter()
                .filter_map(|r| r.curve.get(i).copied())
                .collect();
            let steps = at.iter().map(|p| p.0).max().unwrap_or(0);
            (steps, at.iter().map(|p| p.1).sum::<f64>() / at.len() as f64)
        })
        .collect()
}

pub(crate) fn summary_csv(summary: &Summary) -> String {
    let mut out = String::from("task,learner,seed,scaled_score,return,budget,trajectories\n");
    for l in &summary.learners {
        for (seed, (score, ret)) in l.scores.iter().zip(&l.returns).enumerate() {
            out += &format!(
                "{},{},{seed},{score},{ret},{},{}\n",
                summary.task, l.name, summary.budget, summary.trajectories
            );
        }
    }
    out
}

/// The table printed at the end of a sweep.
pub fn print_table(summary: &Summary) {
    println!(
        "{}: {} env steps per run, {} expert trajectories (expert return {:.1}, random {:.1})",
        summary.task,
        summary.budget,
        summary.trajectories,
        summary.expert_return,
        summary.random_return
    );
    println!(
        "{:<8} {:>6} {:>7} {:>17} {:>7} {:>7} {:>12} {:>9}",
        "learner", "seeds", "IQM", "95% CI", "mean", "std", "mean return", "time (s)"
    );
    for l in &summary.learners {
        let mean_ret = l.returns.iter().sum::<f64>() / l.returns.len().max(1) as f64;
        let (iqm, ci) = l.iqm.map_or((f64::NAN, String::new()), |i| {
            (i.point, format!("[{:.3}, {:.3}]", i.lo, i.hi))
        });
        println!(
            "{:<8} {:>6} {:>7.3} {:>17} {:>7.3} {:>7.3} {:>12.1} {:>9.0}",
            l.name,
            l.scores.len(),
            iqm,
            ci,
            l.mean,
            l.std,
            mean_ret,
            l.mean_wall_seconds
        );
    }
    for i in &summary.improvements {
        println!(
            "  P({} > {}) = {:.2} [{:.2}, {:.2}]",
            i.learner, i.over, i.probability.point, i.probability.lo, i.probability.hi
        );
    }
}

#[cfg(test)]
impl LearnerSummary {
    /// A learner with these final scores and nothing else measured, for the tests of what is
    /// made from summaries.
    pub(crate) fn scored(name: LearnerName, scores: &[f64]) -> Self {
        LearnerSummary {
            name,
            scores: scores.to_vec(),
            mean: scores.iter().sum::<f64>() / scores.len() as f64,
            std: 0.0,
            returns: vec![0.0; scores.len()],
            mean_wall_seconds: 1.0,
            mean_time_spent: None,
            iqm: None,
            last_fifth_change: None,
            speed: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn learner(name: LearnerName, scores: &[f64]) -> LearnerSummary {
        LearnerSummary::scored(name, scores)
    }

    #[test]
    fn improvements_are_ebgails_over_each_learner_with_scores() {
        let learners = [
            learner(LearnerName::Bc, &[]),
            learner(LearnerName::Gail, &[0.5, 0.85, 0.7]),
            learner(LearnerName::Ebgail, &[0.9, 0.8, 1.0]),
            learner(LearnerName::Gcl, &[0.8, 0.8, 0.8]),
        ];
        let found = improvements_of_ebgail(&learners);
        let over: Vec<LearnerName> = found.iter().map(|i| i.over).collect();
        // BC has no runs here, so no comparison; EB-GAIL is not compared with itself.
        assert_eq!(over, [LearnerName::Gail, LearnerName::Gcl]);
        // 8 of the 9 pairs against GAIL (0.8 < 0.85); against GCL, 2 wins and a tie.
        let gail = found[0].probability;
        assert!((gail.point - 8.0 / 9.0).abs() < 1e-12, "{gail:?}");
        assert!((found[1].probability.point - 2.5 / 3.0).abs() < 1e-12);
        assert!(0.0 <= gail.lo && gail.lo <= gail.point && gail.point <= gail.hi);
        assert!(gail.lo < gail.hi && gail.hi <= 1.0, "{gail:?}");
        assert!(
            found
                .iter()
                .all(|i| i.learner == LearnerName::Ebgail && i.comparisons == 1)
        );
    }

    #[test]
    fn no_improvements_without_ebgail_runs() {
        let learners = [
            learner(LearnerName::Gail, &[0.5, 0.6]),
            learner(LearnerName::Ebgail, &[]),
        ];
        assert!(improvements_of_ebgail(&learners).is_empty());
    }
}
