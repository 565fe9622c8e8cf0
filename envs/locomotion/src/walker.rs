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

use crate::hopper::deg;
use crate::model::{Attach, Body, Geom, Hinge, Integration, RobotDesc, Shape};
use crate::task::{Locomotion, ResetNoise, Task};
use rapier3d::prelude::Vec3;

/// The Walker task definition.
pub struct WalkerTask;

/// The Walker environment.
pub type Walker = Locomotion<WalkerTask>;

fn hinge(name: &'static str, anchor: Vec3, range: [f32; 2]) -> Hinge {
    Hinge {
        name,
        anchor,
        axis: Vec3::new(0.0, -1.0, 0.0),
        range: Some([deg(range[0]), deg(range[1])]),
        damping: 0.1,
        armature: 0.01,
        stiffness: 0.0,
    }
}

fn capsule(center: Vec3, dir: Vec3, radius: f32, half: f32, friction: f32) -> Geom {
    Geom {
        shape: Shape::capsule_at(center, dir, radius, half),
        friction,
    }
}

/// One leg (thigh, leg, foot) under the torso, joint names with `suffix`.
fn leg(bodies: &mut Vec<Body>, names: [&'static str; 6]) {
    let [thigh, thigh_j, shin, shin_j, foot, foot_j] = names;
    let t = bodies.len();
    bodies.push(Body {
        name: thigh,
        parent: Some(0),
        pos: Vec3::new(0.0, 0.0, -0.2),
        inertial: None,
        attach: Attach::Hinge(hinge(thigh_j, Vec3::ZERO, [-150.0, 0.0])),
        geoms: vec![capsule(
            Vec3::new(0.0, 0.0, -0.225),
            Vec3::Z,
            0.05,
            0.225,
            0.9,
        )],
    });
    bodies.push(Body {
        name: shin,
        parent: Some(t),
        pos: Vec3::new(0.0, 0.0, -0.7),
        inertial: None,
        attach: Attach::Hinge(hinge(shin_j, Vec3::new(0.0, 0.0, 0.25), [-150.0, 0.0])),
        geoms: vec![capsule(Vec3::ZERO, Vec3::Z, 0.04, 0.25, 0.9)],
    });
    bodies.push(Body {
        name: foot,
        parent: Some(t + 1),
        pos: Vec3::new(0.2, 0.0, -0.35),
        inertial: None,
        attach: Attach::Hinge(hinge(foot_j, Vec3::new(-0.2, 0.0, 0.1), [-45.0, 45.0])),
        // quat (0.707, 0, -0.707, 0): the capsule lies along x.
        geoms: vec![capsule(Vec3::new(-0.1, 0.0, 0.1), Vec3::X, 0.06, 0.1, 1.9)],
    });
}

impl Task for WalkerTask {
    const NAME: &'static str = "walker";
    const OBS_DIM: usize = 17;

    fn desc() -> RobotDesc {
        let mut bodies = vec![Body {
            name: "torso",
            parent: None,
            pos: Vec3::new(0.0, 0.0, 1.25),
            inertial: None,
            attach: Attach::PlanarXz,
            geoms: vec![capsule(Vec3::ZERO, Vec3::Z, 0.05, 0.2, 0.9)],
        }];
        leg(
            &mut bodies,
            [
                "thigh",
                "thigh_joint",
                "leg",
                "leg_joint",
                "foot",
                "foot_joint",
            ],
        );
        leg(
            &mut bodies,
            [
                "thigh_left",
                "thigh_left_joint",
                "leg_left",
                "leg_left_joint",
                "foot_left",
                "foot_left_joint",
            ],
        );
        RobotDesc {
            bodies,
            density: 1000.0,
            total_mass: None,
            actuators: [
                "thigh_joint",
                "leg_joint",
                "foot_joint",
                "thigh_left_joint",
                "leg_left_joint",
                "foot_left_joint",
            ]
            .into_iter()
            .map(|j| (j, 100.0))
            .collect(),
            gravity: 9.81,
            floor_friction: Some(0.7),
            root_armature: 0.0,
            root_z_ref: 1.25,
        }
    }

    fn integration() -> Integration {
        Integration {
            control_dt: 0.008,
            steps: 1,
            substeps: 2,
            prediction: 0.1,
            friction_in_bias_pass: false,
        }
    }

    fn noise() -> ResetNoise {
        ResetNoise::Uniform(5e-3)
    }

    fn observe(qpos: &[f32], qvel: &[f32], obs: &mut [f32]) {
        obs[..8].copy_from_slice(&qpos[1..]);
        for (o, &v) in obs[8..].iter_mut().zip(qvel) {
            *o = v.clamp(-10.0, 10.0);
        }
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], _qvel: &[f32]) -> (f32, bool) {
        let healthy = qpos[1] > 0.8 && qpos[1] < 2.0 && qpos[2] > -1.0 && qpos[2] < 1.0;
        let ctrl_cost = 1e-3 * ctrl.iter().map(|a| a * a).sum::<f32>();
        let healthy_reward = if healthy { 1.0 } else { 0.0 };
        (forward_velocity + healthy_reward - ctrl_cost, !healthy)
    }
}
