//! Physics against closed form: the rapier models follow their equations of motion.

use envs_classic::cartpole_params as cp;
use envs_classic::{
    Acrobot, AcrobotState, Cartpole, CartpoleState, DoublePendulum, DoublePendulumState,
    MountainCar, MountainCarState,
};
use envs_core::Env;

/// Cart-pole equations of motion from the Lagrangian, theta counter-clockwise from upright:
///
/// ```text
/// (M + m) x'' - m h cos(theta) theta''            = F - m h sin(theta) theta'^2
/// -m h cos(theta) x'' + (I + m h^2) theta''       = m g h sin(theta)
/// ```
///
/// with the pole a uniform 0.1 x 1 rectangle hinged at its end (h = l/2, I = m (l^2 + w^2)/12).
fn cartpole_rhs(s: [f64; 4], force: f64) -> [f64; 4] {
    let (m_cart, m, g) = (
        f64::from(cp::CART_MASS),
        f64::from(cp::POLE_MASS),
        f64::from(cp::GRAVITY),
    );
    let h = f64::from(cp::POLE_LENGTH) / 2.0;
    let inertia = f64::from(cp::POLE_INERTIA);
    let [_, x_dot, theta, theta_dot] = s;
    let (sin, cos) = theta.sin_cos();
    let a = m_cart + m;
    let b = -m * h * cos;
    let c = inertia + m * h * h;
    let r1 = force - m * h * sin * theta_dot * theta_dot;
    let r2 = m * g * h * sin;
    let det = a * c - b * b;
    let x_acc = (c * r1 - b * r2) / det;
    let theta_acc = (a * r2 - b * r1) / det;
    [x_dot, x_acc, theta_dot, theta_acc]
}

