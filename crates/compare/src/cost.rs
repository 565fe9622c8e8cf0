//! What a grid will cost, from what its finished runs cost.
//!
//! Every run records its CPU seconds (all threads) and environment steps. An adversarial
//! learner's cost grows with its budget, so it is estimated per environment step of the same
//! task and learner; BC takes no environment steps, so it is estimated per run. A learner not
//! yet measured on a task borrows the per-step cost of the task's other adversarial learners.
//! Runs written before CPU time was recorded count at their wall time, which undercounts runs
//! that used more than one thread and overcounts runs that shared a core; so a task and
//! learner with any CPU-timed run is priced from its CPU-timed runs alone, and the estimate says
//! how many wall-timed runs it still rests on. Likewise a faster build of the same physics
//! ([`envs::PHYSICS_BUILD`]) makes the earlier runs overcount: a task and learner with any
//! CPU-timed run on the current build is priced from those runs alone.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::learners::LearnerName;
use crate::run_file::RunResult;

/// Every run file in the `trajectories-*/runs/` directories of a task's output directory (all
/// its dataset sizes), unreadable files skipped.
pub fn runs_under(task_out: &Path) -> Vec<RunResult> {
    run_paths_under(task_out)
        .iter()
        .filter_map(|path| RunResult::from_json(&std::fs::read(path).ok()?).ok())
        .collect()
}

/// The paths of the run files (`*.json`) in the `trajectories-*/runs/` directories of a task's
/// output directory, in name order (the cost model's sums do not depend on how the file system
/// lists them).
pub fn run_paths_under(task_out: &Path) -> Vec<PathBuf> {
    let Ok(sizes) = std::fs::read_dir(task_out) else {
        return Vec::new();
    };
    let mut sizes: Vec<PathBuf> = sizes
        .flatten()
        .filter(|size| {
            size.file_name()
                .to_string_lossy()
                .starts_with("trajectories-")
        })
        .map(|size| size.path().join("runs"))
        .collect();
    sizes.sort();
    sizes
        .iter()
        .flat_map(|runs| crate::report::json_files_in(runs).unwrap_or_default())
        .collect()
}

/// Measured costs per (task, learner).
#[derive(Default)]
pub struct CostModel {
    measured: BTreeMap<(String, LearnerName), Measured>,
}

/// The runs of one task and learner, those with a CPU time apart from those without, and of
/// the CPU-timed ones those stepped by the current build of the physics.
#[derive(Default, Clone, Copy)]
struct Measured {
    current_build: Sums,
    cpu_timed: Sums,
    wall_timed: Sums,
}

#[derive(Default, Clone, Copy, Debug, PartialEq)]
struct Sums {
    seconds: f64,
    env_steps: u64,
    runs: usize,
}

impl Sums {
    fn add(&mut self, seconds: f64, env_steps: u64) {
        self.seconds += seconds;
        self.env_steps = self.env_steps.saturating_add(env_steps);
        self.runs += 1;
    }
}

impl Measured {
    /// The runs the estimate rests on: the CPU-timed runs of the current physics build if there
    /// are any, else the CPU-timed ones if there are any.
    fn priced_by(&self) -> &Sums {
        if self.current_build.runs > 0 {
            &self.current_build
        } else if self.cpu_timed.runs > 0 {
            &self.cpu_timed
        } else {
            &self.wall_timed
        }
    }

