//! The six Gymnasium v5 locomotion tasks, each as Gymnasium 1.4.0 defines it (model file, frame
//! skip, observation, reward, termination and reset noise), written out as one [`Definition`]
//! apiece. Sums follow NumPy's pairwise order ([`numpy_sum`]) so that rewards agree with
//! Gymnasium's to the bit.

use envs_core::{ExpertCriterion, TaskProtocol};

use crate::sim::Sim;

/// One task: what Gymnasium's `*_v5.py` sets, read off its constructor defaults.
pub struct Definition {
    /// Registry name, `hopper-mujoco`.
    pub name: &'static str,
    /// Gymnasium's id of the same task, `Hopper-v5`.
    pub gymnasium_id: &'static str,
    /// The rapier task of the same robot, whose protocol this one shares.
    pub twin: &'static str,
    /// The model file in Gymnasium's assets.
    pub model_file: &'static str,
    /// Its MJCF text, compiled into the crate by `build.rs`.
    pub xml: &'static str,
    /// MuJoCo steps per control step.
    pub frame_skip: usize,
    /// Reset noise around `qpos0` and zero velocity.
    pub noise: Noise,
    /// What the forward velocity is the finite difference of.
    pub progress: Progress,
    /// The observation's layout.
    pub observation: Observation,
    /// Reward and termination after a control step, from the state, the forward velocity and
    /// the control applied.
    pub reward: fn(&Sim, f64, &[f64]) -> (f64, bool),
    /// The mean return an expert must reach ([`ExpertCriterion::Walks`]): below GAIL's MuJoCo
    /// experts (Hopper 3,571, Walker 6,717, Half-Cheetah 4,463, Ant 4,228), well above what a
    /// robot that stands or shuffles collects (the alive bonus alone is 1,000 on Hopper, Walker
    /// and Ant, 5,000 on Humanoid; Half-Cheetah has none, and 1,500 is a run of about 1.6 m/s).
    pub expert_return: f64,
}

/// Gymnasium's `reset_model` noise.
#[derive(Clone, Copy, Debug)]
pub enum Noise {
    /// `qpos0 + U(-s, s)`, `U(-s, s)` velocities (Swimmer, Hopper, Walker, Humanoid).
    Uniform(f64),
    /// `qpos0 + U(-s, s)`, `s * N(0, 1)` velocities (Half-Cheetah, Ant).
    UniformNormal(f64),
}

/// The position whose change over a control step, divided by its duration, is rewarded.
#[derive(Clone, Copy, Debug)]
pub enum Progress {
    /// `qpos[0]`, the root's slide along x.
    RootX,
    /// The x of body `i`'s frame (`data.body(i).xpos`; Ant's torso, body 1).
    BodyX(usize),
    /// The x of the centre of mass of all bodies (Humanoid's `mass_center`).
    MassCentreX,
}

/// `qpos` without its first `skip_qpos` entries, `qvel` (clipped if `clip_qvel`), then the
/// extra blocks in order.
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    /// Leading positions left out (`exclude_current_positions_from_observation`).
    pub skip_qpos: usize,
    /// Velocities clipped to +-this (Hopper and Walker: 10).
    pub clip_qvel: Option<f64>,
    /// Blocks after the velocities.
    pub extras: &'static [Extra],
}

/// A block of the observation beyond positions and velocities.
#[derive(Clone, Copy, Debug)]
pub enum Extra {
    /// `cinert[1:]`, every body but the world.
    Cinert,
    /// `cvel[1:]`.
    Cvel,
    /// `qfrc_actuator[6:]`, the free root's six entries left out.
    QfrcActuatorJoints,
    /// `cfrc_ext[1:]`, clipped to +-this if given.
    CfrcExt(Option<f64>),
}

