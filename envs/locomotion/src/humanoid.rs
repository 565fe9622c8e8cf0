//! `humanoid`: gymnasium's `Humanoid-v5` on rapier, without the `cinert`, `cvel`,
//! `qfrc_actuator` and `cfrc_ext` observation blocks and without the contact cost.
//!
//! | | gymnasium `Humanoid-v5` | ours |
//! |---|---|---|
//! | model | `humanoid.xml`: 13 bodies of capsules and spheres, 42.12 kg | same dimensions, density 1000 (42.12 kg); the jointless feet are welded into the shins |
//! | root | free joint, torso at z 1.4 | free multibody root |
//! | joints | 17 hinges with ranges, damping, stiffness about 0 and armature from the XML; bodies with 2 or 3 hinges compose them in order | revolute multibody joints; a multi-hinge body is a chain through virtual bodies of 1e-4 kg at the joint, so the composition is MuJoCo's |
//! | actions | 17, ctrl [-0.4, 0.4], gears 100 (abdomen, hip x/z), 300 (hip y), 200 (knee), 25 (arms) | actions [-1, 1] mapped onto ctrl [-0.4, 0.4], then the same gears |
//! | contacts | every geom pair but parent/child (contype = conaffinity = 1), friction 1 | robot vs floor only, friction 1 |
//! | time step | 0.003 s x frame skip 5 = 0.015 s (RK4) | one rapier step of 0.015 s with 2 substeps, speculative contacts within 0.1 m |
//! | observation | qpos[2:] (22), qvel (23), cinert (130), cvel (78), qfrc_actuator (17), cfrc_ext (78): 348 | qpos[2:] (22: torso z, quaternion w x y z, 17 joint angles) and qvel (23: origin velocity, body-frame angular velocity, 17 joint velocities): 45 |
//! | reward | 1.25 x velocity of the centre of mass + 5 (if healthy) - 0.1 sum ctrl^2 - 5e-7 sum cfrc_ext^2 | 1.25 x velocity of the torso (finite difference, as TASKS.md) + 5 (if healthy) - 0.1 sum ctrl^2 (ctrl in [-0.4, 0.4]) |
//! | termination | torso z outside (1.0, 2.0) | same |
//! | reset | qpos0 + U(+-0.01), qvel U(+-0.01) | same; the knees' qpos0 (0, outside -160..-2 deg) is first projected onto -2 deg |
//!
//! Deviations: no self-collision; the tiny body rotations of `lwaist` and `pelvis`
//! (quat 1 0 -0.002 0, 0.23 deg) are dropped; the two fixed tendons have no stiffness, damping
//! or limits in the XML and so no effect, and are omitted; forward velocity of the torso instead of
//! the centre of mass.

use crate::model::{Attach, Body, Geom, Hinge, Integration, RobotDesc, Shape};
use crate::task::{Locomotion, ResetNoise, Task};
use rapier3d::prelude::Vec3;

/// The Humanoid task definition.
pub struct HumanoidTask;

/// The Humanoid environment.
pub type Humanoid = Locomotion<HumanoidTask>;

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

fn cap(from: Vec3, to: Vec3, radius: f32) -> Geom {
    Geom {
        shape: Shape::Capsule { from, to, radius },
        friction: 1.0,
    }
}

fn ball(center: Vec3, radius: f32) -> Geom {
    Geom {
        shape: Shape::Sphere { center, radius },
        friction: 1.0,
    }
}

/// A hinge: name, anchor, axis, range (deg), damping, stiffness, armature.
fn j(
    name: &'static str,
    anchor: Vec3,
    axis: Vec3,
    range: [f32; 2],
    damping: f32,
    stiffness: f32,
    armature: f32,
) -> Hinge {
    Hinge {
        name,
        anchor,
        axis,
        range: Some([range[0].to_radians(), range[1].to_radians()]),
        damping,
        armature,
        stiffness,
    }
}

