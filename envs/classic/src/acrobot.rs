//! `acrobot`: swing a two-link pendulum up by a torque on its elbow (rllab
//! `box2d/double_pendulum_env.py`, model `double_pendulum.xml.mako`, "Acrobot Swing Up" in the
//! rllab benchmark).

use envs_core::{ExpertCriterion, StartingPolicy, TaskProtocol};

use crate::task::basic;
use envs_core::EnvRng;
use rand_distr::{Distribution, StandardNormal};
use rapier2d::prelude::*;

use crate::sim::{self, Sim};
use crate::task::{Classic, ClassicModel, ClassicTask};

/// Length of each link (m).
pub const LINK_LENGTH: f32 = 1.0;
/// Width of each link (m).
pub const LINK_WIDTH: f32 = 0.1;
/// Mass of each link (kg): a 0.1 x 1 rectangle of density 5.
pub const LINK_MASS: f32 = 0.5;
/// Moment of inertia of each link about its centre of mass (kg m^2), `m (l^2 + w^2) / 12`.
pub const LINK_INERTIA: f32 =
    LINK_MASS * (LINK_LENGTH * LINK_LENGTH + LINK_WIDTH * LINK_WIDTH) / 12.0;
/// Gravity (m/s^2, downwards).
pub const GRAVITY: f32 = 10.0;
/// Torque on the second joint (N m) for an action of 1.
pub const TORQUE_LIMIT: f32 = 50.0;
/// Seconds per control step: rllab's 0.01 s world step with frame skip 2.
pub const CONTROL_DT: f32 = 0.02;
/// Largest link angular velocity (rad/s): Box2D moves a body by at most `0.5 pi` rad per world
/// step (`b2_maxRotation`), i.e. `0.5 pi / 0.01 s`; we clamp to the same speed after each step.
pub const MAX_ANGULAR_SPEED: f32 = 0.5 * std::f32::consts::PI / 0.01;

/// The state of the two links, in Box2D's body angles: each angle is measured from hanging
/// straight down, counter-clockwise positive, unwrapped.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AcrobotState {
    /// Angle of link 1 (rad).
    pub theta1: f32,
    /// Angle of link 2 (rad), absolute (not relative to link 1).
    pub theta2: f32,
    /// Angular velocity of link 1 (rad/s).
    pub omega1: f32,
    /// Angular velocity of link 2 (rad/s), absolute.
    pub omega2: f32,
}

impl AcrobotState {
    /// Position of the free end of link 2 (m), the hinge of link 1 at the origin.
    pub fn tip(&self) -> [f32; 2] {
        let (s1, c1) = self.theta1.sin_cos();
        let (s2, c2) = self.theta2.sin_cos();
        [LINK_LENGTH * (s1 + s2), -LINK_LENGTH * (c1 + c2)]
    }

    /// Kinetic plus potential energy (J), the potential zero at the hinge height.
    pub fn energy(&self) -> f32 {
        let (l, h, m, i) = (LINK_LENGTH, LINK_LENGTH / 2.0, LINK_MASS, LINK_INERTIA);
        let (s1, c1) = self.theta1.sin_cos();
        let (s2, c2) = self.theta2.sin_cos();
        // Centre-of-mass velocities: link 1 at h along link 1; link 2 at its hinge plus h along it.
        let v1 = [h * c1 * self.omega1, h * s1 * self.omega1];
        let v2 = [
            l * c1 * self.omega1 + h * c2 * self.omega2,
            l * s1 * self.omega1 + h * s2 * self.omega2,
        ];
        let kinetic = 0.5 * m * (v1[0] * v1[0] + v1[1] * v1[1] + v2[0] * v2[0] + v2[1] * v2[1])
            + 0.5 * i * (self.omega1 * self.omega1 + self.omega2 * self.omega2);
        let potential = m * GRAVITY * (-h * c1 + (-l * c1 - h * c2));
        kinetic + potential
    }
}

/// `acrobot`: a two-link pendulum hanging from a fixed hinge, driven only at the elbow; bring the
/// tip to the upright target `(0, 2)`.
///
/// | | rllab `DoublePendulumEnv` (Box2D) | this task (rapier2d) |
/// |---|---|---|
/// | links | two 0.1 x 1 rectangles, density 5 (0.5 kg), hinged at the origin and at link 1's end, hanging down | same; no colliders (rllab's share a non-colliding group) |
/// | gravity | (0, -10) | same |
/// | step | 0.01 s x frame skip 2, 20 velocity / 20 position iterations | 0.02 s as 4 semi-implicit Euler substeps of 5 ms, reduced coordinates |
/// | action | joint-2 motor at +-1e5 rad/s with max torque abs(a), a clipped to +-50 | torque `50 a` on joint 2 (equal and opposite on the links) |
/// | observation | sin, cos, angular velocity of link 1, then of link 2 (absolute body angles) | same |
/// | reset | both angles ~ N(0, 0.1^2), both angular velocities ~ N(0, 0.01^2) | same |
/// | reward | minus the distance of the tip to (0, 2) | same, with the exact tip (see below) |
/// | termination | none | none |
///
/// Deviations:
/// - rllab's `get_tip_pos` computes link 2's tip as `hinge2 - l (sin theta2, cos theta2)`, which
///   mirrors its x about the hinge (the end of a link at angle theta2 is `hinge2 + l (sin theta2,
///   -cos theta2)`). We use the true tip; both agree when link 2 is vertical.
/// - rllab sets the two body angles independently at reset, so link 2 starts detached from link 1
///   by up to a few cm and the Box2D solver pulls it back; our reset state is consistent.
/// - Box2D caps rotation at `0.5 pi` rad per 10 ms world step (157 rad/s); we clamp each link's
///   angular velocity to [`MAX_ANGULAR_SPEED`] after each control step. Without it a constant
///   extreme torque spins the links up without bound.
pub type Acrobot = Classic<AcrobotTask>;

