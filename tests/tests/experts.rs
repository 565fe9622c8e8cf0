//! The committed experts load, match their task, and reproduce their recorded returns.

use std::path::PathBuf;

use envs::Env;
use imitation::{ActionMode, Expert, evaluate};

fn experts_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../experts")
}

/// Episodes re-run per expert: the first seeds of its recorded 50-episode evaluation.
const EPISODES: usize = 5;

#[test]
fn committed_experts_load_and_reproduce_their_recorded_returns() {
    let mut checked = Vec::new();
    for task in envs::task_names() {
        let dir = experts_dir().join(task);
        if !Expert::is_present(&dir) {
            continue;
        }
        let spec = envs::make(task).unwrap().spec().clone();
        let expert = Expert::load(&dir, &spec).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            expert.meta.solved,
            "{task}: committed expert does not meet its criterion"
        );
        assert_eq!(expert.demos.obs_dim, spec.obs_dim);
        let stored = expert.demos.num_episodes();
        let wanted = if spec.family == envs::TaskFamily::Basic {
            10
        } else {
            25
        };
        assert_eq!(
            stored, wanted,
            "{task}: demonstrations hold {stored} trajectories"
        );

        let first_seed = expert.meta.expert.first_seed;
        let eval = evaluate(
            &expert.snapshot,
            || envs::make(task).unwrap(),
            EPISODES,
            first_seed,
            ActionMode::Deterministic,
        )
        .unwrap();
        let recorded = &expert.meta.expert.returns[..EPISODES];
        let scale = expert.meta.expert.mean.abs().max(1.0);
        for (i, (&now, &then)) in eval.returns.iter().zip(recorded).enumerate() {
            // Bitwise on the machine that recorded them; the tolerance only allows for another
            // CPU's floating-point paths in faer's kernels.
            assert!(
                (now - then).abs() <= 0.02 * scale,
                "{task}: episode {i} returned {now}, the recorded evaluation {then}"
            );
        }
        checked.push(task);
    }
    assert!(
        checked.contains(&"cartpole"),
        "the cart-pole expert must be committed (checked: {checked:?})"
    );
}

/// What one episode of a locomotion expert did to its body.
#[derive(Debug, Default)]
struct Gait {
    steps: usize,
    /// Forward distance of the root over the episode / its duration (m/s).
    speed: f32,
    /// Lowest point any geom reached (m; the floor is at 0).
    lowest: f32,
    /// Largest linear speed of any body at any step (m/s).
    fastest_body: f32,
    /// Work done by the actuators over the episode (J).
    actuator_work: f64,
    /// Planar robots: the torso's pitch (qpos[2]) range over the episode, radians.
    pitch: Option<(f32, f32)>,
    /// Largest excess of the mechanical energy gained since the start over the actuators'
    /// work since the start, at any step (J): energy the simulation created.
    energy_excess: f64,
}

/// A raw locomotion task that measures its robot after every step; wrapped in `Checked` (the
/// clipping and time limit every learner's environment has).
struct Audited<T: envs_locomotion::task::Task> {
    inner: envs_locomotion::Locomotion<T>,
    /// The robot's actuators: (index of the hinge angle in `qpos`, gear).
    actuators: Vec<(usize, f32)>,
    q_before: Vec<f32>,
    start_x: f32,
    start_energy: f64,
    gait: Gait,
}

impl<T: envs_locomotion::task::Task> Audited<T> {
    fn new() -> Self {
        let inner = envs_locomotion::Locomotion::<T>::new();
        Self {
            actuators: inner.robot().actuator_coordinates(),
            inner,
            q_before: Vec::new(),
            start_x: 0.0,
            start_energy: 0.0,
            gait: Gait::default(),
        }
    }
}

