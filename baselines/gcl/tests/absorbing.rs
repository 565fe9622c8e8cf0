//! Absorbing states (Kostrikov et al. 2019, `imitation`'s adversarial driver) in GCL: off by
//! default with every number as before the option existed, and with them `Auto` takes the
//! reward form for demonstrations that do not terminate.

use gcl::{DemoDensity, GclConfig, RewardForm, RewardMap, gcl};
use testkit::{Pinned, assert_two_iterations_pinned, auto_forms_on_mountain_car};

/// With absorbing states off (the default) and the density fitted to every pair, two iterations on cart-pole (whose episodes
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
            fingerprint: 0xe0e0_d345_8168_3c47,
            loss: 1.0811982636131647,
            kl: 0.010453610680997372,
            train_return: 84.3218812706357,
        },
        Pinned {
            task: "mountain-car",
            fingerprint: 0x4e17_7bcd_4abf_50e5,
            loss: 2.0255315248410124,
            kl: 0.008638843894004822,
            train_return: -411.253227442503,
        },
    ];
    assert_two_iterations_pinned(&pinned, |ctx| {
        // The numbers were captured when GCL's demonstration density was fitted to every
        // pair, the density the option's absence must leave as it was.
        let config = GclConfig {
            demo_density: DemoDensity::BehaviouralCloning,
            ..GclConfig::for_family(ctx.spec.family)
        };
        assert!(!config.adversarial.absorbing);
        gcl(&config, ctx).unwrap()
    });
}

/// Mountain car's demonstrations all end at the flag: without absorbing states `Auto` takes the
/// never-positive `BatchShiftedDown`, with them the never-negative `BatchShifted` of
/// demonstrations that do not terminate (the absorbing state's own cost now says whether ending
/// pays).
#[test]
fn with_absorbing_states_auto_takes_the_form_for_demonstrations_that_do_not_terminate() {
    let forms = auto_forms_on_mountain_car(|ctx, absorbing| {
        let mut config = GclConfig {
            // The form does not depend on the density; the policy's skips fitting BC.
            demo_density: DemoDensity::Policy,
            ..GclConfig::for_family(ctx.spec.family)
        };
        assert_eq!(config.reward, RewardForm::Auto);
        config.adversarial.absorbing = absorbing;
        gcl(&config, ctx).unwrap().reward_model().reward_map()
    });
    assert_eq!(
        forms,
        [RewardMap::BatchShiftedDown, RewardMap::BatchShifted]
    );
}
