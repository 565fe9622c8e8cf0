//! The episode loops (the policy's `imitation::evaluate` and `run_episode`, the uniform-random
//! `evaluate_random`, and the demonstrations `experts` records with them) give bit for bit what
//! they gave before they shared one loop: every fingerprint below hashes the bits of what a
//! loop produced (returns, lengths, endings and, where the loop hands them out, every
//! observation, action and reward), captured at commit eab04ac with these loops unchanged.
//! They hold where this CPU takes the recording's floating-point paths (see
//! `testkit::same_float_paths_as_the_recording`); elsewhere only the invariants are checked.

use std::path::PathBuf;

use envs::{Env, Fnv};
use imitation::{EVALUATION_SEED, EvalStats, Expert, evaluate, evaluate_random, run_episode};
use nn::ActionMode;
use testkit::same_float_paths_as_the_recording;

fn committed(task: &str) -> (Expert, envs::EnvSpec) {
    let spec = envs::make(task).unwrap().spec().clone();
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../experts")
        .join(task);
    (Expert::load(&dir, &spec).unwrap(), spec)
}

/// The hash of every number of `stats`.
fn stats_hash(stats: &EvalStats) -> u64 {
    let mut h = Fnv::default();
    h.f64s(&[stats.mean_return, stats.std_return]);
    h.f64s(&stats.returns);
    for (&length, &terminated) in stats.lengths.iter().zip(&stats.terminated) {
        h.bytes(&(length as u64).to_le_bytes());
        h.bytes(&[u8::from(terminated)]);
    }
    h.finish()
}

/// Asserts `got` is `want` where the bits are comparable; prints it either way, so a
/// deliberate change of numerics can re-capture it.
fn assert_fingerprint(what: &str, got: u64, want: u64) {
    eprintln!("{what}: {got:#018x}");
    if same_float_paths_as_the_recording() {
        assert_eq!(got, want, "{what}: {got:#018x}");
    }
}

/// Deterministic evaluations of the committed cart-pole expert (episodes run to the time limit)
/// and mountain-car expert (episodes end at the flag), from the protocol's evaluation seeds.
#[test]
fn evaluating_a_policy_gives_the_recorded_bits() {
    for (task, episodes, want) in [
        ("cartpole", 2, 0x85fb_430a_6eea_1776_u64),
        ("mountain-car", 5, 0x1ba2_d0b0_83e8_7641),
    ] {
        let (expert, spec) = committed(task);
        let stats = evaluate(
            &expert.snapshot,
            || envs::make(task).unwrap(),
            episodes,
            EVALUATION_SEED,
            ActionMode::Deterministic,
        )
        .unwrap();
        assert_eq!(stats.returns.len(), episodes);
        let to_the_limit = stats.lengths.iter().all(|&l| l == spec.horizon);
        assert_eq!(to_the_limit, task == "cartpole", "{:?}", stats.lengths);
        assert_eq!(stats.terminated.iter().all(|&t| t), task == "mountain-car");
        assert_fingerprint(task, stats_hash(&stats), want);
    }
}

/// One stochastic episode of the mountain-car expert, every step as `run_episode` records it
/// (the raw observation before the step, the action given, the reward) and the episode's end.
#[test]
fn a_recorded_stochastic_episode_gives_the_recorded_bits() {
    let (expert, _) = committed("mountain-car");
    let mut env = envs::make("mountain-car").unwrap();
    let mut h = Fnv::default();
    let mut steps = 0;
    let episode = run_episode(
        &expert.snapshot,
        &mut env,
        7,
        ActionMode::Stochastic,
        |o, a, r| {
            h.f32s(o);
            h.f32s(a);
            h.f32s(&[r]);
            steps += 1;
        },
    )
    .unwrap();
    assert_eq!(steps, episode.length);
    h.f64s(&[episode.ret]);
    h.f32s(&episode.final_obs);
    h.bytes(&[u8::from(episode.terminated)]);
    assert_fingerprint(
        "stochastic mountain-car episode",
        h.finish(),
        0xe1dc_5903_d4ec_da74,
    );
}

/// Uniform-random episodes: cart-pole's fall within a few dozen steps, mountain car's run to
/// the time limit.
#[test]
fn random_episodes_give_the_recorded_bits() {
    for (task, episodes, want) in [
        ("cartpole", 20, 0xd816_f849_51ba_3eaf_u64),
        ("mountain-car", 2, 0xce36_09d8_7d72_69a0),
    ] {
        let stats = evaluate_random(|| envs::make(task).unwrap(), episodes, 123).unwrap();
        assert_eq!(stats.lengths.len(), episodes);
        assert_fingerprint(task, stats_hash(&stats), want);
    }
}

/// Demonstrations recorded beyond the committed ones (the committed ten re-recorded, then one
/// more): every array's bits.
#[test]
fn recorded_demonstrations_give_the_recorded_bits() {
    let (expert, spec) = committed("mountain-car");
    let have = expert.demos.num_episodes();
    let demos = experts::demonstrations(&expert, &spec, have + 1).unwrap();
    assert_eq!(demos.num_episodes(), have + 1);
    let mut h = Fnv::default();
    h.f32s(&demos.obs);
    h.f32s(&demos.acts);
    h.f32s(&demos.rews);
    for &s in &demos.episode_starts {
        h.bytes(&(s as u64).to_le_bytes());
    }
    for &t in &demos.episode_terminated {
        h.bytes(&[u8::from(t)]);
    }
    assert_fingerprint(
        "mountain-car demonstrations",
        h.finish(),
        0x6050_ffca_306e_ddb2,
    );
}
