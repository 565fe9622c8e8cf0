//! Steps of `VecEnv` per second for one task, N copies, on a pool of T threads, with uniform
//! random actions drawn outside the timed loop's physics (as a learner's sampler would hand
//! them over), and how often the copies were spread over the pool.
//!
//! `cargo run --release -p envs-registry --example vec_speed -- hopper 16 2 20000`
//! (task, copies, threads, vectorised steps)

use rand::{Rng, SeedableRng};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "hopper".into());
    let mut number = |what: &str, default: usize| -> usize {
        args.next()
            .map(|s| {
                s.parse()
                    .unwrap_or_else(|_| panic!("{what}: a whole number, got `{s}`"))
            })
            .unwrap_or(default)
    };
    let (copies, threads, steps) = (
        number("copies", 16),
        number("threads", 2),
        number("steps", 20_000),
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut envs = envs::VecEnv::new(copies, 0, || {
            envs::make(&name).unwrap_or_else(|e| panic!("{e}"))
        });
        let act_dim = envs.spec().act_dim;
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
        let mut actions = vec![0.0f32; copies * act_dim];
        let mut spread = 0usize;
        let started = std::time::Instant::now();
        for _ in 0..steps {
            for a in &mut actions {
                *a = rng.random_range(-1.0..=1.0);
            }
            envs.step(&actions).expect("valid actions");
            spread += usize::from(envs.spreads_over_threads());
        }
        let secs = started.elapsed().as_secs_f64();
        println!(
            "{name}: {copies} copies on {threads} thread(s): {:.0} env steps/s, spread over the pool in {:.1}% of steps",
            (steps * copies) as f64 / secs,
            100.0 * spread as f64 / steps as f64
        );
    });
}