    /// How many of [`Measured::priced_by`]'s runs were timed by wall clock only.
    fn wall_only(&self) -> usize {
        if self.cpu_timed.runs > 0 {
            0
        } else {
            self.wall_timed.runs
        }
    }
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
            let seconds = cost.unwrap_or(run.wall_seconds);
            let on_current_build = run.physics_build == Some(envs::PHYSICS_BUILD);
            if cost.is_some() && on_current_build {
                m.current_build.add(seconds, run.env_steps);
            }
            if cost.is_some() {
                m.cpu_timed.add(seconds, run.env_steps);
            } else {
                m.wall_timed.add(seconds, run.env_steps);
            }
        }
        model
    }

    /// Estimated CPU seconds of one run of `learner` on `task` with `budget` steps, if the task
    /// has been measured.
    pub fn run_seconds(&self, task: &str, learner: LearnerName, budget: u64) -> Option<f64> {
        let own = self
            .measured
            .get(&(task.to_owned(), learner))
            .map(Measured::priced_by);
        if !learner.takes_env_steps() {
            return own.map(|m| m.seconds / m.runs as f64);
        }
        let per_step = match own.filter(|m| m.env_steps > 0) {
            Some(m) => m.seconds / m.env_steps as f64,
            None => {
                let mut others: Vec<(LearnerName, &Sums)> = self
                    .measured
                    .iter()
                    .map(|((t, l), m)| (t, *l, m.priced_by()))
                    .filter(|(t, l, m)| *t == task && l.takes_env_steps() && m.env_steps > 0)
                    .map(|(_, l, m)| (l, m))
                    .collect();
                // Summed in the order of the names' spellings, the order plans have always
                // used, so that an estimate's rounding is the same from version to version.
                others.sort_by_key(|(l, _)| l.as_str());
                let (cpu, steps) = others.iter().fold((0.0, 0u64), |(c, s), (_, m)| {
                    (c + m.seconds, s + m.env_steps)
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
            measured_runs: self.measured.values().map(|m| m.priced_by().runs).sum(),
            wall_only: self.measured.values().map(Measured::wall_only).sum(),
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
    use crate::run_file::RUN_FORMAT;
    use crate::settings::SweepSettings;
    use envs::Env;

    /// A finished GAIL run on cart-pole of `steps` steps and `wall` seconds, with `cpu` CPU
    /// seconds if it recorded them.
    fn gail_run(wall: f64, cpu: Option<f64>, steps: u64) -> RunResult {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        RunResult {
            format: RUN_FORMAT,
            expert: String::new(),
            learner: LearnerName::Gail,
            seed: 0,
            settings: SweepSettings::defaults(&spec).unwrap(),
            final_return: 0.0,
            final_score: 0.0,
            env_steps: steps,
            iterations: 1,
            wall_seconds: wall,
            cpu_seconds: cpu,
            threads: None,
            physics_build: None,
            physics: None,
            cpu: None,
            time_spent: None,
            curve: Vec::new(),
            config: None,
            diagnostics: None,
            warm_start_config: None,
            resumed_at: Vec::new(),
        }
    }

    /// A run that shared its core took 100 s of wall time for 10 s of CPU time; once the task
    /// and learner have one CPU-timed run, the wall-timed ones no longer price it (10 s per
    /// 1,000 steps, not (10 + 100) / 2,000), and the estimate rests on no wall-timed run.
    #[test]
    fn cpu_timed_runs_price_a_learner_without_its_wall_timed_ones() {
        let wall_only = CostModel::from_runs([gail_run(100.0, None, 1000)]);
        assert_eq!(
            wall_only.run_seconds("cartpole", LearnerName::Gail, 1000),
            Some(100.0)
        );
        let estimate = wall_only.estimate([("cartpole", LearnerName::Gail, 1000)]);
        assert_eq!((estimate.measured_runs, estimate.wall_only), (1, 1));

        let both = CostModel::from_runs([
            gail_run(100.0, None, 1000),
            gail_run(100.0, Some(10.0), 1000),
        ]);
        assert_eq!(
            both.run_seconds("cartpole", LearnerName::Gail, 1000),
            Some(10.0)
        );
        // So does a learner that borrows GAIL's cost.
        assert_eq!(
            both.run_seconds("cartpole", LearnerName::Ebgail, 2000),
            Some(20.0)
        );
        let estimate = both.estimate([("cartpole", LearnerName::Gail, 1000)]);
        assert_eq!((estimate.measured_runs, estimate.wall_only), (1, 0));
    }

    /// Runs on an earlier build of the physics took 30 s per 1,000 steps, one on the current
    /// build 20 s: once there is one, the earlier ones no longer price the task and learner,
    /// and a wall-timed run on the current build does not count as one.
    #[test]
    fn runs_of_the_current_physics_build_price_a_learner_without_the_earlier_ones() {
        let on = |build: Option<u32>, wall: f64, cpu: Option<f64>| RunResult {
            physics_build: build,
            physics: None,
            ..gail_run(wall, cpu, 1000)
        };
        let earlier = [
            on(None, 30.0, Some(30.0)),
            on(Some(envs::PHYSICS_BUILD - 1), 30.0, Some(30.0)),
            on(Some(envs::PHYSICS_BUILD), 50.0, None),
        ];
        let model = CostModel::from_runs(earlier.clone());
        assert_eq!(
            model.run_seconds("cartpole", LearnerName::Gail, 1000),
            Some(30.0)
        );
        let mut runs = earlier.to_vec();
        runs.push(on(Some(envs::PHYSICS_BUILD), 25.0, Some(20.0)));
        let model = CostModel::from_runs(runs);
        assert_eq!(
            model.run_seconds("cartpole", LearnerName::Gail, 2000),
            Some(40.0)
        );
        let estimate = model.estimate([("cartpole", LearnerName::Gail, 1000)]);
        assert_eq!((estimate.measured_runs, estimate.wall_only), (1, 0));
    }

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
                current_build: Sums::default(),
                cpu_timed: Sums {
                    seconds: cpu_seconds,
                    env_steps,
                    runs: 1,
                },
                wall_timed: Sums::default(),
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
