//! What a run's iterations reported, kept in its run file (format 3): every statistic of every
//! [`IterationReport`], one column per statistic, so that a failed seed can be read instead of
//! rerun (`compare inspect` draws them).
//!
//! The columns are named by their path in the report as it serialises (`policy.kl`,
//! `reward_model.expert_score`, `supervised.validation_loss`, `train_return`), so a statistic
//! a learner starts to report is recorded without a change here. Values keep
//! [`SIGNIFICANT_DIGITS`] digits: they are for reading a run, not for recomputing it (the
//! scores, which are, keep every digit elsewhere in the file), and the rounding keeps a
//! 10M-step Ant run's file small. A value the iteration did not report, or that was not a
//! finite number of magnitude at most [`MAX_MAGNITUDE`] (a diverged value loss can pass it),
//! is `null`: the figures take ranges and logarithms of these values, and beyond the bound
//! their arithmetic overflows.

use std::collections::BTreeMap;

use anyhow::{Result, bail};
use imitation::IterationReport;
use serde::{Deserialize, Serialize};

/// The largest magnitude a run file's returns, scores and times may have. No task reaches it
/// (a return is a sum of f32 rewards, below 1e46 over any horizon, and `meta.json` keeps the
/// expert-random gap that divides it from being a rounding error), and below it every sum, mean
/// and square the summaries and figures take over any number of runs stays finite. The
/// diagnostics' values are held to it too (a diverged statistic beyond it is recorded as absent).
pub const MAX_MAGNITUDE: f64 = 1e100;

/// Significant digits kept of each value.
pub const SIGNIFICANT_DIGITS: usize = 4;

/// A run's per-iteration statistics.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Environment steps used by the end of each iteration (the x axis of every column).
    pub env_steps: Vec<u64>,
    /// Each statistic's value at each iteration, by its path in the report.
    pub columns: BTreeMap<String, Vec<Option<f64>>>,
}

impl Diagnostics {
    /// Iterations recorded.
    pub fn len(&self) -> usize {
        self.env_steps.len()
    }

    /// Whether no iteration is recorded.
    pub fn is_empty(&self) -> bool {
        self.env_steps.is_empty()
    }

    /// Records one iteration, which ended with `env_steps` steps used in all.
    pub fn push(&mut self, env_steps: u64, report: &IterationReport) {
        let mut row = Vec::new();
        let value = serde_json::to_value(report).expect("a report serialises");
        flatten("", &value, &mut row);
        let before = self.len();
        for (name, v) in row {
            let column = self
                .columns
                .entry(name)
                .or_insert_with(|| vec![None; before]);
            column.push(recordable(v));
        }
        // Columns this iteration did not report.
        for column in self.columns.values_mut() {
            column.resize(before + 1, None);
        }
        self.env_steps.push(env_steps);
    }

    /// A column by name, if any iteration reported it.
    pub fn column(&self, name: &str) -> Option<&[Option<f64>]> {
        self.columns.get(name).map(Vec::as_slice)
    }

    /// Checks the record against its run: one entry per iteration in every column, steps in
    /// order and at most the run's, values finite and of magnitude at most [`MAX_MAGNITUDE`].
    ///
    /// # Errors
    /// The first field out of line, by its path in the run file.
    pub fn check(&self, iterations: usize, env_steps: u64) -> Result<()> {
        if self.len() != iterations {
            bail!(
                "diagnostics.env_steps has {} entries for {iterations} iterations",
                self.len()
            );
        }
        let mut previous = 0;
        for (k, &steps) in self.env_steps.iter().enumerate() {
            if steps < previous || steps > env_steps {
                bail!(
                    "diagnostics.env_steps[{k}] is {steps}: the steps must be in order, at \
                     most env_steps = {env_steps}"
                );
            }
            previous = steps;
        }
        for (name, column) in &self.columns {
            if column.len() != iterations {
                bail!(
                    "diagnostics.columns.{name} has {} entries for {iterations} iterations",
                    column.len()
                );
            }
            if let Some((k, v)) = column
                .iter()
                .enumerate()
                .find_map(|(k, v)| v.filter(|&v| !within_bound(v)).map(|v| (k, v)))
            {
                bail!(
                    "diagnostics.columns.{name}[{k}] is {v:e}, not a number of magnitude at most \
                     {MAX_MAGNITUDE:e}"
                );
            }
        }
        Ok(())
    }
}

/// The numbers of a serialised report as `(path, value)`; booleans as 0 and 1. The counter
/// `env_steps` (recorded as the running total instead) and the flag `finished` (true only at a
/// run's last iteration) are left out, and so is an absent part (`supervised` of an
/// adversarial learner).
fn flatten(prefix: &str, value: &serde_json::Value, out: &mut Vec<(String, f64)>) {
    use serde_json::Value;
    let path = |key: &str| match prefix {
        "" => key.to_owned(),
        _ => format!("{prefix}.{key}"),
    };
    match value {
        Value::Object(fields) => {
            for (key, v) in fields {
                if prefix.is_empty() && (key == "env_steps" || key == "finished") {
                    continue;
                }
                flatten(&path(key), v, out);
            }
        }
        Value::Number(n) => out.push((prefix.to_owned(), n.as_f64().unwrap_or(f64::NAN))),
        Value::Bool(b) => out.push((prefix.to_owned(), f64::from(u8::from(*b)))),
        Value::Null | Value::String(_) | Value::Array(_) => {}
    }
}

