//! The protocol of each locomotion task (see [`envs_core::TaskProtocol`]).

use envs_core::{ExpertCriterion, StartingPolicy, TaskProtocol};

/// The protocol of the locomotion task `name`, or `None` if this crate has no such task.
///
/// The expert criteria ask for forward motion at about 0.5 m/s on average over 1000 steps on
/// top of the alive bonus (1 per step for Hopper, Walker and Ant; 5 for the humanoids, whose
/// forward term is weighted 1.25), and 0.04 m/s for the slow Swimmer.
pub fn protocol(name: &str) -> Option<TaskProtocol> {
    let walks = |min_mean_return| ExpertCriterion::Walks {
        full_horizon: 0.9,
        min_mean_return,
    };
    let (dataset_sizes, default_trajectories): (&'static [usize], usize) = match name {
        "simple-humanoid" | "humanoid" => (&[80, 160, 240], 80),
        _ => (&[4, 11, 18, 25], 25),
    };
    let expert = match name {
        "hopper" | "walker" | "ant" => walks(1500.0),
        "half-cheetah" => walks(1000.0),
        "swimmer" => walks(40.0),
        "simple-humanoid" | "humanoid" => walks(5600.0),
        _ => return None,
    };
    Some(TaskProtocol {
        dataset_sizes,
        default_trajectories,
        budget: 5_000_000,
        start: StartingPolicy::Random,
        expert,
    })
}
