//! `double-pendulum`: balance two poles stacked on a cart (rllab
//! `mujoco/inverted_double_pendulum_env.py`, model `inverted_double_pendulum.xml`).

use envs_core::{ExpertCriterion::FullHorizon, StartingPolicy, TaskProtocol};

use crate::task::basic;
use envs_core::EnvRng;
use rand::Rng;
use rapier2d::prelude::*;

use crate::sim::{self, Sim};
use crate::task::{Classic, ClassicModel, ClassicTask};

/// Cart mass (kg): MuJoCo's capsule of radius 0.1 and half-length 0.1 at density 1000.
pub const CART_MASS: f32 = 10.472;
/// Mass of each pole (kg): a capsule of radius 0.045 and length 0.6 at density 1000.
pub const POLE_MASS: f32 = 4.1987;
/// Inertia of each pole about its centre of mass, across the pole (kg m^2), as MuJoCo compiles it.
pub const POLE_INERTIA: f32 = 0.15497;
/// Length of each pole (m), hinge to hinge; the tip site is at the end of pole 2.
pub const POLE_LENGTH: f32 = 0.6;
/// Gravity (m/s^2, downwards). MuJoCo's model also has 1e-5 along x, which we drop.
pub const GRAVITY: f32 = 9.81;
/// Force on the cart (N) for an action of 1: the actuator's gear.
pub const GEAR: f32 = 500.0;
/// Viscous damping of every joint (N s/m or N m s/rad): the model's joint default.
pub const JOINT_DAMPING: f32 = 0.05;
/// Range of the cart's slider (m).
pub const SLIDER_RANGE: f32 = 10.0;
/// Observed velocities are clipped to +-this (rllab's observation).
pub const VELOCITY_CLIP: f32 = 10.0;
/// Seconds per control step: MuJoCo's 0.01 s with frame skip 2.
pub const CONTROL_DT: f32 = 0.02;

/// The state in MuJoCo's generalized coordinates (`qpos`, `qvel`): the pole angles turn about
/// MuJoCo's +y axis, so a positive angle leans the pole towards +x; `q2` is relative to pole 1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DoublePendulumState {
    /// Cart position (m).
    pub x: f32,
    /// Angle of pole 1 from upright (rad), unwrapped.
    pub q1: f32,
    /// Angle of pole 2 relative to pole 1 (rad), unwrapped.
    pub q2: f32,
    /// Cart velocity (m/s).
    pub x_dot: f32,
    /// Angular velocity of hinge 1 (rad/s).
    pub q1_dot: f32,
    /// Angular velocity of hinge 2 (rad/s).
    pub q2_dot: f32,
}

impl DoublePendulumState {
    /// Position `(x, height)` of the tip site at the end of pole 2 (m); the hinge of pole 1 is at
    /// height 0.
    pub fn tip(&self) -> [f32; 2] {
        let a2 = self.q1 + self.q2;
        [
            self.x + POLE_LENGTH * (self.q1.sin() + a2.sin()),
            POLE_LENGTH * (self.q1.cos() + a2.cos()),
        ]
    }
}

/// `double-pendulum`: the inverted double pendulum on a cart, MuJoCo's model rebuilt in 2D.
///
/// | | rllab `InvertedDoublePendulumEnv` (MuJoCo) | this task (rapier2d) |
/// |---|---|---|
/// | bodies | cart 10.472 kg on a slider (range +-10 m); two 0.6 m capsule poles of 4.1987 kg, inertia 0.15497 across | same masses, centres of mass and inertias; no colliders (the model's geoms have `contype 0`) |
/// | joints | slider, hinge, hinge, each with damping 0.05 | same, as one reduced-coordinate multibody |
/// | gravity | -9.81 (and 1e-5 along x) | -9.81 |
/// | step | 0.01 s x frame skip 2, RK4 | 0.02 s as 4 semi-implicit Euler substeps of 5 ms |
/// | action | gear 500 on the slider, ctrl in [-1, 1] | force `500 a` N on the cart |
/// | observation (11) | x, sin q1, sin q2, cos q1, cos q2, clip(qvel, +-10) (3), clip(qfrc_constraint, +-10) (3) | the first 8; the constraint forces are dropped |
/// | reset | q1 ~ U(-20 deg, 20 deg), the rest 0 | same |
/// | reward | `10 - (0.01 x_tip^2 + (y_tip - 2)^2) - (1e-3 q1'^2 + 5e-3 q2'^2)` | same |
/// | termination | y_tip <= 1 | same |
///
/// Deviations:
/// - The observation has 8 components, not 11. MuJoCo's `qfrc_constraint` here is only non-zero
///   while the slider presses its +-10 m limit (the model has no contacts), which an episode that
///   stays balanced for 500 steps does not reach; rapier does not expose it cheaply.
/// - Semi-implicit Euler substeps instead of RK4 (see the crate README for the accuracy check).
/// - The slider limit is rapier's joint limit (a stiff velocity constraint) instead of MuJoCo's
///   soft constraint with margin 0.01.
pub type DoublePendulum = Classic<DoublePendulumTask>;