/// A statistic as recorded: rounded, if it is finite and of magnitude at most
/// [`MAX_MAGNITUDE`] after rounding (which may carry a value at the bound past it).
fn recordable(v: f64) -> Option<f64> {
    v.is_finite()
        .then(|| round_significant(v))
        .filter(|&r| within_bound(r))
}

/// Finite and of magnitude at most [`MAX_MAGNITUDE`].
fn within_bound(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_MAGNITUDE
}

/// `v` to [`SIGNIFICANT_DIGITS`] significant digits, through its decimal form so that the
/// JSON holds the short number (0.009988, not 0.009987999999).
fn round_significant(v: f64) -> f64 {
    format!("{:.*e}", SIGNIFICANT_DIGITS - 1, v)
        .parse()
        .expect("a formatted float parses")
}

#[cfg(test)]
mod tests {
    use imitation::{RewardModelStats, SupervisedStats};
    use trpo::TrpoStats;

    use super::*;

    fn adversarial(kl: f64, train_return: Option<f64>) -> IterationReport {
        IterationReport {
            env_steps: 5_000,
            finished: false,
            policy: Some(TrpoStats {
                kl,
                line_search_steps: 3,
                accepted: true,
                ..TrpoStats::default()
            }),
            reward_model: Some(RewardModelStats {
                loss: 4.987654321,
                expert_score: 1.0,
                expert_score_std: 0.5,
                policy_score: 6.0,
                policy_score_std: 2.0,
                mean_reward: -1.0,
            }),
            supervised: None,
            train_return,
        }
    }

    #[test]
    fn every_statistic_of_a_report_is_a_column_rounded_to_four_digits() {
        let mut d = Diagnostics::default();
        d.push(5_000, &adversarial(0.0099876543, Some(123.456789)));
        d.push(10_000, &adversarial(0.005, None));
        assert_eq!(d.env_steps, [5_000, 10_000]);
        assert_eq!(
            d.column("policy.kl").unwrap(),
            [Some(0.009988), Some(0.005)]
        );
        assert_eq!(
            d.column("reward_model.loss").unwrap(),
            [Some(4.988), Some(4.988)]
        );
        assert_eq!(
            d.column("reward_model.policy_score_std").unwrap(),
            [Some(2.0), Some(2.0)]
        );
        assert_eq!(d.column("policy.accepted").unwrap(), [Some(1.0); 2]);
        assert_eq!(
            d.column("policy.line_search_steps").unwrap(),
            [Some(3.0); 2]
        );
        // An iteration in which no episode finished reports no training return.
        assert_eq!(d.column("train_return").unwrap(), [Some(123.5), None]);
        assert!(d.column("env_steps").is_none() && d.column("finished").is_none());
        assert!(d.columns.keys().all(|k| !k.starts_with("supervised")));
        d.check(2, 10_000).unwrap();
        let json = serde_json::to_string(&d).unwrap();
        assert!(json.contains("0.009988"), "{json}");
        assert_eq!(serde_json::from_str::<Diagnostics>(&json).unwrap(), d);
    }

    #[test]
    fn a_statistic_reported_late_is_null_before_and_a_non_finite_or_huge_one_null() {
        let mut d = Diagnostics::default();
        d.push(
            0,
            &IterationReport {
                supervised: Some(SupervisedStats {
                    train_loss: f64::NAN,
                    validation_loss: 1.0,
                    best_validation_loss: 1.0,
                }),
                ..IterationReport::default()
            },
        );
        d.push(5_000, &adversarial(0.01, None));
        // A diverged statistic past the run file's bound is as absent as a NaN.
        d.push(10_000, &adversarial(1e101, Some(-1e100)));
        assert_eq!(d.column("policy.kl").unwrap(), [None, Some(0.01), None]);
        assert_eq!(
            d.column("train_return").unwrap(),
            [None, None, Some(-1e100)]
        );
        // Never finite, never recorded.
        assert!(d.column("supervised.train_loss").is_none());
        assert_eq!(
            d.column("supervised.validation_loss").unwrap(),
            [Some(1.0), None, None]
        );
        d.check(3, 10_000).unwrap();
    }

    #[test]
    fn a_record_out_of_line_with_its_run_is_named() {
        let mut d = Diagnostics::default();
        d.push(5_000, &adversarial(0.01, None));
        d.push(10_000, &adversarial(0.01, None));
        let err = |d: &Diagnostics, iterations, steps| {
            format!("{:#}", d.check(iterations, steps).unwrap_err())
        };
        assert!(err(&d, 3, 10_000).contains("diagnostics.env_steps has 2 entries"));
        assert!(err(&d, 2, 9_999).contains("diagnostics.env_steps[1] is 10000"));
        let mut short = d.clone();
        short.columns.get_mut("policy.kl").unwrap().pop();
        assert!(err(&short, 2, 10_000).contains("diagnostics.columns.policy.kl has 1"));
        let mut infinite = d.clone();
        infinite.columns.get_mut("policy.kl").unwrap()[1] = Some(f64::INFINITY);
        assert!(err(&infinite, 2, 10_000).contains("diagnostics.columns.policy.kl[1]"));
        let mut huge = d.clone();
        huge.columns.get_mut("reward_model.loss").unwrap()[0] = Some(f64::MAX);
        let huge = err(&huge, 2, 10_000);
        assert!(
            huge.contains("diagnostics.columns.reward_model.loss[0] is 1.7976931348623157e308"),
            "{huge}"
        );
    }
}
