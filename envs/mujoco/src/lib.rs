//! The locomotion tasks on MuJoCo, the physics of the paper's experiments: Gymnasium 1.4.0's v5
//! Swimmer, Hopper, Walker2d, Half-Cheetah, Ant and Humanoid on MuJoCo 4.2.0, under the same
//! [`Env`] API as the rapier tasks, named after them with `-mujoco` (`hopper-mujoco`).
//!
//! An optional backend: without the crate's `mujoco` feature it is empty and needs nothing;
//! with it, `build.rs` finds the pinned MuJoCo and Gymnasium (`scripts/mujoco-setup.sh`
//! installs both) and compiles Gymnasium's model files into the crate. The library is opened
//! at run time, so a binary built with the backend reports a missing MuJoCo as an error of the
//! task (`available`), not as a loader failure.
//!
//! Each task is Gymnasium's, step for step: the same model, frame skip, observation, reward,
//! termination and reset distribution; `scripts/mujoco-parity.py` checks that from the same
//! state and controls the observations, rewards and terminations are Gymnasium's, and pins its
//! result as data for a test that needs no Python. Actions follow the project's convention:
//! `[-1, 1]` per dimension, mapped affinely onto each actuator's control range (the identity
//! on every task but Humanoid, whose range is `[-0.4, 0.4]`). Reset noise is drawn from the
//! project's generator ([`envs_core::EnvRng`]) with Gymnasium's distributions.
#![cfg(feature = "mujoco")]

mod sim;
mod tasks;

use std::sync::Arc;

use envs_core::{Env, EnvError, EnvRng, EnvSpec, Step, TaskFamily, TaskProtocol};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

pub use sim::{Model, Sim, header_version, version_string};
pub use tasks::{DEFINITIONS, Definition, Noise, numpy_sum};

/// The physics these tasks run on, as run files and experts record it: `mujoco 4.2.0`.
pub fn physics() -> String {
    format!("mujoco {}", version_string())
}

/// Every task name, in the rapier tasks' order.
pub const TASK_NAMES: [&str; 6] = {
    let mut names = [""; 6];
    let mut i = 0;
    while i < 6 {
        names[i] = DEFINITIONS[i].name;
        i += 1;
    }
    names
};

fn definition(name: &str) -> Option<&'static Definition> {
    DEFINITIONS.iter().find(|d| d.name == name)
}

/// Whether MuJoCo can be opened, and why not.
///
/// # Errors
/// The message names the library that was tried and how to install the pinned one.
pub fn available() -> Result<(), String> {
    sim::open()
}

/// The raw task `name`, or `None` if this crate has none.
///
/// # Errors
/// [`EnvError::Backend`] if MuJoCo cannot be opened or refuses the model.
pub fn make_raw(name: &str) -> Option<Result<Box<dyn Env>, EnvError>> {
    let definition = definition(name)?;
    Some(
        Mujoco::new(definition)
            .map(|env| Box::new(env) as Box<dyn Env>)
            .map_err(|message| EnvError::Backend {
                task: definition.name,
                message,
            }),
    )
}

/// The protocol of task `name` (its rapier twin's), or `None` if this crate has none.
pub fn protocol(name: &str) -> Option<TaskProtocol> {
    definition(name).map(tasks::protocol)
}

/// A Gymnasium v5 task on MuJoCo.
pub struct Mujoco {
    definition: &'static Definition,
    sim: Sim,
    spec: EnvSpec,
    /// Per actuator: the control of action 0, and what an action of 1 adds to it.
    ctrl_mid: Vec<f64>,
    ctrl_half: Vec<f64>,
    ctrl: Vec<f64>,
    obs: Vec<f64>,
}

