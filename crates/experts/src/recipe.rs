//! What "expert" means for each task ([`Criterion`]) and how one is trained ([`Recipe`]).

use envs::{EnvError, EnvSpec, ExpertCriterion, Sampling, TaskFamily};
use imitation::Episode;
use nn::{ConfigError, check};
use trpo::TrpoConfig;

/// How an expert's episodes are judged against its task's [`ExpertCriterion`].
pub(crate) trait Judge {
    /// Checks the thresholds, and that a goal's observation component exists in `spec`'s task
    /// (else judging an episode would index past its final observation).
    ///
    /// # Errors
    /// [`ConfigError`] naming the field.
    fn validate(&self, spec: &EnvSpec) -> Result<(), ConfigError>;

    /// The criterion in words, as `meta.json` records it.
    fn describe(&self) -> String;

    /// Whether one episode is a success under this criterion.
    fn episode_ok(&self, episode: &Episode, tail_mean: f64) -> bool;

    /// Whether a set of episodes meets the criterion.
    fn holds(&self, episodes: &[Episode], tail_means: &[f64]) -> bool;

    /// Steps at the end of an episode whose mean reward the criterion looks at (1 where it
    /// looks at none).
    fn tail(&self) -> usize;
}

impl Judge for ExpertCriterion {
    fn validate(&self, spec: &EnvSpec) -> Result<(), ConfigError> {
        match *self {
            ExpertCriterion::FullHorizon(f) => check::unit_interval("full_horizon", f),
            ExpertCriterion::ReachGoal { index, goal } => {
                if index >= spec.obs_dim {
                    return Err(ConfigError::new(
                        "index",
                        format!("below the task's {} observations", spec.obs_dim),
                        index,
                    ));
                }
                check::finite("goal", goal)
            }
            ExpertCriterion::Walks {
                full_horizon,
                min_mean_return,
            } => {
                check::unit_interval("full_horizon", full_horizon)?;
                check::finite("min_mean_return", min_mean_return)
            }
            ExpertCriterion::Held {
                steps,
                min_mean_reward,
            } => {
                check::at_least_one("steps", steps)?;
                check::finite("min_mean_reward", min_mean_reward)
            }
        }
    }

    fn describe(&self) -> String {
        match self {
            ExpertCriterion::FullHorizon(f) => format!(
                "at least {:.0}% of episodes run to the time limit",
                f * 100.0
            ),
            ExpertCriterion::Walks {
                full_horizon,
                min_mean_return,
            } => format!(
                "at least {:.0}% of episodes run to the time limit and the mean return is at least {min_mean_return}",
                full_horizon * 100.0
            ),
            ExpertCriterion::ReachGoal { index, goal } => {
                format!("every episode reaches the goal (obs[{index}] >= {goal})")
            }
            ExpertCriterion::Held {
                steps,
                min_mean_reward,
            } => {
                format!(
                    "every episode runs to the limit with mean reward >= {min_mean_reward} over its last {steps} steps"
                )
            }
        }
    }

    fn episode_ok(&self, episode: &Episode, tail_mean: f64) -> bool {
        match *self {
            ExpertCriterion::FullHorizon(_) | ExpertCriterion::Walks { .. } => !episode.terminated,
            ExpertCriterion::ReachGoal { index, goal } => {
                episode.terminated && episode.final_obs[index] >= goal
            }
            ExpertCriterion::Held {
                min_mean_reward, ..
            } => !episode.terminated && tail_mean >= min_mean_reward,
        }
    }

    fn holds(&self, episodes: &[Episode], tail_means: &[f64]) -> bool {
        let ok = episodes
            .iter()
            .zip(tail_means)
            .filter(|(e, t)| self.episode_ok(e, **t))
            .count();
        let needed = match *self {
            ExpertCriterion::FullHorizon(f)
            | ExpertCriterion::Walks {
                full_horizon: f, ..
            } => f,
            _ => 1.0,
        };
        let walks = match *self {
            ExpertCriterion::Walks {
                min_mean_return, ..
            } => {
                episodes.iter().map(|e| e.ret).sum::<f64>()
                    >= min_mean_return * episodes.len() as f64
            }
            _ => true,
        };
        walks && ok as f64 >= needed * episodes.len() as f64
    }

