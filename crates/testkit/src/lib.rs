//! Shared fixtures of the learner crates' integration tests (bc, gail, gcl, ebgail): learner
//! contexts built from the committed experts, and bit-exact fingerprints of training runs.

use std::path::PathBuf;
use std::sync::Arc;

use envs::Env;
use imitation::{Expert, IterationReport, Learner, LearnerContext};

/// The committed expert of `task` (loaded from the repository's `experts/<task>/`) and a
/// protocol context (`LearnerContext::with_protocol`) holding its first `trajectories`
/// demonstration episodes, seeded with `seed`.
///
/// # Panics
///
/// If `task` is not registered, its expert does not load, or it holds fewer than `trajectories`
/// episodes.
pub fn committed_expert_context(
    task: &str,
    trajectories: usize,
    seed: u64,
) -> (LearnerContext, Expert) {
    let spec = envs::make(task).unwrap().spec().clone();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../experts")
        .join(task);
    let expert = Expert::load(&dir, &spec).unwrap();
    let name = spec.name;
    let demos = expert.demos.first_episodes(trajectories).unwrap();
    let make_env = Arc::new(move || Box::new(envs::make(name).unwrap()) as Box<dyn Env>);
    let ctx = LearnerContext::with_protocol(spec, demos, seed, make_env);
    (ctx, expert)
}

/// Runs `iterations` training iterations of `learner` and returns their reports with an FNV-1a
/// hash over the bits of everything they produce: each report's `Debug` text (Rust prints floats
/// with the shortest digits that round-trip, so the text is exact), then the final policy's
/// parameters and its observation statistics.
///
/// # Panics
///
/// If an iteration fails.
pub fn fingerprint(learner: &mut dyn Learner, iterations: usize) -> (u64, Vec<IterationReport>) {
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut reports = Vec::new();
    for _ in 0..iterations {
        let report = learner.train_iteration().unwrap();
        eat(format!("{report:?}").as_bytes());
        reports.push(report);
    }
    let snapshot = learner.snapshot();
    for p in snapshot.policy.params() {
        eat(&p.to_bits().to_le_bytes());
    }
    for m in snapshot.obs_normalizer.mean() {
        eat(&m.to_bits().to_le_bytes());
    }
    (hash, reports)
}
