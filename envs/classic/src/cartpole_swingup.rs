//! `cartpole-swingup`: swing the pole up from hanging and keep it up (rllab
//! `box2d/cartpole_swingup_env.py`, same model as [`crate::Cartpole`]).

use envs_core::{ExpertCriterion, StartingPolicy, TaskProtocol};

use crate::task::basic;
use envs_core::EnvRng;
use rand::Rng;

use crate::cartpole::{CONTROL_DT, CartpoleModel, CartpoleState, FORCE_LIMIT};
use crate::task::{Classic, ClassicTask};

/// `cartpole-swingup`: the cart-pole of [`crate::Cartpole`] started hanging down.
///
/// | | rllab `CartpoleSwingupEnv` (Box2D) | this task (rapier2d) |
/// |---|---|---|
/// | model, step, action | as `cartpole` | as [`crate::Cartpole`] (4 substeps of 12.5 ms, `10 a` N) |
/// | observation | x, x_dot, theta, theta_dot, theta unwrapped | x, x_dot, cos theta, sin theta, theta_dot (5) |
/// | reset | x ~ U(-1, 1), x_dot ~ U(-2, 2), theta ~ U(pi - 1, pi + 1), theta_dot ~ U(-3, 3) | same |
/// | reward | -100 on termination, else -1 if abs(x) > 3, else cos theta | -100 on termination, else cos theta |
/// | termination | abs(x) > 3 | same |
///
/// Deviations: those of [`crate::Cartpole`]. rllab's "-1 beyond the reward range" branch cannot
/// fire (its range equals the termination bound, 3), so it is left out. The observation gives
/// the pole angle as `(cos theta, sin theta)` instead of rllab's unwrapped Box2D angle (the
/// convention of dm_control's swing-ups and of our acrobot). Measured reason: with the unwrapped
/// angle, upright reads 0 or `2 pi` depending on which way the pole went over, and neither
/// TRPO on the true reward (8.4M steps: deterministic return 206-235, never held) nor GAIL
/// (3M steps: scaled score 0.24) learned to hold it, where with `(cos, sin)` GAIL reached 0.78
/// in the same 3M steps and the DAgger expert needed one round instead of six (one-off probes
/// against a since-replaced DAgger expert; what a command reproduces is TRPO holding the pole
/// after 1.19M steps, `compare expert --task cartpole-swingup`).
pub type CartpoleSwingup = Classic<CartpoleSwingupTask>;

/// [`CartpoleSwingup`]'s reset, observation, reward and termination, on the cart-pole's model.
pub struct CartpoleSwingupTask;

const MAX_CART_POS: f32 = 3.0;

impl ClassicTask for CartpoleSwingupTask {
    const NAME: &'static str = "cartpole-swingup";
    // From a random policy no adversarial learner held the pole up in 3M steps (scaled scores
    // 0.14-0.60 over 5 seeds); started from BC's policy, which swings the pole up but lets it
    // fall, GAIL and EB-GAIL held it within 100k steps, so this task starts from cloning and
    // gets 1M. The reward is cos(theta): upright is 1.
    const PROTOCOL: TaskProtocol = basic(
        1_000_000,
        StartingPolicy::Cloned,
        ExpertCriterion::Held {
            steps: 100,
            min_mean_reward: 0.95,
        },
    );
    const OBS_DIM: usize = 5;
    const ACTION_SCALE: f32 = FORCE_LIMIT;
    const CONTROL_DT: f32 = CONTROL_DT;
    type Model = CartpoleModel;

    fn initial_state(_model: &CartpoleModel, rng: &mut EnvRng) -> CartpoleState {
        use std::f32::consts::PI;
        CartpoleState {
            x: rng.random_range(-1.0..1.0),
            x_dot: rng.random_range(-2.0..2.0),
            theta: rng.random_range(PI - 1.0..PI + 1.0),
            theta_dot: rng.random_range(-3.0..3.0),
        }
    }

    /// `[x, x_dot, cos theta, sin theta, theta_dot]`.
    fn observe(state: &CartpoleState, obs: &mut [f32]) {
        let (sin, cos) = state.theta.sin_cos();
        obs.copy_from_slice(&[state.x, state.x_dot, cos, sin, state.theta_dot]);
    }

    fn reward(state: &CartpoleState, _force: f32) -> f32 {
        if Self::is_terminal(state) {
            -100.0
        } else {
            state.theta.cos()
        }
    }

    fn is_terminal(state: &CartpoleState) -> bool {
        state.x.abs() > MAX_CART_POS
    }
}
