//! Reward and termination formulas on hand-made states, and the step's use of them.

use envs_classic::{
    Acrobot, AcrobotState, Cartpole, CartpoleState, CartpoleSwingup, DoublePendulum,
    DoublePendulumState, MountainCar, MountainCarState,
};
use envs_core::Env;
use std::f32::consts::PI;

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-4 * (1.0 + b.abs())
}

#[test]
fn cartpole_reward_and_termination() {
    let s = CartpoleState {
        x: 1.0,
        x_dot: 3.0,
        theta: 0.1,
        theta_dot: -2.0,
    };
    assert!(!Cartpole::is_terminal(&s));
    // 10 - (1 - cos 0.1) - 1e-5 * 5^2
    assert!(close(
        Cartpole::reward(&s, 5.0),
        10.0 - (1.0 - 0.1f32.cos()) - 25e-5
    ));
    for s in [
        CartpoleState { x: 2.41, ..s },
        CartpoleState { x: -2.41, ..s },
        CartpoleState { theta: 0.21, ..s },
        CartpoleState { theta: -0.21, ..s },
    ] {
        assert!(Cartpole::is_terminal(&s), "{s:?}");
        assert_eq!(Cartpole::reward(&s, 5.0), 0.0);
    }
    // Through step: a cart at the edge moving out terminates with reward 0.
    let mut env = Cartpole::new();
    let mut obs = [0.0; 4];
    env.reset(0, &mut obs);
    env.set_state(CartpoleState {
        x: 2.39,
        x_dot: 2.0,
        theta: 0.0,
        theta_dot: 0.0,
    });
    let step = env.step(&[1.0], &mut obs).unwrap();
    assert!(
        step.terminated && step.reward == 0.0 && obs[0] > 2.4,
        "{step:?} {obs:?}"
    );
    // And from the middle, the step's reward is the formula on the new state.
    env.set_state(CartpoleState {
        x: 0.0,
        x_dot: 0.0,
        theta: 0.05,
        theta_dot: 0.0,
    });
    let step = env.step(&[0.5], &mut obs).unwrap();
    assert_eq!(step.reward, Cartpole::reward(&env.state(), 5.0));
    assert!(!step.terminated && !step.truncated);
}

#[test]
fn swingup_reward_and_termination() {
    let s = CartpoleState {
        x: 0.0,
        x_dot: 0.0,
        theta: 0.0,
        theta_dot: 0.0,
    };
    assert!(close(CartpoleSwingup::reward(&s, 0.0), 1.0));
    assert!(close(
        CartpoleSwingup::reward(&CartpoleState { theta: PI, ..s }, 0.0),
        -1.0
    ));
    // Unwrapped: a full turn later the reward is the same.
    assert!(close(
        CartpoleSwingup::reward(
            &CartpoleState {
                theta: 2.0 * PI,
                ..s
            },
            0.0
        ),
        1.0
    ));
    let out = CartpoleState { x: 3.01, ..s };
    assert!(CartpoleSwingup::is_terminal(&out) && CartpoleSwingup::reward(&out, 0.0) == -100.0);
    assert!(!CartpoleSwingup::is_terminal(&CartpoleState {
        x: -2.99,
        ..s
    }));
    let mut env = CartpoleSwingup::new();
    let mut obs = [0.0; 5];
    env.reset(4, &mut obs);
    let theta = env.state().theta;
    assert!((PI - 1.0..PI + 1.0).contains(&theta), "{obs:?}");
    // The observation carries the angle as its cosine and sine.
    assert!((obs[2] - theta.cos()).abs() < 1e-6 && (obs[3] - theta.sin()).abs() < 1e-6);
    env.set_state(CartpoleState {
        x: -2.99,
        x_dot: -3.0,
        ..s
    });
    let step = env.step(&[-1.0], &mut obs).unwrap();
    assert!(step.terminated && step.reward == -100.0, "{step:?}");
}

#[test]
fn mountain_car_reward_and_termination() {
    let s = MountainCarState {
        x: 0.2,
        y: 0.5,
        ..MountainCarState::default()
    };
    assert!(close(MountainCar::reward(&s, 0.0), -0.5));
    assert!(!MountainCar::is_terminal(&s));
    assert!(MountainCar::is_terminal(&MountainCarState { x: 0.6, ..s }));
    assert!(MountainCar::is_terminal(&MountainCarState { x: -2.0, ..s }));
    assert!(!MountainCar::is_terminal(&MountainCarState {
        x: -1.99,
        ..s
    }));
    // The track: bottom 0 at x = 0, rims 2 at x = +-2.
    assert!(envs_classic::track_height(0.0).abs() < 1e-6);
    assert!(
        close(envs_classic::track_height(2.0), 2.0) && close(envs_classic::track_height(-2.0), 2.0)
    );
    // Reset: at the bottom, resting (centre about 0.15 above the track), x velocity in (-1, 1).
    let mut env = MountainCar::new();
    let mut obs = [0.0; 2];
    env.reset(3, &mut obs);
    let r = env.state();
    assert!(
        r.x.abs() < 1e-3 && (0.14..0.155).contains(&r.y) && obs[1].abs() < 1.0,
        "{r:?}"
    );
    // Through step: a car near the goal moving fast reaches it; the reward is -1 + height.
    env.place_on_track(0.58, 2.0);
    let step = env.step(&[1.0], &mut obs).unwrap();
    assert!(step.terminated && obs[0] >= 0.6, "{step:?} {obs:?}");
    assert_eq!(step.reward, MountainCar::reward(&env.state(), 1.0));
}

