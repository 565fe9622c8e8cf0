//! Tests every finished robot passes: dimensions, bitwise determinism, stress under random and
//! extreme actions, joint ranges, mass, resting on the floor, zero-torque behaviour, and the
//! sign of the forward-velocity term.

use envs_core::{Checked, Env, EnvRng};
use rand::{Rng, SeedableRng};

use crate::task::{Locomotion, Task};

/// Runs `steps` control steps with actions from `policy`, resetting on termination or after
/// 1000 steps, and calls `check` after every step.
fn drive<T: Task>(
    env: &mut Locomotion<T>,
    steps: usize,
    seed: u64,
    mut policy: impl FnMut(&mut EnvRng, &mut [f32]),
    mut check: impl FnMut(&Locomotion<T>, &[f32], f32),
) {
    let spec = env.spec().clone();
    let mut obs = vec![0.0; spec.obs_dim];
    let mut act = vec![0.0; spec.act_dim];
    let mut rng = EnvRng::seed_from_u64(seed);
    let mut episode = 0;
    env.reset(seed, &mut obs);
    let mut t = 0;
    for _ in 0..steps {
        policy(&mut rng, &mut act);
        let step = env.step(&act, &mut obs).unwrap();
        check(env, &obs, step.reward);
        t += 1;
        if step.terminated || t >= 1000 {
            episode += 1;
            t = 0;
            env.reset(seed + 1000 * episode, &mut obs);
        }
    }
}

pub(crate) fn uniform(rng: &mut EnvRng, a: &mut [f32]) {
    for x in a {
        *x = rng.random_range(-1.0..=1.0);
    }
}

fn extreme(rng: &mut EnvRng, a: &mut [f32]) {
    for x in a {
        *x = if rng.random::<bool>() { 1.0 } else { -1.0 };
    }
}

/// Dimensions and a finite first observation.
pub(crate) fn dimensions<T: Task>(obs_dim: usize, act_dim: usize) {
    let mut env = Locomotion::<T>::new();
    assert_eq!(env.spec().obs_dim, obs_dim);
    assert_eq!(env.spec().act_dim, act_dim);
    assert_eq!(env.spec().name, T::NAME);
    let mut obs = vec![f32::NAN; obs_dim];
    env.reset(3, &mut obs);
    assert!(obs.iter().all(|x| x.is_finite()), "{obs:?}");
    assert!(crate::TASK_NAMES.contains(&T::NAME));
    let made = crate::make_raw(T::NAME).unwrap();
    assert_eq!(made.spec().obs_dim, obs_dim);
}

/// Same seed and actions give bitwise the same trajectory, also after another episode ran.
pub(crate) fn determinism<T: Task>(steps: usize) {
    let run = |warm_up: bool| {
        let mut env = Locomotion::<T>::new();
        let d = env.spec().obs_dim;
        let mut obs = vec![0.0; d];
        if warm_up {
            drive(&mut env, 50, 99, uniform, |_, _, _| {});
        }
        let mut rng = EnvRng::seed_from_u64(7);
        let mut act = vec![0.0; env.spec().act_dim];
        env.reset(11, &mut obs);
        let mut trace: Vec<u32> = obs.iter().map(|x| x.to_bits()).collect();
        for _ in 0..steps {
            uniform(&mut rng, &mut act);
            let s = env.step(&act, &mut obs).unwrap();
            trace.extend(obs.iter().map(|x| x.to_bits()));
            trace.push(s.reward.to_bits());
            if s.terminated {
                break;
            }
        }
        trace
    };
    let a = run(false);
    assert_eq!(a, run(false));
    assert_eq!(
        a,
        run(true),
        "a reset must not depend on the previous episode"
    );
}

