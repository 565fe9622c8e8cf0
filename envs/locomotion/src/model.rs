//! A Rust-side description of a MuJoCo-style articulated robot and its builder on rapier3d.
//!
//! Each task writes its robot as a list of [`Body`]s (in the MJCF file's tree order) whose
//! geoms are capsules and spheres given in the body frame, exactly as `fromto` / `pos` + `size`
//! in the reference XML. [`Robot::build`] turns it into one reduced-coordinate multibody:
//!
//! - masses come from the geom volumes at the model's density (capsule = cylinder + two
//!   hemispheres, as MuJoCo's `inertiafromgeom`), optionally rescaled to a total mass
//!   (`settotalmass`); bodies without a joint are welded into their parent's rigid body;
//! - the root is either a planar joint to a fixed base (MuJoCo's slide x, slide z, hinge y, or
//!   the swimmer's slide x, slide y, hinge z) or a free 6-DoF root;
//! - hinges become multibody revolute joints with their range as limits, and their damping,
//!   armature and stiffness as rapier's per-DoF multibody damping (implicit), armature (added to
//!   the joint-space mass-matrix diagonal, MuJoCo's definition) and implicit joint spring;
//! - contacts: only robot-vs-floor (self-contacts of the multibody are disabled, parent/child
//!   pairs excluded as in MuJoCo); friction combines with `max`, as MuJoCo does.
//!
//! The generalised state is exposed in MuJoCo's layout (`qpos`, `qvel`), see [`Robot::qpos`].
//!
//! The task files write their descriptions in a small vocabulary with MuJoCo's defaults:
//! [`Geom::capsule`], [`Geom::capsule_at`], [`Geom::sphere`] (friction 1 unless
//! [`Geom::friction`] says otherwise), [`Hinge::new`] with `.at(..)`, `.range_deg(..)`,
//! `.damping(..)`, `.armature(..)`, `.stiffness(..)`, [`Body::root`] / [`Body::child`],
//! [`RobotDesc::new`] and [`Integration::new`] (the rest by struct update), and
//! [`planar_runner`], the body plan Hopper and Walker share.

use rapier3d::na::Unit;
use rapier3d::prelude::*;

/// Shape of one geom, in the frame of the body it belongs to.
#[derive(Clone, Copy, Debug)]
pub enum Shape {
    /// A capsule between two end points (MuJoCo `fromto`).
    Capsule {
        /// One end of the axis segment.
        from: Vec3,
        /// The other end.
        to: Vec3,
        /// Radius, m.
        radius: f32,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius, m.
        radius: f32,
    },
}

impl Shape {
    /// A capsule centred at `center` along the direction `dir` (unit), half-length `half`
    /// (MuJoCo's `pos`, orientation and `size="radius half"`).
    pub fn capsule_at(center: Vec3, dir: Vec3, radius: f32, half: f32) -> Shape {
        Shape::Capsule {
            from: center - dir * half,
            to: center + dir * half,
            radius,
        }
    }

    /// Centroid (centre of mass at uniform density).
    pub fn centroid(&self) -> Vec3 {
        match *self {
            Shape::Capsule { from, to, .. } => (from + to) * 0.5,
            Shape::Sphere { center, .. } => center,
        }
    }

    /// Volume in m^3.
    pub fn volume(&self) -> f32 {
        use std::f32::consts::PI;
        match *self {
            Shape::Capsule { from, to, radius } => {
                PI * radius * radius * (from.distance(to) + 4.0 / 3.0 * radius)
            }
            Shape::Sphere { radius, .. } => 4.0 / 3.0 * PI * radius.powi(3),
        }
    }
}

/// One geom: shape and friction coefficient (MuJoCo's sliding friction).
#[derive(Clone, Copy, Debug)]
pub struct Geom {
    /// Shape and placement.
    pub shape: Shape,
    /// Sliding friction coefficient.
    pub friction: f32,
}

/// Degrees to radians: the XML files give joint ranges in degrees.
pub fn deg(d: f32) -> f32 {
    d.to_radians()
}

impl Geom {
    /// A capsule between `from` and `to` (MuJoCo `fromto`), with MuJoCo's default friction 1.
    pub fn capsule(from: Vec3, to: Vec3, radius: f32) -> Geom {
        Geom {
            shape: Shape::Capsule { from, to, radius },
            friction: 1.0,
        }
    }

    /// A capsule centred at `center` along the unit direction `dir`, half-length `half` (MuJoCo
    /// `pos`, orientation and `size="radius half"`), friction 1.
    pub fn capsule_at(center: Vec3, dir: Vec3, radius: f32, half: f32) -> Geom {
        Geom {
            shape: Shape::capsule_at(center, dir, radius, half),
            friction: 1.0,
        }
    }

    /// A sphere, friction 1.
    pub fn sphere(center: Vec3, radius: f32) -> Geom {
        Geom {
            shape: Shape::Sphere { center, radius },
            friction: 1.0,
        }
    }

    /// The same geom with sliding friction `friction`.
    pub fn friction(self, friction: f32) -> Geom {
        Geom { friction, ..self }
    }
}

/// A MuJoCo hinge joint between a body and its parent.
#[derive(Clone, Copy, Debug)]
pub struct Hinge {
    /// Joint name as in the XML.
    pub name: &'static str,
    /// Joint position in the child body's frame (MuJoCo `pos`).
    pub anchor: Vec3,
    /// Rotation axis (MuJoCo `axis`; need not be normalised).
    pub axis: Vec3,
    /// Range in radians, if the joint is limited.
    pub range: Option<[f32; 2]>,
    /// Viscous damping, N m s / rad.
    pub damping: f32,
    /// Rotor inertia added to the joint's diagonal of the mass matrix, kg m^2.
    pub armature: f32,
    /// Joint spring stiffness about `qpos = 0`, N m / rad.
    pub stiffness: f32,
}

impl Hinge {
    /// A hinge about `axis` through the child body's origin with MuJoCo's defaults: unlimited,
    /// no damping, armature or stiffness. The methods below set the rest, in the XML's terms.
    pub fn new(name: &'static str, axis: Vec3) -> Hinge {
        Hinge {
            name,
            anchor: Vec3::ZERO,
            axis,
            range: None,
            damping: 0.0,
            armature: 0.0,
            stiffness: 0.0,
        }
    }

    /// Placed at `anchor` in the child body's frame (MuJoCo `pos`).
    pub fn at(self, anchor: Vec3) -> Hinge {
        Hinge { anchor, ..self }
    }

    /// Limited to `[lo, hi]` radians.
    pub fn range(self, [lo, hi]: [f32; 2]) -> Hinge {
        Hinge {
            range: Some([lo, hi]),
            ..self
        }
    }

    /// Limited to `[lo, hi]` degrees.
    pub fn range_deg(self, [lo, hi]: [f32; 2]) -> Hinge {
        self.range([deg(lo), deg(hi)])
    }