    fn tail(&self) -> usize {
        match *self {
            ExpertCriterion::Held { steps, .. } => steps,
            _ => 1,
        }
    }
}

/// How an expert is trained for one task.
#[derive(Clone, Debug)]
pub struct Recipe {
    /// Environment copies sampled in parallel.
    pub num_envs: usize,
    /// Environment steps per TRPO iteration (the protocol: 5,000 basic, 50,000 locomotion).
    pub steps_per_iteration: usize,
    /// Upper bound on iterations.
    pub max_iterations: usize,
    /// Iterations between selection evaluations.
    pub eval_every: usize,
    /// Episodes per selection evaluation (each in both action modes).
    pub selection_episodes: usize,
    /// Stop once this many consecutive selection evaluations met the criterion (basic tasks:
    /// one lucky evaluation is not a robust expert); `None` trains to `max_iterations` and keeps
    /// the best policy that meets it.
    pub stop_after_solved_streak: Option<usize>,
    /// Demonstration trajectories to record (10 basic, 25 locomotion).
    pub demo_episodes: usize,
    /// When the expert is good enough (the task's protocol, [`envs::TaskProtocol::expert`]).
    pub criterion: ExpertCriterion,
    /// TRPO settings.
    pub trpo: TrpoConfig,
}

impl Recipe {
    /// Checks every field for `spec`'s task, naming the first one outside its range: a zero
    /// would divide by zero (`eval_every`), sample nothing or never stop.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field (`criterion.*`, `trpo.*` for the nested ones).
    pub fn validate(&self, spec: &EnvSpec) -> Result<(), ConfigError> {
        check::at_least_one("num_envs", self.num_envs)?;
        if self.steps_per_iteration < self.num_envs {
            return Err(ConfigError::new(
                "steps_per_iteration",
                format!("at least num_envs ({}, one step per copy)", self.num_envs),
                self.steps_per_iteration,
            ));
        }
        check::at_least_one("max_iterations", self.max_iterations)?;
        check::at_least_one("eval_every", self.eval_every)?;
        check::at_least_one("selection_episodes", self.selection_episodes)?;
        if let Some(streak) = self.stop_after_solved_streak {
            check::at_least_one("stop_after_solved_streak", streak)?;
        }
        check::at_least_one("demo_episodes", self.demo_episodes)?;
        self.criterion
            .validate(spec)
            .map_err(|e| e.within("criterion"))?;
        self.trpo.validate().map_err(|e| e.within("trpo"))
    }
}

/// The recipe for `spec`'s task: the protocol's budgets for its family and the task's own
/// criterion ([`envs::protocol`]).
///
/// # Errors
/// [`EnvError::UnknownTask`] for a task without a protocol.
pub fn recipe(spec: &EnvSpec) -> Result<Recipe, EnvError> {
    let criterion = envs::protocol(spec.name)?.expert;
    let Sampling {
        steps_per_iteration,
        num_envs,
    } = spec.family.sampling();
    Ok(match spec.family {
        TaskFamily::Basic => Recipe {
            num_envs,
            steps_per_iteration,
            max_iterations: 300,
            eval_every: 2,
            // As many as the final evaluation: "every episode" must hold on 50, not on 10.
            selection_episodes: 50,
            stop_after_solved_streak: Some(3),
            demo_episodes: 10,
            criterion,
            trpo: TrpoConfig::default(),
        },
        TaskFamily::Locomotion => Recipe {
            num_envs,
            steps_per_iteration,
            max_iterations: 500,
            eval_every: 5,
            selection_episodes: 10,
            stop_after_solved_streak: None,
            demo_episodes: 25,
            criterion,
            trpo: TrpoConfig {
                fisher_fraction: 0.2,
                ..TrpoConfig::default()
            },
        },
    })
}
