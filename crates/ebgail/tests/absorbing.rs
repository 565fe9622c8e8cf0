//! Absorbing states (Kostrikov et al. 2019, `imitation`'s adversarial driver) in EB-GAIL: off by
//! default with every number as before the option existed, and with them `Auto` takes the
//! reward form for demonstrations that do not terminate.

use ebgail::{EbGailConfig, RewardForm, RewardMap, ebgail};
use testkit::{committed_expert_context, fingerprint};

/// With absorbing states off (the default), two iterations on cart-pole (whose episodes
/// terminate when the pole falls) and on mountain car (seed 7, 4 trajectories) give bit for bit
/// what they gave before the option existed: the fingerprints and numbers below were captured
/// at the parent commit (1161d99) with a scratch copy of this test. They hold on the machine they
/// were captured on; faer may pick other SIMD kernels on another CPU, so a failure there first
/// needs the capture rerun at that commit.
#[test]
fn absorbing_off_gives_the_numbers_from_before_the_option() {
    // (task, fingerprint, second iteration's reward-model loss, KL and mean training return)
    let expected = [
        (
            "cartpole",
            0x8c2e_b9d5_f2a9_579b_u64,
            2.7661541206762195,
            0.010606780648231506,
            79.8186160452276,
        ),
        (
            "mountain-car",
            0x2faf_4615_e672_4293,
            3.5287903090938926,
            0.010005950927734375,
            -399.32639612555505,
        ),
    ];
    for (task, hash, loss, kl, train_return) in expected {
        let (ctx, _) = committed_expert_context(task, 4, 7);
        let config = EbGailConfig::for_family(ctx.spec.family);
        assert!(!config.adversarial.absorbing);
        let mut learner = ebgail(&config, &ctx).unwrap();
        let (got, reports) = fingerprint(&mut learner, 2);
        let last = &reports[1];
        assert_eq!(last.reward_model.unwrap().loss, loss, "{task}");
        assert_eq!(last.policy.unwrap().kl, kl, "{task}");
        assert_eq!(last.train_return, Some(train_return), "{task}");
        assert_eq!(got, hash, "{task}: {got:#018x}");
    }
}

/// Mountain car's demonstrations all end at the flag: without absorbing states `Auto` keeps
/// the paper's never-positive `-D`, with them the smooth hinge of demonstrations that do not
/// terminate (the absorbing state's own energy now says whether ending pays).
#[test]
fn with_absorbing_states_auto_takes_the_form_for_demonstrations_that_do_not_terminate() {
    let (ctx, _) = committed_expert_context("mountain-car", 4, 7);
    assert!(ctx.demos.episode_terminated.iter().all(|&t| t));
    let mut config = EbGailConfig::for_family(ctx.spec.family);
    assert_eq!(config.reward, RewardForm::Auto);
    let form = |config: &EbGailConfig| ebgail(config, &ctx).unwrap().reward_model().reward_map();
    assert_eq!(form(&config), RewardMap::Paper);
    config.adversarial.absorbing = true;
    assert_eq!(form(&config), RewardMap::SoftHinge);
}