    /// With viscous damping `damping` (N m s / rad).
    pub fn damping(self, damping: f32) -> Hinge {
        Hinge { damping, ..self }
    }

    /// With rotor inertia `armature` (kg m^2).
    pub fn armature(self, armature: f32) -> Hinge {
        Hinge { armature, ..self }
    }

    /// With a spring of stiffness `stiffness` (N m / rad) about `qpos = 0`.
    pub fn stiffness(self, stiffness: f32) -> Hinge {
        Hinge { stiffness, ..self }
    }
}

/// Mass of the virtual bodies between the joints of a multi-joint body, kg.
const VIRTUAL_MASS: f32 = 1e-4;
/// Their principal inertia, kg m^2.
const VIRTUAL_INERTIA: f32 = 1e-7;

/// A body's explicit mass properties (MuJoCo `<inertial pos quat mass diaginertia>`).
#[derive(Clone, Copy, Debug)]
pub struct Inertial {
    /// Centre of mass in the body frame.
    pub pos: Vec3,
    /// Orientation of the principal axes in the body frame.
    pub quat: Rotation,
    /// Mass, kg.
    pub mass: f32,
    /// Principal inertia, kg m^2.
    pub diag: Vec3,
}

/// How a body is attached to its parent.
#[derive(Clone, Debug)]
pub enum Attach {
    /// Root: slide x, slide z, hinge y to the world (the planar runners).
    PlanarXz,
    /// Root: slide x, slide y, hinge z to the world (the swimmer).
    PlanarXy,
    /// Root: a free joint (ant, humanoids).
    Free,
    /// A hinge to the parent.
    Hinge(Hinge),
    /// Several hinges in the XML's order (MuJoCo composes them in sequence).
    Hinges(Vec<Hinge>),
    /// No joint: welded to the parent (its geoms join the parent's rigid body).
    Weld,
}

/// One body of the robot.
#[derive(Clone, Debug)]
pub struct Body {
    /// Body name as in the XML.
    pub name: &'static str,
    /// Index of the parent body in the description (`None` for the root).
    pub parent: Option<usize>,
    /// Position of the body frame in the parent's frame (no body rotations in these models).
    pub pos: Vec3,
    /// Joint to the parent.
    pub attach: Attach,
    /// Explicit mass properties (MuJoCo `<inertial>`); `None` computes them from the geoms.
    pub inertial: Option<Inertial>,
    /// Geoms in the body frame.
    pub geoms: Vec<Geom>,
}

impl Body {
    /// The root body: its frame at `pos` in the world, attached by a root joint.
    pub fn root(name: &'static str, pos: Vec3, attach: Attach, geoms: Vec<Geom>) -> Body {
        Body {
            name,
            parent: None,
            pos,
            attach,
            inertial: None,
            geoms,
        }
    }

    /// A child of the body at index `parent`, its frame at `pos` in the parent's, with mass
    /// properties from its geoms.
    pub fn child(
        name: &'static str,
        parent: usize,
        pos: Vec3,
        attach: Attach,
        geoms: Vec<Geom>,
    ) -> Body {
        Body {
            parent: Some(parent),
            ..Body::root(name, pos, attach, geoms)
        }
    }

    /// The same body with explicit mass properties (MuJoCo `<inertial>`).
    pub fn with_inertial(self, inertial: Inertial) -> Body {
        Body {
            inertial: Some(inertial),
            ..self
        }
    }
}