/// 2,000 steps of random and of extreme actions: finite, bounded speeds, joints in range.
pub(crate) fn stress<T: Task>(max_lin: f32, max_ang: f32, range_tol: f32) {
    let mut env = Locomotion::<T>::new();
    let ranges: Vec<(&str, Option<[f32; 2]>)> =
        env.robot.hinges.iter().map(|h| (h.name, h.range)).collect();
    for (label, extreme_actions) in [("random", false), ("extreme", true)] {
        let mut worst_violation = 0.0f32;
        let mut fastest = (0.0f32, 0.0f32);
        let policy = if extreme_actions { extreme } else { uniform };
        drive(&mut env, 2000, 5, policy, |env, obs, reward| {
            assert!(obs.iter().all(|x| x.is_finite()), "{label}: {obs:?}");
            assert!(reward.is_finite(), "{label}");
            let (l, a) = env.robot.max_speeds();
            fastest = (fastest.0.max(l), fastest.1.max(a));
            assert!(
                l < max_lin && a < max_ang,
                "{label}: speeds {l} m/s, {a} rad/s"
            );
            let nroot = env.qpos().len() - ranges.len();
            for (k, (name, range)) in ranges.iter().enumerate() {
                if let Some([lo, hi]) = range {
                    let q = env.qpos()[nroot + k];
                    let v = (lo - q).max(q - hi).max(0.0);
                    worst_violation = worst_violation.max(v);
                    assert!(v <= range_tol, "{label}: {name} = {q} outside [{lo}, {hi}]");
                }
            }
        });
        eprintln!(
            "{} {label}: worst limit violation {worst_violation:.4} rad, fastest body {:.2} m/s {:.2} rad/s",
            T::NAME,
            fastest.0,
            fastest.1
        );
    }
}

/// Total mass against the reference's (the table in `docs/tasks.md`) within 1%.
pub(crate) fn mass<T: Task>(reference: f32) {
    let env = Locomotion::<T>::new();
    let m = env.robot.total_mass();
    assert!(
        (m - reference).abs() < 0.01 * reference,
        "{m} kg vs {reference} kg"
    );
}

/// With zero torque from the initial pose (with the task's reset noise of `seed`), returns the
/// number of steps until termination (`None` if it did not terminate within `steps`), checking
/// that no geom sinks below the floor by more than `sink_tol` metres.
pub(crate) fn passive<T: Task>(seed: u64, steps: usize, sink_tol: f32) -> Option<usize> {
    let mut env = Locomotion::<T>::new();
    let mut obs = vec![0.0; env.spec().obs_dim];
    let act = vec![0.0; env.spec().act_dim];
    env.reset(seed, &mut obs);
    let mut lowest = f32::INFINITY;
    for t in 1..=steps {
        let s = env.step(&act, &mut obs).unwrap();
        lowest = lowest.min(env.robot.lowest_point());
        assert!(
            env.robot.lowest_point() > -sink_tol,
            "{}: sank to {} at step {t}",
            T::NAME,
            env.robot.lowest_point()
        );
        if s.terminated {
            eprintln!(
                "{} seed {seed}: zero torque terminates at step {t}",
                T::NAME
            );
            return Some(t);
        }
    }
    eprintln!("{}: zero torque, lowest geom point {lowest:.4} m", T::NAME);
    None
}

/// Resting on the floor under random actions: the lowest geom never goes below `-sink_tol`.
pub(crate) fn no_sinking<T: Task>(sink_tol: f32) {
    let mut env = Locomotion::<T>::new();
    let mut lowest = f32::INFINITY;
    drive(&mut env, 2000, 17, extreme, |env, _, _| {
        lowest = lowest.min(env.robot.lowest_point());
    });
    eprintln!(
        "{}: lowest geom point under extreme actions {lowest:.4} m",
        T::NAME
    );
    assert!(lowest > -sink_tol, "{}: sank to {lowest}", T::NAME);
}

/// A forward push on the torso (zero torques) gives a positive forward-velocity term.
pub(crate) fn push_forward<T: Task>(force: f32, steps: usize) {
    let mut env = Locomotion::<T>::new();
    let mut obs = vec![0.0; env.spec().obs_dim];
    let act = vec![0.0; env.spec().act_dim];
    let mut still = Locomotion::<T>::new();
    let mut obs2 = obs.clone();
    env.reset(0, &mut obs);
    still.reset(0, &mut obs2);
    env.push = rapier3d::prelude::Vec3::new(force, 0.0, 0.0);
    let (mut r_push, mut r_still) = (0.0, 0.0);
    let x0 = env.qpos()[0];
    for _ in 0..steps {
        r_push += env.step(&act, &mut obs).unwrap().reward;
        r_still += still.step(&act, &mut obs2).unwrap().reward;
    }
    let v = (env.qpos()[0] - x0) / (steps as f32 * env.spec().control_dt);
    eprintln!("{}: pushed mean forward velocity {v:.3} m/s", T::NAME);
    assert!(v > 0.0);
    assert!(r_push > r_still, "{r_push} vs {r_still}");
}