fn body(name: &'static str, parent: usize, pos: Vec3, attach: Attach, geoms: Vec<Geom>) -> Body {
    Body {
        name,
        parent: Some(parent),
        pos,
        attach,
        inertial: None,
        geoms,
    }
}

/// The humanoid's bodies (shared with nothing else; Simple Humanoid has its own file).
pub(crate) fn bodies() -> Vec<Body> {
    let o = Vec3::ZERO;
    let mut b = vec![Body {
        name: "torso",
        parent: None,
        pos: v(0.0, 0.0, 1.4),
        inertial: None,
        attach: Attach::Free,
        geoms: vec![
            cap(v(0.0, -0.07, 0.0), v(0.0, 0.07, 0.0), 0.07),
            ball(v(0.0, 0.0, 0.19), 0.09),
            cap(v(-0.01, -0.06, -0.12), v(-0.01, 0.06, -0.12), 0.06),
        ],
    }];
    // 1
    b.push(body(
        "lwaist",
        0,
        v(-0.01, 0.0, -0.26),
        Attach::Hinges(vec![
            j(
                "abdomen_z",
                v(0.0, 0.0, 0.065),
                Vec3::Z,
                [-45.0, 45.0],
                5.0,
                20.0,
                0.02,
            ),
            j(
                "abdomen_y",
                v(0.0, 0.0, 0.065),
                Vec3::Y,
                [-75.0, 30.0],
                5.0,
                10.0,
                0.02,
            ),
        ]),
        vec![cap(v(0.0, -0.06, 0.0), v(0.0, 0.06, 0.0), 0.06)],
    ));
    // 2
    b.push(body(
        "pelvis",
        1,
        v(0.0, 0.0, -0.165),
        Attach::Hinge(j(
            "abdomen_x",
            v(0.0, 0.0, 0.1),
            Vec3::X,
            [-35.0, 35.0],
            5.0,
            10.0,
            0.02,
        )),
        vec![cap(v(-0.02, -0.07, 0.0), v(-0.02, 0.07, 0.0), 0.09)],
    ));
    for s in [-1.0f32, 1.0f32] {
        let right = s < 0.0;
        let thigh = b.len();
        let (hx, hz, hy, knee, sh, ft) = if right {
            (
                "right_hip_x",
                "right_hip_z",
                "right_hip_y",
                "right_knee",
                "right_shin",
                "right_foot",
            )
        } else {
            (
                "left_hip_x",
                "left_hip_z",
                "left_hip_y",
                "left_knee",
                "left_shin",
                "left_foot",
            )
        };
        b.push(body(
            if right { "right_thigh" } else { "left_thigh" },
            2,
            v(0.0, 0.1 * s, -0.04),
            Attach::Hinges(vec![
                j(hx, o, v(-s, 0.0, 0.0), [-25.0, 5.0], 5.0, 10.0, 0.01),
                j(hz, o, v(0.0, 0.0, -s), [-60.0, 35.0], 5.0, 10.0, 0.01),
                j(
                    hy,
                    o,
                    Vec3::Y,
                    [-110.0, 20.0],
                    5.0,
                    20.0,
                    if right { 0.008 } else { 0.01 },
                ),
            ]),
            vec![cap(o, v(0.0, -0.01 * s, -0.34), 0.06)],
        ));
        b.push(body(
            sh,
            thigh,
            v(0.0, -0.01 * s, -0.403),
            Attach::Hinge(j(
                knee,
                v(0.0, 0.0, 0.02),
                v(0.0, -1.0, 0.0),
                [-160.0, -2.0],
                1.0,
                if right { 0.0 } else { 1.0 },
                0.006,
            )),
            vec![cap(o, v(0.0, 0.0, -0.3), 0.049)],
        ));
        b.push(body(
            ft,
            thigh + 1,
            v(0.0, 0.0, -0.45),
            Attach::Weld,
            vec![ball(v(0.0, 0.0, 0.1), 0.075)],
        ));
    }
    for s in [-1.0f32, 1.0f32] {
        let right = s < 0.0;
        let arm = b.len();
        let (s1, s2, el) = if right {
            ("right_shoulder1", "right_shoulder2", "right_elbow")
        } else {
            ("left_shoulder1", "left_shoulder2", "left_elbow")
        };
        let range = if right { [-85.0, 60.0] } else { [-60.0, 85.0] };
        b.push(body(
            if right {
                "right_upper_arm"
            } else {
                "left_upper_arm"
            },
            0,
            v(0.0, 0.17 * s, 0.06),
            Attach::Hinges(vec![
                j(s1, o, v(2.0, -s, 1.0), range, 1.0, 1.0, 0.0068),
                j(s2, o, v(0.0, s, 1.0), range, 1.0, 1.0, 0.0051),
            ]),
            vec![cap(o, v(0.16, 0.16 * s, -0.16), 0.04)],
        ));
        b.push(body(
            if right {
                "right_lower_arm"
            } else {
                "left_lower_arm"
            },
            arm,
            v(0.18, 0.18 * s, -0.18),
            Attach::Hinge(j(
                el,
                o,
                if right {
                    v(0.0, -1.0, 1.0)
                } else {
                    v(0.0, -1.0, -1.0)
                },
                [-90.0, 50.0],
                1.0,
                0.0,
                0.0028,
            )),
            vec![
                cap(v(0.01, -0.01 * s, 0.01), v(0.17, -0.17 * s, 0.17), 0.031),
                ball(v(0.18, -0.18 * s, 0.18), 0.04),
            ],
        ));
    }
    b
}