/// A whole robot description.
#[derive(Clone, Debug)]
pub struct RobotDesc {
    /// Bodies in tree order (parents first), the root first.
    pub bodies: Vec<Body>,
    /// Geom density, kg/m^3 (MuJoCo's default is 1000).
    pub density: f32,
    /// Rescale all masses so they sum to this (MuJoCo `settotalmass`).
    pub total_mass: Option<f32>,
    /// Actuated joints by name, in the XML's actuator order, with their gear.
    pub actuators: Vec<(&'static str, f32)>,
    /// Gravity along -z, m/s^2 (0 for the swimmer, whose plane is horizontal).
    pub gravity: f32,
    /// Friction of the floor; `None` for no floor.
    pub floor_friction: Option<f32>,
    /// Armature of the planar root's three joints (the swimmer's default class gives 0.1).
    pub root_armature: f32,
    /// MuJoCo's `ref` of the planar root's z slide: `qpos[1]` reads `ref + displacement`
    /// (1.25 for Hopper and Walker, 0 for Half-Cheetah).
    pub root_z_ref: f32,
}

impl RobotDesc {
    /// `bodies` driven by `actuators`, with the defaults most models share: density 1000
    /// (MuJoCo's), gravity 9.81, a floor of friction 1, no total-mass rescaling, no root
    /// armature, no `ref` on the root's z slide. Override the rest with struct-update syntax.
    pub fn new(bodies: Vec<Body>, actuators: Vec<(&'static str, f32)>) -> RobotDesc {
        RobotDesc {
            bodies,
            density: 1000.0,
            total_mass: None,
            actuators,
            gravity: 9.81,
            floor_friction: Some(1.0),
            root_armature: 0.0,
            root_z_ref: 0.0,
        }
    }
}

/// The body plan of the planar runners: Hopper, and Walker with a second leg. A torso capsule
/// on the planar root, frame at height 1.25, and under it for each leg a thigh, a leg (shin) and
/// a foot capsule on hinges about -y ranging over -150..0, -150..0 and -45..45 deg. `legs`
/// names, per leg, the thigh, its joint, the leg, its joint, the foot and its joint. `joint`
/// gives the hinges' damping and armature; the foot's frame is `foot_x` ahead of the shin's
/// end, and `foot` is its geom (they differ between the two robots).
pub fn planar_runner(
    legs: &[[&'static str; 6]],
    joint: Hinge,
    foot_x: f32,
    foot: Geom,
) -> Vec<Body> {
    let hinge = |name, anchor, range| Hinge { name, ..joint }.at(anchor).range_deg(range);
    let capsule_z =
        |center, radius, half| Geom::capsule_at(center, Vec3::Z, radius, half).friction(0.9);
    let mut bodies = vec![Body::root(
        "torso",
        Vec3::new(0.0, 0.0, 1.25),
        Attach::PlanarXz,
        vec![capsule_z(Vec3::ZERO, 0.05, 0.2)],
    )];
    for &[thigh, thigh_joint, leg, leg_joint, foot_body, foot_joint] in legs {
        let t = bodies.len();
        bodies.push(Body::child(
            thigh,
            0,
            Vec3::new(0.0, 0.0, -0.2),
            Attach::Hinge(hinge(thigh_joint, Vec3::ZERO, [-150.0, 0.0])),
            vec![capsule_z(Vec3::new(0.0, 0.0, -0.225), 0.05, 0.225)],
        ));
        bodies.push(Body::child(
            leg,
            t,
            Vec3::new(0.0, 0.0, -0.7),
            Attach::Hinge(hinge(leg_joint, Vec3::new(0.0, 0.0, 0.25), [-150.0, 0.0])),
            vec![capsule_z(Vec3::ZERO, 0.04, 0.25)],
        ));
        bodies.push(Body::child(
            foot_body,
            t + 1,
            Vec3::new(foot_x, 0.0, -0.35),
            Attach::Hinge(hinge(
                foot_joint,
                Vec3::new(-foot_x, 0.0, 0.1),
                [-45.0, 45.0],
            )),
            vec![foot],
        ));
    }
    bodies
}

/// The actuator list for `joints` that all have gear `gear`.
pub fn same_gear(joints: &[&'static str], gear: f32) -> Vec<(&'static str, f32)> {
    joints.iter().map(|&j| (j, gear)).collect()
}

/// Integration settings of a task.
#[derive(Clone, Copy, Debug)]
pub struct Integration {
    /// Seconds per control step.
    pub control_dt: f32,
    /// Rapier steps per control step (user forces are recomputed before each).
    pub steps: usize,
    /// Substeps per rapier step (`num_solver_iterations`).
    pub substeps: usize,
    /// Rapier's speculative-contact distance, m (its default is 0.02). Collision detection
    /// runs once per rapier step, so a long step needs a longer reach to catch fast feet.
    pub prediction: f32,
    /// Solve friction also in rapier's position-correcting pass (its default is off). Without
    /// it, penetration recovery slides resting feet: a resting Half-Cheetah crept backwards at
    /// 2 cm/s, 0.4 cm/s with it.
    pub friction_in_bias_pass: bool,
}

impl Integration {
    /// `steps` rapier steps of `substeps` substeps each per control step of `control_dt`
    /// seconds, with rapier's default contact prediction (0.02) and friction left out of the
    /// position-correcting pass. Override the rest with struct-update syntax.
    pub const fn new(control_dt: f32, steps: usize, substeps: usize) -> Integration {
        Integration {
            control_dt,
            steps,
            substeps,
            prediction: 0.02,
            friction_in_bias_pass: false,
        }
    }
}

/// The kind of root joint, which fixes the layout of `qpos` / `qvel`'s first entries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootKind {
    /// qpos = [x, z, pitch], qvel = [vx, vz, pitch rate] (generalised coordinates of the root
    /// joint; z is the displacement from the initial height).
    PlanarXz,
    /// qpos = [x, y, yaw], qvel likewise.
    PlanarXy,
    /// qpos = [x, y, z, qw, qx, qy, qz], qvel = [linear velocity of the body origin (world),
    /// angular velocity (body frame)], as MuJoCo's free joint.
    Free,
}

/// A restorable copy of every rapier set.
#[derive(Clone)]
struct Snapshot {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
}

/// The velocity of one rigid body of the robot: of its centre of mass, and angular, both in
/// world coordinates.
#[derive(Clone, Copy, Debug)]
pub struct BodyVelocity {
    /// The body.
    pub handle: RigidBodyHandle,
    /// Linear velocity of its centre of mass, m/s.
    pub linvel: Vec3,
    /// Angular velocity, rad/s.
    pub angvel: Vec3,
}

/// A hinge as built: which multibody link and DoF it is.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BuiltHinge {
    pub(crate) name: &'static str,
    link: usize,
    dof: usize,
    child: RigidBodyHandle,
    parent: RigidBodyHandle,
    /// Axis in the child's rapier-body frame (normalised).
    local_axis: Vec3,
    pub(crate) range: Option<[f32; 2]>,
    /// Spring stiffness about 0 (N m / rad) and rotor inertia (kg m^2), for the energy audit.
    stiffness: f32,
    armature: f32,
}

/// A robot built on rapier: the world, the multibody, and the MuJoCo-layout state accessors.
pub struct Robot {
    pub(crate) world: PhysicsWorld,
    root_kind: RootKind,
    /// Distinct rigid bodies of the robot (one per non-welded description body).
    pub(crate) rigid_bodies: Vec<RigidBodyHandle>,
    /// Colliders of the robot.
    pub(crate) robot_colliders: Vec<ColliderHandle>,
    root_body: RigidBodyHandle,
    root_link: usize,
    mb_index: MultibodyIndex,
    /// Hinges in tree (qpos) order.
    pub(crate) hinges: Vec<BuiltHinge>,
    /// For each actuator: index into `hinges` and gear.
    actuators: Vec<(usize, f32)>,
    steps: usize,
    initial: Snapshot,
    /// World position of the root body at the initial pose.
    pub(crate) root_initial: Vec3,
    /// Free root: the rigid-body frame's offset from MuJoCo's body frame (its centre of mass).
    root_offset: Vec3,
    root_z_ref: f32,
    scratch_disp: Vec<f32>,
    scratch_vels: Vec<BodyVelocity>,
}

fn interaction_all() -> InteractionGroups {
    InteractionGroups::all()
}

/// A hinge as inserted, before its DoF is known: the joint, the rapier bodies it connects
/// (child, parent) and its axis in the child's frame (normalised).
type InsertedHinge = (Hinge, RigidBodyHandle, RigidBodyHandle, Vec3);

/// Where the description's bodies are at the initial pose, and which rigid body carries each.
struct Frames {
    /// World position of each body's frame.
    world_pos: Vec<Vec3>,
    /// The body whose rigid body carries each body: itself, or for a welded body its parent's
    /// owner.
    owner: Vec<usize>,
    /// Free root: the rigid-body frame's offset from MuJoCo's body frame (its centre of mass).
    root_offset: Vec3,
    /// World position of each rapier body's frame: the body frame, but the root's moved by
    /// `root_offset`.
    frame_pos: Vec<Vec3>,
}

/// The physics world of a task: its gravity and integration settings, and the floor if it has
/// one.
fn new_world(desc: &RobotDesc, integration: Integration) -> PhysicsWorld {
    let mut world = PhysicsWorld {
        gravity: Vec3::new(0.0, 0.0, -desc.gravity),
        ..Default::default()
    };
    world.integration_parameters.dt = integration.control_dt / integration.steps as f32;
    world.integration_parameters.num_solver_iterations = integration.substeps;
    world.integration_parameters.normalized_prediction_distance = integration.prediction;
    world.integration_parameters.friction_in_bias_pass = integration.friction_in_bias_pass;

    if let Some(friction) = desc.floor_friction {
        let floor = world.insert_body(RigidBodyBuilder::fixed());
        world.insert_collider(
            ColliderBuilder::halfspace(Unit::new_unchecked(Vec3::Z))
                .friction(friction)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(interaction_all()),
            Some(floor),
        );
    }
    world
}

/// The geoms' density: the model's, rescaled so that the total mass matches `settotalmass` if
/// given.
fn geom_density(desc: &RobotDesc) -> f32 {
    let raw_mass: f32 = desc
        .bodies
        .iter()
        .filter(|b| b.inertial.is_none())
        .flat_map(|b| &b.geoms)
        .map(|g| g.shape.volume() * desc.density)
        .sum::<f32>()
        + desc
            .bodies
            .iter()
            .filter_map(|b| b.inertial.map(|i| i.mass))
            .sum::<f32>();
    assert!(
        desc.total_mass.is_none() || desc.bodies.iter().all(|b| b.inertial.is_none()),
        "settotalmass with explicit inertials is not supported"
    );
    match desc.total_mass {
        Some(m) => desc.density * m / raw_mass,
        None => desc.density,
    }
}

impl Frames {
    /// The frames of `desc`'s bodies, its geoms of density `density`.
    fn of(desc: &RobotDesc, density: f32) -> Frames {
        let (world_pos, owner) = body_positions(desc);
        let root_offset = free_root_offset(desc, &world_pos, &owner, density);
        let frame_pos: Vec<Vec3> = (0..desc.bodies.len())
            .map(|i| {
                if i == 0 {
                    world_pos[0] + root_offset
                } else {
                    world_pos[i]
                }
            })
            .collect();
        Frames {
            world_pos,
            owner,
            root_offset,
            frame_pos,
        }
    }
}

/// World positions of the body frames and the owning rigid body of each (checking that the
/// root has a root joint and that every body comes after its parent).
fn body_positions(desc: &RobotDesc) -> (Vec<Vec3>, Vec<usize>) {
    let n = desc.bodies.len();
    let mut world_pos = vec![Vec3::ZERO; n];
    let mut owner = vec![0usize; n];
    for (i, b) in desc.bodies.iter().enumerate() {
        match b.parent {
            None => {
                assert!(
                    matches!(
                        &b.attach,
                        Attach::PlanarXz | Attach::PlanarXy | Attach::Free
                    ),
                    "body `{}` is the root and needs a root joint",
                    b.name
                );
                world_pos[i] = b.pos;
                owner[i] = i;
            }
            Some(p) => {
                assert!(p < i, "body `{}` must come after its parent", b.name);
                world_pos[i] = world_pos[p] + b.pos;
                owner[i] = if matches!(&b.attach, Attach::Weld) {
                    owner[p]
                } else {
                    i
                };
            }
        }
    }
    (world_pos, owner)
}

/// A free root's rigid-body frame is put at its centre of mass: rapier integrates a dynamic
/// multibody root's translation with the velocity its dynamics treat as the centre of mass's,
/// which is only consistent when the two points coincide. (MuJoCo's torso frame is restored in
/// `qpos` / `qvel`.) This is that centre of mass relative to the root's body frame; zero for a
/// planar root.
fn free_root_offset(desc: &RobotDesc, world_pos: &[Vec3], owner: &[usize], density: f32) -> Vec3 {
    let mut root_offset = Vec3::ZERO;
    if matches!(&desc.bodies[0].attach, Attach::Free) {
        let (mut m, mut mc) = (0.0f32, Vec3::ZERO);
        for (k, b) in desc.bodies.iter().enumerate() {
            if owner[k] != 0 {
                continue;
            }
            let rel = world_pos[k] - world_pos[0];
            if let Some(inr) = b.inertial {
                m += inr.mass;
                mc += (rel + inr.pos) * inr.mass;
            } else {
                for g in &b.geoms {
                    let gm = g.shape.volume() * density;
                    m += gm;
                    mc += (rel + g.shape.centroid()) * gm;
                }
            }
        }
        root_offset = mc / m;
    }
    root_offset
}

/// One dynamic rapier body per owning description body, carrying the explicit inertials of the
/// bodies welded into it: the handle of each owner (None for welded bodies) and the list of
/// them.
fn insert_rigid_bodies(
    world: &mut PhysicsWorld,
    desc: &RobotDesc,
    frames: &Frames,
) -> (Vec<Option<RigidBodyHandle>>, Vec<RigidBodyHandle>) {
    let Frames {
        world_pos,
        owner,
        frame_pos,
        ..
    } = frames;
    let n = desc.bodies.len();
    let mut handles: Vec<Option<RigidBodyHandle>> = vec![None; n];
    let mut rigid_bodies = Vec::new();
    for i in 0..n {
        if owner[i] == i {
            // Explicit inertials of this body and of the bodies welded into it.
            let mut extra: Option<MassProperties> = None;
            for (k, b) in desc.bodies.iter().enumerate() {
                if let (true, Some(inr)) = (owner[k] == i, b.inertial) {
                    let mp = MassProperties::with_principal_inertia_frame(
                        inr.pos + world_pos[k] - frame_pos[i],
                        inr.mass,
                        inr.diag,
                        inr.quat,
                    );
                    extra = Some(match extra {
                        Some(e) => e + mp,
                        None => mp,
                    });
                }
            }
            let mut builder = RigidBodyBuilder::dynamic();
            if let Some(mp) = extra {
                builder = builder.additional_mass_properties(mp);
            }
            let h = world.insert_body(builder.translation(frame_pos[i]).can_sleep(false));
            handles[i] = Some(h);
            rigid_bodies.push(h);
        }
    }
    (handles, rigid_bodies)
}

/// Every geom as a collider on its owner's rapier body (massless for bodies with explicit
/// inertials), in the description's order.
fn insert_colliders(
    world: &mut PhysicsWorld,
    desc: &RobotDesc,
    frames: &Frames,
    handles: &[Option<RigidBodyHandle>],
    density: f32,
) -> Vec<ColliderHandle> {
    let mut robot_colliders = Vec::new();
    for (i, b) in desc.bodies.iter().enumerate() {
        let o = frames.owner[i];
        let h = handles[o].expect("owner has a body");
        let offset = frames.world_pos[i] - frames.frame_pos[o];
        for g in &b.geoms {
            let builder = match g.shape {
                Shape::Capsule { from, to, radius } => {
                    ColliderBuilder::capsule_from_endpoints(from + offset, to + offset, radius)
                }
                Shape::Sphere { center, radius } => {
                    ColliderBuilder::ball(radius).translation(center + offset)
                }
            };
            let geom_density = if b.inertial.is_some() { 0.0 } else { density };
            let c = world.insert_collider(
                builder
                    .density(geom_density)
                    .friction(g.friction)
                    .friction_combine_rule(CoefficientCombineRule::Max)
                    .collision_groups(interaction_all()),
                Some(h),
            );
            robot_colliders.push(c);
        }
    }
    robot_colliders
}

/// A planar root's joint: to a fixed base, free along its plane's two axes and about its
/// normal. None for a free root, which becomes the multibody's root link as it is.
fn insert_root_joint(
    world: &mut PhysicsWorld,
    root_kind: RootKind,
    root_pos: Vec3,
    root_body: RigidBodyHandle,
) -> Option<MultibodyJointHandle> {
    let mut first_handle = None;
    if root_kind != RootKind::Free {
        let base = world.insert_body(RigidBodyBuilder::fixed());
        let free = match root_kind {
            RootKind::PlanarXz => {
                JointAxesMask::LIN_X | JointAxesMask::LIN_Z | JointAxesMask::ANG_Y
            }
            _ => JointAxesMask::LIN_X | JointAxesMask::LIN_Y | JointAxesMask::ANG_Z,
        };
        let joint = GenericJointBuilder::new(!free)
            .local_anchor1(root_pos)
            .local_anchor2(Vec3::ZERO)
            .contacts_enabled(false);
        first_handle = world.multibody_joints.insert(base, root_body, joint, true);
    }
    first_handle
}

/// Every body's hinges as multibody revolute joints, in tree order, with the virtual bodies
/// between the joints of a multi-joint body (added to `rigid_bodies`); `first_handle` is set
/// to the first joint if the root has none. Returns the hinges as inserted, in qpos order.
fn insert_hinges(
    world: &mut PhysicsWorld,
    desc: &RobotDesc,
    frames: &Frames,
    body_handles: &[RigidBodyHandle],
    rigid_bodies: &mut Vec<RigidBodyHandle>,
    first_handle: &mut Option<MultibodyJointHandle>,
) -> Vec<InsertedHinge> {
    let Frames {
        world_pos,
        owner,
        frame_pos,
        ..
    } = frames;
    let mut hinge_descs = Vec::new();
    for (i, b) in desc.bodies.iter().enumerate() {
        let chain: Vec<Hinge> = match &b.attach {
            Attach::Hinge(h) => vec![*h],
            Attach::Hinges(hs) => hs.clone(),
            _ => continue,
        };
        let p = b.parent.unwrap();
        let mut parent_body = body_handles[p];
        // MuJoCo composes several joints of one body in order, each about its axis in the
        // frame left by the previous ones: a chain through near-massless virtual bodies
        // that coincide with the body frame at the zero pose.
        for (j, h) in chain.iter().enumerate() {
            let last = j + 1 == chain.len();
            let child_body = if last {
                body_handles[i]
            } else {
                world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .translation(world_pos[i])
                        .can_sleep(false)
                        .additional_mass_properties(MassProperties::new(
                            Vec3::ZERO,
                            VIRTUAL_MASS,
                            Vec3::splat(VIRTUAL_INERTIA),
                        )),
                )
            };
            let anchor1 = if j == 0 {
                world_pos[i] + h.anchor - frame_pos[owner[p]]
            } else {
                h.anchor
            };
            let axis = h.axis.normalize();
            let mut joint = RevoluteJointBuilder::new(axis)
                .local_anchor1(anchor1)
                .local_anchor2(h.anchor)
                .contacts_enabled(false);
            if let Some(range) = h.range {
                joint = joint.limits(range);
            }
            let handle = world
                .multibody_joints
                .insert(parent_body, child_body, joint, true)
                .unwrap_or_else(|| panic!("joint `{}` could not be inserted", h.name));
            first_handle.get_or_insert(handle);
            hinge_descs.push((*h, child_body, parent_body, axis));
            if !last {
                rigid_bodies.push(child_body);
            }
            parent_body = child_body;
        }
    }
    hinge_descs
}

/// Each description body's rapier body: its own, or for a welded body its owner's.
fn body_handles(frames: &Frames, handles: &[Option<RigidBodyHandle>]) -> Vec<RigidBodyHandle> {
    frames
        .owner
        .iter()
        .map(|&o| handles[o].expect("owner has a body"))
        .collect()
}

impl RootKind {
    /// The kind of `desc`'s root joint (that the root has one is checked by
    /// [`body_positions`]).
    fn of(desc: &RobotDesc) -> RootKind {
        match &desc.bodies[0].attach {
            Attach::PlanarXz => RootKind::PlanarXz,
            Attach::PlanarXy => RootKind::PlanarXy,
            _ => RootKind::Free,
        }
    }