/// [`DoublePendulum`]'s reset, observation, reward and termination.
pub struct DoublePendulumTask;

/// The rapier model of [`DoublePendulum`].
pub struct DoublePendulumModel {
    sim: Sim,
    cart: RigidBodyHandle,
    top: MultibodyJointHandle,
}

impl ClassicModel for DoublePendulumModel {
    type State = DoublePendulumState;

    fn build(substeps: usize) -> Self {
        let mut world = sim::empty_world(GRAVITY, CONTROL_DT, substeps);
        let cart = sim::massive_body(
            Vector::ZERO,
            Vector::ZERO,
            CART_MASS,
            // MuJoCo's inertia of the cart capsule; irrelevant, the cart cannot turn.
            0.126_71,
        );
        let com = Vector::new(0.0, POLE_LENGTH / 2.0);
        let pole1 = sim::massive_body(Vector::ZERO, com, POLE_MASS, POLE_INERTIA);
        let pole2 = sim::massive_body(Vector::new(0.0, POLE_LENGTH), com, POLE_MASS, POLE_INERTIA);
        let slider = PrismaticJointBuilder::new(Vector::X).limits([-SLIDER_RANGE, SLIDER_RANGE]);
        let hinge1 = RevoluteJointBuilder::new();
        let hinge2 = RevoluteJointBuilder::new().local_anchor1(Vector::new(0.0, POLE_LENGTH));
        let ([cart, _, _], top) = sim::insert_chain(
            &mut world,
            [
                (cart, slider.into()),
                (pole1, hinge1.into()),
                (pole2, hinge2.into()),
            ],
        );
        Self {
            sim: Sim::new(world, JOINT_DAMPING),
            cart,
            top,
        }
    }

    /// Rapier's angles are counter-clockwise in the x-y plane; MuJoCo's turn about +y of its
    /// x-z plane, the opposite sense, hence the sign flips.
    fn state(&self) -> DoublePendulumState {
        let ([x, a1, a2], [x_dot, w1, w2]) = self.sim.chain_state::<3>(self.top);
        DoublePendulumState {
            x,
            q1: -a1,
            q2: -a2,
            x_dot,
            q1_dot: -w1,
            q2_dot: -w2,
        }
    }

    fn set_state(&mut self, s: DoublePendulumState) {
        self.sim.set_chain_state(
            self.top,
            &[s.x, -s.q1, -s.q2],
            &[s.x_dot, -s.q1_dot, -s.q2_dot],
        );
    }

    fn restore(&mut self) {
        self.sim.restore();
    }

    fn advance(&mut self, force: f32) -> DoublePendulumState {
        let cart = &mut self.sim.world.bodies[self.cart];
        cart.reset_forces(false);
        cart.add_force(Vector::new(force, 0.0), false);
        self.sim.step();
        self.state()
    }
}

impl ClassicTask for DoublePendulumTask {
    const NAME: &'static str = "double-pendulum";
    // GAIL's classic-task budget, 1.5M steps (301 iterations of 5,000): at 300k the
    // adversarial learners' curves still rose by 0.04 to 0.14 over the last fifth at every
    // dataset size. The dynamics and the expert are unchanged. Not in GAIL's pipeline, so its
    // demonstrations keep the basic tasks' step of 5.
    const PROTOCOL: TaskProtocol = basic(1_500_000, StartingPolicy::Random, FullHorizon(1.0));
    const OBS_DIM: usize = 8;
    const ACTION_SCALE: f32 = GEAR;
    const CONTROL_DT: f32 = CONTROL_DT;
    type Model = DoublePendulumModel;

    fn initial_state(_model: &DoublePendulumModel, rng: &mut EnvRng) -> DoublePendulumState {
        DoublePendulumState {
            q1: (rng.random::<f32>() - 0.5) * 40.0f32.to_radians(),
            ..DoublePendulumState::default()
        }
    }

    /// `x, sin q1, sin q2, cos q1, cos q2`, then the three velocities clipped to
    /// +-[`VELOCITY_CLIP`].
    fn observe(s: &DoublePendulumState, obs: &mut [f32]) {
        let clip = |v: f32| v.clamp(-VELOCITY_CLIP, VELOCITY_CLIP);
        obs.copy_from_slice(&[
            s.x,
            s.q1.sin(),
            s.q2.sin(),
            s.q1.cos(),
            s.q2.cos(),
            clip(s.x_dot),
            clip(s.q1_dot),
            clip(s.q2_dot),
        ]);
    }

    fn reward(state: &DoublePendulumState, _force: f32) -> f32 {
        let [x, y] = state.tip();
        let distance_penalty = 0.01 * x * x + (y - 2.0) * (y - 2.0);
        let velocity_penalty =
            1e-3 * state.q1_dot * state.q1_dot + 5e-3 * state.q2_dot * state.q2_dot;
        10.0 - distance_penalty - velocity_penalty
    }

    /// The tip at or below height 1.
    fn is_terminal(state: &DoublePendulumState) -> bool {
        state.tip()[1] <= 1.0
    }
}