fn rk4(s: [f64; 4], force: f64, dt: f64, steps: usize) -> [f64; 4] {
    let add = |s: [f64; 4], k: [f64; 4], f: f64| std::array::from_fn(|i| s[i] + f * k[i]);
    let mut s = s;
    for _ in 0..steps {
        let k1 = cartpole_rhs(s, force);
        let k2 = cartpole_rhs(add(s, k1, dt / 2.0), force);
        let k3 = cartpole_rhs(add(s, k2, dt / 2.0), force);
        let k4 = cartpole_rhs(add(s, k3, dt), force);
        s = std::array::from_fn(|i| s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    s
}

/// Worst absolute error of `[x, x_dot, theta, theta_dot]` over one second (20 control steps) of
/// the rapier cart-pole with `substeps` against RK4 (step 1e-4 s) of the equations of motion, under
/// the force sequence `10 sin(0.7 k)` N, from a state where the pole falls over and swings through
/// about 5 rad.
fn cartpole_error(substeps: usize) -> [f64; 4] {
    let mut env = Cartpole::with_substeps(substeps);
    let mut obs = [0.0; 4];
    env.reset(0, &mut obs);
    env.set_state(CartpoleState {
        x: 0.1,
        x_dot: -0.3,
        theta: 0.1,
        theta_dot: 0.5,
    });
    let mut reference = [0.1, -0.3, 0.1, 0.5];
    let mut worst = [0.0f64; 4];
    for k in 0..20 {
        let a = (0.7 * k as f32).sin();
        env.step(&[a], &mut obs).unwrap();
        reference = rk4(reference, f64::from(cp::FORCE_LIMIT * a), 1e-4, 500);
        for i in 0..4 {
            worst[i] = worst[i].max((f64::from(obs[i]) - reference[i]).abs());
        }
    }
    assert!(
        reference[2] > 4.0,
        "the pole should have swung through: {reference:?}"
    );
    worst
}

#[test]
fn cartpole_follows_its_equations_of_motion_for_one_second() {
    // The task's 4 substeps: about 1% of the range each variable sweeps.
    let worst = cartpole_error(envs_classic::cartpole_params::DEFAULT_SUBSTEPS);
    let tolerance = [0.02, 0.04, 0.06, 0.1];
    for i in 0..4 {
        assert!(
            worst[i] < tolerance[i],
            "component {i}: error {} > {} (all: {worst:?})",
            worst[i],
            tolerance[i]
        );
    }
    // The error is the integrator's, first order in the substep: 4x the substeps, about 1/4 of
    // the error (a modelling mistake would not shrink).
    let fine = cartpole_error(16);
    for i in 0..4 {
        assert!(fine[i] < worst[i] / 3.0, "{fine:?} vs {worst:?}");
    }
}

#[test]
fn passive_acrobot_conserves_energy() {
    // (start, allowed drift over 10 s in J). The energy scale is m g l = 5 J. Rapier's multibody
    // integrator (semi-implicit Coriolis terms) is slightly dissipative, more so in fast chaotic
    // motion; see the crate README for the drift against substeps.
    let cases = [
        // A small swing of both links together (17 degrees, 0.9 J above rest): conserved to 1%.
        (
            AcrobotState {
                theta1: 0.3,
                theta2: 0.3,
                omega1: 0.0,
                omega2: 0.0,
            },
            0.01,
        ),
        // A large swing (57 degrees, 4.6 J above rest): 9% lost in 10 s (2% at 16 substeps).
        (
            AcrobotState {
                theta1: 1.0,
                theta2: 1.0,
                omega1: 0.0,
                omega2: 0.0,
            },
            0.5,
        ),
        // A chaotic tumble with 1.6 J above the hinge height.
        (
            AcrobotState {
                theta1: 2.0,
                theta2: 0.5,
                omega1: 1.0,
                omega2: -2.0,
            },
            2.5,
        ),
    ];
    for (start, allowed) in cases {
        let mut env = Acrobot::new();
        let mut obs = [0.0; 6];
        env.reset(0, &mut obs);
        env.set_state(start);
        let e0 = start.energy();
        let mut worst = 0.0f32;
        for _ in 0..500 {
            env.step(&[0.0], &mut obs).unwrap();
            worst = worst.max((env.state().energy() - e0).abs());
        }
        eprintln!("acrobot from {start:?}: energy {e0} J, worst drift {worst} J");
        assert!(worst < allowed, "energy drifted by {worst} J from {e0} J");
    }
}

#[test]
fn passive_double_pendulum_only_loses_energy_to_joint_damping() {
    use envs_classic::double_pendulum_params as dp;
    let energy = |s: &DoublePendulumState| {
        // Pole centres of mass at h along each pole; MuJoCo angles (positive leans towards +x).
        let h = dp::POLE_LENGTH / 2.0;
        let a2 = s.q1 + s.q2;
        let w2 = s.q1_dot + s.q2_dot;
        let v1 = [
            s.x_dot + h * s.q1.cos() * s.q1_dot,
            -h * s.q1.sin() * s.q1_dot,
        ];
        let v2 = [
            s.x_dot + dp::POLE_LENGTH * s.q1.cos() * s.q1_dot + h * a2.cos() * w2,
            -dp::POLE_LENGTH * s.q1.sin() * s.q1_dot - h * a2.sin() * w2,
        ];
        let kinetic = 0.5 * dp::CART_MASS * s.x_dot * s.x_dot
            + 0.5 * dp::POLE_MASS * (v1[0] * v1[0] + v1[1] * v1[1] + v2[0] * v2[0] + v2[1] * v2[1])
            + 0.5 * dp::POLE_INERTIA * (s.q1_dot * s.q1_dot + w2 * w2);
        let potential = dp::POLE_MASS
            * dp::GRAVITY
            * (h * s.q1.cos() + dp::POLE_LENGTH * s.q1.cos() + h * a2.cos());
        kinetic + potential
    };
    let mut env = DoublePendulum::new();
    let mut obs = [0.0; 8];
    env.reset(0, &mut obs);
    env.set_state(DoublePendulumState {
        q1: 0.3,
        q2: -0.2,
        ..DoublePendulumState::default()
    });
    let mut previous = energy(&env.state());
    let e0 = previous;
    for _ in 0..250 {
        env.step(&[0.0], &mut obs).unwrap();
        let e = energy(&env.state());
        // Damping only removes energy; allow the integrator's small oscillation.
        assert!(e < previous + 0.3, "energy rose from {previous} to {e}");
        previous = previous.max(e).min(e0);
        assert!(e < e0 + 0.3, "energy {e} above the initial {e0}");
    }
    // After 5 s of falling and swinging the poles are down and the energy has gone down.
    assert!(
        energy(&env.state()) < e0,
        "{} >= {e0}",
        energy(&env.state())
    );
}

#[test]
fn mountain_car_released_at_rest_at_the_bottom_stays_there() {
    let mut env = MountainCar::new();
    let mut obs = [0.0; 2];
    // From the settled reset pose (with the reset's velocity removed) and from a pose placed by
    // hand on the track.
    for placed in [false, true] {
        env.reset(0, &mut obs);
        if placed {
            env.place_on_track(0.0, 0.0);
        } else {
            let s = env.state();
            env.set_state(MountainCarState {
                x_dot: 0.0,
                y_dot: 0.0,
                ..s
            });
        }
        let start = env.state();
        for _ in 0..500 {
            env.step(&[0.0], &mut obs).unwrap();
        }
        let end = env.state();
        assert!(end.x.abs() < 1e-3 && end.x_dot.abs() < 1e-3, "{end:?}");
        assert!(
            (end.y - start.y).abs() < 5e-3 && end.angle.abs() < 1e-2,
            "{start:?} -> {end:?}"
        );
    }
}

#[test]
fn mountain_car_released_on_a_slope_swings_through_the_valley() {
    let mut env = MountainCar::new();
    let mut obs = [0.0; 2];
    env.reset(0, &mut obs);
    env.place_on_track(0.5, 0.0);
    let mut lowest_x = f32::MAX;
    for _ in 0..30 {
        env.step(&[0.0], &mut obs).unwrap();
        lowest_x = lowest_x.min(obs[0]);
    }
    // Rolls down, through the bottom, and up the other side (losing some energy on the way).
    assert!(lowest_x < -0.3, "only reached {lowest_x}");
}

#[test]
fn double_pendulum_slider_stops_at_its_range() {
    let mut env = DoublePendulum::new();
    let mut obs = [0.0; 8];
    env.reset(0, &mut obs);
    env.set_state(DoublePendulumState {
        x: 9.5,
        x_dot: 5.0,
        ..DoublePendulumState::default()
    });
    for _ in 0..200 {
        env.step(&[1.0], &mut obs).unwrap();
        assert!(
            obs[0] < 10.05 && obs.iter().all(|v| v.is_finite()),
            "{obs:?}"
        );
    }
    assert!(
        obs[0] > 9.9,
        "the cart should be held at the limit: {obs:?}"
    );
}
