//! What "expert" means for each task ([`Criterion`]) and how one is trained ([`Recipe`]).

use envs::{EnvSpec, TaskFamily};
use imitation::Episode;
use nn::{ConfigError, check};
use trpo::TrpoConfig;

/// What "solved" means for a task (issue: experts must be good, not merely better than random).
#[derive(Clone, Copy, Debug)]
pub enum Criterion {
    /// At least this fraction of episodes run to the time limit.
    FullHorizon(f64),
    /// Every episode ends at the goal: observation component `index` at least `goal`.
    ReachGoal {
        /// Observation component holding the position.
        index: usize,
        /// Goal position.
        goal: f32,
    },
    /// At least `full_horizon` of the episodes run to the time limit and the mean return is at
    /// least `min_mean_return` (a robot that walks, not one that stands still).
    Walks {
        /// Fraction of episodes that must not terminate.
        full_horizon: f64,
        /// Threshold on the mean return over the episodes.
        min_mean_return: f64,
    },
    /// Every episode runs to the limit and its mean reward over the last `steps` steps is at
    /// least `min_mean_reward` (a swing-up brought up and held).
    Held {
        /// Steps at the end of the episode.
        steps: usize,
        /// Threshold on their mean reward.
        min_mean_reward: f64,
    },
}

impl Criterion {
    /// Checks the thresholds, and that a goal's observation component exists in `spec`'s task
    /// (else judging an episode would index past its final observation).
    ///
    /// # Errors
    /// [`ConfigError`] naming the field.
    pub fn validate(&self, spec: &EnvSpec) -> Result<(), ConfigError> {
        match *self {
            Criterion::FullHorizon(f) => check::unit_interval("full_horizon", f),
            Criterion::ReachGoal { index, goal } => {
                if index >= spec.obs_dim {
                    return Err(ConfigError::new(
                        "index",
                        format!("below the task's {} observations", spec.obs_dim),
                        index,
                    ));
                }
                check::finite("goal", goal)
            }
            Criterion::Walks {
                full_horizon,
                min_mean_return,
            } => {
                check::unit_interval("full_horizon", full_horizon)?;
                check::finite("min_mean_return", min_mean_return)
            }
            Criterion::Held {
                steps,
                min_mean_reward,
            } => {
                check::at_least_one("steps", steps)?;
                check::finite("min_mean_reward", min_mean_reward)
            }
        }
    }

    /// The criterion in words, as `meta.json` records it.
    pub(crate) fn describe(&self) -> String {
        match self {
            Criterion::FullHorizon(f) => format!(
                "at least {:.0}% of episodes run to the time limit",
                f * 100.0
            ),
            Criterion::Walks {
                full_horizon,
                min_mean_return,
            } => format!(
                "at least {:.0}% of episodes run to the time limit and the mean return is at least {min_mean_return}",
                full_horizon * 100.0
            ),
            Criterion::ReachGoal { index, goal } => {
                format!("every episode reaches the goal (obs[{index}] >= {goal})")
            }
            Criterion::Held {
                steps,
                min_mean_reward,
            } => {
                format!(
                    "every episode runs to the limit with mean reward >= {min_mean_reward} over its last {steps} steps"
                )
            }
        }
    }

    /// Whether one episode is a success under this criterion.
    pub(crate) fn episode_ok(&self, episode: &Episode, tail_mean: f64) -> bool {
        match *self {
            Criterion::FullHorizon(_) | Criterion::Walks { .. } => !episode.terminated,
            Criterion::ReachGoal { index, goal } => {
                episode.terminated && episode.final_obs[index] >= goal
            }
            Criterion::Held {
                min_mean_reward, ..
            } => !episode.terminated && tail_mean >= min_mean_reward,
        }
    }

    /// Whether a set of episodes meets the criterion.
    pub(crate) fn holds(&self, episodes: &[Episode], tail_means: &[f64]) -> bool {
        let ok = episodes
            .iter()
            .zip(tail_means)
            .filter(|(e, t)| self.episode_ok(e, **t))
            .count();
        let needed = match *self {
            Criterion::FullHorizon(f)
            | Criterion::Walks {
                full_horizon: f, ..
            } => f,
            _ => 1.0,
        };
        let walks = match *self {
            Criterion::Walks {
                min_mean_return, ..
            } => {
                episodes.iter().map(|e| e.ret).sum::<f64>()
                    >= min_mean_return * episodes.len() as f64
            }
            _ => true,
        };
        walks && ok as f64 >= needed * episodes.len() as f64
    }

    /// Steps at the end of an episode whose mean reward the criterion looks at (1 where it
    /// looks at none).
    pub(crate) fn tail(&self) -> usize {
        match *self {
            Criterion::Held { steps, .. } => steps,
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
    /// When the expert is good enough.
    pub criterion: Criterion,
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

/// The recipe for `spec`'s task: the protocol's budgets for its family and its criterion.
pub fn recipe(spec: &EnvSpec) -> Recipe {
    let criterion = match spec.name {
        "mountain-car" => Criterion::ReachGoal {
            index: 0,
            goal: 0.6,
        },
        // Reward cos(theta): upright is 1.
        "cartpole-swingup" => Criterion::Held {
            steps: 100,
            min_mean_reward: 0.95,
        },
        // Reward minus the tip's distance to the upright target (2 m away when hanging).
        "acrobot" => Criterion::Held {
            steps: 100,
            min_mean_reward: -0.3,
        },
        // Moving forward at about 0.5 m/s on average over 1000 steps on top of the alive bonus
        // (1 per step for Hopper, Walker, Ant; 5 for the humanoids, whose forward term is
        // weighted 1.25), and 0.04 m/s for the slow Swimmer.
        "hopper" | "walker" | "ant" => Criterion::Walks {
            full_horizon: 0.9,
            min_mean_return: 1500.0,
        },
        "half-cheetah" => Criterion::Walks {
            full_horizon: 0.9,
            min_mean_return: 1000.0,
        },
        "swimmer" => Criterion::Walks {
            full_horizon: 0.9,
            min_mean_return: 40.0,
        },
        "humanoid" | "simple-humanoid" => Criterion::Walks {
            full_horizon: 0.9,
            min_mean_return: 5600.0,
        },
        _ if spec.family == TaskFamily::Locomotion => Criterion::FullHorizon(0.9),
        _ => Criterion::FullHorizon(1.0),
    };
    match spec.family {
        TaskFamily::Basic => Recipe {
            num_envs: 10,
            steps_per_iteration: 5_000,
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
            num_envs: 50,
            steps_per_iteration: 50_000,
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
    }
}
