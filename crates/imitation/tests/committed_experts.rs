//! Every committed expert (`experts/<task>/`) loads through the checked loaders: its
//! `meta.json` (returns apart by more than rounding), `policy.json` (shapes, finite values,
//! normaliser domain) and `demos.npz` (finite values, actions within `ACTION_LIMIT`).

use std::path::Path;

use envs::Env;
use imitation::{ACTION_LIMIT, Expert};

#[test]
fn every_committed_expert_loads_with_its_actions_within_the_limit() {
    let experts = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experts");
    let mut loaded = 0;
    for task in envs::task_names() {
        let spec = envs::make(task).unwrap().spec().clone();
        let expert = Expert::load(&experts.join(task), &spec).unwrap_or_else(|e| panic!("{e}"));
        let largest = expert.demos.acts.iter().fold(0.0f32, |m, a| m.max(a.abs()));
        let outside = expert.demos.acts.iter().filter(|a| a.abs() > 1.0).count();
        // Printed for docs/testing.md (`-- --nocapture`): how far the experts' samples step
        // outside [-1, 1], against the limit of 10.
        println!(
            "{task}: {} steps, largest |action| {largest:.3}, {outside} of {} components beyond 1",
            expert.demos.len(),
            expert.demos.acts.len()
        );
        assert!(largest <= ACTION_LIMIT);
        loaded += 1;
    }
    assert_eq!(loaded, envs::task_names().len());
    assert_eq!(loaded, 12, "one committed expert per task");
}
