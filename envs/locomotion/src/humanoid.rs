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
//! | reward | 1.25 x velocity of the centre of mass + 5 (if healthy) - 0.1 sum ctrl^2 - 5e-7 sum cfrc_ext^2 | 1.25 x velocity of the torso (finite difference, docs/tasks.md) + 5 (if healthy) - 0.1 sum ctrl^2 (ctrl in [-0.4, 0.4]) |
//! | termination | torso z outside (1.0, 2.0) | same |
//! | reset | qpos0 + U(+-0.01), qvel U(+-0.01) | same; the knees' qpos0 (0, outside -160..-2 deg) is first projected onto -2 deg |
//!
//! Deviations: no self-collision; the tiny body rotations of `lwaist` and `pelvis`
//! (quat 1 0 -0.002 0, 0.23 deg) are dropped; the two fixed tendons have no stiffness, damping
//! or limits in the XML and so no effect, and are omitted; forward velocity of the torso instead of
//! the centre of mass.

use crate::model::{Attach, Body, Geom, Hinge, Integration, RobotDesc};
use crate::task::{Locomotion, ResetNoise, Task, ctrl_cost, healthy_reward};
use rapier3d::glamx::vec3;
use rapier3d::prelude::Vec3;

/// The Humanoid task definition.
pub struct HumanoidTask;

/// The Humanoid environment.
pub type Humanoid = Locomotion<HumanoidTask>;

/// The humanoid's bodies (shared with nothing else; Simple Humanoid has its own file).
fn bodies() -> Vec<Body> {
    let o = Vec3::ZERO;
    let cap = Geom::capsule;
    let ball = Geom::sphere;
    let hinge = |name, axis, range| Hinge::new(name, axis).range_deg(range);
    let mut b = vec![Body::root(
        "torso",
        vec3(0.0, 0.0, 1.4),
        Attach::Free,
        vec![
            cap(vec3(0.0, -0.07, 0.0), vec3(0.0, 0.07, 0.0), 0.07),
            ball(vec3(0.0, 0.0, 0.19), 0.09),
            cap(vec3(-0.01, -0.06, -0.12), vec3(-0.01, 0.06, -0.12), 0.06),
        ],
    )];
    // The abdomen's three hinges: damping 5, armature 0.02.
    let abdomen = |name, axis, range, anchor_z, stiffness| {
        hinge(name, axis, range)
            .at(vec3(0.0, 0.0, anchor_z))
            .damping(5.0)
            .stiffness(stiffness)
            .armature(0.02)
    };
    // 1
    b.push(Body::child(
        "lwaist",
        0,
        vec3(-0.01, 0.0, -0.26),
        Attach::Hinges(vec![
            abdomen("abdomen_z", Vec3::Z, [-45.0, 45.0], 0.065, 20.0),
            abdomen("abdomen_y", Vec3::Y, [-75.0, 30.0], 0.065, 10.0),
        ]),
        vec![cap(vec3(0.0, -0.06, 0.0), vec3(0.0, 0.06, 0.0), 0.06)],
    ));
    // 2
    b.push(Body::child(
        "pelvis",
        1,
        vec3(0.0, 0.0, -0.165),
        Attach::Hinge(abdomen("abdomen_x", Vec3::X, [-35.0, 35.0], 0.1, 10.0)),
        vec![cap(vec3(-0.02, -0.07, 0.0), vec3(-0.02, 0.07, 0.0), 0.09)],
    ));
    for s in [-1.0f32, 1.0f32] {
        let right = s < 0.0;
        let pick = |r: &'static str, l: &'static str| if right { r } else { l };
        let thigh = b.len();
        let hip = |name, axis, range, stiffness, armature| {
            hinge(name, axis, range)
                .damping(5.0)
                .stiffness(stiffness)
                .armature(armature)
        };
        b.push(Body::child(
            pick("right_thigh", "left_thigh"),
            2,
            vec3(0.0, 0.1 * s, -0.04),
            Attach::Hinges(vec![
                hip(
                    pick("right_hip_x", "left_hip_x"),
                    vec3(-s, 0.0, 0.0),
                    [-25.0, 5.0],
                    10.0,
                    0.01,
                ),
                hip(
                    pick("right_hip_z", "left_hip_z"),
                    vec3(0.0, 0.0, -s),
                    [-60.0, 35.0],
                    10.0,
                    0.01,
                ),
                hip(
                    pick("right_hip_y", "left_hip_y"),
                    Vec3::Y,
                    [-110.0, 20.0],
                    20.0,
                    if right { 0.008 } else { 0.01 },
                ),
            ]),
            vec![cap(o, vec3(0.0, -0.01 * s, -0.34), 0.06)],
        ));
        b.push(Body::child(
            pick("right_shin", "left_shin"),
            thigh,
            vec3(0.0, -0.01 * s, -0.403),
            Attach::Hinge(
                hinge(
                    pick("right_knee", "left_knee"),
                    vec3(0.0, -1.0, 0.0),
                    [-160.0, -2.0],
                )
                .at(vec3(0.0, 0.0, 0.02))
                .damping(1.0)
                .stiffness(if right { 0.0 } else { 1.0 })
                .armature(0.006),
            ),
            vec![cap(o, vec3(0.0, 0.0, -0.3), 0.049)],
        ));
        b.push(Body::child(
            pick("right_foot", "left_foot"),
            thigh + 1,
            vec3(0.0, 0.0, -0.45),
            Attach::Weld,
            vec![ball(vec3(0.0, 0.0, 0.1), 0.075)],
        ));
    }
    for s in [-1.0f32, 1.0f32] {
        let right = s < 0.0;
        let pick = |r: &'static str, l: &'static str| if right { r } else { l };
        let arm = b.len();
        let range = if right { [-85.0, 60.0] } else { [-60.0, 85.0] };
        let shoulder = |name, axis, armature| {
            hinge(name, axis, range)
                .damping(1.0)
                .stiffness(1.0)
                .armature(armature)
        };
        b.push(Body::child(
            pick("right_upper_arm", "left_upper_arm"),
            0,
            vec3(0.0, 0.17 * s, 0.06),
            Attach::Hinges(vec![
                shoulder(
                    pick("right_shoulder1", "left_shoulder1"),
                    vec3(2.0, -s, 1.0),
                    0.0068,
                ),
                shoulder(
                    pick("right_shoulder2", "left_shoulder2"),
                    vec3(0.0, s, 1.0),
                    0.0051,
                ),
            ]),
            vec![cap(o, vec3(0.16, 0.16 * s, -0.16), 0.04)],
        ));
        b.push(Body::child(
            pick("right_lower_arm", "left_lower_arm"),
            arm,
            vec3(0.18, 0.18 * s, -0.18),
            Attach::Hinge(
                hinge(
                    pick("right_elbow", "left_elbow"),
                    if right {
                        vec3(0.0, -1.0, 1.0)
                    } else {
                        vec3(0.0, -1.0, -1.0)
                    },
                    [-90.0, 50.0],
                )
                .damping(1.0)
                .armature(0.0028),
            ),
            vec![
                cap(
                    vec3(0.01, -0.01 * s, 0.01),
                    vec3(0.17, -0.17 * s, 0.17),
                    0.031,
                ),
                ball(vec3(0.18, -0.18 * s, 0.18), 0.04),
            ],
        ));
    }
    b
}

