//! The part every locomotion task shares: reset with seeded noise, the control step, forward
//! velocity by finite difference, and the [`Env`] implementation. Each task supplies a
//! [`Task`]: its robot, its integration settings, and its observation, reward and termination.

use envs_core::{Env, EnvError, EnvRng, EnvSpec, Step, TaskFamily};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rapier3d::prelude::RigidBodySet;

use crate::model::{BodyVelocity, Integration, Robot, RobotDesc};

/// Reset noise as gymnasium v5 draws it, added to `qpos0` and to zero velocities.
#[derive(Clone, Copy, Debug)]
pub enum ResetNoise {
    /// `qpos += U(-s, s)`, `qvel += U(-s, s)` (Hopper, Walker, Swimmer).
    Uniform(f32),
    /// `qpos += U(-s, s)`, `qvel += s * N(0, 1)` (Half-Cheetah, Ant).
    UniformNormal(f32),
}

/// What one task adds to the shared machinery.
pub trait Task: Send + 'static {
    /// Registry name.
    const NAME: &'static str;
    /// What the paper's protocol asks of this task (its dataset sizes, budget, starting
    /// policy and expert criterion).
    const PROTOCOL: envs_core::TaskProtocol;
    /// Observation length.
    const OBS_DIM: usize;
    /// Leading `qpos` entries the observation leaves out (gymnasium's
    /// `exclude_current_positions_from_observation`): the root's x, and its y too for the free
    /// and horizontal-plane roots.
    const EXCLUDED_QPOS: usize;
    /// The observed velocities are clipped to +-this, if given (Hopper and Walker: 10).
    const VELOCITY_CLIP: Option<f32> = None;
    /// Time step and substeps.
    const INTEGRATION: Integration;
    /// Reset noise.
    const NOISE: ResetNoise;
    /// The robot.
    fn desc() -> RobotDesc;
    /// What an action of 1 means in the reference's control units, per actuator (1 for every
    /// task but the humanoids).
    fn ctrl_range(act_dim: usize) -> Vec<f32> {
        vec![1.0; act_dim]
    }
    /// The pose reset noise is added to: MuJoCo's `qpos0` with every hinge projected onto its
    /// range (Ant's ankles and the humanoids' knees start outside theirs in the XML, which
    /// MuJoCo's soft limits then push in; rapier's hard limits would kick instead).
    fn initial_qpos(robot: &Robot) -> Vec<f32> {
        robot.qpos0_in_range()
    }
    /// Writes the observation from the MuJoCo-layout state: gymnasium v5's `qpos` without its
    /// first [`Task::EXCLUDED_QPOS`] entries, then `qvel`, clipped to [`Task::VELOCITY_CLIP`].
    fn observe(qpos: &[f32], qvel: &[f32], obs: &mut [f32]) {
        let (positions, velocities) = obs.split_at_mut(qpos.len() - Self::EXCLUDED_QPOS);
        positions.copy_from_slice(&qpos[Self::EXCLUDED_QPOS..]);
        match Self::VELOCITY_CLIP {
            Some(clip) => {
                for (o, &v) in velocities.iter_mut().zip(qvel) {
                    *o = v.clamp(-clip, clip);
                }
            }
            None => velocities.copy_from_slice(qvel),
        }
    }
    /// Reward and `terminated` for a transition; `ctrl` is the control in reference units.
    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], qvel: &[f32]) -> (f32, bool);
    /// Forces to add before every rapier step (the swimmer's fluid); none by default.
    /// `velocities` are the robot's bodies' current velocities.
    fn extra_forces(_bodies: &mut RigidBodySet, _velocities: &[BodyVelocity]) {}
}

/// gymnasium's control cost, `weight * sum ctrl^2`.
pub fn ctrl_cost(weight: f32, ctrl: &[f32]) -> f32 {
    weight * ctrl.iter().map(|a| a * a).sum::<f32>()
}

/// The reward of a task whose episode ends when the robot is no longer healthy, and that end:
/// `forward + healthy_bonus (while healthy) - ctrl_cost`.
pub fn healthy_reward(
    forward: f32,
    healthy_bonus: f32,
    healthy: bool,
    ctrl_cost: f32,
) -> (f32, bool) {
    let bonus = if healthy { healthy_bonus } else { 0.0 };
    (forward + bonus - ctrl_cost, !healthy)
}

/// A locomotion task on rapier: the generic [`Env`] over a [`Task`].
pub struct Locomotion<T: Task> {
    pub(crate) robot: Robot,
    spec: EnvSpec,
    qpos: Vec<f32>,
    qvel: Vec<f32>,
    ctrl: Vec<f32>,
    ctrl_range: Vec<f32>,
    /// Test hook: an extra force on the root body's centre of mass during every step.
    pub(crate) push: rapier3d::prelude::Vec3,
    _task: std::marker::PhantomData<T>,
}

impl<T: Task> Default for Locomotion<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Task> Locomotion<T> {
    /// Builds the task at its initial pose; call [`Env::reset`] before stepping.
    pub fn new() -> Self {
        Self::with_integration(T::INTEGRATION)
    }

