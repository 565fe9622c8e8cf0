//! `cartpole`: balance a pole on a cart (rllab `box2d/cartpole_env.py`, model `cartpole.xml.mako`).
//!
//! The rapier model here is shared with [`crate::CartpoleSwingup`], which only changes the reset
//! distribution, the reward and the termination.

use envs_core::{ExpertCriterion::FullHorizon, StartingPolicy, TaskProtocol};

use crate::task::basic;
use envs_core::EnvRng;
use rand::Rng;
use rapier2d::prelude::*;

use crate::sim::{self, Sim};
use crate::task::{Classic, ClassicModel, ClassicTask};

/// Cart mass (kg): a `4/sqrt(12)` x `3/sqrt(12)` box of density 1.
pub const CART_MASS: f32 = 1.0;
/// Cart width (m).
pub const CART_WIDTH: f32 = 1.154_700_5;
/// Cart height (m); the pole is hinged at the centre of the cart's top edge.
pub const CART_HEIGHT: f32 = 0.866_025_4;
/// Pole mass (kg): a 0.1 x 1.0 rectangle of density 1.
pub const POLE_MASS: f32 = 0.1;
/// Pole length (m), from the hinge to the free end.
pub const POLE_LENGTH: f32 = 1.0;
/// Pole width (m); it enters the pole's inertia.
pub const POLE_WIDTH: f32 = 0.1;
/// Gravity (m/s^2, downwards): Box2D's default in rllab's parser.
pub const GRAVITY: f32 = 10.0;
/// Force on the cart (N) for an action of 1.
pub const FORCE_LIMIT: f32 = 10.0;
/// Seconds per control step (rllab's world time step, frame skip 1).
pub const CONTROL_DT: f32 = 0.05;
/// Pole moment of inertia about its centre of mass (kg m^2), a uniform rectangle:
/// `m (l^2 + w^2) / 12`, as Box2D computes it from the fixture.
pub const POLE_INERTIA: f32 =
    POLE_MASS * (POLE_LENGTH * POLE_LENGTH + POLE_WIDTH * POLE_WIDTH) / 12.0;

/// The state of a cart-pole, as observed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CartpoleState {
    /// Cart position (m), positive to the right.
    pub x: f32,
    /// Cart velocity (m/s).
    pub x_dot: f32,
    /// Pole angle from upright (rad), counter-clockwise positive (Box2D's body angle), unwrapped.
    pub theta: f32,
    /// Pole angular velocity (rad/s).
    pub theta_dot: f32,
}

/// The rapier cart-pole: a multibody chain ground -prismatic(x)-> cart -revolute-> pole.
pub struct CartpoleModel {
    sim: Sim,
    cart: RigidBodyHandle,
    pole_joint: MultibodyJointHandle,
}

impl ClassicModel for CartpoleModel {
    type State = CartpoleState;

    fn build(substeps: usize) -> Self {
        let mut world = sim::empty_world(GRAVITY, CONTROL_DT, substeps);
        let cart_inertia = CART_MASS * (CART_WIDTH * CART_WIDTH + CART_HEIGHT * CART_HEIGHT) / 12.0;
        let cart = sim::massive_body(
            Vector::new(0.0, CART_HEIGHT / 2.0),
            Vector::ZERO,
            CART_MASS,
            cart_inertia,
        );
        // The pole's body origin is the hinge; its centre of mass is half a length above.
        let pole = sim::massive_body(
            Vector::new(0.0, CART_HEIGHT),
            Vector::new(0.0, POLE_LENGTH / 2.0),
            POLE_MASS,
            POLE_INERTIA,
        );
        let track = PrismaticJointBuilder::new(Vector::X)
            .local_anchor1(Vector::new(0.0, CART_HEIGHT / 2.0))
            .local_anchor2(Vector::ZERO);
        let hinge = RevoluteJointBuilder::new()
            .local_anchor1(Vector::new(0.0, CART_HEIGHT / 2.0))
            .local_anchor2(Vector::ZERO);
        let ([cart, _], pole_joint) =
            sim::insert_chain(&mut world, [(cart, track.into()), (pole, hinge.into())]);
        Self {
            sim: Sim::new(world, 0.0),
            cart,
            pole_joint,
        }
    }

    fn state(&self) -> CartpoleState {
        let ([x, theta], [x_dot, theta_dot]) = self.sim.chain_state::<2>(self.pole_joint);
        CartpoleState {
            x,
            x_dot,
            theta,
            theta_dot,
        }
    }