/// A positive action on one actuator accelerates its own joint positively (from rest, one
/// step, compared with a zero-action step).
pub(crate) fn torque_signs<T: Task>() {
    let mut env = Locomotion::<T>::new();
    let nv = env.qvel().len();
    let root_v = nv - env.robot.hinges.len();
    let d = env.spec().act_dim;
    let mut obs = vec![0.0; env.spec().obs_dim];
    let q0 = T::initial_qpos(&env.robot);
    let v0 = vec![0.0; nv];
    let mut baseline = vec![0.0; nv];
    env.set_state(&q0, &v0, &mut obs);
    env.step(&vec![0.0; d], &mut obs).unwrap();
    baseline.copy_from_slice(env.qvel());
    let root_q = q0.len() - env.robot.hinges.len();
    for (i, k) in env.robot.actuated_hinges().into_iter().enumerate() {
        // Push away from a range end the joint starts at.
        let at_upper = env.robot.hinges[k]
            .range
            .is_some_and(|[_, hi]| hi - q0[root_q + k] < 1e-3);
        let sign = if at_upper { -1.0 } else { 1.0 };
        let mut act = vec![0.0; d];
        act[i] = 0.3 * sign;
        env.set_state(&q0, &v0, &mut obs);
        env.step(&act, &mut obs).unwrap();
        let dv = env.qvel()[root_v + k] - baseline[root_v + k];
        assert!(
            dv * sign > 0.0,
            "{}: actuator {i} ({}) gives {dv}",
            T::NAME,
            env.robot.hinges[k].name
        );
    }
}

/// `set_state` then reading the state back gives the same `qpos` / `qvel` (MuJoCo layout),
/// so observations right after a reset describe the state that was set.
pub(crate) fn state_round_trip<T: Task>() {
    let mut env = Locomotion::<T>::new();
    let mut obs = vec![0.0; env.spec().obs_dim];
    let mut q = T::initial_qpos(&env.robot);
    let nv = env.qvel().len();
    let v: Vec<f32> = (0..nv).map(|i| 0.1 * (i as f32 + 1.0).sin()).collect();
    let root = q.len() - env.robot.hinges.len();
    for (k, h) in env.robot.hinges.iter().enumerate() {
        if let Some([lo, hi]) = h.range {
            q[root + k] = 0.7 * lo + 0.3 * hi;
        }
    }
    q[0] += 0.3;
    env.set_state(&q, &v, &mut obs);
    for (i, (a, b)) in env.qpos().iter().zip(&q).enumerate() {
        assert!((a - b).abs() < 1e-5, "{}: qpos[{i}] {a} vs {b}", T::NAME);
    }
    for (i, (a, b)) in env.qvel().iter().zip(&v).enumerate() {
        assert!((a - b).abs() < 1e-5, "{}: qvel[{i}] {a} vs {b}", T::NAME);
    }
}

/// Mean return of a uniform-random policy over 50 episodes (seeds 0..50), through `Checked`.
pub(crate) fn random_return(name: &str) -> (f64, f64) {
    let mut env = Checked::new(crate::make_raw(name).unwrap());
    let mut obs = vec![0.0; env.spec().obs_dim];
    let mut act = vec![0.0; env.spec().act_dim];
    let (mut total, mut len) = (0.0f64, 0.0f64);
    for seed in 0..50u64 {
        env.reset(seed, &mut obs);
        let mut rng = EnvRng::seed_from_u64(1_000_000 + seed);
        loop {
            uniform(&mut rng, &mut act);
            let s = env.step(&act, &mut obs).unwrap();
            total += s.reward as f64;
            len += 1.0;
            if s.done() {
                break;
            }
        }
    }
    (total / 50.0, len / 50.0)
}