impl Observation {
    /// Writes the observation of the current state.
    pub fn write(&self, sim: &Sim, out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(&sim.qpos()[self.skip_qpos..]);
        match self.clip_qvel {
            Some(c) => out.extend(sim.qvel().iter().map(|v| v.clamp(-c, c))),
            None => out.extend_from_slice(sim.qvel()),
        }
        for extra in self.extras {
            match *extra {
                Extra::Cinert => out.extend_from_slice(&sim.cinert()[10..]),
                Extra::Cvel => out.extend_from_slice(&sim.cvel()[6..]),
                Extra::QfrcActuatorJoints => out.extend_from_slice(&sim.qfrc_actuator()[6..]),
                Extra::CfrcExt(None) => out.extend_from_slice(&sim.cfrc_ext()[6..]),
                Extra::CfrcExt(Some(c)) => {
                    out.extend(sim.cfrc_ext()[6..].iter().map(|f| f.clamp(-c, c)))
                }
            }
        }
    }
}

impl Progress {
    /// The tracked x position in the current state.
    pub fn x(&self, sim: &Sim) -> f64 {
        match *self {
            Self::RootX => sim.qpos()[0],
            Self::BodyX(body) => sim.xpos()[3 * body],
            Self::MassCentreX => {
                let mass = sim.body_mass();
                // einsum("b,bj->j") accumulates in body order.
                let moment = mass
                    .iter()
                    .zip(sim.xipos().chunks_exact(3))
                    .fold(0.0, |sum, (m, p)| sum + m * p[0]);
                moment / numpy_sum(mass.iter().copied())
            }
        }
    }
}

/// `np.sum` of a float64 array: NumPy's pairwise summation (eight running sums in blocks of up
/// to 128 values, halves above), whose rounding a plain left-to-right sum does not reproduce.
/// A block is summed as the values stream by, with no buffer (it runs in every step's reward:
/// no task sums more than 84 values); a longer array is gathered once and halved.
pub fn numpy_sum(values: impl ExactSizeIterator<Item = f64>) -> f64 {
    if values.len() <= BLOCK {
        block_sum(values)
    } else {
        halves_sum(&values.collect::<Vec<_>>())
    }
}

/// NumPy's `PW_BLOCKSIZE`.
const BLOCK: usize = 128;

fn block_sum(mut values: impl ExactSizeIterator<Item = f64>) -> f64 {
    let n = values.len();
    if n < 8 {
        return values.fold(0.0, |sum, x| sum + x);
    }
    let mut r = [0.0; 8];
    for (r, x) in r.iter_mut().zip(values.by_ref()) {
        *r = x;
    }
    for i in 8..n - n % 8 {
        r[i % 8] += values.next().expect("n values");
    }
    let tree = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    values.fold(tree, |sum, x| sum + x)
}

fn halves_sum(a: &[f64]) -> f64 {
    if a.len() <= BLOCK {
        return block_sum(a.iter().copied());
    }
    let half = a.len() / 2;
    let half = half - half % 8;
    halves_sum(&a[..half]) + halves_sum(&a[half..])
}

/// `weight * np.sum(np.square(ctrl))`.
fn ctrl_cost(weight: f64, ctrl: &[f64]) -> f64 {
    weight * numpy_sum(ctrl.iter().map(|c| c * c))
}

/// Hopper-v5's `is_healthy`: `qpos[2:]` and `qvel` inside (-100, 100), torso height above 0.7,
/// pitch inside (-0.2, 0.2).
fn hopper(sim: &Sim, x_velocity: f64, ctrl: &[f64]) -> (f64, bool) {
    let (qpos, qvel) = (sim.qpos(), sim.qvel());
    let state_ok = qpos[2..]
        .iter()
        .chain(qvel)
        .all(|&x| -100.0 < x && x < 100.0);
    let healthy =
        state_ok && 0.7 < qpos[1] && qpos[1] < f64::INFINITY && -0.2 < qpos[2] && qpos[2] < 0.2;
    alive_reward(x_velocity, 1.0, healthy, ctrl_cost(1e-3, ctrl))
}

