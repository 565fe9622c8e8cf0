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

use crate::model::{Attach, Body, Geom, Hinge, Integration, RobotDesc, Shape};
use crate::task::{Locomotion, ResetNoise, Task};
use rapier3d::prelude::Vec3;

/// The Hopper task definition.
pub struct HopperTask;

/// The Hopper environment.
pub type Hopper = Locomotion<HopperTask>;

pub(crate) fn deg(d: f32) -> f32 {
    d.to_radians()
}

fn hinge(name: &'static str, anchor: Vec3, range: [f32; 2]) -> Hinge {
    Hinge {
        name,
        anchor,
        axis: Vec3::new(0.0, -1.0, 0.0),
        range: Some([deg(range[0]), deg(range[1])]),
        damping: 1.0,
        armature: 1.0,
        stiffness: 0.0,
    }
}

/// Geom-capsule along z (MuJoCo's default orientation).
fn capsule_z(center: Vec3, radius: f32, half: f32, friction: f32) -> Geom {
    Geom {
        shape: Shape::capsule_at(center, Vec3::Z, radius, half),
        friction,
    }
}

impl Task for HopperTask {
    const NAME: &'static str = "hopper";
    const OBS_DIM: usize = 11;

    fn desc() -> RobotDesc {
        let bodies = vec![
            Body {
                name: "torso",
                parent: None,
                pos: Vec3::new(0.0, 0.0, 1.25),
                inertial: None,
                attach: Attach::PlanarXz,
                geoms: vec![capsule_z(Vec3::ZERO, 0.05, 0.2, 0.9)],
            },
            Body {
                name: "thigh",
                parent: Some(0),
                pos: Vec3::new(0.0, 0.0, -0.2),
                inertial: None,
                attach: Attach::Hinge(hinge("thigh_joint", Vec3::ZERO, [-150.0, 0.0])),
                geoms: vec![capsule_z(Vec3::new(0.0, 0.0, -0.225), 0.05, 0.225, 0.9)],
            },
            Body {
                name: "leg",
                parent: Some(1),
                pos: Vec3::new(0.0, 0.0, -0.7),
                inertial: None,
                attach: Attach::Hinge(hinge("leg_joint", Vec3::new(0.0, 0.0, 0.25), [-150.0, 0.0])),
                geoms: vec![capsule_z(Vec3::ZERO, 0.04, 0.25, 0.9)],
            },
            Body {
                name: "foot",
                parent: Some(2),
                pos: Vec3::new(0.13, 0.0, -0.35),
                inertial: None,
                attach: Attach::Hinge(hinge(
                    "foot_joint",
                    Vec3::new(-0.13, 0.0, 0.1),
                    [-45.0, 45.0],
                )),
                // quat (0.707, 0, -0.707, 0) turns the capsule's z axis onto -x.
                geoms: vec![Geom {
                    shape: Shape::capsule_at(Vec3::new(-0.065, 0.0, 0.1), Vec3::X, 0.06, 0.195),
                    friction: 2.0,
                }],
            },
        ];
        RobotDesc {
            bodies,
            density: 1000.0,
            total_mass: None,
            actuators: vec![
                ("thigh_joint", 200.0),
                ("leg_joint", 200.0),
                ("foot_joint", 200.0),
            ],
            gravity: 9.81,
            floor_friction: Some(1.0),
            root_armature: 0.0,
            root_z_ref: 1.25,
        }
    }

    fn integration() -> Integration {
        Integration {
            control_dt: 0.008,
            steps: 1,
            substeps: 2,
            prediction: 0.02,
            friction_in_bias_pass: false,
        }
    }

    fn noise() -> ResetNoise {
        ResetNoise::Uniform(5e-3)
    }

    fn observe(qpos: &[f32], qvel: &[f32], obs: &mut [f32]) {
        obs[..5].copy_from_slice(&qpos[1..]);
        for (o, &v) in obs[5..].iter_mut().zip(qvel) {
            *o = v.clamp(-10.0, 10.0);
        }
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], qvel: &[f32]) -> (f32, bool) {
        let state_ok = qpos[2..].iter().chain(qvel).all(|x| x.abs() < 100.0);
        let healthy = state_ok && qpos[1] > 0.7 && qpos[2].abs() < 0.2;
        let ctrl_cost = 1e-3 * ctrl.iter().map(|a| a * a).sum::<f32>();
        let healthy_reward = if healthy { 1.0 } else { 0.0 };
        (forward_velocity + healthy_reward - ctrl_cost, !healthy)
    }
}