impl Task for HumanoidTask {
    const NAME: &'static str = "humanoid";
    const OBS_DIM: usize = 45;

    fn desc() -> RobotDesc {
        let gears: [(&str, f32); 17] = [
            ("abdomen_y", 100.0),
            ("abdomen_z", 100.0),
            ("abdomen_x", 100.0),
            ("right_hip_x", 100.0),
            ("right_hip_z", 100.0),
            ("right_hip_y", 300.0),
            ("right_knee", 200.0),
            ("left_hip_x", 100.0),
            ("left_hip_z", 100.0),
            ("left_hip_y", 300.0),
            ("left_knee", 200.0),
            ("right_shoulder1", 25.0),
            ("right_shoulder2", 25.0),
            ("right_elbow", 25.0),
            ("left_shoulder1", 25.0),
            ("left_shoulder2", 25.0),
            ("left_elbow", 25.0),
        ];
        RobotDesc {
            bodies: bodies(),
            density: 1000.0,
            total_mass: None,
            actuators: gears.to_vec(),
            gravity: 9.81,
            floor_friction: Some(1.0),
            root_armature: 0.0,
            root_z_ref: 0.0,
        }
    }

    fn integration() -> Integration {
        Integration {
            control_dt: 0.015,
            steps: 1,
            substeps: 2,
            prediction: 0.1,
            friction_in_bias_pass: false,
        }
    }

    fn noise() -> ResetNoise {
        ResetNoise::Uniform(1e-2)
    }

    fn ctrl_range(act_dim: usize) -> Vec<f32> {
        vec![0.4; act_dim]
    }

    fn observe(qpos: &[f32], qvel: &[f32], obs: &mut [f32]) {
        obs[..22].copy_from_slice(&qpos[2..]);
        obs[22..].copy_from_slice(qvel);
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], _qvel: &[f32]) -> (f32, bool) {
        let healthy = qpos[2] > 1.0 && qpos[2] < 2.0;
        let ctrl_cost = 0.1 * ctrl.iter().map(|a| a * a).sum::<f32>();
        let healthy_reward = if healthy { 5.0 } else { 0.0 };
        (
            1.25 * forward_velocity + healthy_reward - ctrl_cost,
            !healthy,
        )
    }
}
