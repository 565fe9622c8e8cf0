//! Rapier version 1 against MuJoCo, robot by robot in one process: the yardstick of how far our
//! rapier physics is from the paper's. For each of the six robots both engines have:
//!
//! - zero torque from the reference pose (each engine's, without noise): the step of the fall
//!   (termination; 1000 if none) and the distance the root travels along x;
//! - one open-loop sinusoid, `0.8 sin(2 pi 1.5 Hz t + j pi / 2)` on actuator `j`: the same two;
//! - uniform-random actions from shared states (MuJoCo's reset draws, given to both): mean steps
//!   to termination, mean distance over the steps both survive, and the position error
//!   `|qpos_rapier - qpos_mujoco|` (root x left out) after 10 and 50 steps where both survive.
//!
//! Prints a Markdown table (docs/mujoco.md holds it).
//!
//! `cargo run --release -p envs-mujoco --features mujoco --example fidelity [-- STARTS]`

use envs_core::{Env, EnvRng};
use envs_locomotion::task::{Locomotion, Task};
use envs_mujoco::{DEFINITIONS, Mujoco};
use rand::{Rng, SeedableRng};

/// A robot in one engine, driven through its MuJoCo-layout state.
trait Engine {
    fn reference_pose(&self) -> Vec<f64>;
    fn nv(&self) -> usize;
    fn set(&mut self, qpos: &[f64], qvel: &[f64]);
    fn step(&mut self, action: &[f32]) -> bool;
    fn qpos(&self) -> Vec<f64>;
    fn act_dim(&self) -> usize;
    fn dt(&self) -> f64;
}

struct Rapier<T: Task> {
    env: Locomotion<T>,
    obs: Vec<f32>,
}

impl<T: Task> Engine for Rapier<T> {
    fn reference_pose(&self) -> Vec<f64> {
        T::initial_qpos(self.env.robot())
            .into_iter()
            .map(f64::from)
            .collect()
    }
    fn nv(&self) -> usize {
        self.env.qvel().len()
    }
    fn set(&mut self, qpos: &[f64], qvel: &[f64]) {
        let narrow = |x: &[f64]| x.iter().map(|&v| v as f32).collect::<Vec<_>>();
        self.env
            .set_state(&narrow(qpos), &narrow(qvel), &mut self.obs);
    }
    fn step(&mut self, action: &[f32]) -> bool {
        self.env.step(action, &mut self.obs).unwrap().terminated
    }
    fn qpos(&self) -> Vec<f64> {
        self.env.qpos().iter().map(|&q| f64::from(q)).collect()
    }
    fn act_dim(&self) -> usize {
        self.env.spec().act_dim
    }
    fn dt(&self) -> f64 {
        f64::from(self.env.spec().control_dt)
    }
}

struct MuJoCo {
    env: Mujoco,
    obs: Vec<f32>,
}

impl Engine for MuJoCo {
    fn reference_pose(&self) -> Vec<f64> {
        self.env.sim().qpos0().to_vec()
    }
    fn nv(&self) -> usize {
        self.env.sim().nv()
    }
    fn set(&mut self, qpos: &[f64], qvel: &[f64]) {
        self.env.set_state(qpos, qvel, &mut self.obs);
    }
    fn step(&mut self, action: &[f32]) -> bool {
        self.env.step(action, &mut self.obs).unwrap().terminated
    }
    fn qpos(&self) -> Vec<f64> {
        self.env.sim().qpos().to_vec()
    }
    fn act_dim(&self) -> usize {
        self.env.spec().act_dim
    }
    fn dt(&self) -> f64 {
        self.env.dt()
    }
}

fn rapier<T: Task>() -> Box<dyn Engine> {
    let env = Locomotion::<T>::new();
    let obs = vec![0.0; env.spec().obs_dim];
    Box::new(Rapier { env, obs })
}

fn twin(name: &str) -> Box<dyn Engine> {
    use envs_locomotion::*;
    match name {
        "swimmer" => rapier::<swimmer::SwimmerTask>(),
        "hopper" => rapier::<hopper::HopperTask>(),
        "walker" => rapier::<walker::WalkerTask>(),
        "half-cheetah" => rapier::<half_cheetah::HalfCheetahTask>(),
        "ant" => rapier::<ant::AntTask>(),
        "humanoid" => rapier::<humanoid::HumanoidTask>(),
        other => panic!("no rapier twin `{other}`"),
    }
}

