//! Rough single-thread steps/s of each task through `Checked`, random actions, resets on done.
//!
//! `cargo run --release -p envs-classic --example quick_speed [task ...]` (the criterion bench in
//! `benches/benches/env_steps.rs` is the reference measurement).

use envs_core::{Checked, Env, EnvRng};
use rand::{Rng, SeedableRng};

fn main() {
    let only: Vec<String> = std::env::args().skip(1).collect();
    for &name in envs_classic::TASK_NAMES {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        let mut env = Checked::new(envs_classic::make_raw(name).unwrap());
        let mut obs = vec![0.0; env.spec().obs_dim];
        let mut act = vec![0.0; env.spec().act_dim];
        let mut rng = EnvRng::seed_from_u64(0);
        env.reset(0, &mut obs);
        let n = 200_000;
        let start = std::time::Instant::now();
        let mut episodes = 1;
        for _ in 0..n {
            act.iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..1.0));
            if env.step(&act, &mut obs).unwrap().done() {
                env.reset(episodes, &mut obs);
                episodes += 1;
            }
        }
        let secs = start.elapsed().as_secs_f64();
        println!(
            "{name:18} {:>9.0} steps/s ({episodes} episodes)",
            n as f64 / secs
        );
    }
}
