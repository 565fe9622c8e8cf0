//! Property tests of a run's checkpoint as a resuming sweep reads it: [`checkpoint::read`],
//! then [`imitation::Learner::resume`] with the learner's part, then training on. Arbitrary
//! bytes, and byte-level and number-level damage to a valid checkpoint of a GAIL run on
//! cart-pole, give an error naming the file (the sweep then starts the run afresh), a learner
//! that refuses the state, or a learner that trains on: two more iterations that succeed or
//! fail with an error, never a panic, and (when the damage left every number moderate) a
//! policy of finite weights. The case count is `PROPTEST_CASES` (default 48).

#[path = "../../imitation/tests/common/mutations.rs"]
mod mutations;

use std::path::PathBuf;
use std::sync::OnceLock;

use compare::checkpoint::{self, CHECKPOINT_FORMAT, Progress, RunCheckpoint};
use compare::diagnostics::Diagnostics;
use gail::{GailConfig, gail};
use imitation::{Learner, LearnerContext, LearnerError};
use mutations::*;
use proptest::prelude::*;

const IDENTITY: &str = "a GAIL run on cart-pole";

fn context() -> &'static LearnerContext {
    static CTX: OnceLock<LearnerContext> = OnceLock::new();
    CTX.get_or_init(|| testkit::committed_expert_context("cartpole", 2, 1).0)
}

fn learner() -> impl Learner {
    let ctx = context();
    gail(&GailConfig::for_family(ctx.spec.family), ctx).unwrap()
}

/// A checkpoint of two iterations, as the sweep writes it.
fn valid_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let mut trained = learner();
        let (mut steps, mut diagnostics) = (0, Diagnostics::default());
        for _ in 0..2 {
            let report = trained.train_iteration().unwrap();
            steps += report.env_steps;
            diagnostics.push(steps, &report);
        }
        let saved = RunCheckpoint {
            format: CHECKPOINT_FORMAT,
            identity: IDENTITY.into(),
            progress: Progress {
                env_steps: steps,
                iterations: 2,
                curve: vec![(steps, 0.25)],
                diagnostics,
                evaluation_seconds: 0.5,
                wall_seconds: 3.0,
                cpu_seconds: 2.9,
                resumed_at: Vec::new(),
            },
            learner: serde_json::value::RawValue::from_string(trained.checkpoint().unwrap())
                .unwrap(),
        };
        serde_json::to_vec(&saved).unwrap()
    })
}

fn path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ebgail-checkpoint-props-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Reads `bytes` as the sweep does and, if they resume a learner, trains it on.
fn resume(bytes: &[u8]) {
    let file = path(&format!("{:016x}.checkpoint", fnv(bytes)));
    std::fs::write(&file, bytes).unwrap();
    let read = checkpoint::read(&file, IDENTITY);
    let _ = std::fs::remove_file(&file);
    let saved = match read {
        Ok(Some(saved)) => saved,
        Ok(None) => panic!("an existing file read as no checkpoint"),
        Err(e) => {
            assert!(e.contains(&file.display().to_string()), "{e}");
            return;
        }
    };
    let text = saved.learner.get();
    // The generator's 128-bit state (any value is one) and counters aside.
    let skip = ["rng", "t", "calls", "episodes"];
    let moderate = serde_json::from_str(text).is_ok_and(|v| moderate(&v, &skip));
    let mut resumed = learner();
    match resumed.resume(text) {
        Err(LearnerError::Checkpoint { learner, reason }) => {
            assert!(learner == "gail" && !reason.is_empty());
            return;
        }
        Err(e) => panic!("not a checkpoint error: {e}"),
        Ok(()) => {}
    }
    for _ in 0..2 {
        if resumed.train_iteration().is_err() {
            return;
        }
    }
    if moderate {
        let params = resumed.snapshot().policy.params();
        assert!(params.iter().all(|p| p.is_finite()), "non-finite weights");
    }
}

fn fnv(bytes: &[u8]) -> u64 {
    let mut hash = envs::Fnv::default();
    hash.bytes(bytes);
    hash.finish()
}

#[test]
fn the_valid_checkpoint_resumes_and_another_run_s_is_refused() {
    resume(valid_bytes());
    let file = path("other.checkpoint");
    std::fs::write(&file, valid_bytes()).unwrap();
    let e = checkpoint::read(&file, "another run")
        .err()
        .expect("another run's checkpoint is refused");
    assert!(e.contains("saved from another run"), "{e}");
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn arbitrary_bytes_are_no_checkpoint(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        resume(&bytes);
    }

    /// Bytes damaged, numbers swapped for hostile ones (huge, negative, out of range, not
    /// numbers), arrays (weights, moments, statistics, an episode's actions) lengthened or
    /// shortened.
    #[test]
    fn damaged_checkpoints_are_refused_or_train_on(mutations in json_file_mutations()) {
        resume(&apply_all(valid_bytes(), &mutations));
    }
}
