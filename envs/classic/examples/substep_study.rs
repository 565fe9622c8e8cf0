//! Integration accuracy against substeps: each task from a fixed reset under a fixed action
//! sequence, compared with the same task at 200 substeps, over the first 0.2 s and the first
//! second (no termination: raw tasks keep stepping). The actions are scaled down on the acrobot
//! (to 5 N m) and the double pendulum (to 25 N), whose full-scale motions are chaotic within a
//! second, so that the numbers measure integration error rather than its chaotic amplification.
//!
//! `cargo run --release -p envs-classic --example substep_study`

use envs_classic::{Acrobot, Cartpole, CartpoleSwingup, DoublePendulum, MountainCar};
use envs_core::{Checked, Env, EnvRng};
use rand::{Rng, SeedableRng};

/// Single-thread control steps per second through `Checked`, uniform random actions.
fn speed(name: &str, substeps: usize) -> f64 {
    let mut env = Checked::new(make(name, substeps));
    let mut obs = vec![0.0; env.spec().obs_dim];
    let mut rng = EnvRng::seed_from_u64(0);
    env.reset(0, &mut obs);
    let n = 50_000;
    let start = std::time::Instant::now();
    for k in 0..n {
        let a = [rng.random_range(-1.0..1.0)];
        if env.step(&a, &mut obs).unwrap().done() {
            env.reset(k, &mut obs);
        }
    }
    n as f64 / start.elapsed().as_secs_f64()
}

fn make(name: &str, substeps: usize) -> Box<dyn Env> {
    match name {
        "cartpole" => Box::new(Cartpole::with_substeps(substeps)),
        "cartpole-swingup" => Box::new(CartpoleSwingup::with_substeps(substeps)),
        "mountain-car" => Box::new(MountainCar::with_substeps(substeps)),
        "acrobot" => Box::new(Acrobot::with_substeps(substeps)),
        "double-pendulum" => Box::new(DoublePendulum::with_substeps(substeps)),
        _ => unreachable!(),
    }
}

/// Observations over `seconds`, under actions `scale (sin(0.37 k) + 0.3 cos(1.3 k))` clipped.
fn trajectory(env: &mut dyn Env, seconds: f32) -> Vec<Vec<f32>> {
    let scale = match env.spec().name {
        "acrobot" => 0.1,
        "double-pendulum" => 0.05,
        _ => 1.0,
    };
    let mut obs = vec![0.0; env.spec().obs_dim];
    env.reset(3, &mut obs);
    let steps = (seconds / env.spec().control_dt).round() as usize;
    (0..steps)
        .map(|k| {
            let k = k as f32;
            let a = (scale * ((0.37 * k).sin() + 0.3 * (1.3 * k).cos())).clamp(-1.0, 1.0);
            env.step(&[a], &mut obs).unwrap();
            obs.clone()
        })
        .collect()
}

fn main() {
    for &name in envs_classic::TASK_NAMES {
        let reference_short = trajectory(&mut *make(name, 200), 0.2);
        let reference_long = trajectory(&mut *make(name, 200), 1.0);
        println!("{name}");
        for substeps in [1, 2, 3, 4, 5, 6, 8, 10] {
            let err = |reference: &[Vec<f32>], seconds| {
                let run = trajectory(&mut *make(name, substeps), seconds);
                run.iter()
                    .zip(reference)
                    .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
                    .fold(0.0f32, f32::max)
            };
            println!(
                "  {substeps:>3} substeps: max obs error {:>9.2e} (0.2 s) {:>9.2e} (1 s), {:>7.0} steps/s",
                err(&reference_short, 0.2),
                err(&reference_long, 1.0),
                speed(name, substeps)
            );
        }
    }
}