impl Task for HumanoidTask {
    const NAME: &'static str = "humanoid";
    // GAIL ran Humanoid for 1,501 iterations (75M steps), three times its other locomotion
    // tasks; Simple Humanoid, not in GAIL's pipeline, keeps the locomotion protocol's 25M.
    // The grid runs 15M, not 5M: in the 25M-step budget study (`docs/results.md`, the
    // humanoids' budget) GAIL reached the expert's level at 5.75-7.5M steps and stayed there
    // from 5.75-12.5M, EB-GAIL from 4.5-4.75M; 15M leaves the last fifth on the plateau. A
    // protocol setting, not the dynamics: the task and its expert are unchanged.
    const PROTOCOL: envs_core::TaskProtocol = envs_core::TaskProtocol {
        budget: 15_000_000,
        paper_budget: 75_000_000,
        ..crate::task::humanoid(5600.0)
    };
    const OBS_DIM: usize = 45;
    const EXCLUDED_QPOS: usize = 2;
    const INTEGRATION: Integration = Integration {
        prediction: 0.1,
        ..Integration::new(0.015, 1, 2)
    };
    const NOISE: ResetNoise = ResetNoise::Uniform(1e-2);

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
        RobotDesc::new(bodies(), gears.to_vec())
    }

    fn ctrl_range(act_dim: usize) -> Vec<f32> {
        vec![0.4; act_dim]
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], _qvel: &[f32]) -> (f32, bool) {
        let healthy = qpos[2] > 1.0 && qpos[2] < 2.0;
        healthy_reward(1.25 * forward_velocity, 5.0, healthy, ctrl_cost(0.1, ctrl))
    }
}
