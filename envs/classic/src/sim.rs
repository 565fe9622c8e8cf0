//! The rapier plumbing shared by the five tasks: building a world, restoring it on reset, and
//! reading and writing the generalized coordinates of a multibody chain.
//!
//! Every task owns one [`Sim`]. At construction the freshly built world is snapshotted; each
//! `reset` restores the snapshot before writing the new initial state, so an episode never depends
//! on what happened in the previous one (contact caches, warm starts, island order), and a task
//! reset with seed `s` behaves bitwise like a freshly built task reset with `s`.

use rapier2d::prelude::*;

/// The parts of a world that hold simulation state (the pipeline only holds scratch buffers).
#[derive(Clone)]
struct Snapshot {
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
}

/// A rapier world plus the snapshot it is reset to.
pub(crate) struct Sim {
    /// The live world.
    pub world: PhysicsWorld,
    initial: Snapshot,
}

/// A world with the given gravity (along -y) and no bodies yet, whose every step is one control
/// step of `control_dt` split into `substeps` semi-implicit Euler substeps (rapier's
/// `num_solver_iterations`).
///
/// # Panics
/// If `substeps` is zero.
pub(crate) fn empty_world(gravity: f32, control_dt: f32, substeps: usize) -> PhysicsWorld {
    assert!(substeps > 0, "a control step needs at least one substep");
    let mut world = PhysicsWorld {
        gravity: Vector::new(0.0, -gravity),
        ..PhysicsWorld::default()
    };
    let p = &mut world.integration_parameters;
    p.dt = control_dt;
    p.num_solver_iterations = substeps;
    // No continuous collision detection: its motion clamping stops a body that slides along a
    // static collider it touches (the mountain car on its track) every step. Nothing here moves
    // fast enough to tunnel.
    p.max_ccd_substeps = 0;
    world
}

/// A dynamic body without collider whose mass properties are given explicitly (the chains need no
/// contacts: links of one rllab/MuJoCo model never collide with each other or the world).
pub(crate) fn massive_body(
    translation: Vector,
    local_com: Vector,
    mass: f32,
    inertia: f32,
) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .translation(translation)
        .additional_mass_properties(MassProperties::new(local_com, mass, inertia))
        .can_sleep(false)
}

/// Inserts a chain hanging from a new fixed ground: link `i` is the body `links[i].0`, joined to
/// link `i - 1` (the ground for the first) by the joint `links[i].1`; no joint lets its two
/// bodies collide. Returns the links' handles and the last joint's (which names the multibody).
pub(crate) fn insert_chain<const N: usize>(
    world: &mut PhysicsWorld,
    links: [(RigidBodyBuilder, GenericJoint); N],
) -> ([RigidBodyHandle; N], MultibodyJointHandle) {
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    // Bodies first, then joints: the insertion order of the original models, which fixes the
    // handles and so the multibody's assembly order.
    let mut handles = [ground; N];
    let mut joints = Vec::with_capacity(N);
    for (handle, (body, joint)) in handles.iter_mut().zip(links) {
        *handle = world.insert_body(body);
        joints.push(joint);
    }
    let mut parent = ground;
    let mut last = None;
    for (child, mut joint) in handles.into_iter().zip(joints) {
        joint.set_contacts_enabled(false);
        last = world.multibody_joints.insert(parent, child, joint, true);
        assert!(last.is_some(), "a chain's joint closed a loop");
        parent = child;
    }
    (handles, last.expect("a chain has at least one link"))
}

impl Sim {
    /// Takes ownership of a fully built world and remembers it as the reset state.
    ///
    /// Also replaces rapier's default multibody damping (0.1 on every angular degree of freedom,
    /// which would drain energy the references do not lose) by `damping` for every degree of
    /// freedom of every multibody.
    pub fn new(mut world: PhysicsWorld, damping: f32) -> Self {
        let handles: Vec<_> = world
            .multibody_joints
            .iter()
            .map(|(handle, ..)| handle)
            .collect();
        for handle in handles {
            if let Some((mb, _)) = world.multibody_joints.get_mut(handle) {
                // A new multibody counts its root as free until its first forward kinematics,
                // which sees the fixed ground and drops the root's degrees of freedom.
                mb.forward_kinematics(&world.bodies, true);
                mb.update_rigid_bodies(&mut world.bodies, true);
                mb.damping_mut().fill(damping);
            }
        }
        let initial = Snapshot {
            islands: world.islands.clone(),
            broad_phase: world.broad_phase.clone(),
            narrow_phase: world.narrow_phase.clone(),
            bodies: world.bodies.clone(),
            colliders: world.colliders.clone(),
            impulse_joints: world.impulse_joints.clone(),
            multibody_joints: world.multibody_joints.clone(),
        };
        Self { world, initial }
    }

    /// Restores the world as it was built (bodies at their build poses, at rest, no forces).
    pub fn restore(&mut self) {
        let (w, s) = (&mut self.world, &self.initial);
        w.islands.clone_from(&s.islands);
        w.broad_phase.clone_from(&s.broad_phase);
        w.narrow_phase.clone_from(&s.narrow_phase);
        w.bodies.clone_from(&s.bodies);
        w.colliders.clone_from(&s.colliders);
        w.impulse_joints.clone_from(&s.impulse_joints);
        w.multibody_joints.clone_from(&s.multibody_joints);
    }

    /// Advances one control step.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// The generalized coordinates of the multibody that `joint` belongs to, in assembly order
    /// (one per free axis of each link: translations first, then the rotation), and the matching
    /// generalized velocities. `N` must equal the multibody's number of degrees of freedom, and
    /// the chain's root must be a fixed body.
    pub fn chain_state<const N: usize>(&self, joint: MultibodyJointHandle) -> ([f32; N], [f32; N]) {
        let (mb, _) = self.world.multibody_joints.get(joint).expect("chain joint");
        let mut q = [0.0; N];
        let mut dofs = 0;
        // The root is the fixed ground: its (free-looking) joint has no degrees of freedom.
        for link in mb.links().filter(|link| !link.is_root()) {
            let j = link.joint();
            let coords = j.coords();
            for axis in free_axes(j) {
                q[dofs] = coords[axis];
                dofs += 1;
            }
        }
        debug_assert_eq!(dofs, N);
        let mut v = [0.0; N];
        v.copy_from_slice(mb.generalized_velocity().as_slice());
        (q, v)
    }

    /// Writes the generalized coordinates and velocities of the multibody that `joint` belongs to
    /// (same order as [`Sim::chain_state`]) and moves its bodies accordingly.
    pub fn set_chain_state<const N: usize>(
        &mut self,
        joint: MultibodyJointHandle,
        q: &[f32; N],
        v: &[f32; N],
    ) {
        let (current, _) = self.chain_state::<N>(joint);
        let mut disp = [0.0; N];
        for i in 0..N {
            disp[i] = q[i] - current[i];
        }
        let world = &mut self.world;
        let (mb, _) = world.multibody_joints.get_mut(joint).expect("chain joint");
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&world.bodies, false);
        mb.update_rigid_bodies(&mut world.bodies, true);
        mb.generalized_velocity_mut().copy_from_slice(v);
    }
}

/// Indices into a joint's spatial coordinate vector of its free axes, in assembly order.
fn free_axes(joint: &MultibodyJoint) -> impl Iterator<Item = usize> {
    let locked = joint.data.locked_axes.bits();
    (0..3).filter(move |axis| locked & (1 << axis) == 0)
}