    /// Its entries of `qpos`: a position and a unit quaternion for a free root, three
    /// coordinates for a planar one.
    fn pos_len(self) -> usize {
        match self {
            RootKind::Free => 7,
            _ => 3,
        }
    }

    /// Its entries of `qvel`, which are its DoFs in the multibody.
    fn vel_len(self) -> usize {
        match self {
            RootKind::Free => 6,
            _ => 3,
        }
    }
}

/// Folds each rigid body's colliders and explicit inertials into its mass properties now:
/// rapier would otherwise do it at the first step only, after the initial snapshot has been
/// taken and after the tasks' checks of the total mass.
fn compute_mass_properties(world: &mut PhysicsWorld, rigid_bodies: &[RigidBodyHandle]) {
    for &h in rigid_bodies {
        world.bodies[h].recompute_mass_properties_from_colliders(&world.colliders);
    }
}

/// The multibody the joints made and the root's link in it. `first_handle` is the first joint
/// inserted (the planar root's, or a free root's first hinge), so every robot has one, and the
/// root is linked in by it either way.
fn root_multibody(
    world: &PhysicsWorld,
    first_handle: Option<MultibodyJointHandle>,
    root_body: RigidBodyHandle,
) -> (MultibodyIndex, usize) {
    let first_handle = first_handle.expect("a robot has at least one joint");
    let joints = &world.multibody_joints;
    let mb_index = joints
        .get(first_handle)
        .and(joints.rigid_body_link(root_body))
        .map(|l| l.multibody)
        .expect("the root is in the multibody");
    let root_link = joints.rigid_body_link(root_body).unwrap().id;
    (mb_index, root_link)
}

/// Makes the multibody's DoF layout final: rapier turns a dynamic root link into a 6-DoF free
/// joint (and resizes the per-DoF arrays) only in forward kinematics, so a DoF's index is
/// known only after this. Self-contacts go off first: only robot-vs-floor contacts count.
fn resolve_dof_layout(world: &mut PhysicsWorld, mb_index: MultibodyIndex) {
    let PhysicsWorld {
        bodies,
        multibody_joints,
        ..
    } = world;
    let mb = multibody_joints.get_multibody_mut(mb_index).unwrap();
    mb.set_self_contacts_enabled(false);
    mb.forward_kinematics(bodies, true);
}

/// The inserted hinges with their multibody links and DoFs (once the layout is final, see
/// [`resolve_dof_layout`]).
fn built_hinges(
    world: &PhysicsWorld,
    mb_index: MultibodyIndex,
    hinge_descs: &[InsertedHinge],
) -> Vec<BuiltHinge> {
    let joints = &world.multibody_joints;
    let mb = joints.get_multibody(mb_index).unwrap();
    hinge_descs
        .iter()
        .map(|&(h, child, parent, axis)| {
            let link = joints.rigid_body_link(child).unwrap().id;
            BuiltHinge {
                name: h.name,
                link,
                dof: mb.link(link).unwrap().assembly_id(),
                child,
                parent,
                local_axis: axis,
                range: h.range,
                stiffness: h.stiffness,
                armature: h.armature,
            }
        })
        .collect()
}

/// Every DoF's damping, armature and spring: none on a free root, `root_armature` (`Some` for
/// a planar root) on each of a planar root's three, and each hinge's own from the XML.
/// Damping is rapier's implicit per-DoF damping; armature is added to the joint-space mass
/// matrix's diagonal, MuJoCo's definition.
fn set_joint_dynamics(
    world: &mut PhysicsWorld,
    mb_index: MultibodyIndex,
    root_link: usize,
    root_armature: Option<f32>,
    hinge_descs: &[InsertedHinge],
    hinges: &[BuiltHinge],
) {
    let mb = world.multibody_joints.get_multibody_mut(mb_index).unwrap();
    mb.damping_mut().fill(0.0);
    mb.armature_mut().fill(0.0);
    if let Some(armature) = root_armature {
        let a = mb.link(root_link).unwrap().assembly_id();
        for i in 0..3 {
            mb.armature_mut()[a + i] = armature;
        }
    }
    for ((h, ..), built) in hinge_descs.iter().zip(hinges) {
        mb.damping_mut()[built.dof] = h.damping;
        mb.armature_mut()[built.dof] = h.armature;
        if h.stiffness != 0.0 {
            // The revolute joint's free axis is its local X (angular index 3).
            mb.link_mut(built.link)
                .unwrap()
                .joint
                .set_spring(3, h.stiffness, 0.0);
        }
    }
}

/// Checks that the multibody has the root's DoFs and one per hinge, and moves the rigid bodies
/// to the multibody's pose (with their world-frame mass properties).
fn place_rigid_bodies(world: &mut PhysicsWorld, mb_index: MultibodyIndex, expected_dofs: usize) {
    let PhysicsWorld {
        bodies,
        multibody_joints,
        ..
    } = world;
    let mb = multibody_joints.get_multibody(mb_index).unwrap();
    assert_eq!(mb.ndofs(), expected_dofs, "multibody DoF count");
    mb.update_rigid_bodies(bodies, true);
}

/// For each of `desc`'s actuators, the index of its joint in `hinges` and its gear.
fn actuator_map(desc: &RobotDesc, hinges: &[BuiltHinge]) -> Vec<(usize, f32)> {
    desc.actuators
        .iter()
        .map(|&(name, gear)| {
            let k = hinges
                .iter()
                .position(|h| h.name == name)
                .unwrap_or_else(|| panic!("actuator on unknown joint `{name}`"));
            (k, gear)
        })
        .collect()
}

impl Snapshot {
    /// A copy of every set of `world`.
    fn of(world: &PhysicsWorld) -> Snapshot {
        Snapshot {
            bodies: world.bodies.clone(),
            colliders: world.colliders.clone(),
            impulse_joints: world.impulse_joints.clone(),
            multibody_joints: world.multibody_joints.clone(),
            islands: world.islands.clone(),
            broad_phase: world.broad_phase.clone(),
            narrow_phase: world.narrow_phase.clone(),
        }
    }
}

impl Robot {
    /// Builds the robot at its initial pose (every generalised coordinate zero, the root at the
    /// root body's `pos`).
    pub(crate) fn build(desc: &RobotDesc, integration: Integration) -> Robot {
        // The world, then one rigid body per jointed body at its initial pose, with its geoms
        // (and those of the bodies welded into it) as colliders.
        let mut world = new_world(desc, integration);
        let density = geom_density(desc);
        let frames = Frames::of(desc, density);
        let (handles, mut rigid_bodies) = insert_rigid_bodies(&mut world, desc, &frames);
        let robot_colliders = insert_colliders(&mut world, desc, &frames, &handles, density);
        let body_handles = body_handles(&frames, &handles);

        // The joints, which link every rigid body into one multibody: the root's (none for a
        // free root), then the hinges in tree order.
        let root_body = body_handles[0];
        let root_kind = RootKind::of(desc);
        let mut first_handle =
            insert_root_joint(&mut world, root_kind, frames.world_pos[0], root_body);
        let hinge_descs = insert_hinges(
            &mut world,
            desc,
            &frames,
            &body_handles,
            &mut rigid_bodies,
            &mut first_handle,
        );
        compute_mass_properties(&mut world, &rigid_bodies);
        let (mb_index, root_link) = root_multibody(&world, first_handle, root_body);

        // The DoFs: their layout, then their dynamics; the rigid bodies follow the multibody.
        resolve_dof_layout(&mut world, mb_index);
        let hinges = built_hinges(&world, mb_index, &hinge_descs);
        let root_armature = (root_kind != RootKind::Free).then_some(desc.root_armature);
        set_joint_dynamics(
            &mut world,
            mb_index,
            root_link,
            root_armature,
            &hinge_descs,
            &hinges,
        );
        let ndofs = root_kind.vel_len() + hinges.len();
        place_rigid_bodies(&mut world, mb_index, ndofs);

        // What the accessors need, and the initial state that every reset restores.
        let actuators = actuator_map(desc, &hinges);
        let initial = Snapshot::of(&world);
        Robot {
            world,
            root_kind,
            rigid_bodies,
            robot_colliders,
            root_body,
            root_link,
            mb_index,
            hinges,
            actuators,
            steps: integration.steps,
            initial,
            root_initial: frames.world_pos[0],
            root_offset: frames.root_offset,
            root_z_ref: desc.root_z_ref,
            scratch_disp: vec![0.0; ndofs],
            scratch_vels: Vec::new(),
        }
    }