    /// Builds the task with other integration settings than its default (for experiments on
    /// the time step; the control period should stay the task's).
    pub(crate) fn with_integration(integration: Integration) -> Self {
        let desc = T::desc();
        let robot = Robot::build(&desc, integration);
        let act_dim = desc.actuators.len();
        let ctrl_range = T::ctrl_range(act_dim);
        let spec = EnvSpec {
            name: T::NAME,
            family: TaskFamily::Locomotion,
            obs_dim: T::OBS_DIM,
            act_dim,
            action_scale: desc
                .actuators
                .iter()
                .zip(&ctrl_range)
                .map(|(&(_, gear), &r)| gear * r)
                .collect(),
            horizon: 1000,
            control_dt: integration.control_dt,
        };
        Self {
            qpos: vec![0.0; robot.nq()],
            qvel: vec![0.0; robot.ndofs()],
            ctrl: vec![0.0; act_dim],
            ctrl_range,
            robot,
            spec,
            push: rapier3d::prelude::Vec3::ZERO,
            _task: std::marker::PhantomData,
        }
    }

    /// The current generalised positions (MuJoCo layout).
    pub fn qpos(&self) -> &[f32] {
        &self.qpos
    }

    /// The current generalised velocities (MuJoCo layout).
    pub fn qvel(&self) -> &[f32] {
        &self.qvel
    }

    /// The last step's actuator controls in reference units (the action clipped to [-1, 1]
    /// times the control range); the torque of actuator `i` is this times its gear.
    pub fn ctrl(&self) -> &[f32] {
        &self.ctrl
    }

    /// The simulated robot, for diagnostics (lowest point, body speeds, energy).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Sets the state directly (MuJoCo layout) and writes the observation.
    pub fn set_state(&mut self, qpos: &[f32], qvel: &[f32], obs: &mut [f32]) {
        self.robot.reset_to(qpos, qvel);
        self.read_state();
        T::observe(&self.qpos, &self.qvel, obs);
    }

    fn read_state(&mut self) {
        self.robot.qpos(&mut self.qpos);
        self.robot.qvel(&mut self.qvel);
    }
}

impl<T: Task> Env for Locomotion<T> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        let mut rng = EnvRng::seed_from_u64(seed);
        let mut qpos = T::initial_qpos(&self.robot);
        let mut qvel = vec![0.0; self.robot.ndofs()];
        let (s, normal_vel) = match T::NOISE {
            ResetNoise::Uniform(s) => (s, false),
            ResetNoise::UniformNormal(s) => (s, true),
        };
        for q in &mut qpos {
            *q += rng.random_range(-s..=s);
        }
        for v in &mut qvel {
            *v += if normal_vel {
                s * rng.sample::<f32, _>(StandardNormal)
            } else {
                rng.random_range(-s..=s)
            };
        }
        self.set_state(&qpos, &qvel, obs);
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        for ((c, &a), &r) in self.ctrl.iter_mut().zip(action).zip(&self.ctrl_range) {
            *c = a.clamp(-1.0, 1.0) * r;
        }
        let x_before = self.qpos[0];
        let push = self.push;
        let root = self.robot.root_handle();
        self.robot.step(&self.ctrl, |bodies, velocities| {
            T::extra_forces(bodies, velocities);
            if push != rapier3d::prelude::Vec3::ZERO {
                bodies[root].add_force(push, true);
            }
        });
        self.read_state();
        let forward_velocity = (self.qpos[0] - x_before) / self.spec.control_dt;
        let (reward, terminated) = T::reward(forward_velocity, &self.ctrl, &self.qpos, &self.qvel);
        T::observe(&self.qpos, &self.qvel, obs);
        Ok(Step {
            reward,
            terminated,
            truncated: false,
            diverged: false,
        })
    }
}

/// The registry's entry of the locomotion task `T`.
pub const fn entry<T: Task>() -> envs_core::TaskEntry {
    envs_core::TaskEntry {
        name: T::NAME,
        make: make_boxed::<T>,
        protocol: T::PROTOCOL,
    }
}

fn make_boxed<T: Task>() -> Box<dyn envs_core::Env> {
    Box::new(Locomotion::<T>::new())
}

/// A locomotion task's protocol: Figure 2's sizes 4, 11, 18, 25 (25 for a one-size
/// comparison) and 5M steps from a random policy. Its expert must run to the time limit in 90%
/// of its episodes with a mean return of at least `min_mean_return`: about 0.5 m/s forward on
/// average over 1000 steps on top of the alive bonus (1 per step for Hopper, Walker and Ant; 5
/// for the humanoids, whose forward term is weighted 1.25), and 0.04 m/s for the slow Swimmer.
pub(crate) const fn locomotion(min_mean_return: f64) -> envs_core::TaskProtocol {
    envs_core::TaskProtocol {
        dataset_sizes: &[4, 11, 18, 25],
        default_trajectories: 25,
        budget: 5_000_000,
        demonstration_step: envs_core::TaskFamily::Locomotion.demonstration_step(),
        paper_budget: 25_000_000,
        start: envs_core::StartingPolicy::Random,
        expert: envs_core::ExpertCriterion::Walks {
            full_horizon: 0.9,
            min_mean_return,
        },
    }
}

/// [`locomotion`] with the humanoids' dataset sizes: GAIL's 80, 160, 240 (the paper gives them
/// "more" without a number), 80 for a one-size comparison.
pub(crate) const fn humanoid(min_mean_return: f64) -> envs_core::TaskProtocol {
    envs_core::TaskProtocol {
        dataset_sizes: &[80, 160, 240],
        default_trajectories: 80,
        ..locomotion(min_mean_return)
    }
}
