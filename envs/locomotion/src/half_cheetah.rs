//! `half-cheetah`: gymnasium's `HalfCheetah-v5` on rapier.
//!
//! | | gymnasium `HalfCheetah-v5` | ours |
//! |---|---|---|
//! | model | `half_cheetah.xml`: torso + head, two legs of three capsules, `settotalmass` 14 kg | same dimensions, densities scaled so the total is 14 kg |
//! | root | slide x, slide z, hinge y (no `ref`: qpos[1] is the z displacement from 0.7) | one planar multibody joint (x, z, pitch) |
//! | joints | 6 hinges with ranges, damping 6 / 4.5 / 3 / 4.5 / 3 / 1.5, stiffness 240 / 180 / 120 / 180 / 120 / 60 about 0, armature 0.1 | revolute multibody joints with those limits, implicit damping, implicit joint springs, armature on the mass-matrix diagonal |
//! | actions | 6, ctrl [-1, 1], gears 120, 90, 60, 120, 60, 30 | same |
//! | contacts | robot geoms with the floor only (conaffinity 0), friction 0.4 | same |
//! | time step | 0.01 s x frame skip 5 = 0.05 s (Euler) | two rapier steps of 0.025 s (torques and contacts refreshed) with 2 substeps each, speculative contacts within 0.25 m |
//! | observation (17) | qpos[1:] (8), qvel (9) | same |
//! | reward | x velocity - 0.1 sum a^2 | same (x velocity: finite difference of the torso x) |
//! | termination | none | none |
//! | reset | qpos0 + U(+-0.1), qvel + 0.1 N(0, 1) | same |
//!
//! Deviations: MuJoCo's soft contacts and limits are rapier's constraints (the reference's limits
//! are unusually soft, `solimplimit="0 .8 .03"`); rapier solves friction also in its
//! position-correcting pass here, because otherwise a resting cheetah creeps backwards at 2 cm/s
//! (0.4 cm/s with it). The head and torso can touch the floor as in the reference.

// Numbers are the XML's, digit for digit, even where they approximate pi/4 or 1/sqrt(2).
#![allow(clippy::approx_constant)]

use crate::model::{Attach, Body, Geom, Hinge, Integration, RobotDesc};
use crate::task::{Locomotion, ResetNoise, Task, ctrl_cost};
use rapier3d::prelude::Vec3;

/// The Half-Cheetah task definition.
pub struct HalfCheetahTask;

/// The Half-Cheetah environment.
pub type HalfCheetah = Locomotion<HalfCheetahTask>;

const FRICTION: f32 = 0.4;

/// A capsule at `pos` turned by `angle` about y from MuJoCo's default z orientation
/// (`axisangle="0 1 0 angle"`).
fn geom(pos: [f32; 3], angle: f32, half: f32) -> Geom {
    let dir = Vec3::new(angle.sin(), 0.0, angle.cos());
    Geom::capsule_at(Vec3::from_array(pos), dir, 0.046, half).friction(FRICTION)
}

/// A body on a hinge about y named like it, with the joint's range, damping and stiffness.
fn body(
    name: &'static str,
    parent: usize,
    pos: [f32; 3],
    range: [f32; 2],
    damping: f32,
    stiffness: f32,
    geom: Geom,
) -> Body {
    let hinge = Hinge::new(name, Vec3::Y)
        .range(range)
        .damping(damping)
        .armature(0.1)
        .stiffness(stiffness);
    Body::child(
        name,
        parent,
        Vec3::from_array(pos),
        Attach::Hinge(hinge),
        vec![geom],
    )
}

impl Task for HalfCheetahTask {
    const NAME: &'static str = "half-cheetah";
    const PROTOCOL: envs_core::TaskProtocol = crate::task::locomotion(1000.0);
    const OBS_DIM: usize = 17;
    const EXCLUDED_QPOS: usize = 1;
    const INTEGRATION: Integration = Integration {
        prediction: 0.25,
        friction_in_bias_pass: true,
        ..Integration::new(0.05, 2, 2)
    };
    const NOISE: ResetNoise = ResetNoise::UniformNormal(0.1);

    fn desc() -> RobotDesc {
        let bodies = vec![
            Body::root(
                "torso",
                Vec3::new(0.0, 0.0, 0.7),
                Attach::PlanarXz,
                vec![
                    Geom::capsule(Vec3::new(-0.5, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0), 0.046)
                        .friction(FRICTION),
                    geom([0.6, 0.0, 0.1], 0.87, 0.15),
                ],
            ),
            body(
                "bthigh",
                0,
                [-0.5, 0.0, 0.0],
                [-0.52, 1.05],
                6.0,
                240.0,
                geom([0.1, 0.0, -0.13], -3.8, 0.145),
            ),
            body(
                "bshin",
                1,
                [0.16, 0.0, -0.25],
                [-0.785, 0.785],
                4.5,
                180.0,
                geom([-0.14, 0.0, -0.07], -2.03, 0.15),
            ),
            body(
                "bfoot",
                2,
                [-0.28, 0.0, -0.14],
                [-0.4, 0.785],
                3.0,
                120.0,
                geom([0.03, 0.0, -0.097], -0.27, 0.094),
            ),
            body(
                "fthigh",
                0,
                [0.5, 0.0, 0.0],
                [-1.0, 0.7],
                4.5,
                180.0,
                geom([-0.07, 0.0, -0.12], 0.52, 0.133),
            ),
            body(
                "fshin",
                4,
                [-0.14, 0.0, -0.24],
                [-1.2, 0.87],
                3.0,
                120.0,
                geom([0.065, 0.0, -0.09], -0.6, 0.106),
            ),
            body(
                "ffoot",
                5,
                [0.13, 0.0, -0.18],
                [-0.5, 0.5],
                1.5,
                60.0,
                geom([0.045, 0.0, -0.07], -0.6, 0.07),
            ),
        ];
        let actuators = vec![
            ("bthigh", 120.0),
            ("bshin", 90.0),
            ("bfoot", 60.0),
            ("fthigh", 120.0),
            ("fshin", 60.0),
            ("ffoot", 30.0),
        ];
        RobotDesc {
            total_mass: Some(14.0),
            floor_friction: Some(FRICTION),
            ..RobotDesc::new(bodies, actuators)
        }
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], _qpos: &[f32], _qvel: &[f32]) -> (f32, bool) {
        (forward_velocity - ctrl_cost(0.1, ctrl), false)
    }
}