    /// Total mass of the robot, kg (including the negligible virtual bodies between the
    /// joints of multi-joint bodies).
    pub fn total_mass(&self) -> f32 {
        self.rigid_bodies
            .iter()
            .map(|&h| self.world.bodies[h].mass())
            .sum()
    }

    /// Number of generalised velocities (MuJoCo `nv`).
    pub(crate) fn ndofs(&self) -> usize {
        self.root_vel_len() + self.hinges.len()
    }

    /// Number of generalised positions (MuJoCo `nq`).
    pub(crate) fn nq(&self) -> usize {
        self.root_pos_len() + self.hinges.len()
    }

    fn root_pos_len(&self) -> usize {
        self.root_kind.pos_len()
    }

    fn root_vel_len(&self) -> usize {
        self.root_kind.vel_len()
    }

    fn multibody(&self) -> &Multibody {
        self.world
            .multibody_joints
            .get_multibody(self.mb_index)
            .unwrap()
    }

    /// The root body (torso) rigid body.
    pub(crate) fn root(&self) -> &RigidBody {
        &self.world.bodies[self.root_body]
    }

    /// Writes the generalised positions in MuJoCo's layout (see [`RootKind`]; hinges in tree
    /// order, in radians, unwrapped).
    pub(crate) fn qpos(&self, out: &mut [f32]) {
        let mb = self.multibody();
        let r = self.root_pos_len();
        match self.root_kind {
            RootKind::PlanarXz | RootKind::PlanarXy => {
                let c = mb.link(self.root_link).unwrap().joint().coords();
                let (a, b, ang) = if self.root_kind == RootKind::PlanarXz {
                    (0, 2, 4)
                } else {
                    (0, 1, 5)
                };
                out[0] = c[a];
                out[1] = c[b]
                    + if self.root_kind == RootKind::PlanarXz {
                        self.root_z_ref
                    } else {
                        0.0
                    };
                out[2] = c[ang];
            }
            RootKind::Free => {
                let rb = self.root();
                let q = rb.rotation();
                let t = rb.translation() - *q * self.root_offset;
                out[..7].copy_from_slice(&[t.x, t.y, t.z, q.w, q.x, q.y, q.z]);
            }
        }
        for (k, h) in self.hinges.iter().enumerate() {
            out[r + k] = mb.link(h.link).unwrap().joint().coords()[3];
        }
    }