/// Dropped from `lift` metres above its initial pose at rest with zero torque, the robot falls
/// freely for `steps` control steps, as far as symplectic Euler lets a body fall (`1/n` more
/// than `g t^2 / 2` after `n` substeps), and its mechanical energy (the audit of trained
/// gaits) never grows: it loses what the integrator loses, `m g` times that extra distance.
fn free_fall_conserves_energy<T: Task>(z_index: usize, lift: f32, steps: usize) {
    let mut env = Locomotion::<T>::new();
    let spec = env.spec().clone();
    let integration = T::INTEGRATION;
    let substeps = (steps * integration.steps * integration.substeps) as f32;
    let mut obs = vec![0.0; spec.obs_dim];
    env.reset(0, &mut obs);
    let mut qpos = T::initial_qpos(env.robot());
    qpos[z_index] += lift;
    let qvel = vec![0.0; env.qvel().len()];
    env.set_state(&qpos, &qvel, &mut obs);
    let e0 = env.robot().mechanical_energy();
    let z0 = env.qpos()[z_index];
    let zero = vec![0.0; spec.act_dim];
    for _ in 0..steps {
        env.step(&zero, &mut obs).unwrap();
        assert!(
            env.robot().lowest_point() > 0.05,
            "{}: touched the floor",
            T::NAME
        );
    }
    let drop = z0 - env.qpos()[z_index];
    let t = steps as f32 * spec.control_dt;
    let expected = 0.5 * 9.81 * t * t * (1.0 + 1.0 / substeps);
    assert!(
        (drop - expected).abs() < 0.005 * expected,
        "{}: fell {drop} m in {t} s, expected {expected}",
        T::NAME
    );
    let integrator_loss =
        f64::from(env.robot().total_mass() * 9.81 * 0.5 * 9.81 * t * t / substeps);
    let drift = env.robot().mechanical_energy() - e0;
    assert!(
        (drift + integrator_loss).abs() < 0.1 * integrator_loss,
        "{}: energy changed by {drift} J, the integrator's loss is {integrator_loss} J",
        T::NAME
    );
}

#[test]
#[ignore = "measurement: cargo test -p envs-locomotion --release -- --ignored --nocapture"]
fn random_policy_returns() {
    for name in crate::TASK_NAMES {
        let (r, l) = random_return(name);
        println!("{name}: uniform-random mean return {r:.2}, mean length {l:.1} (seeds 0..50)");
    }
}

/// With zero torque from the initial pose the robot falls: for every seed in `seeds` the
/// episode terminates within `steps`, before step `before`.
fn zero_torque_falls<T: Task>(seeds: std::ops::Range<u64>, steps: usize, before: usize) {
    for seed in seeds {
        let t = passive::<T>(seed, steps, 0.01)
            .unwrap_or_else(|| panic!("{} must fall (seed {seed})", T::NAME));
        assert!(t < before, "{}: terminated at step {t}", T::NAME);
    }
}

/// With zero torque from the initial pose no episode of `seeds` terminates within `steps`, and
/// no geom sinks below `-sink_tol`.
fn zero_torque_never_terminates<T: Task>(seeds: std::ops::Range<u64>, steps: usize, sink_tol: f32) {
    for seed in seeds {
        assert_eq!(
            passive::<T>(seed, steps, sink_tol),
            None,
            "{} seed {seed}",
            T::NAME
        );
    }
}

