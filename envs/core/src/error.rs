/// Everything that can go wrong when talking to an environment.
///
/// Each variant names the task, so a message read in a long sweep's log says where it came from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvError {
    /// The action vector has the wrong number of components.
    #[error("task `{task}`: action has {got} components, the task takes {expected}")]
    ActionLength {
        /// Task name.
        task: &'static str,
        /// The task's action dimension.
        expected: usize,
        /// Length of the action passed.
        got: usize,
    },
    /// An action component is NaN or infinite.
    #[error(
        "task `{task}`: action component {index} is {value}; actions must be finite (they are clipped to [-1, 1])"
    )]
    ActionNotFinite {
        /// Task name.
        task: &'static str,
        /// First offending component.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// `step` was called before the first `reset` or after the episode ended.
    #[error("task `{task}`: step called outside an episode; call reset first")]
    NotInEpisode {
        /// Task name.
        task: &'static str,
    },
    /// An observation buffer of the wrong length was passed.
    #[error("task `{task}`: observation buffer has {got} slots, the task writes {expected}")]
    ObservationLength {
        /// Task name.
        task: &'static str,
        /// The task's observation dimension.
        expected: usize,
        /// Length of the buffer passed.
        got: usize,
    },
    /// A vectorised step received the wrong number of actions.
    #[error(
        "task `{task}`: vectorised step got {got} action values, expected {expected} ({num_envs} envs x {act_dim})"
    )]
    VecActionLength {
        /// Task name.
        task: &'static str,
        /// `num_envs * act_dim`.
        expected: usize,
        /// Length of the slice passed.
        got: usize,
        /// Number of environment copies.
        num_envs: usize,
        /// Action dimension.
        act_dim: usize,
    },
    /// No task is registered under this name.
    #[error("unknown task `{name}`; valid tasks: {}", valid.join(", "))]
    UnknownTask {
        /// The name asked for.
        name: String,
        /// Every registered name.
        valid: Vec<&'static str>,
    },
    /// A saved [`crate::VecEnvState`] does not fit these copies, or its replay does not
    /// retrace the episodes it recorded (another task or build wrote it).
    #[error("task `{task}`: cannot restore the saved copies: {reason}")]
    BadState {
        /// Task name.
        task: &'static str,
        /// What does not fit.
        reason: String,
    },
    /// The task's physics backend cannot run here (MuJoCo not installed, or of another
    /// version).
    #[error("task `{task}`: {message}")]
    Backend {
        /// Task name.
        task: &'static str,
        /// What is missing and how to install it.
        message: String,
    },
}