    /// Writes the generalised velocities in MuJoCo's layout.
    pub(crate) fn qvel(&self, out: &mut [f32]) {
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        let r = self.root_vel_len();
        match self.root_kind {
            RootKind::PlanarXz | RootKind::PlanarXy => {
                let a = mb.link(self.root_link).unwrap().assembly_id();
                out[..3].copy_from_slice(&[v[a], v[a + 1], v[a + 2]]);
            }
            RootKind::Free => {
                // The free joint's DoFs: centre-of-mass velocity and angular velocity (world).
                let rb = self.root();
                let a = mb.link(self.root_link).unwrap().assembly_id();
                let v_com = Vec3::new(v[a], v[a + 1], v[a + 2]);
                let w = Vec3::new(v[a + 3], v[a + 4], v[a + 5]);
                let origin = rb.translation() - *rb.rotation() * self.root_offset;
                let lin = v_com + w.cross(origin - rb.center_of_mass());
                let ang = rb.rotation().inverse() * w;
                out[..6].copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
            }
        }
        for (k, h) in self.hinges.iter().enumerate() {
            out[r + k] = v[h.dof];
        }
    }

    /// Restores the initial pose, then sets the generalised state (MuJoCo layout; a free
    /// root's quaternion is normalised, its velocities are taken in the same frames as
    /// [`Robot::qvel`] reports them).
    pub(crate) fn reset_to(&mut self, qpos: &[f32], qvel: &[f32]) {
        self.restore_initial();
        let root_dof = self.multibody().link(self.root_link).unwrap().assembly_id();
        let rot = self.root_rotation(qpos);
        let mut disp = std::mem::take(&mut self.scratch_disp);
        self.displacements(qpos, rot, root_dof, &mut disp);
        self.world
            .multibody_joints
            .get_multibody_mut(self.mb_index)
            .unwrap()
            .apply_displacements(&disp);
        self.scratch_disp = disp;
        self.set_generalised_velocities(qvel, rot, root_dof);
        self.place_bodies_at_state();
    }

