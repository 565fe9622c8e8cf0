//! Model-based controllers for the two swing-up tasks. The acrobot's is the teacher its expert
//! is distilled from (TRPO on the true reward plateaus before the links are held up; see the
//! repository README's expert table); the cart-pole's checks the simulator's linearisation.
//!
//! Each controller is classical and uses only the observation, so it can label any state a
//! student visits (DAgger):
//! - a swing-up phase that pumps energy into the pendulum until it reaches the upright level
//!   (cart-pole: Åström and Furuta 2000's energy law; acrobot: Spong 1995's "pumping" of the
//!   elbow against the shoulder's velocity), and
//! - a balancing phase, the discrete-time LQR of the task's own simulator linearised at the
//!   upright equilibrium by central finite differences over one control step ([`linearize`],
//!   [`lqr`]), switched on when the LQR's cost-to-go says the state is close enough.
//!
//! The gains come from the simulator rather than from textbook equations, so they include
//! everything our rapier model does (substeps, the inertia of the rectangles).

use envs_core::Env;

use crate::acrobot::{Acrobot, AcrobotState, LINK_INERTIA, LINK_LENGTH, LINK_MASS, TORQUE_LIMIT};
use crate::cartpole::{
    CART_MASS, CartpoleState, FORCE_LIMIT, GRAVITY, POLE_INERTIA, POLE_LENGTH, POLE_MASS,
};
use crate::cartpole_swingup::CartpoleSwingup;

/// A deterministic feedback law from observations to actions in `[-1, 1]`.
pub trait Controller: Send + Sync {
    /// Writes the action for observation `obs`.
    fn act(&self, obs: &[f32], action: &mut [f32]);
}

/// The teacher of task `name`'s expert, for tasks where TRPO alone does not reach the expert
/// criterion: the acrobot. (The cart-pole swing-up's TRPO expert holds the pole up since its
/// observation carries `cos theta, sin theta`; its controller stays as a check of the
/// simulator's linearisation and as a teacher for studies.)
pub fn teacher(name: &str) -> Option<Box<dyn Controller>> {
    match name {
        Acrobot::NAME => Some(Box::new(AcrobotController::new())),
        _ => None,
    }
}

/// Angle wrapped into `(-pi, pi]`.
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::PI;
    let wrapped = (angle + PI).rem_euclid(2.0 * PI) - PI;
    if wrapped <= -PI {
        wrapped + 2.0 * PI
    } else {
        wrapped
    }
}

/// Central finite-difference linearisation `x' ≈ A x + B u` of a one-input map `step(x, u)`
/// about the equilibrium `(0, 0)`, with step `h` in every coordinate.
pub fn linearize<const N: usize>(
    mut step: impl FnMut(&[f64; N], f64) -> [f64; N],
    h: f64,
) -> ([[f64; N]; N], [f64; N]) {
    let mut a = [[0.0; N]; N];
    for j in 0..N {
        let mut plus = [0.0; N];
        plus[j] = h;
        let mut minus = [0.0; N];
        minus[j] = -h;
        let (fp, fm) = (step(&plus, 0.0), step(&minus, 0.0));
        for i in 0..N {
            a[i][j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let (fp, fm) = (step(&[0.0; N], h), step(&[0.0; N], -h));
    let b = std::array::from_fn(|i| (fp[i] - fm[i]) / (2.0 * h));
    (a, b)
}

/// The infinite-horizon discrete LQR for `x' = A x + B u`, cost `sum x' diag(q) x + r u^2`:
/// the gain `K` of `u = -K x` and the cost-to-go matrix `P`, by iterating the Riccati
/// recursion to a fixed point.
///
/// The recursion is written in its symmetric ("Joseph") form, `P <- Q + r K'K + (A - BK)' P
/// (A - BK)`, symmetrised each pass: the textbook form `Q + A'PA - A'PB K` loses symmetry in
/// f64 and, on the cart-pole, diverges after having converged.
///
/// # Panics
/// If the recursion does not settle in 100,000 iterations (the pair is not stabilisable).
pub fn lqr<const N: usize>(
    a: &[[f64; N]; N],
    b: &[f64; N],
    q: &[f64; N],
    r: f64,
) -> ([f64; N], [[f64; N]; N]) {
    let mut p = [[0.0; N]; N];
    for i in 0..N {
        p[i][i] = q[i];
    }
    for _ in 0..100_000 {
        // K = (r + B'PB)^-1 B'PA.
        let pb: [f64; N] = std::array::from_fn(|i| (0..N).map(|m| p[i][m] * b[m]).sum());
        let bpb: f64 = (0..N).map(|i| b[i] * pb[i]).sum();
        let k: [f64; N] =
            std::array::from_fn(|j| (0..N).map(|i| pb[i] * a[i][j]).sum::<f64>() / (r + bpb));
        let closed: [[f64; N]; N] =
            std::array::from_fn(|i| std::array::from_fn(|j| a[i][j] - b[i] * k[j]));
        let p_closed: [[f64; N]; N] = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..N).map(|m| p[i][m] * closed[m][j]).sum())
        });
        let mut next = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                let quadratic: f64 = (0..N).map(|m| closed[m][i] * p_closed[m][j]).sum();
                next[i][j] = quadratic + r * k[i] * k[j] + if i == j { q[i] } else { 0.0 };
            }
        }
        let mut change: f64 = 0.0;
        for i in 0..N {
            for j in 0..N {
                let symmetric = 0.5 * (next[i][j] + next[j][i]);
                change = change.max((symmetric - p[i][j]).abs() / (1.0 + p[i][j].abs()));
                p[i][j] = symmetric;
            }
        }
        assert!(change.is_finite(), "the Riccati recursion diverged");
        if change < 1e-13 {
            return (k, p);
        }
    }
    panic!("the Riccati recursion did not converge: the linearisation is not stabilisable");
}

