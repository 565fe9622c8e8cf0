//! GCL on cart-pole from the committed expert: it must beat a random policy within a small
//! budget.

use gcl::{GclConfig, gcl};
use imitation::Learner;
use testkit::{adversarial_score_after, committed_expert_context, config_error};

#[test]
fn gcl_beats_random_on_cartpole_within_a_small_budget() {
    let (ctx, expert) = committed_expert_context("cartpole", 4, 7);
    let config = GclConfig::for_family(ctx.spec.family);
    let mut learner = gcl(&config, &ctx).unwrap();
    let score = adversarial_score_after(&mut learner, &expert, ITERATIONS, "cost");
    assert!(score > THRESHOLD, "scaled score {score}");
}

#[test]
fn a_bad_config_is_a_config_error_naming_the_field() {
    let (ctx, _) = committed_expert_context("cartpole", 1, 1);
    let config = GclConfig {
        lr: f32::NAN,
        ..GclConfig::for_family(ctx.spec.family)
    };
    let reason = config_error(gcl(&config, &ctx), "gcl");
    assert!(reason.contains("lr"), "{reason}");
}

// Measured (seed 7, 4 trajectories, 5,000 steps x 10 envs per iteration, dev test profile, BC's
// density for the demonstrations; `cargo test -p gcl --test cartpole -- --nocapture`): scaled
// score after iteration 1..12 = 0.02 0.03 0.07 0.12 0.18 0.24 0.26 0.96, then 1.00 from
// iteration 9. Seeds 1, 2, 3 (same setup) reached 1.00 at iterations 9, 8 and 9 and stayed
// there to 12. 12 iterations with threshold 0.5 leaves margin.
const ITERATIONS: usize = 12;
const THRESHOLD: f64 = 0.5;

/// Records what the driver hands its reward model.
#[derive(Default)]
struct Recorder {
    /// Per update: (rows per side, mean log q_demo of the expert rows, of the policy rows).
    seen: Vec<Option<(usize, f64, f64)>>,
}

impl imitation::RewardModel for Recorder {
    fn name(&self) -> &'static str {
        "recorder"
    }

    fn update(&mut self, batch: &imitation::RewardBatch<'_>) -> imitation::RewardModelStats {
        let mean = |x: &[f32]| x.iter().map(|&v| f64::from(v)).sum::<f64>() / x.len() as f64;
        self.seen.push(batch.demo_log_prob.map(|demo| {
            assert_eq!(demo.expert.len(), batch.expert.nrows());
            assert_eq!(demo.policy.len(), batch.policy.nrows());
            assert!(demo.expert.iter().chain(demo.policy).all(|v| v.is_finite()));
            (batch.expert.nrows(), mean(demo.expert), mean(demo.policy))
        }));
        imitation::RewardModelStats::default()
    }

    fn reward(&self, inputs: faer::MatRef<'_, f32>) -> Vec<f32> {
        vec![0.0; inputs.nrows()]
    }
}

#[test]
fn the_driver_hands_every_update_the_demonstrations_density() {
    let (ctx, _) = committed_expert_context("cartpole", 4, 3);
    let config = GclConfig::for_family(ctx.spec.family).adversarial;
    let mut plain = imitation::Adversarial::new(Recorder::default(), config.clone(), &ctx).unwrap();
    plain.train_iteration().unwrap();
    assert!(plain.reward_model().seen.iter().all(Option::is_none));

    let mut learner = imitation::Adversarial::new(Recorder::default(), config, &ctx).unwrap();
    learner
        .set_demo_density(bc::fit(&bc::BcConfig::default(), &ctx).unwrap())
        .unwrap();
    learner.train_iteration().unwrap();
    let seen = &learner.reward_model().seen;
    assert_eq!(seen.len(), 10, "one record per reward update");
    for record in seen {
        // BC's Gaussian is fitted to the expert's actions, so it rates them well above the
        // random initial policy's (measured: -0.99 against -3.74 per row on the first update).
        let (rows, expert, policy) = record.expect("a density was set");
        assert_eq!(rows, 64);
        assert!(
            expert > policy + 1.0,
            "log q_demo expert {expert} policy {policy}"
        );
    }
}

/// A run checkpointed after 2 iterations and resumed in a learner built afresh goes on bit for
/// bit as the run that was never stopped, with the local-constancy term's runs of three steps
/// drawn (the demonstration density is refitted from the same demonstrations at the build).
#[test]
fn a_checkpointed_run_resumes_bit_for_bit() {
    testkit::assert_resumes_bit_for_bit("cartpole", 2, |ctx| {
        let config = GclConfig {
            lcr_weight: 0.1,
            ..GclConfig::for_family(ctx.spec.family)
        };
        gcl(&config, ctx).unwrap()
    });
}
