//! TRPO on the true reward solves cart-pole balancing: the whole 500-step horizon, in every
//! evaluation episode, within a fixed budget and for fixed seeds.

use envs::VecEnv;
use rand::SeedableRng;
use trpo::{Agent, TrpoConfig, collect, true_reward_iteration};

/// Budget: 20 iterations of 5,000 steps (100,000 environment steps), the protocol's basic-task
/// batch size. Measured when this test was written: both seeds balanced every evaluation
/// episode for the whole horizon after 9 iterations (45,000 steps).
const MAX_ITERATIONS: usize = 20;

#[test]
fn trpo_balances_the_cart_pole_for_the_whole_horizon() {
    for seed in [1u64, 2] {
        let config = TrpoConfig::default();
        let mut envs = VecEnv::new(8, seed, || envs::make("cartpole").unwrap());
        let spec = envs.spec().clone();
        let mut agent = Agent::new(spec.obs_dim, spec.act_dim, &config, seed);
        let mut rng = nn::Rng::seed_from_u64(seed);
        let (mut solved_at, mut full_steps) = (None, 0);
        for it in 0..MAX_ITERATIONS {
            let (stats, _batch) =
                true_reward_iteration(&mut agent, &mut envs, &config, 5000, &mut rng).unwrap();
            // Deterministic evaluation: 10 episodes on fresh seeds, all must last 500 steps.
            let mut eval = VecEnv::new(10, 1_000_000 + seed, || envs::make("cartpole").unwrap());
            let roll = collect(
                &mut eval,
                &agent.policy,
                &agent.obs_normalizer,
                spec.horizon,
                nn::ActionMode::Deterministic,
                &mut rng,
            )
            .unwrap();
            assert!(stats.entropy.is_finite());
            // A full step (the line search's first candidate) is scaled so that the quadratic
            // model of the KL, through the exact Fisher product, equals max_kl, and the linear
            // model of the surrogate predicts its gain: measured 0.92-1.10 x max_kl and gains
            // at 0.93-1.08 x the prediction, every step a full one. A wrong step scale or
            // Fisher product misses the KL band; a wrong gradient misses the gain.
            if stats.line_search_steps == 1 {
                full_steps += 1;
                let kl = stats.kl / config.max_kl;
                let gain = stats.surrogate_gain / stats.expected_gain;
                assert!(
                    stats.accepted && (0.8..1.25).contains(&kl) && (0.75..1.25).contains(&gain),
                    "seed {seed}, iteration {it}: {stats:?}"
                );
            }
            let all_full =
                roll.finished.len() == 10 && roll.finished.iter().all(|e| e.length == spec.horizon);
            if all_full {
                solved_at = Some(it);
                break;
            }
        }
        assert!(
            solved_at.is_some(),
            "seed {seed}: not solved within {MAX_ITERATIONS} iterations"
        );
        let iterations = solved_at.unwrap() + 1;
        assert!(
            2 * full_steps >= iterations,
            "seed {seed}: {full_steps} full steps in {iterations} iterations"
        );
        eprintln!("seed {seed}: solved at iteration {solved_at:?}");
    }
}
