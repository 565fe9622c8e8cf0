//! `walker`: gymnasium's `Walker2d-v5` on rapier.
//!
//! | | gymnasium `Walker2d-v5` | ours |
//! |---|---|---|
//! | model | `walker2d_v5.xml`: torso, two legs of thigh, leg, foot capsules, 23.68 kg | same dimensions, density 1000 (23.68 kg) |
//! | root | slide x, slide z (`ref` 1.25), hinge y | one planar multibody joint (x, z, pitch) |
//! | joints | 6 hinges, ranges -150..0, -150..0, -45..45 deg, damping 0.1, armature 0.01 | revolute multibody joints with those limits, implicit damping, armature on the mass-matrix diagonal |
//! | actions | 6, ctrl [-1, 1], gear 100 | same |
//! | contacts | robot geoms with the floor only (conaffinity 0); friction floor 0.7, torso/thighs/legs 0.9, feet 1.9 | same, combined with max as MuJoCo |
//! | time step | 0.002 s x frame skip 4 = 0.008 s (RK4) | one rapier step of 0.008 s with 2 substeps, speculative contacts within 0.1 m |
//! | observation (17) | qpos[1:] (8), clip(qvel, -10, 10) (9) | same |
//! | reward | x velocity + 1 (if healthy) - 1e-3 sum a^2 | same (x velocity: finite difference of the torso x) |
//! | termination | z outside (0.8, 2.0) or pitch outside (-1, 1) | same |
//! | reset | qpos0 + U(+-0.005), qvel U(+-0.005) | same |
//!
//! Deviations: MuJoCo's soft contacts and limits are rapier's constraints; semi-implicit Euler
//! instead of RK4.

use crate::model::{Geom, Hinge, Integration, RobotDesc, planar_runner, same_gear};
use crate::task::{Locomotion, ResetNoise, Task, ctrl_cost, healthy_reward};
use rapier3d::prelude::Vec3;

/// The Walker task definition.
pub struct WalkerTask;

/// The Walker environment.
pub type Walker = Locomotion<WalkerTask>;

impl Task for WalkerTask {
    const NAME: &'static str = "walker";
    const PROTOCOL: envs_core::TaskProtocol = crate::task::locomotion(1500.0);
    const OBS_DIM: usize = 17;
    const EXCLUDED_QPOS: usize = 1;
    const VELOCITY_CLIP: Option<f32> = Some(10.0);
    const INTEGRATION: Integration = Integration {
        prediction: 0.1,
        ..Integration::new(0.008, 1, 2)
    };
    const NOISE: ResetNoise = ResetNoise::Uniform(5e-3);

    /// Hopper's body plan with two legs, other joint damping and armature, and a longer foot.
    fn desc() -> RobotDesc {
        let joint = Hinge::new("", Vec3::NEG_Y).damping(0.1).armature(0.01);
        // quat (0.707, 0, -0.707, 0): the foot capsule lies along x.
        let foot = Geom::capsule_at(Vec3::new(-0.1, 0.0, 0.1), Vec3::X, 0.06, 0.1).friction(1.9);
        let legs = [
            [
                "thigh",
                "thigh_joint",
                "leg",
                "leg_joint",
                "foot",
                "foot_joint",
            ],
            [
                "thigh_left",
                "thigh_left_joint",
                "leg_left",
                "leg_left_joint",
                "foot_left",
                "foot_left_joint",
            ],
        ];
        let actuators = legs
            .iter()
            .flat_map(|l| [l[1], l[3], l[5]])
            .collect::<Vec<_>>();
        RobotDesc {
            floor_friction: Some(0.7),
            root_z_ref: 1.25,
            ..RobotDesc::new(
                planar_runner(&legs, joint, 0.2, foot),
                same_gear(&actuators, 100.0),
            )
        }
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], _qvel: &[f32]) -> (f32, bool) {
        let healthy = qpos[1] > 0.8 && qpos[1] < 2.0 && qpos[2] > -1.0 && qpos[2] < 1.0;
        healthy_reward(forward_velocity, 1.0, healthy, ctrl_cost(1e-3, ctrl))
    }
}
