//! What a grid will cost, from what its finished runs cost.
//!
//! Every run records its CPU seconds (all threads) and environment steps. An adversarial
//! learner's cost grows with its budget, so it is estimated per environment step of the same
//! task and learner; BC takes no environment steps, so it is estimated per run. A learner not
//! yet measured on a task borrows the per-step cost of the task's other adversarial learners.
//! Runs written before CPU time was recorded count at their wall time, which undercounts runs
//! that used more than one thread; the estimate says how many such runs it rests on.

use std::collections::BTreeMap;
use std::path::Path;

use crate::learners::LearnerName;
use crate::sweep::RunResult;

/// Every run file in the `trajectories-*/runs/` directories of a task's output directory (all
/// its dataset sizes), unreadable files skipped.
pub fn runs_under(task_out: &Path) -> Vec<RunResult> {
    let Ok(sizes) = std::fs::read_dir(task_out) else {
        return Vec::new();
    };
    let mut runs = Vec::new();
    for size in sizes.flatten() {
        if !size
            .file_name()
            .to_string_lossy()
            .starts_with("trajectories-")
        {
            continue;
        }
        let Ok(files) = std::fs::read_dir(size.path().join("runs")) else {
            continue;
        };
        for file in files.flatten() {
            let path = file.path();
            if path.extension().is_some_and(|e| e == "json")
                && let Ok(bytes) = std::fs::read(&path)
                && let Ok(run) = RunResult::from_json(&bytes)
            {
                runs.push(run);
            }
        }
    }
    runs
}

/// Measured costs per (task, learner).
#[derive(Default)]
pub struct CostModel {
    measured: BTreeMap<(String, LearnerName), Measured>,
}

#[derive(Default, Clone, Copy)]
struct Measured {
    cpu_seconds: f64,
    env_steps: u64,
    runs: usize,
    wall_only: usize,
}

/// An estimate of the CPU time of some runs.
#[derive(Debug, PartialEq)]
pub struct Estimate {
    /// Estimated CPU seconds of the runs that could be estimated.
    pub cpu_seconds: f64,
    /// Runs estimated.
    pub estimated: usize,
    /// Runs of a task with no measured run at all.
    pub unknown: usize,
    /// Measured runs the estimate rests on, and how many of them recorded only wall time.
    pub measured_runs: usize,
    /// Of those, runs without a CPU time (counted at their wall time).
    pub wall_only: usize,
}

impl Estimate {
    /// One line for the plan.
    pub fn describe(&self) -> String {
        if self.estimated + self.unknown == 0 {
            return "nothing to run".to_owned();
        }
        let mut text = format!(
            "estimated {:.1} CPU-hours for {} of them (from {} measured runs",
            self.cpu_seconds / 3600.0,
            self.estimated,
            self.measured_runs
        );
        if self.wall_only > 0 {
            text += &format!(", {} of them timed by wall clock only", self.wall_only);
        }
        text += ")";
        if self.unknown > 0 {
            text += &format!(
                "; {} runs of tasks not yet measured are not in the estimate",
                self.unknown
            );
        }
        text
    }
}

impl CostModel {
    /// The costs of `runs`.
    pub fn from_runs(runs: impl IntoIterator<Item = RunResult>) -> Self {
        let mut model = Self::default();
        for run in runs {
            let cost = run.cpu_seconds.filter(|c| c.is_finite());
            let m = model
                .measured
                .entry((run.settings.task.clone(), run.learner))
                .or_default();
            m.cpu_seconds += cost.unwrap_or(run.wall_seconds);
            m.env_steps = m.env_steps.saturating_add(run.env_steps);
            m.runs += 1;
            m.wall_only += usize::from(cost.is_none());
        }
        model
    }

    /// Estimated CPU seconds of one run of `learner` on `task` with `budget` steps, if the task
    /// has been measured.
    pub fn run_seconds(&self, task: &str, learner: LearnerName, budget: u64) -> Option<f64> {
        let own = self.measured.get(&(task.to_owned(), learner));
        if !learner.takes_env_steps() {
            return own.map(|m| m.cpu_seconds / m.runs as f64);
        }
        let per_step = match own.filter(|m| m.env_steps > 0) {
            Some(m) => m.cpu_seconds / m.env_steps as f64,
            None => {
                let mut others: Vec<(LearnerName, &Measured)> = self
                    .measured
                    .iter()
                    .filter(|((t, l), m)| t == task && l.takes_env_steps() && m.env_steps > 0)
                    .map(|((_, l), m)| (*l, m))
                    .collect();
                // Summed in the order of the names' spellings, the order plans have always
                // used, so that an estimate's rounding is the same from version to version.
                others.sort_by_key(|(l, _)| l.as_str());
                let (cpu, steps) = others.iter().fold((0.0, 0u64), |(c, s), (_, m)| {
                    (c + m.cpu_seconds, s + m.env_steps)
                });
                if steps == 0 {
                    return None;
                }
                cpu / steps as f64
            }
        };
        Some(per_step * budget as f64)
    }

    /// The estimate for `pending` runs, each `(task, learner, budget)`.
    pub fn estimate<'a>(
        &self,
        pending: impl IntoIterator<Item = (&'a str, LearnerName, u64)>,
    ) -> Estimate {
        let mut estimate = Estimate {
            cpu_seconds: 0.0,
            estimated: 0,
            unknown: 0,
            measured_runs: self.measured.values().map(|m| m.runs).sum(),
            wall_only: self.measured.values().map(|m| m.wall_only).sum(),
        };
        for (task, learner, budget) in pending {
            match self.run_seconds(task, learner, budget) {
                Some(s) => {
                    estimate.cpu_seconds += s;
                    estimate.estimated += 1;
                }
                None => estimate.unknown += 1,
            }
        }
        estimate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unmeasured_learner_is_priced_at_the_others_summed_in_the_order_of_their_names() {
        let mut model = CostModel::default();
        // Seconds whose sum rounds differently in the order of the variants (gcl, gail, ebgail)
        // and in the order of the spellings (ebgail, gail, gcl), over four steps in all, so
        // that dividing by them keeps the difference.
        for (learner, cpu_seconds, env_steps) in [
            (LearnerName::Gcl, 0.1, 1),
            (LearnerName::Gail, 0.7, 1),
            (LearnerName::Ebgail, 0.2, 2),
            (LearnerName::Bc, 5.0, 0),
        ] {
            let measured = Measured {
                cpu_seconds,
                env_steps,
                runs: 1,
                wall_only: 0,
            };
            model.measured.insert(("t".into(), learner), measured);
        }
        let spelled = ((0.0 + 0.2) + 0.7) + 0.1;
        assert_ne!(spelled, ((0.0 + 0.1) + 0.7) + 0.2);
        let estimate = model.run_seconds("t", LearnerName::EbgailPaper, 1);
        assert_eq!(estimate, Some(spelled / 4.0));
        // BC is priced per run, at its own cost, and no one else's.
        assert_eq!(model.run_seconds("t", LearnerName::Bc, 10), Some(5.0));
        assert_eq!(model.run_seconds("u", LearnerName::Gail, 10), None);
    }
}