/// One module of tests per robot, from its row of tolerances: `dimensions` (obs, act),
/// `stress` (largest linear and angular body speed, joint-range tolerance in rad), `mass`
/// (kg, from `docs/tasks.md`), `push` (N on the torso), and where they apply the zero-torque
/// behaviour (seeds, steps, and the step it must fall before or the sink tolerance), the
/// sink tolerance under extreme actions (m) and the free fall (index of the height in `qpos`,
/// lift in m, control steps).
macro_rules! robot_tests {
    ($(
        $module:ident: $task:ty {
            dimensions: ($obs:expr, $act:expr),
            stress: ($max_lin:expr, $max_ang:expr, $range_tol:expr),
            mass: $mass:expr,
            push: $force:expr,
            $(zero_torque_falls: ($f_seeds:expr, $f_steps:expr, $before:expr),)?
            $(zero_torque_never_terminates: ($n_seeds:expr, $n_steps:expr, $n_sink:expr),)?
            $(never_sinks: $sink:expr,)?
            $(free_fall: ($z_index:expr, $lift:expr, $fall_steps:expr),)?
        }
    )*) => {$(
        mod $module {
            type T = $task;

            #[test]
            fn dimensions() {
                super::dimensions::<T>($obs, $act);
            }
            #[test]
            fn determinism() {
                super::determinism::<T>(200);
            }
            #[test]
            fn stress() {
                super::stress::<T>($max_lin, $max_ang, $range_tol);
            }
            #[test]
            fn mass() {
                super::mass::<T>($mass);
            }
            #[test]
            fn push_gives_forward_reward() {
                super::push_forward::<T>($force, 20);
            }
            #[test]
            fn torque_signs() {
                super::torque_signs::<T>();
            }
            #[test]
            fn state_round_trip() {
                super::state_round_trip::<T>();
            }
            $(
                #[test]
                fn zero_torque_falls_and_terminates() {
                    super::zero_torque_falls::<T>($f_seeds, $f_steps, $before);
                }
            )?
            $(
                #[test]
                fn zero_torque_never_terminates() {
                    super::zero_torque_never_terminates::<T>($n_seeds, $n_steps, $n_sink);
                }
            )?
            $(
                #[test]
                fn never_sinks() {
                    super::no_sinking::<T>($sink);
                }
            )?
            $(
                #[test]
                fn free_fall_conserves_energy() {
                    super::free_fall_conserves_energy::<T>($z_index, $lift, $fall_steps);
                }
            )?
        }
    )*};
}

robot_tests! {
    hopper: crate::hopper::HopperTask {
        dimensions: (11, 3),
        stress: (30.0, 100.0, 0.05),
        mass: 15.82,
        push: 100.0,
        zero_torque_falls: (0..5, 300, 200),
        never_sinks: 0.01,
        // qpos[1] is the root's height (rootz slide).
        free_fall: (1, 3.0, 80),
    }
    ant: crate::ant::AntTask {
        dimensions: (27, 8),
        stress: (30.0, 100.0, 0.25),
        mass: 0.9109,
        push: 5.0,
        // It stands for the horizon.
        zero_torque_never_terminates: (0..3, 1000, 0.01),
        // Under +-1 actions (150 N m on a 0.9 kg robot) a foot can dig in by most of its
        // radius (0.08 m) for a step; resting, it stays within 1 cm (zero-torque test).
        never_sinks: 0.08,
        // qpos[2] is the free root's height.
        free_fall: (2, 3.0, 12),
    }
    half_cheetah: crate::half_cheetah::HalfCheetahTask {
        dimensions: (17, 6),
        // The reference's limits are very soft (solimplimit 0 .8 .03): ours overshoot less.
        stress: (30.0, 100.0, 0.35),
        mass: 14.0,
        push: 100.0,
        zero_torque_never_terminates: (0..2, 1000, 0.01),
        never_sinks: 0.04,
        free_fall: (1, 3.0, 12),
    }
    walker: crate::walker::WalkerTask {
        dimensions: (17, 6),
        stress: (30.0, 150.0, 0.3),
        mass: 23.6771,
        push: 100.0,
        zero_torque_falls: (0..5, 1000, 500),
        never_sinks: 0.01,
        free_fall: (1, 3.0, 80),
    }
    swimmer: crate::swimmer::SwimmerTask {
        dimensions: (8, 2),
        stress: (30.0, 100.0, 0.05),
        mass: 106.8142,
        push: 100.0,
        // No floor to sink into.
        zero_torque_never_terminates: (0..1, 1000, f32::INFINITY),
    }
    humanoid: crate::humanoid::HumanoidTask {
        dimensions: (45, 17),
        stress: (30.0, 150.0, 0.3),
        mass: 42.116,
        push: 200.0,
        zero_torque_falls: (0..3, 1000, 200),
        never_sinks: 0.02,
    }
    simple_humanoid: crate::simple_humanoid::SimpleHumanoidTask {
        dimensions: (31, 10),
        stress: (30.0, 150.0, 0.3),
        mass: 39.8886,
        push: 200.0,
        zero_torque_falls: (0..3, 1000, 200),
        never_sinks: 0.02,
    }
}

