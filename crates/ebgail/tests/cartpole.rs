//! EB-GAIL on cart-pole from the committed expert: it must beat a random policy within a small
//! budget, and the energy model must separate expert from policy pairs while the policy is
//! unlike the expert.

use ebgail::{EbGailConfig, RewardMap, ebgail};
use imitation::Learner;
use testkit::{committed_expert_context, config_error, deterministic_score};

/// Measured when written (seed 7, 4 trajectories, release build): scaled score 0.40 after 18
/// iterations, 0.90 after 22, 1.00 from 23 on. The test allows 25 iterations and asks 0.3.
///
/// The energies (mean `D` of the minibatch's expert and policy pairs) measured on the first
/// run of this check (dev profile): over the first 10 iterations, while the policy's training
/// return is still below 3,000 of the expert's 5,000, policy pairs sat 2.3-4.9 above expert
/// pairs, and the expert's energy at 1.1-2.0 stayed below the margin 5; once the policy balances
/// (return 4,999 from iteration 13) the two sides come together, with a mean gap of 0.97 over
/// the last 5 iterations against 4.05 over the first 10.
#[test]
fn ebgail_beats_random_on_cartpole_within_a_small_budget() {
    let (ctx, expert) = committed_expert_context("cartpole", 4, 7);
    let config = EbGailConfig::for_family(ctx.spec.family);
    let mut learner = ebgail(&config, &ctx).unwrap();
    let mut gaps = Vec::new();
    for it in 0..25 {
        let report = learner.train_iteration().unwrap();
        let rm = report.reward_model.unwrap();
        assert_eq!(report.env_steps, 5000);
        let gap = rm.policy_score - rm.expert_score;
        if it < 10 {
            assert!(
                gap > 1.0 && rm.expert_score < f64::from(config.margin),
                "iteration {it}: energy of expert pairs {}, of policy pairs {}",
                rm.expert_score,
                rm.policy_score
            );
        }
        gaps.push(gap);
    }
    let mean = |g: &[f64]| g.iter().sum::<f64>() / g.len() as f64;
    let (early, late) = (mean(&gaps[..10]), mean(&gaps[20..]));
    assert!(
        late < 0.5 * early,
        "energy gaps: {early} over the first 10 iterations, {late} over the last 5"
    );
    let (score, mean_return) = deterministic_score(&learner, &expert);
    assert!(score > 0.3, "scaled score {score} (return {mean_return})");
}

/// Cart-pole's demonstrations are cut by the time limit (the expert balances to the horizon),
/// so `Auto` takes the never-negative smooth hinge: staying alive never costs reward.
#[test]
fn auto_takes_the_smooth_hinge_for_cartpoles_time_limited_demonstrations() {
    let (ctx, _) = committed_expert_context("cartpole", 4, 7);
    assert!(ctx.demos.episode_terminated.iter().all(|&t| !t));
    let learner = ebgail(&EbGailConfig::for_family(ctx.spec.family), &ctx).unwrap();
    assert_eq!(learner.reward_model().reward_map(), RewardMap::SoftHinge);
}

/// A zero hidden width, from a config file or `--set ebgail.hidden=[100,0]`, is a config error
/// that names the field, not nn's panic.
#[test]
fn a_zero_hidden_width_is_a_config_error() {
    let (ctx, _) = committed_expert_context("cartpole", 1, 1);
    for (edit, field) in [
        (
            (|c: &mut EbGailConfig| c.hidden = vec![100, 0]) as fn(&mut EbGailConfig),
            "hidden",
        ),
        (
            |c| c.adversarial.trpo.policy_hidden = vec![0],
            "adversarial.trpo.policy_hidden",
        ),
    ] {
        let mut config = EbGailConfig::for_family(ctx.spec.family);
        edit(&mut config);
        let reason = config_error(ebgail(&config, &ctx), "ebgail");
        assert!(reason.starts_with(&format!("{field} must be")), "{reason}");
    }
}

/// A run checkpointed after 2 iterations and resumed in a learner built afresh goes on bit for
/// bit as the run that was never stopped (the environments replayed, the energy model's
/// network and Adam state, the policy, the generator): what `compare`'s resumable runs rest on.
#[test]
fn a_checkpointed_run_resumes_bit_for_bit() {
    testkit::assert_resumes_bit_for_bit("cartpole", 2, |ctx| {
        ebgail(&EbGailConfig::for_family(ctx.spec.family), ctx).unwrap()
    });
}
