//! GAIL on cart-pole from the committed expert: it must beat a random policy within a small
//! budget.

use gail::{GailConfig, gail};
use testkit::{adversarial_score_after, committed_expert_context, config_error};

#[test]
fn gail_beats_random_on_cartpole_within_a_small_budget() {
    let (ctx, expert) = committed_expert_context("cartpole", 4, 7);
    let config = GailConfig::for_family(ctx.spec.family);
    let mut learner = gail(&config, &ctx).unwrap();
    let score = adversarial_score_after(&mut learner, &expert, ITERATIONS, "D");
    assert!(score > THRESHOLD, "scaled score {score}");
}

#[test]
fn a_bad_config_is_a_config_error_naming_the_field() {
    let (ctx, _) = committed_expert_context("cartpole", 1, 1);
    let config = GailConfig {
        lr: f32::NAN,
        ..GailConfig::for_family(ctx.spec.family)
    };
    let reason = config_error(gail(&config, &ctx), "gail");
    assert!(reason.contains("lr"), "{reason}");
}

// Measured (seed 7, 4 trajectories, 5,000 steps x 10 envs per iteration, dev test profile;
// `cargo test -p gail --test cartpole -- --nocapture`):
// scaled score after iteration 1..30 = 0.03 0.08 0.13 0.63 0.19 0.46 0.95, then 1.00 from
// iteration 8 to 20, a dip to 0.45 and 0.37 at 21-22, and 1.00 again to 30 (30 iterations in
// 8.9 s). 12 iterations with threshold 0.5 leaves margin on both.
// Seeds 1, 2, 3 (same setup) reached 1.00 at iterations 9, 7 and 8 and stayed there to 12.
const ITERATIONS: usize = 12;
const THRESHOLD: f64 = 0.5;

/// A run checkpointed after 2 iterations and resumed in a learner built afresh goes on bit for
/// bit as the run that was never stopped.
#[test]
fn a_checkpointed_run_resumes_bit_for_bit() {
    testkit::assert_resumes_bit_for_bit("cartpole", 2, |ctx| {
        gail(&GailConfig::for_family(ctx.spec.family), ctx).unwrap()
    });
}