/// Sinking, limit overshoot, speeds and rate of one integration setting under random and
/// extreme actions (the measurements behind each task's choice; see README.md).
fn experiment<T: Task>(configs: &[(usize, usize, f32)]) {
    use crate::model::Integration;
    for &(steps, substeps, pred) in configs {
        let integ = Integration {
            steps,
            substeps,
            prediction: pred,
            ..T::INTEGRATION
        };
        for (k, policy) in [uniform as fn(&mut EnvRng, &mut [f32]), extreme]
            .into_iter()
            .enumerate()
        {
            let start = std::time::Instant::now();
            let mut lows = Vec::new();
            let mut worst = 0.0f32;
            let mut fast = (0.0f32, 0.0f32);
            let mut n = 0;
            let mut env = Locomotion::<T>::with_integration(integ);
            if let Ok(f) = std::env::var("FREQ") {
                env.robot
                    .world
                    .integration_parameters
                    .static_contact_softness
                    .natural_frequency = f.parse().unwrap();
            }
            if let Ok(f) = std::env::var("ZETA") {
                env.robot
                    .world
                    .integration_parameters
                    .static_contact_softness
                    .damping_ratio = f.parse().unwrap();
            }
            let ranges: Vec<_> = env.robot.hinges.iter().map(|h| h.range.unwrap()).collect();
            let mut ret = 0.0;
            drive(&mut env, 4000, 17 + k as u64, policy, |env, _, r| {
                n += 1;
                ret += r;
                lows.push(env.robot.lowest_point());
                let (l, a) = env.robot.max_speeds();
                fast.0 = fast.0.max(l);
                fast.1 = fast.1.max(a);
                let nr = env.qpos().len() - ranges.len();
                for (i, [lo, hi]) in ranges.iter().enumerate() {
                    let q = env.qpos()[nr + i];
                    worst = worst.max((lo - q).max(q - hi));
                }
            });
            let el = start.elapsed().as_secs_f64();
            lows.sort_by(f32::total_cmp);
            eprintln!(
                "{} steps {steps} sub {substeps} pred {pred} policy {k}: lowest {:.4} p0.1% {:.4} p1% {:.4} limit viol {worst:.4} speeds {fast:?} ret/step {:.3} ({:.0} steps/s)",
                T::NAME,
                lows[0],
                lows[lows.len() / 1000],
                lows[lows.len() / 100],
                ret / n as f32,
                n as f64 / el
            );
        }
    }
}

/// `EXP=cheetah,walker,hopper,ant cargo test --release -p envs-locomotion experiment -- --ignored
/// --nocapture` (optional `FREQ` / `ZETA`: rapier's static contact softness).
#[test]
#[ignore = "measurement"]
fn experiment_integration() {
    let which = std::env::var("EXP").unwrap_or_default();
    if which.contains("cheetah") {
        experiment::<crate::half_cheetah::HalfCheetahTask>(&[(1, 2, 0.5)]);
    }
    if which.contains("walker") {
        experiment::<crate::walker::WalkerTask>(&[
            (1, 2, 0.02),
            (1, 4, 0.02),
            (1, 2, 0.1),
            (4, 1, 0.02),
            (1, 1, 0.05),
        ]);
    }
    if which.contains("hopper") {
        experiment::<crate::hopper::HopperTask>(&[(1, 2, 0.02), (1, 1, 0.02), (1, 1, 0.05)]);
    }
    if which.contains("humanoid") {
        experiment::<crate::humanoid::HumanoidTask>(&[(1, 3, 0.1), (1, 2, 0.1), (1, 1, 0.1)]);
    }
    if which.contains("simple") {
        experiment::<crate::simple_humanoid::SimpleHumanoidTask>(&[(1, 2, 0.1), (1, 1, 0.1)]);
    }
    if which.contains("ant") {
        experiment::<crate::ant::AntTask>(&[(2, 2, 0.25), (1, 2, 0.25), (1, 4, 0.25)]);
    }
}

