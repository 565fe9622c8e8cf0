//! The protocol of each basic task (see [`envs_core::TaskProtocol`]).

use envs_core::{ExpertCriterion, StartingPolicy, TaskProtocol};

use crate::{Acrobot, Cartpole, CartpoleSwingup, DoublePendulum, MountainCar};

/// Figure 2's sizes on the basic tasks.
const SIZES: &[usize] = &[1, 4, 7, 10];

/// The protocol of the basic task `name`, or `None` if this crate has no such task.
pub fn protocol(name: &str) -> Option<TaskProtocol> {
    let basic = |budget, start, expert| TaskProtocol {
        dataset_sizes: SIZES,
        default_trajectories: 10,
        budget,
        start,
        expert,
    };
    let balance = ExpertCriterion::FullHorizon(1.0);
    Some(match name {
        Cartpole::NAME | DoublePendulum::NAME => basic(300_000, StartingPolicy::Random, balance),
        MountainCar::NAME => basic(
            300_000,
            StartingPolicy::Random,
            ExpertCriterion::ReachGoal {
                index: 0,
                goal: crate::mountain_car::GOAL_X,
            },
        ),
        // From a random policy no adversarial learner held the pole up in 3M steps (scaled
        // scores 0.14-0.60 over 5 seeds); started from BC's policy, which swings the pole up but
        // lets it fall, GAIL and EB-GAIL held it within 100k steps, so this task starts from
        // cloning and gets 1M. The reward is cos(theta): upright is 1.
        CartpoleSwingup::NAME => basic(
            1_000_000,
            StartingPolicy::Cloned,
            ExpertCriterion::Held {
                steps: 100,
                min_mean_reward: 0.95,
            },
        ),
        // The pump and the balance take every learner 3M steps to plateau. The reward is minus
        // the tip's distance to the upright target (2 m away when hanging).
        Acrobot::NAME => basic(
            3_000_000,
            StartingPolicy::Random,
            ExpertCriterion::Held {
                steps: 100,
                min_mean_reward: -0.3,
            },
        ),
        _ => return None,
    })
}
