//! Steps one locomotion task with uniform-random actions for a fixed number of control steps and
//! prints the rate and a fingerprint of every observation: a target for `perf record` and a
//! bitwise check that a speed change left the dynamics alone.
//!
//! `cargo run --release -p envs-locomotion --example step_profile -- half-cheetah 20000`

use envs_core::{Env, EnvRng};
use rand::{Rng, SeedableRng};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "half-cheetah".into());
    let steps: usize = args
        .next()
        .map(|s| s.parse().expect("steps: a whole number"))
        .unwrap_or(20_000);
    let mut env = envs_locomotion::make_raw(&name).unwrap_or_else(|| panic!("no task `{name}`"));
    let (obs_dim, act_dim) = (env.spec().obs_dim, env.spec().act_dim);
    let mut obs = vec![0.0; obs_dim];
    let mut act = vec![0.0; act_dim];
    let mut rng = EnvRng::seed_from_u64(0);
    let (mut episode, mut t) = (0u64, 0usize);
    // FNV-1a over the bits of every observation and reward.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut mix = |x: f32| {
        for b in x.to_bits().to_le_bytes() {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    env.reset(episode, &mut obs);
    let started = std::time::Instant::now();
    for _ in 0..steps {
        for a in &mut act {
            *a = rng.random_range(-1.0..=1.0);
        }
        let step = env.step(&act, &mut obs).expect("valid action");
        obs.iter().for_each(|&x| mix(x));
        mix(step.reward);
        t += 1;
        if step.terminated || t >= 1000 {
            episode += 1;
            t = 0;
            env.reset(episode, &mut obs);
        }
    }
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{name}: {steps} steps in {secs:.2} s, {:.0} steps/s, fingerprint {hash:016x}",
        steps as f64 / secs
    );
}