#[test]
fn swimmer_drag_is_anisotropic_as_a_slender_body() {
    // The torso segment is a capsule along x (length 1, radius 0.1): MuJoCo's inertia box is
    // about 1.14 x 0.17 x 0.17 m, so moving sideways meets ~6.6x the quadratic drag of moving
    // along the axis.
    let env = crate::swimmer::Swimmer::new();
    let h = env.robot.rigid_bodies[0];
    let drag = |vel: rapier3d::prelude::Vec3| {
        let mut bodies = env.robot.world.bodies.clone();
        bodies[h].reset_forces(false);
        let bv = crate::model::BodyVelocity {
            handle: h,
            linvel: vel,
            angvel: rapier3d::prelude::Vec3::ZERO,
        };
        crate::swimmer::fluid_forces(&mut bodies, &[bv]);
        bodies[h].user_force()
    };
    let along = drag(rapier3d::prelude::Vec3::X);
    let side = drag(rapier3d::prelude::Vec3::Y);
    assert!(along.x < 0.0 && side.y < 0.0, "{along} {side}");
    assert!(
        along.y.abs() < 1e-3 && side.x.abs() < 1e-3,
        "{along} {side}"
    );
    let ratio = side.y / along.x;
    assert!((5.0..8.0).contains(&ratio), "ratio {ratio}: {along} {side}");
}

/// Steps per second of integration settings, interleaved so that machine load hits them alike:
/// `SPEED=humanoid cargo test --release -p envs-locomotion speed_of_settings -- --ignored --nocapture`.
#[test]
#[ignore = "measurement"]
fn speed_of_settings() {
    fn rate<T: Task>(steps: usize, substeps: usize, prediction: f32) -> f64 {
        let mut env = Locomotion::<T>::with_integration(crate::model::Integration {
            steps,
            substeps,
            prediction,
            ..T::INTEGRATION
        });
        let start = std::time::Instant::now();
        let mut n = 0;
        drive(&mut env, 3000, 1, uniform, |_, _, _| n += 1);
        n as f64 / start.elapsed().as_secs_f64()
    }
    let which = std::env::var("SPEED").unwrap_or_default();
    for round in 0..2 {
        if which.contains("humanoid") {
            for (a, b, p) in [(1, 3, 0.1), (1, 2, 0.1), (1, 1, 0.1), (1, 3, 0.02)] {
                let r = rate::<crate::humanoid::HumanoidTask>(a, b, p);
                eprintln!("round {round} humanoid {a}x{b} pred {p}: {r:.0} steps/s");
            }
        }
        if which.contains("cheetah") {
            for (a, b, p) in [(2, 2, 0.25), (2, 1, 0.25), (1, 2, 0.5), (1, 4, 0.5)] {
                let r = rate::<crate::half_cheetah::HalfCheetahTask>(a, b, p);
                eprintln!("round {round} cheetah {a}x{b} pred {p}: {r:.0} steps/s");
            }
        }
    }
}

/// In free flight (no gravity, no floor) the centre of mass of a spinning humanoid moves in a
/// straight line at constant speed: guards the free-root frame placement (see `Robot::build`).
#[test]
fn free_flight_conserves_linear_momentum() {
    use crate::model::Robot;
    for desc in [
        <crate::humanoid::HumanoidTask as Task>::desc(),
        <crate::simple_humanoid::SimpleHumanoidTask as Task>::desc(),
    ] {
        let mut desc = desc;
        desc.gravity = 0.0;
        desc.floor_friction = None;
        let mut robot = Robot::build(&desc, <crate::humanoid::HumanoidTask as Task>::INTEGRATION);
        let root = robot.root_handle();
        assert!(robot.world.bodies[root].local_center_of_mass().length() < 1e-4);
        let mut q = robot.qpos0_in_range();
        q[2] = 5.0;
        let mut v = vec![0.0; robot.ndofs()];
        v[0] = 0.3;
        v[3] = 2.0; // spin about the body x axis
        v[5] = -1.0;
        robot.reset_to(&q, &v);
        let com = |r: &Robot| {
            let (m, mc) =
                r.rigid_bodies
                    .iter()
                    .fold((0.0, rapier3d::prelude::Vec3::ZERO), |(m, mc), &h| {
                        let rb = &r.world.bodies[h];
                        (m + rb.mass(), mc + rb.center_of_mass() * rb.mass())
                    });
            mc / m
        };
        let ctrl = vec![0.0; desc.actuators.len()];
        let c0 = com(&robot);
        robot.step(&ctrl, |_, _| {});
        let c1 = com(&robot);
        for _ in 0..99 {
            robot.step(&ctrl, |_, _| {});
        }
        let c100 = com(&robot);
        let predicted = c0 + (c1 - c0) * 100.0;
        assert!((c100 - predicted).length() < 0.01, "{c100} vs {predicted}");
    }
}