/// Steps to termination (the horizon if none) and root x travelled, under `policy(t)`.
fn open_loop(engine: &mut dyn Engine, policy: impl Fn(usize, usize) -> f32) -> (usize, f64) {
    let pose = engine.reference_pose();
    engine.set(&pose, &vec![0.0; engine.nv()]);
    let x0 = engine.qpos()[0];
    let mut action = vec![0.0; engine.act_dim()];
    for t in 0..1000 {
        for (j, a) in action.iter_mut().enumerate() {
            *a = policy(t, j);
        }
        if engine.step(&action) {
            return (t + 1, engine.qpos()[0] - x0);
        }
    }
    (1000, engine.qpos()[0] - x0)
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .skip(1)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn main() {
    let starts: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("STARTS: a whole number"))
        .unwrap_or(20);
    println!(
        "| robot | zero torque: fall step (rapier / MuJoCo) | x travelled (m) | sinusoid: fall step | x travelled (m) | random actions: steps survived | x per step both survive (mm) | position error after 10 / 50 steps |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for definition in &DEFINITIONS {
        let mut ours = twin(definition.twin);
        let mut theirs: Box<dyn Engine> = {
            let env = Mujoco::new(definition).expect("MuJoCo opens");
            let obs = vec![0.0; env.spec().obs_dim];
            Box::new(MuJoCo { env, obs })
        };
        let dt = theirs.dt();
        assert!(
            (ours.dt() - dt).abs() < 1e-6,
            "{}: control periods differ",
            definition.name
        );
        let zero = |e: &mut dyn Engine| open_loop(e, |_, _| 0.0);
        let sine = |e: &mut dyn Engine| {
            open_loop(e, |t, j| {
                let phase = 2.0 * std::f64::consts::PI * 1.5 * t as f64 * dt;
                (0.8 * (phase + j as f64 * std::f64::consts::FRAC_PI_2).sin()) as f32
            })
        };
        let (zr, zm) = (zero(ours.as_mut()), zero(theirs.as_mut()));
        let (sr, sm) = (sine(ours.as_mut()), sine(theirs.as_mut()));

        // Random actions from MuJoCo's reset draws, the same actions for both engines.
        let mut reset = Mujoco::new(definition).expect("MuJoCo opens");
        let mut obs = vec![0.0; reset.spec().obs_dim];
        let (mut survived, mut x_rate) = ([0.0, 0.0], [0.0, 0.0]);
        let (mut error10, mut error50) = (Vec::new(), Vec::new());
        for k in 0..starts {
            reset.reset(1_000 + k, &mut obs);
            let (qpos, qvel) = (reset.sim().qpos().to_vec(), reset.sim().qvel().to_vec());
            ours.set(&qpos, &qvel);
            theirs.set(&qpos, &qvel);
            let (x0r, x0m) = (ours.qpos()[0], theirs.qpos()[0]);
            let mut rng = EnvRng::seed_from_u64(k);
            let mut action = vec![0.0; ours.act_dim()];
            let (mut alive, mut both) = ([true, true], 0usize);
            let mut steps = [0usize; 2];
            let mut both_x = [0.0; 2];
            for t in 0..1000 {
                action
                    .iter_mut()
                    .for_each(|a| *a = rng.random_range(-1.0..=1.0));
                for (e, engine) in [ours.as_mut(), theirs.as_mut()].into_iter().enumerate() {
                    if alive[e] {
                        alive[e] = !engine.step(&action);
                        steps[e] += 1;
                    }
                }
                if alive == [true, true] {
                    both = t + 1;
                    both_x = [ours.qpos()[0] - x0r, theirs.qpos()[0] - x0m];
                    match both {
                        10 => error10.push(distance(&ours.qpos(), &theirs.qpos())),
                        50 => error50.push(distance(&ours.qpos(), &theirs.qpos())),
                        _ => {}
                    }
                } else if alive == [false, false] {
                    break;
                }
            }
            for e in 0..2 {
                survived[e] += steps[e] as f64 / starts as f64;
                if both > 0 {
                    x_rate[e] += 1000.0 * both_x[e] / both as f64 / starts as f64;
                }
            }
        }
        let mean = |v: &[f64]| {
            if v.is_empty() {
                "-".to_owned()
            } else {
                format!(
                    "{:.3} (n={})",
                    v.iter().sum::<f64>() / v.len() as f64,
                    v.len()
                )
            }
        };
        println!(
            "| {} | {} / {} | {:.2} / {:.2} | {} / {} | {:.2} / {:.2} | {:.0} / {:.0} | {:.2} / {:.2} | {} / {} |",
            definition.twin,
            zr.0,
            zm.0,
            zr.1,
            zm.1,
            sr.0,
            sm.0,
            sr.1,
            sm.1,
            survived[0],
            survived[1],
            x_rate[0],
            x_rate[1],
            mean(&error10),
            mean(&error50)
        );
    }
}
