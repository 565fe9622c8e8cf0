//! The floor for stepping N copies on T threads: each thread owns a contiguous part of the
//! copies (`VecEnv::copies`) and the threads meet at a spin barrier after every step, with
//! nothing else in the loop. What the Python binding's vector env is measured against.
//!
//! `cargo run --release -p envs-registry --example lockstep_probe -- hopper 16 2 3000`
//! (task, copies, threads, steps; constant actions of 0.3)

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("hopper", String::as_str);
    let number = |i: usize, default: usize| {
        args.get(i)
            .map_or(default, |s| s.parse().expect("a whole number"))
    };
    let (n, threads, steps) = (number(1, 16), number(2, 2), number(3, 3000));
    let per = n.div_ceil(threads);
    let arrived = AtomicU64::new(0);
    let started = Instant::now();
    let busy: Vec<f64> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                let arrived = &arrived;
                s.spawn(move || {
                    let range = (k * per).min(n)..((k + 1) * per).min(n);
                    let mut envs = envs::VecEnv::copies(range.clone(), 0, || {
                        envs::make(name).unwrap_or_else(|e| panic!("{e}"))
                    })
                    .on_calling_thread();
                    let actions = vec![0.3f32; range.len() * envs.spec().act_dim];
                    let mut busy = 0.0;
                    for t in 0..steps {
                        let t0 = Instant::now();
                        envs.step(&actions).expect("valid actions");
                        busy += t0.elapsed().as_secs_f64();
                        arrived.fetch_add(1, Ordering::AcqRel);
                        let everyone = ((t + 1) * threads) as u64;
                        while arrived.load(Ordering::Acquire) < everyone {
                            std::hint::spin_loop();
                        }
                    }
                    busy
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{name}: {n} copies on {threads} thread(s): {:.0} env steps/s; each thread busy {:?} s of {secs:.2} s",
        (n * steps) as f64 / secs,
        busy.iter()
            .map(|b| (b * 100.0).round() / 100.0)
            .collect::<Vec<_>>()
    );
}
