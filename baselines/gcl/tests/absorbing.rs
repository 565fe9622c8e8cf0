//! Absorbing states (Kostrikov et al. 2019, `imitation`'s adversarial driver) in GCL: off by
//! default with every number as before the option existed, and with them `Auto` takes the
//! reward form for demonstrations that do not terminate.

use std::path::PathBuf;
use std::sync::Arc;

use envs::Env;
use gcl::{DemoDensity, GclConfig, RewardForm, gcl};
use imitation::{Expert, IterationReport, Learner, LearnerContext};

fn context(task: &str, trajectories: usize, seed: u64) -> (LearnerContext, Expert) {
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

/// FNV-1a over the bits of everything `iterations` iterations produce: each report's `Debug`
/// text (Rust prints floats with the shortest digits that round-trip, so the text is exact),
/// the policy's parameters and its observation statistics.
fn fingerprint(learner: &mut dyn Learner, iterations: usize) -> (u64, Vec<IterationReport>) {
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
            0xd0e5_97a8_8ccf_b427_u64,
            1.0811982636131647,
            0.010453610680997372,
            84.3218812706357,
        ),
        (
            "mountain-car",
            0x905d_1e3b_b715_604a,
            2.0255315248410124,
            0.008638843894004822,
            -411.253227442503,
        ),
    ];
    for (task, hash, loss, kl, train_return) in expected {
        let (ctx, _) = context(task, 4, 7);
        let config = GclConfig::for_family(ctx.spec.family);
        assert!(!config.adversarial.absorbing);
        let mut learner = gcl(&config, &ctx).unwrap();
        let (got, reports) = fingerprint(&mut learner, 2);
        let last = &reports[1];
        assert_eq!(last.reward_model.unwrap().loss, loss, "{task}");
        assert_eq!(last.policy.unwrap().kl, kl, "{task}");
        assert_eq!(last.train_return, Some(train_return), "{task}");
        assert_eq!(got, hash, "{task}: {got:#018x}");
    }
}

/// Mountain car's demonstrations all end at the flag: without absorbing states `Auto` takes the
/// never-positive `BatchShiftedDown`, with them the never-negative `BatchShifted` of
/// demonstrations that do not terminate (the absorbing state's own cost now says whether ending
/// pays).
#[test]
fn with_absorbing_states_auto_takes_the_form_for_demonstrations_that_do_not_terminate() {
    let (ctx, _) = context("mountain-car", 4, 7);
    assert!(ctx.demos.episode_terminated.iter().all(|&t| t));
    let mut config = GclConfig {
        // The form does not depend on the density; the policy's skips fitting BC.
        demo_density: DemoDensity::Policy,
        ..GclConfig::for_family(ctx.spec.family)
    };
    assert_eq!(config.reward, RewardForm::Auto);
    let form = |config: &GclConfig| gcl(config, &ctx).unwrap().reward_model().reward_form();
    assert_eq!(form(&config), RewardForm::BatchShiftedDown);
    config.adversarial.absorbing = true;
    assert_eq!(form(&config), RewardForm::BatchShifted);
}
