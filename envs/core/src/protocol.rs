//! What the paper's protocol asks of each task, beside its dynamics: the dataset sizes of
//! Figure 2, the environment budget at which the learners are compared, how the demonstrations
//! are subsampled for every learner, where their policies
//! start, and when a trained expert is good enough to record demonstrations from. One
//! [`TaskProtocol`] per task, defined in the crate that defines the task and served by the
//! registry (`envs::protocol`), so that adding a task is one edit in one crate.

/// The protocol of one task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskProtocol {
    /// The numbers of expert trajectories on Figure 2's x axis, smallest first: 1, 4, 7, 10 on
    /// the basic tasks and 4, 11, 18, 25 on locomotion (the paper, after GAIL's protocol); 80,
    /// 160, 240 on the humanoids, GAIL's sizes, for which the paper says only "more".
    pub dataset_sizes: &'static [usize],
    /// The dataset size of a one-size comparison (`compare --task T`): the largest of
    /// `dataset_sizes`, except on the humanoids, where it is the smallest (80), the cheapest
    /// that GAIL's protocol used.
    pub default_trajectories: usize,
    /// Environment steps per learner run: enough for every learner to reach its plateau.
    pub budget: u64,
    /// Every learner's demonstration data keeps one state-action pair in this many of each
    /// expert trajectory, from a random offset (GAIL's `data_subsamp_freq`, which its pipeline
    /// applies to behavioural cloning as much as to GAIL): 20 on locomotion and the humanoids,
    /// 10 on cart-pole, 5 on mountain car and the acrobot. Consecutive expert steps are nearly
    /// duplicates, so the pairs kept stand for the trajectory without repeating it.
    pub demonstration_step: usize,
    /// Environment steps per run in GAIL's pipeline, which the paper's experiments follow: 301
    /// iterations of 5,000 (1.5M) on the classic tasks, 501 of 50,000 (25M) on locomotion and
    /// 1,501 of 50,000 (75M) on Humanoid. `budget` is ours; the tables print both, since a
    /// comparison at a fraction of this budget measures how fast each learner learns more than
    /// where it ends.
    pub paper_budget: u64,
    /// Where the adversarial learners' policies start.
    pub start: StartingPolicy,
    /// When a trained expert counts as solving the task.
    pub expert: ExpertCriterion,
}

/// Where an adversarial learner's policy starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartingPolicy {
    /// A randomly initialised policy, as in the paper's Algorithm 1.
    Random,
    /// The policy behavioural cloning fits to the same demonstrations with the run's seed, as
    /// OpenAI baselines' GAIL does with `--pretrained`.
    Cloned,
}

/// What "solved" means for a task's expert: good, not merely better than random.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ExpertCriterion {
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

impl TaskProtocol {
    /// The largest dataset size, which the committed demonstrations must hold.
    pub fn largest_dataset(&self) -> usize {
        self.dataset_sizes.iter().copied().max().unwrap_or(0)
    }
}

/// One task as its crate lists it for the registry: its name, a constructor of the raw task,
/// and its protocol. A task crate's `TASKS` table is the one place a task is registered.
#[derive(Clone, Copy)]
pub struct TaskEntry {
    /// The registry name (`cartpole`, `hopper`, ...).
    pub name: &'static str,
    /// Builds the raw task (the registry wraps it in `Checked`).
    pub make: fn() -> Box<dyn crate::Env>,
    /// What the paper's protocol asks of it.
    pub protocol: TaskProtocol,
}

/// The names of `entries`, in order (for a task crate's `TASK_NAMES`).
pub const fn names<const N: usize>(entries: &[TaskEntry; N]) -> [&'static str; N] {
    let mut names = [""; N];
    let mut i = 0;
    while i < N {
        names[i] = entries[i].name;
        i += 1;
    }
    names
}

/// The entry named `name` among `entries`.
pub fn find(entries: &[TaskEntry], name: &str) -> Option<TaskEntry> {
    entries.iter().find(|e| e.name == name).copied()
}
