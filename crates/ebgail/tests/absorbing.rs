//! Absorbing states (Kostrikov et al. 2019, `imitation`'s adversarial driver) in EB-GAIL: off by
//! default with every number as before the option existed, and with them `Auto` takes the
//! reward form for demonstrations that do not terminate.

use ebgail::{EbGailConfig, RewardForm, RewardMap, ebgail};
use testkit::{Pinned, assert_two_iterations_pinned, auto_forms_on_mountain_car};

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
            fingerprint: 0x7a26_4906_0410_4d97,
            loss: 2.7661541206762195,
            kl: 0.010606780648231506,
            train_return: 79.8186160452276,
        },
        Pinned {
            task: "mountain-car",
            fingerprint: 0xa96d_8921_a3fd_6bc4,
            loss: 3.5287903090938926,
            kl: 0.010005950927734375,
            train_return: -399.32639612555505,
        },
    ];
    assert_two_iterations_pinned(&pinned, |ctx| {
        let config = EbGailConfig::for_family(ctx.spec.family);
        assert!(!config.adversarial.absorbing);
        ebgail(&config, ctx).unwrap()
    });
}

/// Mountain car's demonstrations all end at the flag: without absorbing states `Auto` keeps
/// the paper's never-positive `-D`, with them the smooth hinge of demonstrations that do not
/// terminate (the absorbing state's own energy now says whether ending pays).
#[test]
fn with_absorbing_states_auto_takes_the_form_for_demonstrations_that_do_not_terminate() {
    let forms = auto_forms_on_mountain_car(|ctx, absorbing| {
        let mut config = EbGailConfig::for_family(ctx.spec.family);
        assert_eq!(config.reward, RewardForm::Auto);
        config.adversarial.absorbing = absorbing;
        ebgail(&config, ctx).unwrap().reward_model().reward_map()
    });
    assert_eq!(forms, [RewardMap::Paper, RewardMap::SoftHinge]);
}