#[test]
fn acrobot_reward_and_state() {
    let down = AcrobotState::default();
    // Hanging: the tip at (0, -2), 4 below the target (0, 2).
    assert!(close(Acrobot::reward(&down, 0.0), -4.0));
    let up = AcrobotState {
        theta1: PI,
        theta2: PI,
        ..down
    };
    assert!(Acrobot::reward(&up, 0.0).abs() < 1e-5);
    let level = AcrobotState {
        theta1: PI / 2.0,
        theta2: PI / 2.0,
        ..down
    };
    // Both links pointing along +x (counter-clockwise from hanging): tip at (2, 0).
    let tip = level.tip();
    assert!(close(tip[0], 2.0) && tip[1].abs() < 1e-5, "{tip:?}");
    assert!(close(Acrobot::reward(&level, 0.0), -(8.0f32).sqrt()));
    // Observation order: sin, cos, omega of link 1, then of link 2; angles absolute.
    let mut env = Acrobot::new();
    let mut obs = [0.0; 6];
    env.reset(0, &mut obs);
    let s = AcrobotState {
        theta1: 0.4,
        theta2: -0.7,
        omega1: 1.5,
        omega2: -0.5,
    };
    env.set_state(s);
    let got = env.state();
    assert!(
        close(got.theta1, 0.4) && close(got.theta2, -0.7) && close(got.omega2, -0.5),
        "{got:?}"
    );
    let step = env.step(&[0.0], &mut obs).unwrap();
    let after = env.state();
    let expect = [
        after.theta1.sin(),
        after.theta1.cos(),
        after.omega1,
        after.theta2.sin(),
        after.theta2.cos(),
        after.omega2,
    ];
    assert_eq!(obs, expect);
    assert!(!step.terminated && step.reward == Acrobot::reward(&after, 0.0));
    // The torque acts on joint 2 only: from rest hanging, +1 spins link 2 counter-clockwise and
    // link 1 the other way.
    env.set_state(down);
    env.step(&[1.0], &mut obs).unwrap();
    let after = env.state();
    assert!(after.omega2 > 0.0 && after.omega1 < 0.0, "{after:?}");
}

#[test]
fn double_pendulum_reward_termination_and_observation() {
    let up = DoublePendulumState::default();
    // Upright tip at height 1.2: 10 - (1.2 - 2)^2.
    assert!(close(DoublePendulum::reward(&up, 0.0), 10.0 - 0.64));
    assert!(!DoublePendulum::is_terminal(&up));
    let moving = DoublePendulumState {
        x: 1.0,
        q1_dot: 2.0,
        q2_dot: 1.0,
        ..up
    };
    // x_tip = 1: 0.01 * 1 + 0.64, and 1e-3 * 4 + 5e-3 * 1.
    assert!(close(
        DoublePendulum::reward(&moving, 0.0),
        10.0 - 0.65 - 0.009
    ));
    // Tip height 1.2 cos(q1) when the poles are aligned: above 1 at 0.5 rad, not at 0.6.
    assert!(!DoublePendulum::is_terminal(&DoublePendulumState {
        q1: 0.5,
        ..up
    }));
    assert!(DoublePendulum::is_terminal(&DoublePendulumState {
        q1: 0.6,
        ..up
    }));
    // A positive q1 leans the poles towards +x (MuJoCo's convention).
    let lean = DoublePendulumState {
        q1: 0.3,
        q2: 0.2,
        ..up
    };
    let tip = lean.tip();
    assert!(
        close(tip[0], 0.6 * (0.3f32.sin() + 0.5f32.sin())),
        "{tip:?}"
    );
    // Observation: x, sin q1, sin q2, cos q1, cos q2, velocities clipped to +-10.
    let mut env = DoublePendulum::new();
    let mut obs = [0.0; 8];
    env.reset(5, &mut obs);
    assert!(
        obs[1].abs() <= 20f32.to_radians().sin() && obs[0] == 0.0 && obs[5..] == [0.0; 3],
        "{obs:?}"
    );
    env.set_state(DoublePendulumState {
        x: 0.5,
        q1: 0.1,
        q2: -0.2,
        x_dot: 30.0,
        q1_dot: -30.0,
        q2_dot: 3.0,
    });
    let got = env.state();
    assert!(
        close(got.q1, 0.1) && close(got.q2, -0.2) && close(got.x_dot, 30.0),
        "{got:?}"
    );
    let step = env.step(&[0.0], &mut obs).unwrap();
    let s = env.state();
    assert_eq!(
        obs[..5],
        [s.x, s.q1.sin(), s.q2.sin(), s.q1.cos(), s.q2.cos()]
    );
    assert!(
        obs[5] == 10.0 && obs[6] == -10.0 && s.x_dot > 10.0,
        "{obs:?}"
    );
    assert_eq!(step.reward, DoublePendulum::reward(&s, 0.0));
    // Pushing right accelerates the cart right.
    env.set_state(up);
    env.step(&[1.0], &mut obs).unwrap();
    assert!(env.state().x_dot > 0.0);
}
