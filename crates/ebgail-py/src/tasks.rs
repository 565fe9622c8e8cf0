//! The tasks' Gymnasium ids, made from the registry's pinned table (`envs::PINNED`).
//!
//! Gymnasium's rule is that an id's version changes whenever the environment's dynamics do, so
//! that a result recorded against `ebgail_rs/Hopper-v1` always means the same MDP. The
//! registry pins each task's version with the fingerprint of the dynamics it names, and its
//! test fails when they drift; the ids here are only read from those rows, so the binding keeps
//! no table of its own that could disagree.

use envs::Pinned;

/// Gymnasium namespace of every id.
pub const NAMESPACE: &str = "ebgail_rs";

/// `ebgail_rs/Hopper-v1`.
pub fn gym_id(task: &Pinned) -> String {
    format!("{NAMESPACE}/{}-v{}", task.gym_name, task.version)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_task_has_one_id_in_the_registrys_order() {
        let names: Vec<&str> = envs::PINNED.iter().map(|t| t.task).collect();
        assert_eq!(names, envs::task_names());
        let mut ids: Vec<String> = envs::PINNED.iter().map(gym_id).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), envs::PINNED.len());
        assert_eq!(
            gym_id(envs::pinned("hopper").unwrap()),
            "ebgail_rs/Hopper-v1"
        );
    }
}