impl<T: envs_locomotion::task::Task> envs_core::Env for Audited<T> {
    fn spec(&self) -> &envs_core::EnvSpec {
        self.inner.spec()
    }
    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        self.inner.reset(seed, obs);
        self.start_x = self.inner.qpos()[0];
        self.start_energy = self.inner.robot().mechanical_energy();
        // A planar root has as many positions as velocities (x, z, pitch); a free root has a
        // quaternion, one position more.
        let planar = self.inner.qpos().len() == self.inner.qvel().len();
        self.gait = Gait {
            lowest: f32::INFINITY,
            pitch: planar.then_some((f32::INFINITY, f32::NEG_INFINITY)),
            ..Gait::default()
        };
    }
    fn step(
        &mut self,
        action: &[f32],
        obs: &mut [f32],
    ) -> Result<envs_core::Step, envs_core::EnvError> {
        self.q_before.clear();
        self.q_before.extend_from_slice(self.inner.qpos());
        let step = self.inner.step(action, obs)?;
        let (robot, qpos) = (self.inner.robot(), self.inner.qpos());
        let g = &mut self.gait;
        for (&(i, gear), &u) in self.actuators.iter().zip(self.inner.ctrl()) {
            g.actuator_work += f64::from(gear * u * (qpos[i] - self.q_before[i]));
        }
        let gained = robot.mechanical_energy() - self.start_energy;
        g.energy_excess = g.energy_excess.max(gained - g.actuator_work);
        if let Some((lo, hi)) = &mut g.pitch {
            (*lo, *hi) = (lo.min(qpos[2]), hi.max(qpos[2]));
        }
        g.steps += 1;
        g.lowest = g.lowest.min(robot.lowest_point());
        g.fastest_body = g.fastest_body.max(robot.max_speeds().0);
        g.speed = (qpos[0] - self.start_x) / (g.steps as f32 * self.inner.spec().control_dt);
        Ok(step)
    }
}

fn gait_of<T: envs_locomotion::task::Task>(task: &str, episodes: usize) -> Option<Vec<Gait>> {
    let dir = experts_dir().join(task);
    if !Expert::is_present(&dir) {
        return None;
    }
    let spec = envs::make(task).unwrap().spec().clone();
    let expert = Expert::load(&dir, &spec).unwrap_or_else(|e| panic!("{e}"));
    let mut gaits = Vec::new();
    for i in 0..episodes as u64 {
        let mut env = envs_core::Checked::new(Audited::<T>::new());
        imitation::run_episode(
            &expert.snapshot,
            &mut env,
            expert.meta.expert.first_seed + i,
            ActionMode::Deterministic,
            |_, _, _| {},
        )
        .unwrap();
        gaits.push(std::mem::take(&mut env.inner_mut().gait));
    }
    Some(gaits)
}

/// The committed locomotion experts move forward on energy their actuators supplied: at no step
/// of an episode has the robot's mechanical energy grown by more than the actuators' work
/// since the start (contacts, friction and damping only dissipate; a gait that fed on energy
/// the contact solver made up would fail this). And no geom sinks deeper than 8 cm, the
/// Ant's leg radius (under the Ant's 150 N m per kilogram a foot digs in by most of its
/// radius for a step; see the envs-locomotion tests), no body moves faster than 40 m/s (a
/// blow-up reaches hundreds; the Half-Cheetah's fastest foot moves at 28), and the robot makes forward progress. Prints each gait for the docs
/// (`cargo test -p e2e-tests locomotion -- --nocapture`).
#[test]
fn locomotion_experts_move_forward_without_exploiting_the_physics() {
    use envs_locomotion::{
        ant::AntTask, half_cheetah::HalfCheetahTask, hopper::HopperTask, humanoid::HumanoidTask,
        simple_humanoid::SimpleHumanoidTask, swimmer::SwimmerTask, walker::WalkerTask,
    };
    let audits = [
        ("hopper", gait_of::<HopperTask>("hopper", 2)),
        ("walker", gait_of::<WalkerTask>("walker", 2)),
        (
            "half-cheetah",
            gait_of::<HalfCheetahTask>("half-cheetah", 2),
        ),
        ("ant", gait_of::<AntTask>("ant", 2)),
        ("swimmer", gait_of::<SwimmerTask>("swimmer", 2)),
        (
            "simple-humanoid",
            gait_of::<SimpleHumanoidTask>("simple-humanoid", 2),
        ),
        ("humanoid", gait_of::<HumanoidTask>("humanoid", 2)),
    ];
    for (task, gaits) in audits {
        let Some(gaits) = gaits else { continue };
        for g in gaits {
            println!("{task}: {g:?}");
            // The swimmer has no floor: it swims in the plane z = 0.
            if task != "swimmer" {
                assert!(g.lowest > -0.08, "{task}: a geom sank to {} m", g.lowest);
            }
            assert!(
                g.fastest_body < 40.0,
                "{task}: a body reached {} m/s",
                g.fastest_body
            );
            assert!(g.speed > 0.2, "{task}: forward speed {} m/s", g.speed);
            assert!(
                g.energy_excess < 0.01 * g.actuator_work.abs().max(100.0),
                "{task}: the simulation created {} J (actuators did {} J)",
                g.energy_excess,
                g.actuator_work
            );
        }
    }
}
