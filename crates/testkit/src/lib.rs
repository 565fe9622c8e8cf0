//! Shared fixtures of the workspace's tests: learner contexts built from the committed experts,
//! scores, config errors and bit-exact fingerprints of training runs, and the check of whether
//! this CPU takes the floating-point paths the committed numbers were recorded on.

use std::path::PathBuf;

use envs::{Env, Fnv};
use imitation::{
    EVALUATION_SEED, Expert, IterationReport, Learner, LearnerContext, LearnerError, RewardForm,
    RewardMaps, RewardModel, RewardModelConfig, evaluate,
};
use nn::ActionMode;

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
    let make_env = envs::factory(name).unwrap();
    let ctx = LearnerContext::with_protocol(spec, demos, seed, make_env);
    (ctx, expert)
}

/// The scaled score against `expert`, and the mean return, of `learner`'s current policy over
/// 10 deterministic episodes of the expert's task from the protocol's evaluation seed.
///
/// # Panics
///
/// If the task is not registered or an episode fails.
pub fn deterministic_score(learner: &dyn Learner, expert: &Expert) -> (f64, f64) {
    let task = expert.meta.task.as_str();
    let eval = evaluate(
        &learner.snapshot(),
        || envs::make(task).unwrap(),
        10,
        EVALUATION_SEED,
        ActionMode::Deterministic,
    )
    .unwrap();
    (expert.scaled_score(eval.mean_return), eval.mean_return)
}

/// Trains an adversarial `learner` for `iterations` iterations, scoring it
/// ([`deterministic_score`]) after each, and returns the last scaled score. Each iteration's
/// reward-model numbers go to stderr, the two sides' mean outputs labelled `output` (GAIL's
/// `D`, GCL's cost).
///
/// # Panics
///
/// If an iteration fails or reports no reward-model numbers.
pub fn adversarial_score_after(
    learner: &mut dyn Learner,
    expert: &Expert,
    iterations: usize,
    output: &str,
) -> f64 {
    let mut score = f64::NAN;
    for it in 0..iterations {
        let report = learner.train_iteration().unwrap();
        let rm = report.reward_model.unwrap();
        let mean_return;
        (score, mean_return) = deterministic_score(learner, expert);
        eprintln!(
            "it {it}: train return {:?} {output} expert {:.3} policy {:.3} loss {:.3} reward {:.3} eval {:.1} score {:.3}",
            report.train_return,
            rm.expert_score,
            rm.policy_score,
            rm.loss,
            rm.mean_reward,
            mean_return,
            score
        );
    }
    score
}

/// The reason of the config error that building `learner` must have given.
///
/// # Panics
///
/// If `built` is a learner, another error, or a config error of another learner.
pub fn config_error<L>(built: Result<L, LearnerError>, learner: &str) -> String {
    match built {
        Err(LearnerError::Config {
            learner: named,
            reason,
        }) => {
            assert_eq!(named, learner, "{reason}");
            reason
        }
        Err(other) => panic!("{learner}: expected a config error, got {other}"),
        Ok(_) => panic!("{learner}: the config was accepted"),
    }
}

/// What two training iterations gave at some commit, bit for bit.
#[derive(Clone, Copy, Debug)]
pub struct Pinned {
    /// The task (seed 7, 4 trajectories of its committed expert).
    pub task: &'static str,
    /// [`fingerprint`] of the two iterations.
    pub fingerprint: u64,
    /// The second iteration's reward-model loss.
    pub loss: f64,
    /// The second iteration's policy KL.
    pub kl: f64,
    /// The second iteration's mean training return.
    pub train_return: f64,
}

/// Asserts that two iterations of the learner `build` makes for each pinned task (seed 7, 4
/// trajectories) give the pinned numbers bit for bit.
///
/// # Panics
///
/// On the first number that differs, naming the task (and the fingerprint it got, for a
/// deliberate re-capture).
pub fn assert_two_iterations_pinned<L: Learner>(
    pinned: &[Pinned],
    build: impl Fn(&LearnerContext) -> L,
) {
    for p in pinned {
        let (ctx, _) = committed_expert_context(p.task, 4, 7);
        let mut learner = build(&ctx);
        let (got, reports) = fingerprint(&mut learner, 2);
        let last = &reports[1];
        let task = p.task;
        assert_eq!(last.reward_model.unwrap().loss, p.loss, "{task}");
        assert_eq!(last.policy.unwrap().kl, p.kl, "{task}");
        assert_eq!(last.train_return, Some(p.train_return), "{task}");
        assert_eq!(got, p.fingerprint, "{task}: {got:#018x}");
    }
}

/// What `form(ctx, absorbing)` (the reward form a learner resolves `Auto` to) gives on mountain
/// car, whose demonstrations all end at the flag (checked), without and with absorbing states.
///
/// # Panics
///
/// If a demonstration of the committed expert does not terminate.
pub fn auto_forms_on_mountain_car<F>(form: impl Fn(&LearnerContext, bool) -> F) -> [F; 2] {
    let (ctx, _) = committed_expert_context("mountain-car", 4, 7);
    assert!(ctx.demos.episode_terminated.iter().all(|&t| t));
    [form(&ctx, false), form(&ctx, true)]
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
    let mut hash = Fnv::default();
    let mut reports = Vec::new();
    for _ in 0..iterations {
        let report = learner.train_iteration().unwrap();
        hash.bytes(format!("{report:?}").as_bytes());
        reports.push(report);
    }
    let snapshot = learner.snapshot();
    hash.f32s(&snapshot.policy.params());
    hash.f64s(snapshot.obs_normalizer.mean());
    (hash.finish(), reports)
}

