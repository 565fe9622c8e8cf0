//! `cartpole-swingup`: swing the pole up from hanging and keep it up (rllab
//! `box2d/cartpole_swingup_env.py`, same model as [`crate::Cartpole`]).

use envs_core::{Env, EnvError, EnvRng, EnvSpec, Step, TaskFamily};
use rand::{Rng, SeedableRng};

use crate::cartpole::{CONTROL_DT, CartpolePhysics, CartpoleState, DEFAULT_SUBSTEPS, FORCE_LIMIT};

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
pub struct CartpoleSwingup {
    spec: EnvSpec,
    physics: CartpolePhysics,
}

const MAX_CART_POS: f32 = 3.0;

impl CartpoleSwingup {
    /// Registry name.
    pub const NAME: &'static str = "cartpole-swingup";

    /// Builds the task with the cart-pole's [`DEFAULT_SUBSTEPS`]; call [`Env::reset`] before
    /// stepping.
    pub fn new() -> Self {
        Self::with_substeps(DEFAULT_SUBSTEPS)
    }

    /// Builds the task with `substeps` integration substeps per control step.
    pub fn with_substeps(substeps: usize) -> Self {
        Self {
            spec: EnvSpec {
                name: Self::NAME,
                family: TaskFamily::Basic,
                obs_dim: 5,
                act_dim: 1,
                action_scale: vec![FORCE_LIMIT],
                horizon: 500,
                control_dt: CONTROL_DT,
            },
            physics: CartpolePhysics::new(substeps),
        }
    }

    /// The current state.
    pub fn state(&self) -> CartpoleState {
        self.physics.state()
    }

    /// Puts the system in `state` (for tests and demonstrations); the next `step` starts there.
    pub fn set_state(&mut self, state: CartpoleState) {
        self.physics.set_state(state);
    }

    /// Whether `state` ends the episode.
    pub fn is_terminal(state: &CartpoleState) -> bool {
        state.x.abs() > MAX_CART_POS
    }

    /// The reward for arriving in `state`.
    pub fn reward(state: &CartpoleState) -> f32 {
        if Self::is_terminal(state) {
            -100.0
        } else {
            state.theta.cos()
        }
    }
}

impl Default for CartpoleSwingup {
    fn default() -> Self {
        Self::new()
    }
}

impl Env for CartpoleSwingup {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        use std::f32::consts::PI;
        let mut rng = EnvRng::seed_from_u64(seed);
        let state = CartpoleState {
            x: rng.random_range(-1.0..1.0),
            x_dot: rng.random_range(-2.0..2.0),
            theta: rng.random_range(PI - 1.0..PI + 1.0),
            theta_dot: rng.random_range(-3.0..3.0),
        };
        self.physics.reset_to(state);
        write_observation(&self.physics.state(), obs);
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        self.physics.step(FORCE_LIMIT * action[0]);
        let state = self.physics.state();
        write_observation(&state, obs);
        Ok(Step {
            reward: Self::reward(&state),
            terminated: Self::is_terminal(&state),
            ..Step::default()
        })
    }
}

/// Writes `[x, x_dot, cos theta, sin theta, theta_dot]`.
fn write_observation(state: &CartpoleState, obs: &mut [f32]) {
    let (sin, cos) = state.theta.sin_cos();
    obs.copy_from_slice(&[state.x, state.x_dot, cos, sin, state.theta_dot]);
}