/// Walker2d-v5's: torso height in (0.8, 2), pitch in (-1, 1).
fn walker(sim: &Sim, x_velocity: f64, ctrl: &[f64]) -> (f64, bool) {
    let q = sim.qpos();
    let healthy = 0.8 < q[1] && q[1] < 2.0 && -1.0 < q[2] && q[2] < 1.0;
    alive_reward(x_velocity, 1.0, healthy, ctrl_cost(1e-3, ctrl))
}

fn half_cheetah(_: &Sim, x_velocity: f64, ctrl: &[f64]) -> (f64, bool) {
    (x_velocity - ctrl_cost(0.1, ctrl), false)
}

fn swimmer(_: &Sim, x_velocity: f64, ctrl: &[f64]) -> (f64, bool) {
    (x_velocity - ctrl_cost(1e-4, ctrl), false)
}

/// Ant-v5's: a finite state with torso height in [0.2, 1]; contact cost on the contact forces
/// clipped to +-1.
fn ant(sim: &Sim, x_velocity: f64, ctrl: &[f64]) -> (f64, bool) {
    let (qpos, qvel) = (sim.qpos(), sim.qvel());
    let finite = qpos.iter().chain(qvel).all(|x| x.is_finite());
    let healthy = finite && 0.2 <= qpos[2] && qpos[2] <= 1.0;
    let contact = 5e-4
        * numpy_sum(
            sim.cfrc_ext()
                .iter()
                .map(|f| f.clamp(-1.0, 1.0))
                .map(|f| f * f),
        );
    alive_reward(x_velocity, 1.0, healthy, ctrl_cost(0.5, ctrl) + contact)
}

/// Humanoid-v5's: torso height in (1, 2); contact cost on the raw contact forces, capped at
/// 10; control cost on `data.ctrl`.
fn humanoid(sim: &Sim, x_velocity: f64, _: &[f64]) -> (f64, bool) {
    let z = sim.qpos()[2];
    let healthy = 1.0 < z && z < 2.0;
    let contact = (5e-7 * numpy_sum(sim.cfrc_ext().iter().map(|f| f * f))).min(10.0);
    let costs = ctrl_cost(0.1, sim.ctrl()) + contact;
    alive_reward(1.25 * x_velocity, 5.0, healthy, costs)
}

/// `(forward + healthy_reward * healthy) - costs`, in Gymnasium's order of operations, and the
/// end of the episode when unhealthy.
fn alive_reward(forward: f64, bonus: f64, healthy: bool, costs: f64) -> (f64, bool) {
    let survive = if healthy { bonus } else { 0.0 };
    ((forward + survive) - costs, !healthy)
}

macro_rules! model {
    ($file:literal) => {
        include_str!(concat!(env!("OUT_DIR"), "/", $file))
    };
}