fn quadratic<const N: usize>(p: &[[f64; N]; N], x: &[f64; N]) -> f64 {
    (0..N)
        .map(|i| (0..N).map(|j| x[i] * p[i][j] * x[j]).sum::<f64>())
        .sum()
}

/// Åström–Furuta energy swing-up plus LQR balance for `cartpole-swingup`.
///
/// With `theta` from upright, the pole's energy relative to resting upright is
/// `E = J theta_dot^2 / 2 + m g l (cos theta - 1)` (`J` about the hinge, `l` the centre of mass's
/// distance from it), and a cart acceleration `a` changes it at `dE/dt = m l a theta_dot cos
/// theta`; so `a = k_E (-E) theta_dot cos theta` raises it to 0 monotonically. A centring term
/// `-(k_x x + k_v x_dot)` keeps the cart inside its 3 m track.
pub struct CartpoleSwingupController {
    gain: [f64; 4],
    cost_to_go: [[f64; 4]; 4],
}

// Gains picked by a grid search over 20 reset seeds (every combination of pump 0.5-8, centring
// 0.3-3, catch 30-150 was run); these held the pole up in all 20 with the highest return.
/// `k_E` of the energy law (1/(J s)).
const CARTPOLE_PUMP_GAIN: f64 = 8.0;
/// Cart centring gains on position (1/s^2) and velocity (1/s) during the swing-up.
const CARTPOLE_CENTRING: [f64; 2] = [3.0, 3.0];
/// Largest cart acceleration the swing-up asks for (m/s^2), about the actuator's 10 N / 1.1 kg.
const CARTPOLE_MAX_ACCEL: f64 = 20.0;
/// LQR cost-to-go below which balancing takes over (`Q = diag(1, 1, 20, 2)`, `R = 1`).
const CARTPOLE_CATCH: f64 = 150.0;

impl CartpoleSwingupController {
    /// Linearises a fresh [`CartpoleSwingup`] about upright and solves its LQR.
    pub fn new() -> Self {
        let mut env = CartpoleSwingup::new();
        let mut obs = [0.0f32; 5];
        let (a, b) = linearize::<4>(
            |x, u| {
                env.set_state(CartpoleState {
                    x: x[0] as f32,
                    x_dot: x[1] as f32,
                    theta: x[2] as f32,
                    theta_dot: x[3] as f32,
                });
                env.step(&[u as f32], &mut obs).expect("cart-pole steps");
                let s = env.state();
                [s.x, s.x_dot, s.theta, s.theta_dot].map(f64::from)
            },
            1e-3,
        );
        let (gain, cost_to_go) = lqr(&a, &b, &[1.0, 1.0, 20.0, 2.0], 1.0);
        Self { gain, cost_to_go }
    }
}

