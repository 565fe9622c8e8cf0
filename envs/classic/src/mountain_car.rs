//! `mountain-car`: drive an under-powered car out of a valley (rllab `box2d/mountain_car_env.py`,
//! model `mountain_car.xml.mako`).

use envs_core::{ExpertCriterion, StartingPolicy, TaskProtocol};

use crate::task::basic;
use envs_core::EnvRng;
use rand::Rng;
use rapier2d::prelude::*;

use crate::sim::{self, Sim};
use crate::task::{Classic, ClassicModel, ClassicTask};

/// Half-extents of the car box (m).
pub const CAR_HALF_EXTENTS: [f32; 2] = [0.2, 0.1];
/// Car density (kg/m^2): 0.4 x 0.2 m at 5 kg/m^2 is 0.4 kg.
pub const CAR_DENSITY: f32 = 5.0;
/// Radius of the car's rounded corners (m), inside its 0.4 x 0.2 outline: Box2D's polygon skin
/// (`b2_polygonRadius`, 0.01 m). Sharp corners would sit exactly on track vertices and get
/// lopsided contact normals there.
pub const CORNER_RADIUS: f32 = 0.01;
/// Friction between car and track: Box2D mixes the car's 5e-4 with the track's default 0.2 as
/// `sqrt(5e-4 * 0.2) = 0.01`.
pub const FRICTION: f32 = 0.01;
/// Gravity (m/s^2, downwards).
pub const GRAVITY: f32 = 10.0;
/// Force on the car (N) for an action of 1, along the car's own x axis.
pub const FORCE_LIMIT: f32 = 1.0;
/// Seconds per control step (rllab's world time step).
pub const CONTROL_DT: f32 = 0.05;
/// The episode succeeds when the car's centre reaches this x (m).
pub const GOAL_X: f32 = 0.6;
/// The episode fails when the car's centre is this far from the valley's middle (m).
pub const MAX_ABS_X: f32 = 2.0;
/// Vertices of the track polyline (rllab's sine chain).
pub const TRACK_VERTICES: usize = 201;

/// Height of the track (m) at `x`: rllab's sine chain `sin((x/2 - 0.5) pi)` placed at height 1,
/// i.e. `1 - cos(pi x / 2)`: 0 at the valley's bottom `x = 0`, 2 at the rims `x = +-2`.
pub fn track_height(x: f32) -> f32 {
    1.0 + ((x / 2.0 - 0.5) * std::f32::consts::PI).sin()
}

/// The car's planar pose and velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MountainCarState {
    /// Centre x (m); observed.
    pub x: f32,
    /// Centre height (m); the reward's height bonus.
    pub y: f32,
    /// Car angle (rad), counter-clockwise.
    pub angle: f32,
    /// Horizontal velocity (m/s); observed.
    pub x_dot: f32,
    /// Vertical velocity (m/s).
    pub y_dot: f32,
    /// Angular velocity (rad/s).
    pub angle_dot: f32,
}

/// `mountain-car`: a 0.4 kg box sliding on the curve `y = 1 - cos(pi x / 2)` under gravity 10 with
/// at most 1 N of drive: it has to rock back and forth to climb to `x = 0.6`.
///
/// | | rllab `MountainCarEnv` (Box2D) | this task (rapier2d) |
/// |---|---|---|
/// | car | dynamic box 0.4 x 0.2, density 5 (0.4 kg), friction 5e-4 | same outline as a rigid body with a cuboid collider, corners rounded by [`CORNER_RADIUS`] |
/// | track | static chain of 201 vertices on `y = 1 + sin((x/2 - 0.5) pi)`, x in [-2, 2], default friction 0.2 | the same 201 vertices as a static one-sided polyline; friction 0.01 on both (Box2D's mixed value) |
/// | gravity | (0, -10) | same |
/// | step | 0.05 s, 8 velocity / 3 position iterations | 0.05 s as 4 substeps of 12.5 ms |
/// | action | force along the car's x axis at its centre (`GetWorldVector`), clipped to +-1 N | `1 a` N, the same way |
/// | observation | centre x, x velocity | same |
/// | reset | car at (0, 0.05), at rest but for x velocity ~ U(-1, 1) | car settled at rest on the track at x = 0 (centre height 0.145), x velocity ~ U(-1, 1) |
/// | reward | `-1 + y` (centre height) | same |
/// | termination | x >= 0.6 or abs(x) >= 2 | same |
///
/// Deviations: rllab starts the car at height 0.05, 0.1 m into the track, and Box2D pops it out
/// in the first steps; we start it settled on the track. Contact is rapier's soft contact model,
/// not Box2D's: in fast passes through the valley the car sinks up to about 2 cm. CCD is off
/// (its motion clamping stopped a car sliding along the track it touches). Summaries of rllab's
/// model call the force horizontal; rllab's code applies it along the car's own x axis, which we
/// follow.
///
/// Why a rigid body on a polyline rather than the bead-on-a-curve equation of motion: it is the
/// reference's physics (a box whose two corners ride the curve, which can tilt, and can leave the
/// track over the convex rims), and the valley test (released at rest at the bottom, it stays
/// there) checks the contact model holds it.
pub type MountainCar = Classic<MountainCarTask>;

/// [`MountainCar`]'s reset, observation, reward and termination.
pub struct MountainCarTask;

impl MountainCar {
    /// Puts the car at centre `x` resting on the track (see [`MountainCarModel::place_on_track`]).
    pub fn place_on_track(&mut self, x: f32, x_dot: f32) {
        self.model_mut().place_on_track(x, x_dot);
    }
}

/// The rapier model of [`MountainCar`].
pub struct MountainCarModel {
    sim: Sim,
    car: RigidBodyHandle,
}