/// Checks that `make`'s learner resumes bit for bit: one learner trains `before` iterations
/// on `task` (seed 3, 2 trajectories) and is checkpointed; a second learner, built afresh, resumes from it. Both then train
/// 3 iterations, which must give the same reports, policy and next checkpoint to the bit.
///
/// # Panics
///
/// If they differ, or the learner takes no checkpoint.
pub fn assert_resumes_bit_for_bit<L: Learner>(
    task: &str,
    before: usize,
    make: impl Fn(&LearnerContext) -> L,
) {
    let (ctx, _) = committed_expert_context(task, 2, 3);
    let mut saved = make(&ctx);
    fingerprint(&mut saved, before);
    let text = saved.checkpoint().expect("a checkpoint");
    let mut resumed = make(&ctx);
    resumed.resume(&text).unwrap();
    let (ahead, ahead_reports) = fingerprint(&mut saved, 3);
    let (after, after_reports) = fingerprint(&mut resumed, 3);
    assert_eq!(format!("{after_reports:?}"), format!("{ahead_reports:?}"));
    assert_eq!(after, ahead, "{task}: the resumed learner's policy differs");
    // Everything but the wall seconds by part, which are measured (the generator's 128-bit
    // state is compared as a float here, and exactly by the iterations above).
    let untimed = |learner: &L| {
        let mut v: serde_json::Value =
            serde_json::from_str(&learner.checkpoint().unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("time_spent");
        v
    };
    assert!(
        untimed(&saved) == untimed(&resumed),
        "{task}: the checkpoints differ after 3 more iterations"
    );
    // The checkpoint of another task's learner does not fit this one.
    let other = if task == "cartpole" {
        "acrobot"
    } else {
        "cartpole"
    };
    let (other_ctx, _) = committed_expert_context(other, 2, 3);
    let mut wrong = make(&other_ctx);
    let e = wrong.resume(&saved.checkpoint().unwrap()).unwrap_err();
    assert!(
        matches!(e, LearnerError::Checkpoint { .. }),
        "{task} into {other}: {e}"
    );
}

/// Whether this CPU takes the floating-point paths of the machine on which every committed
/// expert was checked to reproduce its recorded returns bit for bit (an x86-64 Sapphire
/// Rapids Xeon), and on which the episode fingerprints were captured. An evaluation runs one
/// observation at a time, which never reaches faer's kernels (`nn::mlp::SMALL_BATCH`), nn's
/// activation kernels give the same bits at every SIMD level (tested in nn), and rapier runs
/// with `enhanced-determinism`; what is left is the C library's `exp`/`sin`/`cos`, whose x86-64
/// variants glibc picks by AVX2 and FMA.
pub fn same_float_paths_as_the_recording() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Checks a reward model's choice for `Auto` (`ending` where ending episodes should pay,
/// `living` elsewhere; the rule that picks between them is `AdversarialConfig::resolve_auto`'s,
/// tested in `imitation`), that its config's default form is `Auto`, and that a model built
/// from `config` calls itself by its learner's name.
///
/// # Panics
/// If any of these does not hold.
pub fn assert_auto_choices_and_name<C: RewardModelConfig>(
    config: &C,
    (ending, living): (C::Map, C::Map),
) {
    assert_eq!(config.reward_form(), RewardForm::Auto);
    assert_eq!(C::Map::PAYS_FOR_ENDING, ending);
    assert_eq!(C::Map::PAYS_FOR_LIVING, living);
    let model = config.build_model(2, ending, 0).unwrap();
    assert_eq!(model.name(), C::LEARNER);
}

/// An edit of a config that puts one field out of its range.
pub type ConfigEdit<C> = fn(&mut C);

/// Checks that `default` and `locomotion` (a reward model's defaults for the two families)
/// pass validation, and that each edit of `cases` makes `validate` fail naming its field; the
/// model's own fields (those without a `.`) also make building the model fail, the loop's and
/// the policy step's (`adversarial.*`) only validation.
///
/// # Panics
/// If any of these does not hold.
pub fn assert_bad_configs_name_their_fields<C: RewardModelConfig + Clone>(
    default: &C,
    locomotion: &C,
    cases: &[(ConfigEdit<C>, &str)],
) {
    assert!(default.validate().is_ok());
    assert!(locomotion.validate().is_ok());
    for &(edit, field) in cases {
        let mut config = default.clone();
        edit(&mut config);
        assert_eq!(config.validate().unwrap_err().field, field);
        let map = C::Map::PAYS_FOR_LIVING;
        assert_eq!(
            config.build_model(5, map, 0).is_err(),
            !field.contains('.'),
            "{field}"
        );
    }
}
