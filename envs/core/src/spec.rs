/// Which half of the paper's benchmark a task belongs to; the protocol (expert trajectory
/// counts, env steps per iteration, thinning) follows from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TaskFamily {
    /// The five basic tasks (rllab's Box2D tasks and the inverted double pendulum), horizon 500.
    Basic,
    /// The seven locomotion tasks (rllab's and Gymnasium's MuJoCo robots), horizon 1000.
    Locomotion,
}

/// How a task of a family is sampled per TRPO iteration, for its expert and every learner alike
/// (`docs/tasks.md`, after GAIL's protocol).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampling {
    /// Environment steps per iteration.
    pub steps_per_iteration: usize,
    /// Environment copies stepped side by side.
    pub num_envs: usize,
}

impl TaskFamily {
    /// 5,000 steps over 10 copies on basic tasks (one horizon of 500 each), 50,000 over 50 on
    /// locomotion (one horizon of 1,000 each).
    pub const fn sampling(self) -> Sampling {
        match self {
            Self::Basic => Sampling {
                steps_per_iteration: 5_000,
                num_envs: 10,
            },
            Self::Locomotion => Sampling {
                steps_per_iteration: 50_000,
                num_envs: 50,
            },
        }
    }

    /// The family's usual demonstration step ([`crate::TaskProtocol::demonstration_step`]): 5
    /// on the basic tasks (GAIL's for mountain car and the acrobot), 20 on locomotion (GAIL's
    /// for the MuJoCo tasks and Humanoid). A task may set its own (cart-pole: 10).
    pub const fn demonstration_step(self) -> usize {
        match self {
            Self::Basic => 5,
            Self::Locomotion => 20,
        }
    }
}

/// What a learner needs to know about a task before it sees an observation.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvSpec {
    /// Registry name, e.g. `cartpole`.
    pub name: &'static str,
    /// Basic or locomotion.
    pub family: TaskFamily,
    /// Length of an observation vector.
    pub obs_dim: usize,
    /// Length of an action vector; every component is clipped to `[-1, 1]`.
    pub act_dim: usize,
    /// What an action of `1.0` means in physical units per dimension (a force in N, a torque in
    /// N m, ...): the task's gear. Purely informative; tasks scale internally.
    pub action_scale: Vec<f32>,
    /// Episode length limit in control steps; reaching it sets `truncated`.
    pub horizon: usize,
    /// Simulated seconds per control step.
    pub control_dt: f32,
}

impl EnvSpec {
    /// Checks `action` against the spec, naming the task in the error.
    pub fn validate_action(&self, action: &[f32]) -> Result<(), crate::EnvError> {
        if action.len() != self.act_dim {
            return Err(crate::EnvError::ActionLength {
                task: self.name,
                expected: self.act_dim,
                got: action.len(),
            });
        }
        if let Some((index, &value)) = action.iter().enumerate().find(|(_, a)| !a.is_finite()) {
            return Err(crate::EnvError::ActionNotFinite {
                task: self.name,
                index,
                value,
            });
        }
        Ok(())
    }
}