    /// Every rapier set as it was when the robot was built (at its initial pose, at rest).
    fn restore_initial(&mut self) {
        let s = self.initial.clone();
        self.world.bodies = s.bodies;
        self.world.colliders = s.colliders;
        self.world.impulse_joints = s.impulse_joints;
        self.world.multibody_joints = s.multibody_joints;
        self.world.islands = s.islands;
        self.world.broad_phase = s.broad_phase;
        self.world.narrow_phase = s.narrow_phase;
    }

    /// A free root's orientation in `qpos` (normalised; MuJoCo's order is w x y z), the
    /// identity for a planar root. Both the root's displacement and its velocity's frames
    /// depend on it.
    fn root_rotation(&self, qpos: &[f32]) -> Rotation {
        match self.root_kind {
            RootKind::PlanarXz | RootKind::PlanarXy => Rotation::IDENTITY,
            RootKind::Free => Rotation::from_xyzw(qpos[4], qpos[5], qpos[6], qpos[3]).normalize(),
        }
    }

    /// The multibody's displacements from the initial pose to `qpos`, per DoF (the root's
    /// from `root_dof` on). A planar root's coordinates are its joint's, less the z slide's
    /// `ref`; a free root's are the rigid-body frame's (at its centre of mass) translation and
    /// rotation as a scaled axis.
    fn displacements(&self, qpos: &[f32], rot: Rotation, root_dof: usize, disp: &mut [f32]) {
        disp.fill(0.0);
        match self.root_kind {
            RootKind::PlanarXz | RootKind::PlanarXy => {
                disp[root_dof..root_dof + 3].copy_from_slice(&qpos[..3]);
                if self.root_kind == RootKind::PlanarXz {
                    disp[root_dof + 1] -= self.root_z_ref;
                }
            }
            RootKind::Free => {
                let t = Vec3::new(qpos[0], qpos[1], qpos[2]) + rot * self.root_offset
                    - (self.root_initial + self.root_offset);
                let sa = rot.to_scaled_axis();
                disp[root_dof..root_dof + 6].copy_from_slice(&[t.x, t.y, t.z, sa.x, sa.y, sa.z]);
            }
        }
        let r = self.root_pos_len();
        for (k, h) in self.hinges.iter().enumerate() {
            disp[h.dof] = qpos[r + k];
        }
    }

    /// Sets the multibody's generalised velocities from `qvel` (MuJoCo's layout, the root's
    /// DoFs from `root_dof` on, `rot` the free root's orientation).
    fn set_generalised_velocities(&mut self, qvel: &[f32], rot: Rotation, root_dof: usize) {
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(self.mb_index)
            .unwrap();
        let mut v = mb.generalized_velocity_mut();
        match self.root_kind {
            RootKind::PlanarXz | RootKind::PlanarXy => {
                for i in 0..3 {
                    v[root_dof + i] = qvel[i];
                }
            }
            RootKind::Free => {
                // qvel's angular part is in the body frame; the free joint's is world.
                let root_ang_world = rot * Vec3::new(qvel[3], qvel[4], qvel[5]);
                // The free joint's linear DoFs are the centre of mass's velocity.
                let com_vel = Vec3::new(qvel[0], qvel[1], qvel[2])
                    + root_ang_world.cross(rot * self.root_offset);
                v[root_dof] = com_vel.x;
                v[root_dof + 1] = com_vel.y;
                v[root_dof + 2] = com_vel.z;
                v[root_dof + 3] = root_ang_world.x;
                v[root_dof + 4] = root_ang_world.y;
                v[root_dof + 5] = root_ang_world.z;
            }
        }
        let rv = self.root_kind.vel_len();
        for (k, h) in self.hinges.iter().enumerate() {
            v[h.dof] = qvel[rv + k];
        }
    }

