//! `simple-humanoid`: rllab's `SimpleHumanoidEnv` model (`simple_humanoid.xml`) with the
//! project's humanoid reward and termination (`docs/tasks.md`) and an observation in the spirit
//! of gymnasium v5.
//!
//! | | rllab `SimpleHumanoidEnv` | ours |
//! |---|---|---|
//! | model | `simple_humanoid.xml`: torso + welded pelvis, two legs (hip x, hip y, knee; the feet are jointless), two arms (two shoulder hinges, no elbow), explicit `<inertial>`s, 39.89 kg | same dimensions and the same explicit masses, centres of mass and principal inertias (the feet, without `<inertial>`, from their sphere at density 1000) |
//! | root | free joint, torso at z 1.4 | free multibody root |
//! | joints | 10 hinges with ranges, stiffness about 0, damping 1, armature 1 | revolute multibody joints; the two hinges of a hip or shoulder form a chain through virtual bodies of 1e-4 kg, composing them as MuJoCo does |
//! | actions | 10 motors, gear 1, ctrl +-100 (legs), +-20 (arms) | actions [-1, 1] mapped onto those ranges |
//! | contacts | robot geoms with the floor only (conaffinity 0), friction 1, margin 0.1 | robot vs floor only, friction 1, no margin |
//! | time step | 0.01 s, frame skip 1 (RK4) | one rapier step of 0.01 s, 1 substep, speculative contacts within 0.1 m |
//! | observation | qpos, qvel, clip(cfrc_ext, -1, 1), torso centre of mass | qpos[2:] (15: torso z, quaternion w x y z, 10 joint angles), qvel (16): 31, as gymnasium v5's humanoid without its extra blocks |
//! | reward | x velocity of the torso + 0.2 - 5e-4 sum (ctrl / range)^2 - impact and lateral-velocity costs | docs/tasks.md: 1.25 x velocity of the torso (finite difference) + 5 (if healthy) - 0.1 sum a^2, with `a = ctrl / range` in [-1, 1] (rllab's control cost is in these normalised units; in raw units of +-100 the term would be 10^4 times the reward scale) |
//! | termination | torso z below 0.8 or above 2.0 | docs/tasks.md: torso z outside (1.0, 2.0) |
//! | reset | qpos0 + N(0, 0.01), qvel + N(0, 0.1) | gymnasium v5 humanoid's: qpos0 + U(+-0.01), qvel U(+-0.01); the knees' qpos0 (0, outside their ranges) projected onto -2 deg |
//!
//! Deviations besides the task definition of `docs/tasks.md`: no contact margin; the pelvis's
//! tiny rotation (quat 0.999998 0 -0.002 0) is dropped.

// Numbers are the XML's, digit for digit, even where they approximate pi/4 or 1/sqrt(2).
#![allow(clippy::approx_constant)]

use crate::model::{Attach, Body, Geom, Hinge, Inertial, Integration, RobotDesc};
use crate::task::{Locomotion, ResetNoise, Task, healthy_reward};
use rapier3d::glamx::vec3;
use rapier3d::prelude::{Rotation, Vec3};

/// The Simple Humanoid task definition.
pub struct SimpleHumanoidTask;

/// The Simple Humanoid environment.
pub type SimpleHumanoid = Locomotion<SimpleHumanoidTask>;

/// MuJoCo quaternion (w, x, y, z).
fn q(w: f32, x: f32, y: f32, z: f32) -> Rotation {
    Rotation::from_xyzw(x, y, z, w).normalize()
}

/// A capsule of `size="radius half"` at `pos`, oriented by `quat` from the z axis.
fn cap(pos: Vec3, quat: Rotation, radius: f32, half: f32) -> Geom {
    Geom::capsule_at(pos, quat * Vec3::Z, radius, half)
}

/// An `<inertial pos quat mass diaginertia>`.
fn inertial(pos: Vec3, quat: Rotation, mass: f32, diag: Vec3) -> Inertial {
    Inertial {
        pos,
        quat,
        mass,
        diag,
    }
}

/// A hinge with the model's default damping 1 and armature 1; `range` in radians.
fn j(name: &'static str, axis: Vec3, range: [f32; 2], stiffness: f32) -> Hinge {
    Hinge::new(name, axis)
        .range(range)
        .damping(1.0)
        .armature(1.0)
        .stiffness(stiffness)
}

