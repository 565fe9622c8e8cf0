//! Absorbing states (Kostrikov et al. 2019, `imitation`'s adversarial driver) in GAIL: off by
//! default with every number as before the option existed, and with them `Auto` takes the
//! reward form for demonstrations that do not terminate.

use gail::{GailConfig, RewardForm, RewardMap, gail};
use imitation::Learner;
use testkit::{
    Pinned, assert_two_iterations_pinned, auto_forms_on_mountain_car, committed_expert_context,
    deterministic_score,
};

/// With absorbing states off (the default), two iterations on cart-pole (whose episodes
/// terminate when the pole falls) and on mountain car (seed 7, 4 trajectories) give bit for bit
/// what they gave before the option existed: the fingerprints and numbers below were captured
/// at the parent commit (1161d99) with a scratch copy of this test. They hold on the machine they
/// were captured on; faer may pick other SIMD kernels on another CPU, so a failure there first
/// needs the capture rerun at that commit. The fingerprints were taken again when
/// every report gained its reward model's scores over the whole batch: the loss, KL and
/// return (the training itself) stayed bit for bit those of the capture.
#[test]
fn absorbing_off_gives_the_numbers_from_before_the_option() {
    let pinned = [
        Pinned {
            task: "cartpole",
            fingerprint: 0xc3bd_8e3d_260c_5fe3,
            loss: 0.322949351936586,
            kl: 0.009842711500823498,
            train_return: 83.63147421633259,
        },
        Pinned {
            task: "mountain-car",
            fingerprint: 0xe8bd_912a_2527_4afd,
            loss: 0.7083054718095809,
            kl: 0.008589164353907108,
            train_return: -409.4836154341698,
        },
    ];
    assert_two_iterations_pinned(&pinned, |ctx| {
        let config = GailConfig::for_family(ctx.spec.family);
        assert!(!config.adversarial.absorbing);
        gail(&config, ctx).unwrap()
    });
}

/// Mountain car's demonstrations all end at the flag: without absorbing states `Auto` takes the
/// never-positive `log(1 - D)`, with them the positive `-log D` of demonstrations that do not
/// terminate (the absorbing state's own reward now says whether ending pays).
#[test]
fn with_absorbing_states_auto_takes_the_form_for_demonstrations_that_do_not_terminate() {
    let forms = auto_forms_on_mountain_car(|ctx, absorbing| {
        let mut config = GailConfig::for_family(ctx.spec.family);
        assert_eq!(config.reward, RewardForm::Auto);
        config.adversarial.absorbing = absorbing;
        gail(&config, ctx).unwrap().reward_model().reward_map()
    });
    assert_eq!(forms, [RewardMap::LogOneMinusD, RewardMap::PositiveNegLogD]);
}

/// Mountain car with the positive `-log D`, learned from 4 demonstrations (seed 7): with
/// absorbing states the policy learns to reach the flag, because the absorbing state after it
/// earns a learned reward forever; without them the same positive reward pays for staying out
/// until the time limit.
///
/// Measured (test profile, busy 2-core machine, about 4 s per 12 iterations): with absorbing
/// states the scaled score after iteration 8, 10, 12 was 0.84, 0.96, 1.01 (training return
/// -279, -126, -85), and 1.02 from iteration 17 to 40; seeds 1, 2, 3 scored 0.91-1.01 at
/// iteration 8 and 1.01-1.02 at 12. Without, the training return stayed between -319 and -424
/// over 40 iterations (seeds 1 and 2: -355 to -415 over iterations 8-14) and the
/// deterministic score jumped about between -0.02 and 0.93. The test asks a score above 0.9
/// after 12 iterations, and a mean training return over iterations 10-12 above -200 with
/// absorbing states (measured -103) and below -280 without (measured -358).
#[test]
fn with_absorbing_states_a_positive_reward_learns_to_reach_mountain_cars_flag() {
    let run = |absorbing: bool| {
        let (ctx, expert) = committed_expert_context("mountain-car", 4, 7);
        let mut config = GailConfig::for_family(ctx.spec.family);
        config.adversarial.absorbing = absorbing;
        config.reward = RewardForm::Fixed(RewardMap::PositiveNegLogD);
        let mut learner = gail(&config, &ctx).unwrap();
        let mut returns = Vec::new();
        for _ in 0..12 {
            returns.extend(learner.train_iteration().unwrap().train_return);
        }
        let late = &returns[returns.len() - 3..];
        let late = late.iter().sum::<f64>() / late.len() as f64;
        eprintln!("absorbing {absorbing}: training returns {returns:.0?}");
        (deterministic_score(&learner, &expert).0, late)
    };
    let (score, late) = run(true);
    assert!(score > 0.9, "scaled score {score} with absorbing states");
    assert!(
        late > -200.0,
        "late training return {late} with absorbing states"
    );
    let (_, late) = run(false);
    assert!(
        late < -280.0,
        "late training return {late} without absorbing states"
    );
}
