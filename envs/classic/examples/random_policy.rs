//! The uniform-random policy's return on every basic task: 50 episodes (reset seeds 0..50),
//! actions uniform in [-1, 1] from `EnvRng::seed_from_u64(1_000_000 + seed)`, through the
//! registry's `Checked` wrapper (horizon 500). This is the "0" of the normalised scores.
//!
//! `cargo run --release -p envs-classic --example random_policy`

use envs_core::{Checked, Env, EnvRng};
use rand::{Rng, SeedableRng};

/// Mean and (population) standard deviation of the returns of `episodes` random episodes.
pub fn random_returns(name: &str, episodes: u64) -> (f64, f64) {
    let mut env = Checked::new(envs_classic::make_raw(name).expect("registered task"));
    let mut obs = vec![0.0; env.spec().obs_dim];
    let mut action = vec![0.0; env.spec().act_dim];
    let returns: Vec<f64> = (0..episodes)
        .map(|seed| {
            let mut rng = EnvRng::seed_from_u64(1_000_000 + seed);
            env.reset(seed, &mut obs);
            let mut total = 0.0;
            loop {
                action
                    .iter_mut()
                    .for_each(|a| *a = rng.random_range(-1.0..1.0));
                let step = env.step(&action, &mut obs).expect("valid action");
                total += f64::from(step.reward);
                if step.done() {
                    break total;
                }
            }
        })
        .collect();
    let mean = returns.iter().sum::<f64>() / returns.len() as f64;
    let var = returns.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>() / returns.len() as f64;
    (mean, var.sqrt())
}

fn main() {
    for &name in envs_classic::TASK_NAMES {
        let (mean, std) = random_returns(name, 50);
        println!("{name:18} {mean:>10.2} +- {std:.2}");
    }
}
