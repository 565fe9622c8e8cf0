//! `swimmer`: gymnasium's `Swimmer-v5` on rapier, with MuJoCo's inertia-box fluid model.
//!
//! | | gymnasium `Swimmer-v5` | ours |
//! |---|---|---|
//! | model | `swimmer.xml`: three capsules of length 1, radius 0.1, 106.8 kg | same dimensions and density (106.8 kg) |
//! | root | slide x, slide y, hinge z in the horizontal plane, armature 0.1 | one planar multibody joint (x, y, yaw), armature 0.1 |
//! | joints | 2 hinges about z, range +-100 deg, armature 0.1, no damping | revolute multibody joints with those limits and armature |
//! | actions | 2, ctrl [-1, 1], gear 150 | same |
//! | contacts | none (contype 0) | none (no floor; gravity is perpendicular to the plane and has no effect) |
//! | fluid | `viscosity` 0.1, `density` 4000: MuJoCo's inertia-box model per body | the same model (below), forces applied before every 0.01 s step |
//! | time step | 0.01 s x frame skip 4 = 0.04 s (RK4) | four rapier steps of 0.01 s, 2 substeps each |
//! | observation (8) | qpos[2:] (yaw, 2 joint angles), qvel (5) | same |
//! | reward | x velocity - 1e-4 sum a^2 | same (x velocity: finite difference of the torso x) |
//! | termination | none | none |
//! | reset | qpos0 + U(+-0.1), qvel U(+-0.1) | same |
//!
//! ## Fluid model (MuJoCo's `mj_inertiaBoxFluidModel`)
//! Each body is replaced by the box with its mass and principal inertia, sides
//! `b_i = sqrt(6 (I_j + I_k - I_i) / m)`. With `v`, `w` the body's linear (at the centre of
//! mass) and angular velocity in its principal frame, `beta` the viscosity and `rho` the
//! density, and `d = (b_x + b_y + b_z) / 3`:
//! - viscous (Stokes) force `-3 pi d beta v` and torque `-pi d^3 beta w`;
//! - quadratic drag force `f_i -= rho / 2 b_j b_k |v_i| v_i` and torque
//!   `t_i -= rho / 64 b_i (b_j^4 + b_k^4) |w_i| w_i`.
//!
//! The forces are computed from the state at the start of each 0.01 s step and held over it
//! (MuJoCo evaluates them at every RK4 stage).
//!
//! Two substeps per 0.01 s step: with one, position integration in reduced coordinates made
//! a randomly flailing swimmer's centre of mass drift backwards at 6 mm/s (0.23 m per episode,
//! a mean random return of -8); with two, 0.7 mm/s, near MuJoCo's +2 mm/s.

use crate::model::{Attach, Body, BodyVelocity, Geom, Hinge, Integration, RobotDesc, same_gear};
use crate::task::{Locomotion, ResetNoise, Task, ctrl_cost};
use rapier3d::prelude::{RigidBodySet, Vec3};

/// The Swimmer task definition.
pub struct SwimmerTask;

/// The Swimmer environment.
pub type Swimmer = Locomotion<SwimmerTask>;

/// Fluid viscosity (`option viscosity`), Pa s.
const VISCOSITY: f32 = 0.1;
/// Fluid density (`option density`), kg/m^3.
const FLUID_DENSITY: f32 = 4000.0;

/// Adds MuJoCo's inertia-box fluid forces (see the module docs) to every body.
pub(crate) fn fluid_forces(bodies: &mut RigidBodySet, velocities: &[BodyVelocity]) {
    use std::f32::consts::PI;
    for bv in velocities {
        let rb = &mut bodies[bv.handle];
        let mp = &rb.mass_properties().local_mprops;
        let m = mp.mass();
        let inertia = mp.principal_inertia();
        let frame = *rb.rotation() * mp.principal_inertia_local_frame;
        let side = |i: f32, j: f32, k: f32| ((j + k - i).max(1e-12) / m * 6.0).sqrt();
        let b = Vec3::new(
            side(inertia.x, inertia.y, inertia.z),
            side(inertia.y, inertia.x, inertia.z),
            side(inertia.z, inertia.x, inertia.y),
        );
        let v = frame.inverse() * bv.linvel;
        let w = frame.inverse() * bv.angvel;
        let d = (b.x + b.y + b.z) / 3.0;
        let mut f = v * (-3.0 * PI * d * VISCOSITY);
        let mut t = w * (-PI * d * d * d * VISCOSITY);
        f.x -= 0.5 * FLUID_DENSITY * b.y * b.z * v.x.abs() * v.x;
        f.y -= 0.5 * FLUID_DENSITY * b.x * b.z * v.y.abs() * v.y;
        f.z -= 0.5 * FLUID_DENSITY * b.x * b.y * v.z.abs() * v.z;
        t.x -= FLUID_DENSITY * b.x * (b.y.powi(4) + b.z.powi(4)) / 64.0 * w.x.abs() * w.x;
        t.y -= FLUID_DENSITY * b.y * (b.x.powi(4) + b.z.powi(4)) / 64.0 * w.y.abs() * w.y;
        t.z -= FLUID_DENSITY * b.z * (b.x.powi(4) + b.y.powi(4)) / 64.0 * w.z.abs() * w.z;
        rb.add_force(frame * f, true);
        rb.add_torque(frame * t, true);
    }
}

impl Task for SwimmerTask {
    const NAME: &'static str = "swimmer";
    const PROTOCOL: envs_core::TaskProtocol = crate::task::locomotion(40.0);
    const OBS_DIM: usize = 8;
    const EXCLUDED_QPOS: usize = 2;
    const INTEGRATION: Integration = Integration::new(0.04, 4, 2);
    const NOISE: ResetNoise = ResetNoise::Uniform(0.1);

    fn desc() -> RobotDesc {
        let segment =
            |from, to| Geom::capsule(Vec3::new(from, 0.0, 0.0), Vec3::new(to, 0.0, 0.0), 0.1);
        let hinge = |name| {
            Hinge::new(name, Vec3::Z)
                .range_deg([-100.0, 100.0])
                .armature(0.1)
        };
        let bodies = vec![
            Body::root(
                "torso",
                Vec3::ZERO,
                Attach::PlanarXy,
                vec![segment(1.5, 0.5)],
            ),
            Body::child(
                "mid",
                0,
                Vec3::new(0.5, 0.0, 0.0),
                Attach::Hinge(hinge("motor1_rot")),
                vec![segment(0.0, -1.0)],
            ),
            Body::child(
                "back",
                1,
                Vec3::new(-1.0, 0.0, 0.0),
                Attach::Hinge(hinge("motor2_rot")),
                vec![segment(0.0, -1.0)],
            ),
        ];
        RobotDesc {
            gravity: 0.0,
            floor_friction: None,
            root_armature: 0.1,
            ..RobotDesc::new(bodies, same_gear(&["motor1_rot", "motor2_rot"], 150.0))
        }
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], _qpos: &[f32], _qvel: &[f32]) -> (f32, bool) {
        (forward_velocity - ctrl_cost(1e-4, ctrl), false)
    }

    fn extra_forces(bodies: &mut RigidBodySet, velocities: &[BodyVelocity]) {
        fluid_forces(bodies, velocities);
    }
}