/// Control steps per second of CPU time of this thread (from `/proc/thread-self/schedstat`, so
/// that a loaded machine does not distort it), uniform-random actions, with resets:
/// `cargo test --release -p envs-locomotion cpu_rate -- --ignored --nocapture`.
#[test]
#[ignore = "measurement"]
fn cpu_rate_of_tasks() {
    fn cpu_ns() -> u64 {
        let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap();
        s.split_whitespace().next().unwrap().parse().unwrap()
    }
    for &name in crate::TASK_NAMES {
        let mut env = crate::make_raw(name).unwrap();
        let mut obs = vec![0.0; env.spec().obs_dim];
        let mut act = vec![0.0; env.spec().act_dim];
        let mut rng = EnvRng::seed_from_u64(0);
        let (mut t, mut episode) = (0, 0);
        env.reset(0, &mut obs);
        let steps = 20_000;
        let start = cpu_ns();
        for _ in 0..steps {
            uniform(&mut rng, &mut act);
            let s = env.step(&act, &mut obs).unwrap();
            t += 1;
            if s.terminated || t >= 1000 {
                episode += 1;
                t = 0;
                env.reset(episode, &mut obs);
            }
        }
        let secs = (cpu_ns() - start) as f64 * 1e-9;
        println!("{name}: {:.0} steps per CPU second", steps as f64 / secs);
    }
}

/// Mean forward drift (m/s) of the torso under uniform-random actions for several settings:
/// `DRIFT=swimmer,cheetah cargo test --release -p envs-locomotion drift -- --ignored --nocapture`.
/// MuJoCo (gymnasium's models, 4.0.1): Swimmer +0.002, Half-Cheetah -0.096 m/s.
#[test]
#[ignore = "measurement"]
fn drift_of_settings() {
    fn drift<T: Task>(steps: usize, substeps: usize) -> (f64, f64) {
        let mut env = Locomotion::<T>::with_integration(crate::model::Integration {
            steps,
            substeps,
            ..T::INTEGRATION
        });
        let mut obs = vec![0.0; env.spec().obs_dim];
        let mut act = vec![0.0; env.spec().act_dim];
        let (mut dx, mut t) = (0.0f64, 0.0f64);
        let start = std::time::Instant::now();
        for ep in 0..10u64 {
            env.reset(ep, &mut obs);
            let mut rng = EnvRng::seed_from_u64(ep + 77);
            let x0 = env.qpos()[0];
            for _ in 0..1000 {
                uniform(&mut rng, &mut act);
                env.step(&act, &mut obs).unwrap();
            }
            dx += (env.qpos()[0] - x0) as f64;
            t += 1000.0 * env.spec().control_dt as f64;
        }
        (dx / t, 10000.0 / start.elapsed().as_secs_f64())
    }
    let which = std::env::var("DRIFT").unwrap_or_default();
    if which.contains("swimmer") {
        for (a, b) in [(4, 1), (4, 2), (4, 4), (8, 1), (4, 8)] {
            eprintln!(
                "swimmer {a}x{b}: drift {:?}",
                drift::<crate::swimmer::SwimmerTask>(a, b)
            );
        }
    }
    if which.contains("cheetah") {
        for (a, b) in [(2, 2), (5, 1), (5, 2), (10, 1), (5, 4)] {
            eprintln!(
                "cheetah {a}x{b}: drift {:?}",
                drift::<crate::half_cheetah::HalfCheetahTask>(a, b)
            );
        }
    }
}