/// [`Acrobot`]'s reset, observation and reward.
pub struct AcrobotTask;

/// The rapier model of [`Acrobot`].
pub struct AcrobotModel {
    sim: Sim,
    link1: RigidBodyHandle,
    link2: RigidBodyHandle,
    elbow: MultibodyJointHandle,
}

impl ClassicModel for AcrobotModel {
    type State = AcrobotState;

    fn build(substeps: usize) -> Self {
        let mut world = sim::empty_world(GRAVITY, CONTROL_DT, substeps);
        let com = Vector::new(0.0, -LINK_LENGTH / 2.0);
        let link1 = sim::massive_body(Vector::ZERO, com, LINK_MASS, LINK_INERTIA);
        let link2 = sim::massive_body(Vector::new(0.0, -LINK_LENGTH), com, LINK_MASS, LINK_INERTIA);
        let shoulder = RevoluteJointBuilder::new();
        let elbow = RevoluteJointBuilder::new().local_anchor1(Vector::new(0.0, -LINK_LENGTH));
        let ([link1, link2], elbow) = sim::insert_chain(
            &mut world,
            [(link1, shoulder.into()), (link2, elbow.into())],
        );
        Self {
            sim: Sim::new(world, 0.0),
            link1,
            link2,
            elbow,
        }
    }

    fn state(&self) -> AcrobotState {
        let ([theta1, rel], [omega1, rel_dot]) = self.sim.chain_state::<2>(self.elbow);
        AcrobotState {
            theta1,
            theta2: theta1 + rel,
            omega1,
            omega2: omega1 + rel_dot,
        }
    }

    fn set_state(&mut self, s: AcrobotState) {
        self.sim.set_chain_state(
            self.elbow,
            &[s.theta1, s.theta2 - s.theta1],
            &[s.omega1, s.omega2 - s.omega1],
        );
    }

    fn restore(&mut self) {
        self.sim.restore();
    }

    fn advance(&mut self, torque: f32) -> AcrobotState {
        let bodies = &mut self.sim.world.bodies;
        bodies[self.link1].reset_torques(false);
        bodies[self.link1].add_torque(-torque, false);
        bodies[self.link2].reset_torques(false);
        bodies[self.link2].add_torque(torque, false);
        self.sim.step();

        let mut state = self.state();
        let (w1, w2) = (
            state.omega1.clamp(-MAX_ANGULAR_SPEED, MAX_ANGULAR_SPEED),
            state.omega2.clamp(-MAX_ANGULAR_SPEED, MAX_ANGULAR_SPEED),
        );
        if (w1, w2) != (state.omega1, state.omega2) {
            state.omega1 = w1;
            state.omega2 = w2;
            self.set_state(state);
        }
        state
    }
}

impl ClassicTask for AcrobotTask {
    const NAME: &'static str = "acrobot";
    // The pump and the balance take every learner 3M steps to plateau. The reward is minus the
    // tip's distance to the upright target (2 m away when hanging).
    const PROTOCOL: TaskProtocol = basic(
        3_000_000,
        StartingPolicy::Random,
        ExpertCriterion::Held {
            steps: 100,
            min_mean_reward: -0.3,
        },
    );
    const OBS_DIM: usize = 6;
    const ACTION_SCALE: f32 = TORQUE_LIMIT;
    const CONTROL_DT: f32 = CONTROL_DT;
    type Model = AcrobotModel;

    fn initial_state(_model: &AcrobotModel, rng: &mut EnvRng) -> AcrobotState {
        let mut normal = |std: f32| -> f32 {
            let z: f32 = StandardNormal.sample(rng);
            std * z
        };
        AcrobotState {
            theta1: normal(0.1),
            theta2: normal(0.1),
            omega1: normal(0.01),
            omega2: normal(0.01),
        }
    }

    /// `[sin, cos, angular velocity]` of link 1, then of link 2.
    fn observe(state: &AcrobotState, obs: &mut [f32]) {
        let (s1, c1) = state.theta1.sin_cos();
        let (s2, c2) = state.theta2.sin_cos();
        obs.copy_from_slice(&[s1, c1, state.omega1, s2, c2, state.omega2]);
    }

    /// Minus the tip's distance to `(0, 2 l)`.
    fn reward(state: &AcrobotState, _torque: f32) -> f32 {
        let [x, y] = state.tip();
        -(x * x + (y - 2.0 * LINK_LENGTH) * (y - 2.0 * LINK_LENGTH)).sqrt()
    }
}