    fn restore(&mut self) {
        self.sim.restore();
    }

    fn set_state(&mut self, s: CartpoleState) {
        self.sim
            .set_chain_state(self.pole_joint, &[s.x, s.theta], &[s.x_dot, s.theta_dot]);
    }

    /// A horizontal force `force` (N) on the cart's centre.
    fn advance(&mut self, force: f32) -> CartpoleState {
        let cart = &mut self.sim.world.bodies[self.cart];
        cart.reset_forces(false);
        cart.add_force(Vector::new(force, 0.0), false);
        self.sim.step();
        self.state()
    }
}

/// `cartpole`: keep the pole within 0.2 rad of upright and the cart within 2.4 m of the centre.
///
/// | | rllab `CartpoleEnv` (Box2D) | this task (rapier2d) |
/// |---|---|---|
/// | cart | box 1.1547 x 0.8660, 1 kg, friction 5e-4 on the track | same mass; no collider, held by a prismatic multibody joint |
/// | pole | rectangle 0.1 x 1.0, 0.1 kg, hinged at the cart's top | same, inertia `m (l^2 + w^2) / 12` about its centre |
/// | gravity | (0, -10) | same |
/// | step | 0.05 s, 8 velocity / 3 position iterations | 0.05 s as 4 semi-implicit Euler substeps of 12.5 ms, reduced coordinates |
/// | action | force on the cart, clipped to +-10 N | `10 a` N, `a` in [-1, 1] |
/// | observation | x, x_dot, theta, theta_dot | same (theta counter-clockwise from upright) |
/// | reset | each variable ~ U(-0.05 b, 0.05 b), b = (2.4, 4, 0.2, 4) | same |
/// | reward | `10 - (1 - cos theta) - 1e-5 F^2`, 0 on the terminating step | same (F in N) |
/// | termination | abs(x) > 2.4 or abs(theta) > 0.2 | same |
///
/// Deviations: no friction (Box2D mixes the cart's 5e-4 and the track's 2e-6 to 3e-5, under
/// 1 mN of friction against a 10 N actuator); the joints are exact (Box2D's are iterative and
/// drift slightly); 4 substeps instead of one 50 ms step, so the dynamics follow the cart-pole
/// equations of motion more closely than Box2D's.
pub type Cartpole = Classic<CartpoleTask>;

/// [`Cartpole`]'s reset, observation, reward and termination.
pub struct CartpoleTask;

/// rllab's limits, which define both the termination and the reset box.
const MAX_CART_POS: f32 = 2.4;
const MAX_CART_SPEED: f32 = 4.0;
const MAX_POLE_ANGLE: f32 = 0.2;
const MAX_POLE_SPEED: f32 = 4.0;
const RESET_FRACTION: f32 = 0.05;

impl ClassicTask for CartpoleTask {
    const NAME: &'static str = "cartpole";
    // GAIL's pipeline subsamples cart-pole's demonstrations by 10, not the 5 of the other basic
    // tasks.
    const PROTOCOL: TaskProtocol = TaskProtocol {
        demonstration_step: 10,
        ..basic(300_000, StartingPolicy::Random, FullHorizon(1.0))
    };
    const OBS_DIM: usize = 4;
    const ACTION_SCALE: f32 = FORCE_LIMIT;
    const CONTROL_DT: f32 = CONTROL_DT;
    type Model = CartpoleModel;

    fn initial_state(_model: &CartpoleModel, rng: &mut EnvRng) -> CartpoleState {
        let mut draw = |bound: f32| {
            let b = RESET_FRACTION * bound;
            rng.random_range(-b..b)
        };
        CartpoleState {
            x: draw(MAX_CART_POS),
            x_dot: draw(MAX_CART_SPEED),
            theta: draw(MAX_POLE_ANGLE),
            theta_dot: draw(MAX_POLE_SPEED),
        }
    }

    /// `[x, x_dot, theta, theta_dot]`.
    fn observe(s: &CartpoleState, obs: &mut [f32]) {
        obs[..4].copy_from_slice(&[s.x, s.x_dot, s.theta, s.theta_dot]);
    }

    fn reward(state: &CartpoleState, force: f32) -> f32 {
        if Self::is_terminal(state) {
            0.0
        } else {
            10.0 - (1.0 - state.theta.cos()) - 1e-5 * force * force
        }
    }

    fn is_terminal(state: &CartpoleState) -> bool {
        state.x.abs() > MAX_CART_POS || state.theta.abs() > MAX_POLE_ANGLE
    }
}