impl Mujoco {
    /// The task at the model's default state; call [`Env::reset`] before stepping.
    ///
    /// # Errors
    /// MuJoCo cannot be opened or refuses the model.
    pub fn new(definition: &'static Definition) -> Result<Self, String> {
        let model = Model::shared(definition.model_file, definition.xml)?;
        let sim = Sim::new(Arc::clone(&model));
        let range = sim.ctrl_range();
        let ctrl_mid: Vec<f64> = range.chunks_exact(2).map(|r| 0.5 * (r[0] + r[1])).collect();
        let ctrl_half: Vec<f64> = range.chunks_exact(2).map(|r| 0.5 * (r[1] - r[0])).collect();
        let mut obs = Vec::new();
        definition.observation.write(&sim, &mut obs);
        let spec = EnvSpec {
            name: definition.name,
            family: TaskFamily::Locomotion,
            obs_dim: obs.len(),
            act_dim: sim.nu(),
            action_scale: sim
                .gear()
                .chunks_exact(6)
                .zip(&ctrl_half)
                .map(|(gear, half)| (gear[0] * half) as f32)
                .collect(),
            horizon: 1000,
            control_dt: (sim.timestep() * definition.frame_skip as f64) as f32,
        };
        Ok(Self {
            definition,
            ctrl: vec![0.0; sim.nu()],
            sim,
            spec,
            ctrl_mid,
            ctrl_half,
            obs,
        })
    }

    /// The simulation, for checks against Gymnasium and for diagnostics.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The last observation in double precision, as Gymnasium returns it.
    pub fn observation(&self) -> &[f64] {
        &self.obs
    }

    /// Gymnasium's `dt`: the time step times the frame skip, in double precision.
    pub fn dt(&self) -> f64 {
        self.sim.timestep() * self.definition.frame_skip as f64
    }

    /// Sets the state (Gymnasium's `set_state`, after a reset of the data) and writes the
    /// observation.
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64], obs: &mut [f32]) {
        self.sim.reset_to(qpos, qvel);
        self.observe(obs);
    }

    /// One control step under `ctrl` in the model's control units (Gymnasium's `step`); the
    /// reward and termination in double precision.
    pub fn step_ctrl(&mut self, ctrl: &[f64], obs: &mut [f32]) -> (f64, bool) {
        let before = self.definition.progress.x(&self.sim);
        self.sim.step(ctrl, self.definition.frame_skip);
        let after = self.definition.progress.x(&self.sim);
        let x_velocity = (after - before) / self.dt();
        self.observe(obs);
        (self.definition.reward)(&self.sim, x_velocity, ctrl)
    }

    fn observe(&mut self, obs: &mut [f32]) {
        self.definition.observation.write(&self.sim, &mut self.obs);
        for (o, &x) in obs.iter_mut().zip(&self.obs) {
            *o = x as f32;
        }
    }
}

impl Env for Mujoco {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        let mut rng = EnvRng::seed_from_u64(seed);
        let (s, normal_velocity) = match self.definition.noise {
            tasks::Noise::Uniform(s) => (s, false),
            tasks::Noise::UniformNormal(s) => (s, true),
        };
        let qpos: Vec<f64> = self
            .sim
            .qpos0()
            .iter()
            .map(|q| q + rng.random_range(-s..s))
            .collect();
        let qvel: Vec<f64> = (0..self.sim.nv())
            .map(|_| {
                if normal_velocity {
                    s * rng.sample::<f64, _>(StandardNormal)
                } else {
                    rng.random_range(-s..s)
                }
            })
            .collect();
        self.set_state(&qpos, &qvel, obs);
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        let mut ctrl = std::mem::take(&mut self.ctrl);
        for ((c, &a), (mid, half)) in ctrl
            .iter_mut()
            .zip(action)
            .zip(self.ctrl_mid.iter().zip(&self.ctrl_half))
        {
            *c = mid + half * f64::from(a.clamp(-1.0, 1.0));
        }
        let (reward, terminated) = self.step_ctrl(&ctrl, obs);
        self.ctrl = ctrl;
        Ok(Step {
            reward: reward as f32,
            terminated,
            truncated: false,
            diverged: false,
        })
    }
}
