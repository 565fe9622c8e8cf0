//! The committed experts load, match their task, and reproduce their recorded returns.

use std::path::PathBuf;

use envs::Env;
use imitation::{ActionMode, Expert, evaluate};

fn experts_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../experts")
}

/// Episodes re-run per expert: the first seeds of its recorded 50-episode evaluation.
const EPISODES: usize = 5;

#[test]
fn committed_experts_load_and_reproduce_their_recorded_returns() {
    let mut checked = Vec::new();
    for task in envs::task_names() {
        let dir = experts_dir().join(task);
        if !dir.join("meta.json").exists() {
            continue;
        }
        let spec = envs::make(task).unwrap().spec().clone();
        let expert = Expert::load(&dir, &spec).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            expert.meta.solved,
            "{task}: committed expert does not meet its criterion"
        );
        assert_eq!(expert.demos.obs_dim, spec.obs_dim);
        let stored = expert.demos.num_episodes();
        let wanted = if spec.family == envs::TaskFamily::Basic {
            10
        } else {
            25
        };
        assert_eq!(
            stored, wanted,
            "{task}: demonstrations hold {stored} trajectories"
        );

        let first_seed = expert.meta.expert.first_seed;
        let eval = evaluate(
            &expert.snapshot,
            || envs::make(task).unwrap(),
            EPISODES,
            first_seed,
            ActionMode::Deterministic,
        )
        .unwrap();
        let recorded = &expert.meta.expert.returns[..EPISODES];
        let scale = expert.meta.expert.mean.abs().max(1.0);
        for (i, (&now, &then)) in eval.returns.iter().zip(recorded).enumerate() {
            // Bitwise on the machine that recorded them; the tolerance only allows for another
            // CPU's floating-point paths in faer's kernels.
            assert!(
                (now - then).abs() <= 0.02 * scale,
                "{task}: episode {i} returned {now}, the recorded evaluation {then}"
            );
        }
        checked.push(task);
    }
    assert!(
        checked.contains(&"cartpole"),
        "the cart-pole expert must be committed (checked: {checked:?})"
    );
}
