//! The committed experts load, match their task, and reproduce their recorded returns.

use std::path::PathBuf;

use envs::Env;
use imitation::{Expert, evaluate};
use nn::ActionMode;
use testkit::same_float_paths_as_the_recording;

fn experts_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../experts")
}

/// Episodes re-run per expert: the first seeds of its recorded 50-episode evaluation.
const EPISODES: usize = 5;

/// The episodes whose return is not bitwise the recorded one: `(episode, now, then)`.
fn mismatches(now: &[f64], recorded: &[f64]) -> Vec<(usize, f64, f64)> {
    now.iter()
        .zip(recorded)
        .enumerate()
        .filter(|(_, (a, b))| a.to_bits() != b.to_bits())
        .map(|(i, (&a, &b))| (i, a, b))
        .collect()
}

fn evaluate_expert(expert: &Expert, snapshot: &imitation::PolicySnapshot, task: &str) -> Vec<f64> {
    evaluate(
        snapshot,
        || envs::make(task).unwrap(),
        EPISODES,
        expert.meta.expert.first_seed,
        ActionMode::Deterministic,
    )
    .unwrap()
    .returns
}

/// Every committed expert reproduces the first episodes of its recorded evaluation bit for bit
/// (where this CPU takes the recording's floating-point paths). Nothing looser discriminates:
/// measured, the cart-pole expert with every weight scaled by `1 +- 1e-2` changes its returns
/// by at most 3e-4 of 5,000 (a relative tolerance of 1e-7 would pass it), while a change of
/// `1 +- 1e-7`, the size of a rounding difference, moves a Hopper or Walker return by 13-26%
/// (the gait is chaotic). So elsewhere the check falls back to "still an expert": each return
/// within 3 standard deviations of the recorded mean (at least 1% of it).
#[test]
fn committed_experts_load_and_reproduce_their_recorded_returns() {
    let bitwise = same_float_paths_as_the_recording();
    if !bitwise {
        eprintln!(
            "this CPU lacks AVX2 or FMA: returns are checked against the recorded spread, not bit \
             for bit"
        );
    }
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

        let now = evaluate_expert(&expert, &expert.snapshot, task);
        let recorded = &expert.meta.expert.returns[..EPISODES];
        if bitwise {
            let wrong = mismatches(&now, recorded);
            assert!(
                wrong.is_empty(),
                "{task}: (episode, return now, recorded return) {wrong:?}: the policy, the task \
                 or the evaluation changed (or the C library did: then re-record the experts)"
            );
        } else {
            let (mean, std) = (expert.meta.expert.mean, expert.meta.expert.std);
            let band = (3.0 * std).max(0.01 * mean.abs());
            for (i, &r) in now.iter().enumerate() {
                assert!(
                    (r - mean).abs() <= band,
                    "{task}: episode {i} returned {r}, the recorded evaluation {mean} +- {std}"
                );
            }
        }
        checked.push(task);
    }
    assert!(
        checked.contains(&"cartpole"),
        "the cart-pole expert must be committed (checked: {checked:?})"
    );
    // Built with MuJoCo, its committed experts are replayed too.
    #[cfg(feature = "mujoco")]
    assert!(
        checked.contains(&"hopper-mujoco"),
        "the MuJoCo Hopper expert must be committed and checked (checked: {checked:?})"
    );
}

/// The bitwise check tells the committed cart-pole expert from a slightly different policy
/// that balances just as well: every weight scaled by `1 +- 1e-4` (alternating) moves the
/// returns of 4 of the 5 episodes by about 1e-6, invisible at the old 2% tolerance (+-100).
#[test]
fn a_slightly_perturbed_expert_does_not_reproduce_the_recorded_returns() {
    if !same_float_paths_as_the_recording() {
        return;
    }
    let spec = envs::make("cartpole").unwrap().spec().clone();
    let expert = Expert::load(&experts_dir().join("cartpole"), &spec).unwrap();
    let mut perturbed = expert.snapshot.clone();
    let mut params = perturbed.policy.params();
    for (i, p) in params.iter_mut().enumerate() {
        *p *= if i % 2 == 0 { 1.0 + 1e-4 } else { 1.0 - 1e-4 };
    }
    perturbed.policy.set_params(&params);
    let now = evaluate_expert(&expert, &perturbed, "cartpole");
    let recorded = &expert.meta.expert.returns[..EPISODES];
    let wrong = mismatches(&now, recorded);
    assert!(wrong.len() >= 3, "only {wrong:?} differ");
    assert!(
        wrong.iter().all(|&(_, a, b)| (a - b).abs() < 1e-3),
        "{wrong:?}: still balancing"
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
/// (`cargo test -p tests locomotion -- --nocapture`).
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