    /// Moves the rigid bodies to the multibody's generalised state: their poses by forward
    /// kinematics, and their velocities through the body Jacobians, since the observations of a
    /// free root read its rigid body's velocities.
    fn place_bodies_at_state(&mut self) {
        let PhysicsWorld {
            bodies,
            multibody_joints,
            ..
        } = &mut self.world;
        let mb = multibody_joints.get_multibody_mut(self.mb_index).unwrap();
        mb.forward_kinematics(bodies, false);
        mb.update_rigid_bodies(bodies, true);
        let vel = mb.generalized_velocity().clone_owned();
        for link in mb.links() {
            let j = mb.body_jacobian(link.link_id());
            let tw = j * &vel;
            let rb = &mut bodies[link.rigid_body_handle()];
            rb.set_linvel(Vec3::new(tw[0], tw[1], tw[2]), true);
            rb.set_angvel(Vec3::new(tw[3], tw[4], tw[5]), true);
        }
    }

    /// Advances one control period with actuator controls `ctrl` (already scaled to torques
    /// in N m by the caller's gear mapping: `ctrl[i]` multiplies actuator `i`'s gear).
    /// `extra` is called before every rapier step to add further forces (e.g. fluid drag).
    pub(crate) fn step(
        &mut self,
        ctrl: &[f32],
        mut extra: impl FnMut(&mut RigidBodySet, &[BodyVelocity]),
    ) {
        let mut vels = std::mem::take(&mut self.scratch_vels);
        for _ in 0..self.steps {
            self.body_velocities(&mut vels);
            for &h in &self.rigid_bodies {
                let rb = &mut self.world.bodies[h];
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
            for (&(k, gear), &u) in self.actuators.iter().zip(ctrl) {
                let h = &self.hinges[k];
                let torque = gear * u;
                let axis = self.world.bodies[h.child].rotation() * h.local_axis;
                self.world.bodies[h.child].add_torque(axis * torque, true);
                self.world.bodies[h.parent].add_torque(-axis * torque, true);
            }
            extra(&mut self.world.bodies, &vels);
            self.world.step();
        }
        self.scratch_vels = vels;
    }

    /// The current velocity of every robot rigid body, from the multibody's generalised
    /// velocities. (Rapier writes rigid-body velocities back before each substep but the last,
    /// so `RigidBody::linvel` lags one substep behind after a step; these do not.)
    pub fn body_velocities(&self, out: &mut Vec<BodyVelocity>) {
        out.clear();
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        for link in mb.links() {
            let handle = link.rigid_body_handle();
            if !self.world.bodies[handle].is_dynamic() {
                continue;
            }
            let tw = mb.body_jacobian(link.link_id()) * v;
            out.push(BodyVelocity {
                handle,
                linvel: Vec3::new(tw[0], tw[1], tw[2]),
                angvel: Vec3::new(tw[3], tw[4], tw[5]),
            });
        }
    }

    /// The robot's mechanical energy (J): every body's kinetic energy (translation of its
    /// centre of mass and rotation), the hinges' rotor inertia (armature), gravitational
    /// potential energy of the centres of mass above z = 0, and the hinge springs' elastic
    /// energy. Contacts, friction and joint damping can only remove energy, so over any stretch
    /// of an episode its increase is at most the actuators' work (see
    /// [`Robot::actuator_coordinates`]): the check that a trained gait does not feed on energy
    /// the simulation made up. (The root joint's armature, non-zero only for the planar
    /// swimmer, is left out.)
    pub fn mechanical_energy(&self) -> f64 {
        let mut vels = Vec::new();
        self.body_velocities(&mut vels);
        let gravity = self.world.gravity;
        let mut energy = 0.0f64;
        for b in &vels {
            let rb = &self.world.bodies[b.handle];
            let mprops = rb.mass_properties();
            let inertia = mprops.effective_angular_inertia();
            let m = rb.mass();
            let kinetic =
                0.5 * m * b.linvel.length_squared() + 0.5 * b.angvel.dot(inertia * b.angvel);
            let potential = -m * gravity.dot(mprops.world_com);
            energy += f64::from(kinetic) + f64::from(potential);
        }
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        let mut qpos = vec![0.0; self.nq()];
        self.qpos(&mut qpos);
        let first_hinge = self.root_pos_len();
        for (k, h) in self.hinges.iter().enumerate() {
            let (q, qdot) = (qpos[first_hinge + k], v[h.dof]);
            energy += f64::from(0.5 * h.armature * qdot * qdot + 0.5 * h.stiffness * q * q);
        }
        energy
    }

    /// For each actuator, the index of its hinge's angle in the MuJoCo-layout `qpos` and its
    /// gear: over a control period with control `u`, actuator `i` does the work
    /// `gear * u * (q_after - q_before)` (its torque is constant over the period).
    pub fn actuator_coordinates(&self) -> Vec<(usize, f32)> {
        let first_hinge = self.root_pos_len();
        self.actuators
            .iter()
            .map(|&(k, gear)| (first_hinge + k, gear))
            .collect()
    }

    /// Lowest point of any robot geom (world z).
    pub fn lowest_point(&self) -> f32 {
        self.robot_colliders
            .iter()
            .map(|&c| self.world.colliders[c].compute_aabb().mins.z)
            .fold(f32::INFINITY, f32::min)
    }

    /// Largest linear and angular speed of any robot rigid body.
    pub fn max_speeds(&self) -> (f32, f32) {
        let mut vels = Vec::new();
        self.body_velocities(&mut vels);
        vels.iter().fold((0.0f32, 0.0f32), |(l, a), b| {
            (l.max(b.linvel.length()), a.max(b.angvel.length()))
        })
    }

    /// For each actuator, the index of its hinge in [`Robot::hinges`].
    #[cfg(test)]
    pub(crate) fn actuated_hinges(&self) -> Vec<usize> {
        self.actuators.iter().map(|&(k, _)| k).collect()
    }

    /// The root body's handle.
    pub(crate) fn root_handle(&self) -> RigidBodyHandle {
        self.root_body
    }

    /// [`Robot::qpos0`] with every hinge clamped to its range.
    pub fn qpos0_in_range(&self) -> Vec<f32> {
        let mut q = self.qpos0();
        let r = self.root_pos_len();
        for (k, h) in self.hinges.iter().enumerate() {
            if let Some([lo, hi]) = h.range {
                q[r + k] = q[r + k].clamp(lo, hi);
            }
        }
        q
    }

    /// MuJoCo's `qpos0`: the generalised positions of the model as written in the file.
    pub fn qpos0(&self) -> Vec<f32> {
        let mut q = vec![0.0; self.nq()];
        match self.root_kind {
            RootKind::PlanarXz => q[1] = self.root_z_ref,
            RootKind::PlanarXy => {}
            RootKind::Free => {
                q[..3].copy_from_slice(&self.root_initial.to_array());
                q[3] = 1.0;
            }
        }
        q
    }
}
