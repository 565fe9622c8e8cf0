//! `ant`: gymnasium's `Ant-v5` on rapier (with `use_contact_forces` off, i.e. without the
//! contact-force terms of observation and reward).
//!
//! | | gymnasium `Ant-v5` | ours |
//! |---|---|---|
//! | model | `ant.xml`: sphere torso, four legs of three capsules, density 5, 0.911 kg | same dimensions and density (0.911 kg); the jointless `*_leg` bodies are welded into the torso |
//! | root | free joint | free multibody root |
//! | joints | 8 hinges, hips +-30 deg, ankles 30..70 / -70..-30 deg, damping 1, armature 1 | revolute multibody joints with those limits, implicit damping, armature on the mass-matrix diagonal |
//! | actions | 8, ctrl [-1, 1], gear 150, actuator order hip_4, ankle_4, hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3 | same order and gear |
//! | contacts | robot geoms collide with the floor only (conaffinity 0), friction 1, margin 0.01 | robot vs floor only, friction 1, no margin |
//! | time step | 0.01 s x frame skip 5 = 0.05 s (RK4) | two rapier steps of 0.025 s (torques and contacts refreshed) with 2 substeps each, speculative contacts within 0.25 m |
//! | observation (27) | qpos[2:] (z, quaternion w x y z, 8 joint angles), qvel (origin velocity, body-frame angular velocity, 8 joint velocities); contact forces excluded | same |
//! | reward | x velocity + 1 (if healthy) - 0.5 sum a^2 (- contact cost, off here) | same; x velocity is the finite difference of the torso x |
//! | termination | state not finite or torso z outside [0.2, 1.0] | same |
//! | reset | qpos0 + U(+-0.1) (quaternion included), qvel + 0.1 N(0, 1) | same, quaternion renormalised; qpos0's ankles (0, outside their ranges, which MuJoCo's soft limits then push in) are first projected onto the nearest range end (+-30 deg, legs down) |
//!
//! Deviations: the ankles start at their range ends instead of at 0 (rapier's limits are hard
//! constraints; starting outside them kicks the legs); no contact margin; semi-implicit Euler.

use crate::model::{Attach, Body, Geom, Hinge, Integration, RobotDesc, same_gear};
use crate::task::{Locomotion, ResetNoise, Task, ctrl_cost, healthy_reward};
use rapier3d::prelude::Vec3;

/// One leg: body, hip and ankle names, direction in the plane, ankle axis, ankle range (deg).
type LegSpec = (
    &'static str,
    &'static str,
    &'static str,
    [f32; 2],
    Vec3,
    [f32; 2],
);

/// The Ant task definition.
pub struct AntTask;

/// The Ant environment.
pub type Ant = Locomotion<AntTask>;

impl Task for AntTask {
    const NAME: &'static str = "ant";
    // 10M steps, not the other locomotion tasks' 5M: at 5M GAIL's and EB-GAIL's curves were
    // still rising steeply (+0.38 and +0.29 over the last 1M); from scratch both stay near the
    // random policy until about 3M steps and flatten from about 7M (`docs/lab-notes.md`, the
    // 10M-step runs of `scripts/ant-budget.sh`). A protocol setting, not the dynamics: the task
    // and its expert are unchanged.
    const PROTOCOL: envs_core::TaskProtocol = envs_core::TaskProtocol {
        budget: 10_000_000,
        ..crate::task::locomotion(1500.0)
    };
    const OBS_DIM: usize = 27;
    const EXCLUDED_QPOS: usize = 2;
    const INTEGRATION: Integration = Integration {
        prediction: 0.25,
        ..Integration::new(0.05, 2, 2)
    };
    const NOISE: ResetNoise = ResetNoise::UniformNormal(0.1);

    fn desc() -> RobotDesc {
        let capsule = |from, to| Geom::capsule(from, to, 0.08);
        let hinge = |name, axis, range| {
            Hinge::new(name, axis)
                .range_deg(range)
                .damping(1.0)
                .armature(1.0)
        };
        let mut bodies = vec![Body::root(
            "torso",
            Vec3::new(0.0, 0.0, 0.75),
            Attach::Free,
            vec![Geom::sphere(Vec3::ZERO, 0.25)],
        )];
        // (leg, hip, ankle, direction, ankle axis, ankle range) in the XML's order.
        let legs: [LegSpec; 4] = [
            (
                "front_left_leg",
                "hip_1",
                "ankle_1",
                [1.0, 1.0],
                Vec3::new(-1.0, 1.0, 0.0),
                [30.0, 70.0],
            ),
            (
                "front_right_leg",
                "hip_2",
                "ankle_2",
                [-1.0, 1.0],
                Vec3::new(1.0, 1.0, 0.0),
                [-70.0, -30.0],
            ),
            (
                "back_leg",
                "hip_3",
                "ankle_3",
                [-1.0, -1.0],
                Vec3::new(-1.0, 1.0, 0.0),
                [-70.0, -30.0],
            ),
            (
                "right_back_leg",
                "hip_4",
                "ankle_4",
                [1.0, -1.0],
                Vec3::new(1.0, 1.0, 0.0),
                [30.0, 70.0],
            ),
        ];
        for (leg, hip, ankle, [sx, sy], ankle_axis, ankle_range) in legs {
            let d = Vec3::new(sx, sy, 0.0);
            let base = bodies.len();
            bodies.push(Body::child(
                leg,
                0,
                Vec3::ZERO,
                Attach::Weld,
                vec![capsule(Vec3::ZERO, d * 0.2)],
            ));
            bodies.push(Body::child(
                hip,
                base,
                d * 0.2,
                Attach::Hinge(hinge(hip, Vec3::Z, [-30.0, 30.0])),
                vec![capsule(Vec3::ZERO, d * 0.2)],
            ));
            bodies.push(Body::child(
                ankle,
                base + 1,
                d * 0.2,
                Attach::Hinge(hinge(ankle, ankle_axis, ankle_range)),
                vec![capsule(Vec3::ZERO, d * 0.4)],
            ));
        }
        let actuators = [
            "hip_4", "ankle_4", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3",
        ];
        RobotDesc {
            density: 5.0,
            ..RobotDesc::new(bodies, same_gear(&actuators, 150.0))
        }
    }

    fn reward(forward_velocity: f32, ctrl: &[f32], qpos: &[f32], qvel: &[f32]) -> (f32, bool) {
        let finite = qpos.iter().chain(qvel).all(|x| x.is_finite());
        let healthy = finite && (0.2..=1.0).contains(&qpos[2]);
        healthy_reward(forward_velocity, 1.0, healthy, ctrl_cost(0.5, ctrl))
    }
}
