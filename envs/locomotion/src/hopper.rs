//! `hopper`: gymnasium's `Hopper-v5` on rapier.
//!
//! | | gymnasium `Hopper-v5` | ours |
//! |---|---|---|
//! | model | `hopper.xml`: torso, thigh, leg, foot capsules, 15.82 kg | same dimensions, masses from the geoms at density 1000 (15.82 kg) |
//! | root | slide x, slide z (`ref` 1.25), hinge y | one planar multibody joint (x, z, pitch) to a fixed base |
//! | joints | 3 hinges, ranges -150..0, -150..0, -45..45 deg, damping 1, armature 1 | revolute multibody joints with those limits, damping (implicit) and armature (mass-matrix diagonal) |
//! | actions | 3, ctrl [-1, 1], gear 200 | same |
//! | contacts | all geoms collide except parent/child (contype = conaffinity = 1) | robot vs floor only; friction max(geom, floor): foot 2.0, others 1.0 |
//! | time step | 0.002 s x frame skip 4 = 0.008 s (RK4) | one rapier step of 0.008 s with 2 substeps |
//! | observation (11) | qpos[1:] (z, pitch, 3 joint angles), clip(qvel, -10, 10) (6) | same |
//! | reward | x velocity + 1 (if healthy) - 1e-3 sum a^2 | same (x velocity: finite difference of the torso x over the control step) |
//! | termination | any of qpos[2:], qvel beyond 100, z <= 0.7, abs(pitch) >= 0.2 | same |
//! | reset | qpos0 + U(+-0.005), qvel U(+-0.005) | same |
//!
//! Deviations: no self-collision (the reference lets the foot hit the torso, which a healthy
//! hopper never does); MuJoCo's soft contacts and limits (solref 0.02) are rapier's
//! constraint-based contacts and limits; semi-implicit Euler instead of RK4.

use crate::model::{Geom, Hinge, Integration, RobotDesc, planar_runner, same_gear};
use crate::task::{Locomotion, ResetNoise, Task, ctrl_cost, healthy_reward};
use rapier3d::prelude::Vec3;

/// The Hopper task definition.
pub struct HopperTask;

/// The Hopper environment.
pub type Hopper = Locomotion<HopperTask>;

impl Task for HopperTask {
    const NAME: &'static str = "hopper";
    const PROTOCOL: envs_core::TaskProtocol = crate::task::locomotion(1500.0);
    const OBS_DIM: usize = 11;
    const EXCLUDED_QPOS: usize = 1;
    const VELOCITY_CLIP: Option<f32> = Some(10.0);
    const INTEGRATION: Integration = Integration::new(0.008, 1, 2);
    const NOISE: ResetNoise = ResetNoise::Uniform(5e-3);

    fn desc() -> RobotDesc {
        let joint = Hinge::new("", Vec3::NEG_Y).damping(1.0).armature(1.0);
        // quat (0.707, 0, -0.707, 0) turns the foot capsule's z axis onto -x.
        let foot =
            Geom::capsule_at(Vec3::new(-0.065, 0.0, 0.1), Vec3::X, 0.06, 0.195).friction(2.0);
        let leg = [
            "thigh",
            "thigh_joint",
            "leg",
            "leg_joint",
            "foot",
            "foot_joint",
        ];
        RobotDesc {
            root_z_ref: 1.25,
            ..RobotDesc::new(
                planar_runner(&[leg], joint, 0.13, foot),
                same_gear(&["thigh_joint", "leg_joint", "foot_joint"], 200.0),
            )
        }
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], qvel: &[f32]) -> (f32, bool) {
        let state_ok = qpos[2..].iter().chain(qvel).all(|x| x.abs() < 100.0);
        let healthy = state_ok && qpos[1] > 0.7 && qpos[2].abs() < 0.2;
        healthy_reward(forward_velocity, 1.0, healthy, ctrl_cost(1e-3, ctrl))
    }
}