fn bodies() -> Vec<Body> {
    let o = Vec3::ZERO;
    let id = Rotation::IDENTITY;
    let ball = Geom::sphere;
    // quat="0.707107 0.707107 0 0": capsules along y.
    let along_y = q(0.707107, 0.707107, 0.0, 0.0);
    let mut b = vec![
        Body::root(
            "torso",
            vec3(0.0, 0.0, 1.4),
            Attach::Free,
            vec![
                cap(o, along_y, 0.07, 0.07),
                ball(vec3(0.0, 0.0, 0.19), 0.09),
                cap(vec3(0.0, 0.0, -0.12), along_y, 0.06, 0.06),
            ],
        )
        .with_inertial(inertial(
            vec3(0.0, 0.0, 0.0403624),
            id,
            8.32208,
            vec3(0.159056, 0.147471, 0.0330627),
        )),
        Body::child(
            "pelvis",
            0,
            vec3(0.0, 0.0, -0.425),
            Attach::Weld,
            vec![
                cap(vec3(0.0, 0.0, 0.15), along_y, 0.06, 0.06),
                cap(vec3(-0.02, 0.0, 0.0), along_y, 0.09, 0.07),
            ],
        )
        .with_inertial(inertial(
            vec3(-0.0148387, 0.0, 0.0387097),
            q(0.997805, 0.0, 0.0662273, 0.0),
            7.88854,
            vec3(0.0795697, 0.0619562, 0.0449816),
        )),
    ];
    for s in [-1.0f32, 1.0] {
        let right = s < 0.0;
        let pick = |r: &'static str, l: &'static str| if right { r } else { l };
        let thigh = b.len();
        let thigh_quat = q(0.999892, -0.0147011 * s, 0.0, 0.0);
        b.push(
            Body::child(
                pick("right_thigh", "left_thigh"),
                1,
                vec3(0.0, 0.1 * s, -0.04),
                Attach::Hinges(vec![
                    j(
                        pick("right_hip1", "left_hip1"),
                        vec3(-s, 0.0, 0.0),
                        [-0.15, 0.0872665],
                        10.0,
                    ),
                    j(
                        pick("right_hip3", "left_hip3"),
                        Vec3::Y,
                        [-1.91986, 0.174533],
                        20.0,
                    ),
                ]),
                vec![cap(
                    vec3(0.0, -0.005 * s, -0.17),
                    thigh_quat,
                    0.065,
                    0.170074,
                )],
            )
            .with_inertial(inertial(
                vec3(0.0, -0.005 * s, -0.17),
                thigh_quat,
                5.37761,
                vec3(0.0792387, 0.0792387, 0.0113602),
            )),
        );
        b.push(
            Body::child(
                pick("right_shin", "left_shin"),
                thigh,
                vec3(0.0, -0.01 * s, -0.403),
                Attach::Hinge(
                    j(
                        pick("right_knee", "left_knee"),
                        vec3(0.0, -1.0, 0.0),
                        [-1.3, -0.0349066],
                        0.0,
                    )
                    .at(vec3(0.0, 0.0, 0.05)),
                ),
                vec![cap(vec3(0.0, 0.0, -0.181), id, 0.049, 0.181)],
            )
            .with_inertial(inertial(
                vec3(0.0, 0.0, -0.181),
                id,
                3.10016,
                vec3(0.045501, 0.045501, 0.00372174),
            )),
        );
        b.push(Body::child(
            pick("right_foot", "left_foot"),
            thigh + 1,
            vec3(0.0, 0.0, -0.45),
            Attach::Weld,
            vec![ball(vec3(0.0, 0.0, 0.1), 0.075)],
        ));
    }
    for s in [-1.0f32, 1.0] {
        let right = s < 0.0;
        let pick = |r: &'static str, l: &'static str| if right { r } else { l };
        let arm_quat = q(0.888074, 0.325058 * s, -0.325058, 0.0);
        b.push(
            Body::child(
                pick("right_upper_arm", "left_upper_arm"),
                0,
                vec3(0.0, 0.17 * s, 0.06),
                Attach::Hinges(vec![
                    j(
                        pick("right_shoulder1", "left_shoulder1"),
                        vec3(0.0, 0.707107 * s, 0.707107),
                        [-1.0472, 0.785398],
                        1.0,
                    ),
                    j(
                        pick("right_shoulder2", "left_shoulder2"),
                        vec3(0.816497, -0.408248 * s, 0.408248),
                        [-0.785398, 0.785398],
                        1.0,
                    ),
                ]),
                vec![cap(vec3(0.08, 0.08 * s, -0.08), arm_quat, 0.04, 0.2)],
            )
            .with_inertial(inertial(
                vec3(0.08, 0.08 * s, -0.08),
                arm_quat,
                1.59406,
                vec3(0.0139972, 0.0139972, 0.00127525),
            )),
        );
    }
    b
}

impl Task for SimpleHumanoidTask {
    const NAME: &'static str = "simple-humanoid";
    // 15M steps, not 5M: in the 25M-step budget study (`docs/results.md`, the humanoids'
    // budget) GAIL stayed near 0.13 until 7-9M steps and then reached the expert's level,
    // EB-GAIL from 4M; both stay flat after 10M, so 15M leaves the last fifth on the plateau. A
    // protocol setting, not the dynamics: the task and its expert are unchanged.
    const PROTOCOL: envs_core::TaskProtocol = envs_core::TaskProtocol {
        budget: 15_000_000,
        ..crate::task::humanoid(5600.0)
    };
    const OBS_DIM: usize = 31;
    const EXCLUDED_QPOS: usize = 2;
    const INTEGRATION: Integration = Integration {
        prediction: 0.1,
        ..Integration::new(0.01, 1, 1)
    };
    const NOISE: ResetNoise = ResetNoise::Uniform(1e-2);

    fn desc() -> RobotDesc {
        RobotDesc::new(
            bodies(),
            vec![
                ("right_hip1", 1.0),
                ("right_hip3", 1.0),
                ("right_knee", 1.0),
                ("left_hip1", 1.0),
                ("left_hip3", 1.0),
                ("left_knee", 1.0),
                ("right_shoulder1", 1.0),
                ("right_shoulder2", 1.0),
                ("left_shoulder1", 1.0),
                ("left_shoulder2", 1.0),
            ],
        )
    }

    fn ctrl_range(act_dim: usize) -> Vec<f32> {
        assert_eq!(act_dim, 10);
        let mut r = vec![100.0; 6];
        r.extend([20.0; 4]);
        r
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], _qvel: &[f32]) -> (f32, bool) {
        let healthy = qpos[2] > 1.0 && qpos[2] < 2.0;
        // Normalised actions (ctrl / range), as rllab's control cost.
        let ctrl_cost = 0.1
            * ctrl
                .iter()
                .zip(Self::ctrl_range(ctrl.len()))
                .map(|(c, r)| (c / r) * (c / r))
                .sum::<f32>();
        healthy_reward(1.25 * forward_velocity, 5.0, healthy, ctrl_cost)
    }
}