impl MountainCarModel {
    /// Puts the car at centre `x` resting on the track (tilted along the chord its corners sit
    /// on where the track is concave, along the tangent where it is convex), moving with
    /// horizontal velocity `x_dot` parallel to its base and not turning.
    pub fn place_on_track(&mut self, x: f32, x_dot: f32) {
        let [hx, hy] = CAR_HALF_EXTENTS;
        let slope = if x.abs() < 1.0 {
            (track_height(x + hx) - track_height(x - hx)) / (2.0 * hx)
        } else {
            let eps = 1e-3;
            (track_height(x + eps) - track_height(x - eps)) / (2.0 * eps)
        };
        let angle = slope.atan();
        let (sin, cos) = angle.sin_cos();
        // Lift the box until no point of its base is below the curve (ignoring the corners'
        // rounding, so it starts up to a few mm high and settles).
        let mut lift = f32::NEG_INFINITY;
        for i in 0..=40 {
            let s = -hx + 2.0 * hx * i as f32 / 40.0;
            let (px, py) = (s * cos + hy * sin, s * sin - hy * cos);
            lift = lift.max(track_height(x + px) - py);
        }
        self.set_state(MountainCarState {
            x,
            y: lift,
            angle,
            x_dot,
            y_dot: x_dot * slope,
            angle_dot: 0.0,
        });
    }
}

impl ClassicModel for MountainCarModel {
    type State = MountainCarState;

    fn build(substeps: usize) -> Self {
        let mut world = sim::empty_world(GRAVITY, CONTROL_DT, substeps);
        // Right to left, so that the solid side (the right of each segment) is below the track.
        let track: Vec<Vector> = (0..TRACK_VERTICES)
            .map(|i| {
                let x = MAX_ABS_X - 2.0 * MAX_ABS_X * i as f32 / (TRACK_VERTICES - 1) as f32;
                Vector::new(x, track_height(x))
            })
            .collect();
        world.insert(
            RigidBodyBuilder::fixed(),
            ColliderBuilder::oriented_polyline(track, None)
                .friction(FRICTION)
                .restitution(0.0),
        );
        let [hx, hy] = CAR_HALF_EXTENTS;
        let (car, _) = world.insert(
            RigidBodyBuilder::dynamic().can_sleep(false),
            ColliderBuilder::round_cuboid(hx - CORNER_RADIUS, hy - CORNER_RADIUS, CORNER_RADIUS)
                .density(CAR_DENSITY)
                .friction(FRICTION)
                .restitution(0.0),
        );
        let mut this = Self {
            sim: Sim::new(world, 0.0),
            car,
        };
        // Snapshot the world with the car settled at the bottom (a second of simulation from
        // resting on the track, then velocities zeroed), contacts and warm starts in place.
        this.place_on_track(0.0, 0.0);
        for _ in 0..20 {
            this.sim.step();
        }
        let settled = this.state();
        this.set_state(MountainCarState {
            x_dot: 0.0,
            y_dot: 0.0,
            angle_dot: 0.0,
            ..settled
        });
        this.sim = Sim::new(std::mem::take(&mut this.sim.world), 0.0);
        this
    }

    fn state(&self) -> MountainCarState {
        let rb = &self.sim.world.bodies[self.car];
        let (p, v) = (rb.translation(), rb.linvel());
        MountainCarState {
            x: p.x,
            y: p.y,
            angle: rb.rotation().angle(),
            x_dot: v.x,
            y_dot: v.y,
            angle_dot: rb.angvel(),
        }
    }

    /// Puts the car in `state` exactly; see [`MountainCarModel::place_on_track`] for a resting
    /// pose.
    fn set_state(&mut self, s: MountainCarState) {
        let rb = &mut self.sim.world.bodies[self.car];
        rb.set_position(Pose::new(Vector::new(s.x, s.y), s.angle), false);
        rb.set_linvel(Vector::new(s.x_dot, s.y_dot), false);
        rb.set_angvel(s.angle_dot, false);
    }

    fn restore(&mut self) {
        self.sim.restore();
    }

    fn advance(&mut self, force: f32) -> MountainCarState {
        let rb = &mut self.sim.world.bodies[self.car];
        let force = *rb.rotation() * Vector::new(force, 0.0);
        rb.reset_forces(false);
        rb.add_force(force, false);
        self.sim.step();
        self.state()
    }
}

impl ClassicTask for MountainCarTask {
    const NAME: &'static str = "mountain-car";
    const PROTOCOL: TaskProtocol = basic(
        300_000,
        StartingPolicy::Random,
        ExpertCriterion::ReachGoal {
            index: 0,
            goal: GOAL_X,
        },
    );
    const OBS_DIM: usize = 2;
    const ACTION_SCALE: f32 = FORCE_LIMIT;
    const CONTROL_DT: f32 = CONTROL_DT;
    type Model = MountainCarModel;

    /// The settled car of the built world, pushed with an x velocity ~ U(-1, 1).
    fn initial_state(model: &MountainCarModel, rng: &mut EnvRng) -> MountainCarState {
        MountainCarState {
            x_dot: rng.random_range(-1.0..1.0),
            ..model.state()
        }
    }

    /// The centre's x and x velocity.
    fn observe(state: &MountainCarState, obs: &mut [f32]) {
        obs[0] = state.x;
        obs[1] = state.x_dot;
    }

    /// -1 plus the centre's height.
    fn reward(state: &MountainCarState, _force: f32) -> f32 {
        -1.0 + state.y
    }

    /// Goal reached or off the track.
    fn is_terminal(state: &MountainCarState) -> bool {
        state.x >= GOAL_X || state.x.abs() >= MAX_ABS_X
    }
}
