//! Every task reproduces the fingerprint pinned in `src/pinned.rs` ([`envs::PINNED`]): the spec,
//! then a long run of seeded random actions through [`envs::make`] with a reset after every
//! episode end, every observation, reward and flag hashed bit for bit.
//!
//! The pins were taken from the code that made the committed experts and results ("version 1"
//! of the physics); a refactoring of `envs/` must leave all of them unchanged. A deliberate
//! change of a task's dynamics, observation, reward, termination, reset or spec shows up here
//! first, and invalidates that task's experts and results.

use envs::{FINGERPRINT_STEPS, PINNED, fingerprint};

#[test]
fn every_task_reproduces_its_committed_trajectory_fingerprint() {
    let pinned: Vec<&str> = PINNED.iter().map(|p| p.task).collect();
    let missing: Vec<String> = envs::task_names()
        .into_iter()
        .filter(|name| !pinned.contains(name))
        .map(|name| {
            let now = fingerprint(name, FINGERPRINT_STEPS).unwrap().hash;
            format!("{name}: not pinned; its fingerprint is {now:#018x}")
        })
        .collect();
    assert!(
        missing.is_empty() && pinned == envs::task_names(),
        "every registered task needs its row in envs/registry/src/pinned.rs, in the registry's \
         order:\n{}",
        missing.join("\n")
    );
    let changed: Vec<String> = PINNED
        .iter()
        .filter_map(|p| {
            let now = fingerprint(p.task, FINGERPRINT_STEPS).unwrap();
            // Every run crosses resets, so the reset distribution is covered too.
            assert!(
                now.episodes >= 2,
                "{}: only {} episodes ended",
                p.task,
                now.episodes
            );
            (now.hash != p.fingerprint).then(|| {
                format!(
                    "{} (version {}): pinned {:#018x}, now {:#018x}",
                    p.task, p.version, p.fingerprint, now.hash
                )
            })
        })
        .collect();
    assert!(
        changed.is_empty(),
        "trajectories changed bitwise: a new dynamics is a new version of the task (bump its \
         row's version in envs/registry/src/pinned.rs and pin the new fingerprint), with its \
         expert retrained and its results rerun:\n{}",
        changed.join("\n")
    );
}

#[test]
fn the_fingerprint_depends_on_every_step() {
    // One step fewer must hash differently, or the test above would prove nothing.
    let hash = |name, steps| fingerprint(name, steps).unwrap().hash;
    assert_ne!(hash("cartpole", 100), hash("cartpole", 99));
    assert_ne!(hash("hopper", 10), hash("hopper", 9));
}

#[test]
fn every_pinned_row_has_its_own_gymnasium_name() {
    let mut names: Vec<&str> = PINNED.iter().map(|p| p.gym_name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), PINNED.len());
    assert!(PINNED.iter().all(|p| p.version >= 1));
    assert_eq!(envs::pinned("walker").unwrap().gym_name, "Walker2d");
}
