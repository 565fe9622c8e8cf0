//! How fast the committed locomotion experts move: the root's mean forward speed over 10
//! deterministic episodes from held-out seeds (x travelled over the episode's simulated time),
//! with the episodes' mean return and length, on rapier version 1 and (with `--features
//! mujoco`) on MuJoCo. A return says little across engines whose rewards weigh speed, control
//! and survival alike but whose robots move differently; the speed says how the expert moves.
//!
//! `cargo run --release -p compare --features mujoco --example expert_speed`
//! (without the feature, the rapier experts only). Prints a Markdown table
//! (`docs/mujoco.md` holds it).

use std::path::Path;

use envs::Env;
use envs_locomotion::task::{Locomotion, Task};
use imitation::{EVALUATION_SEED, Expert};

/// Episodes per expert, from `EVALUATION_SEED` on (the held-out seeds of every evaluation).
const EPISODES: u64 = 10;

/// A robot whose root x can be read after any step.
trait Rooted: Env {
    fn root_x(&self) -> f64;
    fn dt(&self) -> f64;
}

impl<T: Task> Rooted for Locomotion<T> {
    fn root_x(&self) -> f64 {
        f64::from(self.qpos()[0])
    }
    fn dt(&self) -> f64 {
        f64::from(self.spec().control_dt)
    }
}

#[cfg(feature = "mujoco")]
impl Rooted for envs_mujoco::Mujoco {
    fn root_x(&self) -> f64 {
        self.sim().qpos()[0]
    }
    fn dt(&self) -> f64 {
        envs_mujoco::Mujoco::dt(self)
    }
}

/// Mean speed (m/s), return and length of the expert's deterministic episodes.
fn measure(env: &mut dyn Rooted, expert: &Expert) -> (f64, f64, f64) {
    let spec = env.spec().clone();
    let (mut speed, mut ret, mut length) = (0.0, 0.0, 0.0);
    let mut obs = vec![0.0f32; spec.obs_dim];
    let mut next = vec![0.0f32; spec.obs_dim];
    for k in 0..EPISODES {
        env.reset(EVALUATION_SEED + k, &mut obs);
        let x0 = env.root_x();
        let (mut total, mut steps) = (0.0, 0usize);
        loop {
            let x = nn::rows_to_mat(&obs, spec.obs_dim, Some(&expert.snapshot.obs_normalizer));
            let mean = expert.snapshot.policy.mean_action(x.as_ref());
            let action: Vec<f32> = (0..spec.act_dim).map(|j| mean[(0, j)]).collect();
            let step = env
                .step(&action, &mut next)
                .expect("an expert's action is valid");
            total += f64::from(step.reward);
            steps += 1;
            std::mem::swap(&mut obs, &mut next);
            if step.done() || steps >= spec.horizon {
                break;
            }
        }
        speed += (env.root_x() - x0) / (steps as f64 * env.dt());
        ret += total;
        length += steps as f64;
    }
    let n = EPISODES as f64;
    (speed / n, ret / n, length / n)
}

fn row(task: &str, env: &mut dyn Rooted, experts: &Path) {
    let dir = experts.join(task);
    if !Expert::is_present(&dir) {
        println!("| `{task}` | no expert | | |");
        return;
    }
    let expert = Expert::load(&dir, env.spec()).unwrap_or_else(|e| panic!("{task}: {e}"));
    let (speed, ret, length) = measure(env, &expert);
    println!("| `{task}` | {speed:.2} | {ret:.1} | {length:.0} |");
}

fn main() {
    use envs_locomotion::{ant, half_cheetah, hopper, swimmer, walker};
    let experts = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experts");
    println!("| expert | forward speed (m/s) | return | steps |");
    println!("|---|---|---|---|");
    row(
        "swimmer",
        &mut Locomotion::<swimmer::SwimmerTask>::new(),
        &experts,
    );
    row(
        "hopper",
        &mut Locomotion::<hopper::HopperTask>::new(),
        &experts,
    );
    row(
        "walker",
        &mut Locomotion::<walker::WalkerTask>::new(),
        &experts,
    );
    row(
        "half-cheetah",
        &mut Locomotion::<half_cheetah::HalfCheetahTask>::new(),
        &experts,
    );
    row("ant", &mut Locomotion::<ant::AntTask>::new(), &experts);
    #[cfg(feature = "mujoco")]
    for d in envs_mujoco::DEFINITIONS.iter() {
        match envs_mujoco::Mujoco::new(d) {
            Ok(mut env) => row(d.name, &mut env, &experts),
            Err(e) => println!("| `{}` | MuJoCo unavailable: {e} | | |", d.name),
        }
    }
}
