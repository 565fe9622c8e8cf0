//! The MuJoCo tasks' counterpart of `envs-locomotion`'s `step_profile`: one task stepped with
//! uniform-random actions (reset at termination or after 1,000 steps), the rate printed in the
//! same form, so that `scripts/physics-vs-mujoco.py` times both backends alike.
//!
//! `cargo run --release -p envs-mujoco --features mujoco --example mujoco_step_profile -- hopper-mujoco 20000`

use envs_core::EnvRng;
use rand::{Rng, SeedableRng};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "half-cheetah-mujoco".into());
    let steps: usize = args
        .next()
        .map(|s| s.parse().expect("steps: a whole number"))
        .unwrap_or(20_000);
    let mut env = match envs_mujoco::make_raw(&name) {
        Some(Ok(env)) => env,
        Some(Err(e)) => panic!("{e}"),
        None => panic!("no MuJoCo task `{name}`"),
    };
    let mut obs = vec![0.0; env.spec().obs_dim];
    let mut action = vec![0.0; env.spec().act_dim];
    let mut rng = EnvRng::seed_from_u64(0);
    let (mut episode, mut t) = (0u64, 0usize);
    env.reset(episode, &mut obs);
    let started = std::time::Instant::now();
    for _ in 0..steps {
        action
            .iter_mut()
            .for_each(|a| *a = rng.random_range(-1.0..=1.0));
        let step = env.step(&action, &mut obs).expect("valid action");
        t += 1;
        if step.terminated || t >= 1000 {
            (episode, t) = (episode + 1, 0);
            env.reset(episode, &mut obs);
        }
    }
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{name}: {steps} steps in {secs:.2} s, {:.0} steps/s",
        steps as f64 / secs
    );
}