/// Every task, in the rapier tasks' order.
pub const DEFINITIONS: [Definition; 6] = [
    Definition {
        name: "swimmer-mujoco",
        gymnasium_id: "Swimmer-v5",
        twin: "swimmer",
        model_file: "swimmer.xml",
        xml: model!("swimmer.xml"),
        frame_skip: 4,
        noise: Noise::Uniform(0.1),
        progress: Progress::RootX,
        observation: Observation {
            skip_qpos: 2,
            clip_qvel: None,
            extras: &[],
        },
        reward: swimmer,
        expert_return: 100.0,
    },
    Definition {
        name: "hopper-mujoco",
        gymnasium_id: "Hopper-v5",
        twin: "hopper",
        model_file: "hopper.xml",
        xml: model!("hopper.xml"),
        frame_skip: 4,
        noise: Noise::Uniform(5e-3),
        progress: Progress::RootX,
        observation: Observation {
            skip_qpos: 1,
            clip_qvel: Some(10.0),
            extras: &[],
        },
        reward: hopper,
        expert_return: 2500.0,
    },
    Definition {
        name: "walker-mujoco",
        gymnasium_id: "Walker2d-v5",
        twin: "walker",
        model_file: "walker2d_v5.xml",
        xml: model!("walker2d_v5.xml"),
        frame_skip: 4,
        noise: Noise::Uniform(5e-3),
        progress: Progress::RootX,
        observation: Observation {
            skip_qpos: 1,
            clip_qvel: Some(10.0),
            extras: &[],
        },
        reward: walker,
        expert_return: 3000.0,
    },
    Definition {
        name: "half-cheetah-mujoco",
        gymnasium_id: "HalfCheetah-v5",
        twin: "half-cheetah",
        model_file: "half_cheetah.xml",
        xml: model!("half_cheetah.xml"),
        frame_skip: 5,
        noise: Noise::UniformNormal(0.1),
        progress: Progress::RootX,
        observation: Observation {
            skip_qpos: 1,
            clip_qvel: None,
            extras: &[],
        },
        reward: half_cheetah,
        expert_return: 1500.0,
    },
    Definition {
        name: "ant-mujoco",
        gymnasium_id: "Ant-v5",
        twin: "ant",
        model_file: "ant.xml",
        xml: model!("ant.xml"),
        frame_skip: 5,
        noise: Noise::UniformNormal(0.1),
        progress: Progress::BodyX(1),
        observation: Observation {
            skip_qpos: 2,
            clip_qvel: None,
            extras: &[Extra::CfrcExt(Some(1.0))],
        },
        reward: ant,
        expert_return: 2500.0,
    },
    Definition {
        name: "humanoid-mujoco",
        gymnasium_id: "Humanoid-v5",
        twin: "humanoid",
        model_file: "humanoid.xml",
        xml: model!("humanoid.xml"),
        frame_skip: 5,
        noise: Noise::Uniform(1e-2),
        progress: Progress::MassCentreX,
        observation: Observation {
            skip_qpos: 2,
            clip_qvel: None,
            extras: &[
                Extra::Cinert,
                Extra::Cvel,
                Extra::QfrcActuatorJoints,
                Extra::CfrcExt(None),
            ],
        },
        reward: humanoid,
        expert_return: 5600.0,
    },
];

/// The protocol of the task: its rapier twin's (dataset sizes, budget, demonstration step,
/// starting policy), so that a panel on MuJoCo is read as the rapier one beside it, but for the
/// expert's return, which is the MuJoCo robot's own.
pub fn protocol(definition: &Definition) -> TaskProtocol {
    let twin = envs_locomotion::protocol(definition.twin).expect("every twin is a rapier task");
    let full_horizon = match twin.expert {
        ExpertCriterion::Walks { full_horizon, .. } => full_horizon,
        other => unreachable!("a locomotion task's criterion is Walks, not {other:?}"),
    };
    TaskProtocol {
        expert: ExpertCriterion::Walks {
            full_horizon,
            min_mean_return: definition.expert_return,
        },
        ..twin
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// NumPy's sums of one large value and many ones (printed by `np.sum` of NumPy 2.4.6): a
    /// left-to-right sum loses every one (1e16 + 1 rounds back to 1e16); the pairwise order
    /// keeps the ones summed among themselves, block by block.
    #[test]
    fn sums_round_as_numpys_pairwise_summation() {
        let ones = |n: usize| {
            let mut v = vec![1.0; n + 1];
            v[0] = 1e16;
            v
        };
        let sum = |v: Vec<f64>| numpy_sum(v.iter().copied());
        assert_eq!(sum(ones(7)), 1.0000000000000006e16);
        assert_eq!(sum(ones(20)), 1.0000000000000016e16);
        assert_eq!(sum(ones(300)), 1.0000000000000292e16);
        assert_eq!(ones(7).iter().fold(0.0, |s, x| s + x), 1e16);
        assert_eq!(sum(Vec::new()), 0.0);
    }
}