impl Default for CartpoleSwingupController {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller for CartpoleSwingupController {
    fn act(&self, obs: &[f32], action: &mut [f32]) {
        let [x, x_dot, cos, sin, theta_dot] =
            [obs[0], obs[1], obs[2], obs[3], obs[4]].map(f64::from);
        let theta = sin.atan2(cos);
        let z = [x, x_dot, theta, theta_dot];
        let u = if quadratic(&self.cost_to_go, &z) < CARTPOLE_CATCH {
            -(0..4).map(|i| self.gain[i] * z[i]).sum::<f64>()
        } else {
            let (m, g) = (f64::from(POLE_MASS), f64::from(GRAVITY));
            let l = f64::from(POLE_LENGTH) / 2.0;
            let j = f64::from(POLE_INERTIA) + m * l * l;
            let energy = 0.5 * j * theta_dot * theta_dot + m * g * l * (theta.cos() - 1.0);
            let pump = CARTPOLE_PUMP_GAIN * (-energy) * theta_dot * theta.cos();
            let centre = CARTPOLE_CENTRING[0] * x + CARTPOLE_CENTRING[1] * x_dot;
            let accel = (pump - centre).clamp(-CARTPOLE_MAX_ACCEL, CARTPOLE_MAX_ACCEL);
            (f64::from(CART_MASS) + m) * accel / f64::from(FORCE_LIMIT)
        };
        action[0] = u.clamp(-1.0, 1.0) as f32;
    }
}

/// Spong-style pumping swing-up plus LQR balance for `acrobot`.
///
/// The elbow angle `q2` (relative to link 1) is made to follow
/// `q2* = A (2 / pi) atan(k_p p1) clamp(k_E (E_up - E), -1, 1)` by collocated partial feedback
/// linearisation ([`elbow_torque`]): folding the second link in step with the swing feeds
/// energy in each half swing (Spong 1995), in proportion to the energy still missing, and the
/// same motion in antiphase takes energy out after an overshoot. Two changes to Spong's law:
/// the phase comes from the angular momentum about the shoulder `p1` rather than from the
/// shoulder's velocity, since the elbow torque moves the latter within one 20 ms control step
/// and the loop then chatters; and the energy factor, without which the links overshoot and
/// spin. Near upright `(pi, pi)` the LQR of the linearised simulator takes over.
pub struct AcrobotController {
    gain: [f64; 4],
    cost_to_go: [[f64; 4]; 4],
    upright_energy: f64,
}

// Gains picked by a grid search over 20 reset seeds (729 combinations around Spong's kp 61.2,
// kd 35.8), then checked on 100 others: 99 of those were brought up and held.
/// `A`: the largest elbow angle the pump asks for (rad).
const ACROBOT_PUMP_AMPLITUDE: f64 = 2.75;
/// `k_p`: how sharply the pump switches with the momentum's sign (1/(kg m^2/s)).
const ACROBOT_MOMENTUM_GAIN: f64 = 15.0;
/// `k_E`: the energy deficit (J) times this is the pump's share of `A`.
const ACROBOT_ENERGY_GAIN: f64 = 0.2;
/// Elbow PD gains (1/s^2, 1/s) of the linearised elbow `q2_ddot = v`.
const ACROBOT_ELBOW_PD: [f64; 2] = [140.0, 30.0];
/// LQR cost-to-go below which balancing takes over (`Q = diag(10, 10, 1, 1)`, `R = 1`).
const ACROBOT_CATCH: f64 = 1000.0;

impl AcrobotController {
    /// Linearises a fresh [`Acrobot`] about upright and solves its LQR.
    pub fn new() -> Self {
        use std::f64::consts::PI;
        let mut env = Acrobot::new();
        let mut obs = [0.0f32; 6];
        let (a, b) = linearize::<4>(
            |x, u| {
                env.set_state(AcrobotState {
                    theta1: (PI + x[0]) as f32,
                    theta2: (PI + x[1]) as f32,
                    omega1: x[2] as f32,
                    omega2: x[3] as f32,
                });
                env.step(&[u as f32], &mut obs).expect("acrobot steps");
                let s = env.state();
                [
                    f64::from(s.theta1) - PI,
                    f64::from(s.theta2) - PI,
                    f64::from(s.omega1),
                    f64::from(s.omega2),
                ]
            },
            1e-3,
        );
        let (gain, cost_to_go) = lqr(&a, &b, &[10.0, 10.0, 1.0, 1.0], 1.0);
        let upright_energy = f64::from(
            AcrobotState {
                theta1: PI as f32,
                theta2: PI as f32,
                omega1: 0.0,
                omega2: 0.0,
            }
            .energy(),
        );
        Self {
            gain,
            cost_to_go,
            upright_energy,
        }
    }
}

impl Default for AcrobotController {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller for AcrobotController {
    fn act(&self, obs: &[f32], action: &mut [f32]) {
        use std::f64::consts::PI;
        let [s1, c1, omega1, s2, c2, omega2] =
            [obs[0], obs[1], obs[2], obs[3], obs[4], obs[5]].map(f64::from);
        let (theta1, theta2) = (s1.atan2(c1), s2.atan2(c2));
        let z = [
            wrap_angle(theta1 - PI),
            wrap_angle(theta2 - PI),
            omega1,
            omega2,
        ];
        let u = if quadratic(&self.cost_to_go, &z) < ACROBOT_CATCH {
            -(0..4).map(|i| self.gain[i] * z[i]).sum::<f64>()
        } else {
            let state = AcrobotState {
                theta1: theta1 as f32,
                theta2: theta2 as f32,
                omega1: omega1 as f32,
                omega2: omega2 as f32,
            };
            let (q2, q1_dot, q2_dot) = (wrap_angle(theta2 - theta1), omega1, omega2 - omega1);
            let missing = self.upright_energy - f64::from(state.energy());
            let target = ACROBOT_PUMP_AMPLITUDE
                * std::f64::consts::FRAC_2_PI
                * (ACROBOT_MOMENTUM_GAIN * shoulder_momentum(q2, q1_dot, q2_dot)).atan()
                * (ACROBOT_ENERGY_GAIN * missing).clamp(-1.0, 1.0);
            let elbow_accel = ACROBOT_ELBOW_PD[0] * (target - q2) - ACROBOT_ELBOW_PD[1] * q2_dot;
            elbow_torque(theta1, q2, q1_dot, q2_dot, elbow_accel) / f64::from(TORQUE_LIMIT)
        };
        action[0] = u.clamp(-1.0, 1.0) as f32;
    }
}

/// The acrobot's angular momentum about the shoulder, `p1 = M11 q1_dot + M12 q2_dot`: the
/// elbow torque is internal, so only gravity changes it, and a law driven by it does not feed
/// its own output back within a control step (one driven by `q1_dot` chatters at 20 ms).
fn shoulder_momentum(q2: f64, q1_dot: f64, q2_dot: f64) -> f64 {
    let [m11, m12, _] = acrobot_mass_matrix(q2);
    m11 * q1_dot + m12 * q2_dot
}

/// `[M11, M12, M22]` of the acrobot's mass matrix in the coordinates of [`elbow_torque`].
fn acrobot_mass_matrix(q2: f64) -> [f64; 3] {
    let (m, l, lc, i) = (
        f64::from(LINK_MASS),
        f64::from(LINK_LENGTH),
        f64::from(LINK_LENGTH) / 2.0,
        f64::from(LINK_INERTIA),
    );
    let c2 = q2.cos();
    [
        m * lc * lc + m * (l * l + lc * lc + 2.0 * l * lc * c2) + 2.0 * i,
        m * (lc * lc + l * lc * c2) + i,
        m * lc * lc + i,
    ]
}

/// The elbow torque that gives the acrobot elbow acceleration `q2_ddot` (collocated partial
/// feedback linearisation, Spong 1995), from the equations of motion of two uniform links in
/// the coordinates `q1` (link 1 from hanging, counter-clockwise) and `q2` (elbow, relative):
/// `M(q2) q_ddot + h(q, q_dot) + phi(q) = (0, tau)`.
fn elbow_torque(q1: f64, q2: f64, q1_dot: f64, q2_dot: f64, q2_ddot: f64) -> f64 {
    let (m, l, lc) = (
        f64::from(LINK_MASS),
        f64::from(LINK_LENGTH),
        f64::from(LINK_LENGTH) / 2.0,
    );
    let g = f64::from(crate::acrobot::GRAVITY);
    let s2 = q2.sin();
    let [m11, m12, m22] = acrobot_mass_matrix(q2);
    let h1 = -m * l * lc * s2 * (2.0 * q1_dot * q2_dot + q2_dot * q2_dot);
    let h2 = m * l * lc * s2 * q1_dot * q1_dot;
    let phi2 = m * lc * g * (q1 + q2).sin();
    let phi1 = (m * lc + m * l) * g * q1.sin() + phi2;
    (m22 - m12 * m12 / m11) * q2_ddot + h2 + phi2 - m12 * (h1 + phi1) / m11
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `controller` on `env` for one 500-step episode from `seed`; returns (terminated,
    /// mean reward of the last 100 steps, return).
    fn episode(env: &mut dyn Env, controller: &dyn Controller, seed: u64) -> (bool, f64, f64) {
        let spec = env.spec().clone();
        let mut obs = vec![0.0f32; spec.obs_dim];
        let mut act = vec![0.0f32; spec.act_dim];
        env.reset(seed, &mut obs);
        let mut rewards = Vec::new();
        for _ in 0..spec.horizon {
            controller.act(&obs, &mut act);
            let step = env.step(&act, &mut obs).expect("steps");
            rewards.push(f64::from(step.reward));
            if step.terminated {
                return (true, f64::NAN, rewards.iter().sum());
            }
        }
        let tail = rewards[rewards.len() - 100..].iter().sum::<f64>() / 100.0;
        (false, tail, rewards.iter().sum())
    }

    #[test]
    fn wrap_angle_maps_into_the_half_open_interval() {
        use std::f64::consts::PI;
        assert!((wrap_angle(2.0 * PI + 0.1) - 0.1).abs() < 1e-12);
        assert!((wrap_angle(-0.1 - 4.0 * PI) + 0.1).abs() < 1e-12);
        assert!((wrap_angle(PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
    }

    /// LQR of the double integrator with a known closed-form Riccati solution: for `x' = x + u`
    /// (scalar), `q = r = 1`, `P = (1 + sqrt 5) / 2` and `K = P / (1 + P)`.
    #[test]
    fn lqr_matches_the_scalar_riccati_solution() {
        let (k, p) = lqr::<1>(&[[1.0]], &[1.0], &[1.0], 1.0);
        let golden = (1.0 + 5f64.sqrt()) / 2.0;
        assert!((p[0][0] - golden).abs() < 1e-9, "{p:?}");
        assert!((k[0] - golden / (1.0 + golden)).abs() < 1e-9, "{k:?}");
    }

    /// The teachers bring the pendulum up and hold it (the expert criterion: no termination and
    /// a mean reward over the last 100 steps of at least 0.95 for the swing-up, -0.3 for the
    /// acrobot) from 20 reset seeds the gains were not tuned on; the acrobot's teacher misses
    /// about 1 in 100, so one miss in 20 is allowed.
    #[test]
    fn teachers_swing_up_and_hold() {
        let cases: [(Box<dyn Env>, f64, usize); 2] = [
            (Box::new(CartpoleSwingup::new()), 0.95, 20),
            (Box::new(Acrobot::new()), -0.3, 19),
        ];
        let teachers: [Box<dyn Controller>; 2] = [
            Box::new(CartpoleSwingupController::new()),
            Box::new(AcrobotController::new()),
        ];
        for ((mut env, threshold, needed), teacher) in cases.into_iter().zip(teachers) {
            let name = env.spec().name;
            let held = (200..220)
                .filter(|&seed| {
                    let (terminated, tail, _) = episode(env.as_mut(), teacher.as_ref(), seed);
                    !terminated && tail >= threshold
                })
                .count();
            assert!(held >= needed, "{name}: held in {held} of 20 episodes");
        }
    }

    /// The LQR computed from the finite-difference linearisation stabilises the nonlinear
    /// simulator: from 0.2 m and 0.05 rad off upright, 10 s of balancing bring the cart-pole
    /// back to the equilibrium.
    #[test]
    fn cartpole_lqr_returns_the_simulator_to_upright() {
        let controller = CartpoleSwingupController::new();
        let mut env = CartpoleSwingup::new();
        let mut obs = [0.0f32; 5];
        env.set_state(CartpoleState {
            x: 0.2,
            x_dot: 0.0,
            theta: 0.05,
            theta_dot: 0.0,
        });
        let mut act = [0.0f32];
        for _ in 0..200 {
            let s = env.state();
            let (sin, cos) = s.theta.sin_cos();
            controller.act(&[s.x, s.x_dot, cos, sin, s.theta_dot], &mut act);
            env.step(&act, &mut obs).expect("steps");
        }
        let s = env.state();
        assert!(s.x.abs() < 1e-3 && s.theta.abs() < 1e-4, "{s:?}");
    }
}
