//! The part every basic task shares: the spec, seeded reset, the control step and the [`Env`]
//! implementation. Each task supplies a [`ClassicTask`]: its rapier model (a [`ClassicModel`]),
//! and its initial-state distribution, observation, reward and termination.

use envs_core::{Env, EnvError, EnvRng, EnvSpec, Step, TaskFamily};
use rand::SeedableRng;

/// Substeps per control step used by `new` (see the crate README for the accuracy study).
pub const DEFAULT_SUBSTEPS: usize = 4;

/// The rapier model of a basic task: built once, restored at every reset, stepped under the
/// force or torque of its one actuator. The two cart-pole tasks share one.
pub trait ClassicModel: Send + 'static {
    /// The physical state the task's observation, reward and termination are functions of.
    type State: Copy;

    /// The model built with `substeps` integration substeps per control step.
    fn build(substeps: usize) -> Self;
    /// The current state.
    fn state(&self) -> Self::State;
    /// Puts the system in `state`; the next step starts there.
    fn set_state(&mut self, state: Self::State);
    /// Restores the world as it was built (contacts, warm starts and all).
    fn restore(&mut self);
    /// One control step under the actuator's force or torque `control`; returns the state it
    /// arrives in (the acrobot's has its link speeds clamped).
    fn advance(&mut self, control: f32) -> Self::State;
}

/// The state of task `T`'s model.
pub type State<T> = <<T as ClassicTask>::Model as ClassicModel>::State;

/// What one basic task adds to its model: its name and dimensions, its initial-state
/// distribution, observation, reward and termination. Every basic task has one actuator and a
/// horizon of 500 steps.
pub trait ClassicTask: Send + 'static {
    /// Registry name.
    const NAME: &'static str;
    /// What the paper's protocol asks of this task (its dataset sizes, budget, starting
    /// policy and expert criterion).
    const PROTOCOL: envs_core::TaskProtocol;
    /// Observation length.
    const OBS_DIM: usize;
    /// What an action of 1 means: the force (N) or torque (N m) of the actuator.
    const ACTION_SCALE: f32;
    /// Seconds per control step.
    const CONTROL_DT: f32;
    /// The rapier model.
    type Model: ClassicModel;

    /// An initial state drawn from `rng`, called on the restored model.
    fn initial_state(model: &Self::Model, rng: &mut EnvRng) -> State<Self>;
    /// Writes the observation of `state`.
    fn observe(state: &State<Self>, obs: &mut [f32]);
    /// The reward for arriving in `state` under the force or torque `control` (only the
    /// cart-pole charges for it).
    fn reward(state: &State<Self>, control: f32) -> f32;
    /// Whether `state` ends the episode; no state does by default.
    fn is_terminal(_state: &State<Self>) -> bool {
        false
    }
}

/// A basic task on rapier2d: the generic [`Env`] over a [`ClassicTask`].
pub struct Classic<T: ClassicTask> {
    spec: EnvSpec,
    model: T::Model,
}

impl<T: ClassicTask> Classic<T> {
    /// Registry name.
    pub const NAME: &'static str = T::NAME;

    /// Builds the task with [`DEFAULT_SUBSTEPS`]; call [`Env::reset`] before stepping.
    pub fn new() -> Self {
        Self::with_substeps(DEFAULT_SUBSTEPS)
    }

    /// Builds the task with `substeps` integration substeps per control step (for accuracy
    /// studies; the task is defined with [`DEFAULT_SUBSTEPS`]).
    pub fn with_substeps(substeps: usize) -> Self {
        Self {
            spec: EnvSpec {
                name: T::NAME,
                family: TaskFamily::Basic,
                obs_dim: T::OBS_DIM,
                act_dim: 1,
                action_scale: vec![T::ACTION_SCALE],
                horizon: 500,
                control_dt: T::CONTROL_DT,
            },
            model: T::Model::build(substeps),
        }
    }

    /// The current state.
    pub fn state(&self) -> State<T> {
        self.model.state()
    }

    /// Puts the system in `state` (for tests and demonstrations); the next `step` starts there.
    pub fn set_state(&mut self, state: State<T>) {
        self.model.set_state(state);
    }

    /// Whether `state` ends the episode.
    pub fn is_terminal(state: &State<T>) -> bool {
        T::is_terminal(state)
    }

    /// The reward for arriving in `state` under the actuator's force or torque `control`.
    pub fn reward(state: &State<T>, control: f32) -> f32 {
        T::reward(state, control)
    }

    /// The model, for what only one task has (the mountain car's `place_on_track`).
    pub(crate) fn model_mut(&mut self) -> &mut T::Model {
        &mut self.model
    }
}

impl<T: ClassicTask> Default for Classic<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: ClassicTask> Env for Classic<T> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        let mut rng = EnvRng::seed_from_u64(seed);
        self.model.restore();
        let state = T::initial_state(&self.model, &mut rng);
        self.model.set_state(state);
        T::observe(&self.model.state(), obs);
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        let control = T::ACTION_SCALE * action[0];
        let state = self.model.advance(control);
        T::observe(&state, obs);
        Ok(Step {
            reward: T::reward(&state, control),
            terminated: T::is_terminal(&state),
            ..Step::default()
        })
    }
}

/// The registry's entry of the basic task `T`.
pub const fn entry<T: ClassicTask>() -> envs_core::TaskEntry {
    envs_core::TaskEntry {
        name: T::NAME,
        make: make_boxed::<T>,
        protocol: T::PROTOCOL,
    }
}

fn make_boxed<T: ClassicTask>() -> Box<dyn Env> {
    Box::new(Classic::<T>::new())
}

/// A basic task's protocol: Figure 2's sizes 1, 4, 7, 10 (a one-size comparison uses 10), with
/// its budget, starting policy and expert criterion, and demonstrations subsampled by 5 (GAIL's
/// step for mountain car and the acrobot; cart-pole sets its own 10).
pub(crate) const fn basic(
    budget: u64,
    start: envs_core::StartingPolicy,
    expert: envs_core::ExpertCriterion,
) -> envs_core::TaskProtocol {
    envs_core::TaskProtocol {
        dataset_sizes: &[1, 4, 7, 10],
        default_trajectories: 10,
        budget,
        demonstration_step: envs_core::TaskFamily::Basic.demonstration_step(),
        paper_budget: 1_500_000,
        start,
        expert,
    }
}
