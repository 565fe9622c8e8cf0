use crate::{Env, EnvError, EnvSpec, Step};

/// The wrapper every task is handed out in: validation, clipping, time limit, blow-up check.
///
/// - An action of the wrong length or with a NaN/inf component is rejected with an [`EnvError`]
///   naming the task; the episode is untouched, so the caller can fix the action and go on.
/// - Valid actions are clipped to `[-1, 1]` before the task sees them.
/// - After `spec().horizon` steps the step reports `truncated` (unless it also terminated).
/// - A non-finite observation or reward ends the episode as `terminated` with `diverged` set,
///   and the last finite observation is written instead, so a blow-up is never passed on
///   silently. [`Checked::divergences`] counts them.
pub struct Checked<E> {
    inner: E,
    clipped: Vec<f32>,
    last_obs: Vec<f32>,
    elapsed: usize,
    in_episode: bool,
    divergences: u64,
}

impl<E: Env> Checked<E> {
    /// Wraps a raw task.
    pub fn new(inner: E) -> Self {
        let spec = inner.spec();
        Self {
            clipped: vec![0.0; spec.act_dim],
            last_obs: vec![0.0; spec.obs_dim],
            inner,
            elapsed: 0,
            in_episode: false,
            divergences: 0,
        }
    }

    /// The raw task, e.g. to set a state by hand in a test.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// The raw task, mutably.
    pub fn inner_mut(&mut self) -> &mut E {
        &mut self.inner
    }

    /// Control steps taken in the current episode.
    pub fn elapsed(&self) -> usize {
        self.elapsed
    }

    /// How many episodes ended in a physics blow-up since this wrapper was made.
    pub fn divergences(&self) -> u64 {
        self.divergences
    }

    fn check_obs_len(&self, obs: &[f32]) -> Result<(), EnvError> {
        let spec = self.inner.spec();
        if obs.len() != spec.obs_dim {
            return Err(EnvError::ObservationLength {
                task: spec.name,
                expected: spec.obs_dim,
                got: obs.len(),
            });
        }
        Ok(())
    }
}

impl<E: Env> Env for Checked<E> {
    fn spec(&self) -> &EnvSpec {
        self.inner.spec()
    }

    /// # Panics
    /// If `obs` does not have `spec().obs_dim` slots (a programming error, not bad data).
    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        if let Err(e) = self.check_obs_len(obs) {
            panic!("{e}");
        }
        self.inner.reset(seed, obs);
        self.last_obs.copy_from_slice(obs);
        self.elapsed = 0;
        self.in_episode = true;
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        let spec = self.inner.spec();
        if !self.in_episode {
            return Err(EnvError::NotInEpisode { task: spec.name });
        }
        spec.validate_action(action)?;
        self.check_obs_len(obs)?;
        for (c, &a) in self.clipped.iter_mut().zip(action) {
            *c = a.clamp(-1.0, 1.0);
        }

        let mut step = self.inner.step(&self.clipped, obs)?;
        self.elapsed += 1;

        if !step.reward.is_finite() || obs.iter().any(|x| !x.is_finite()) {
            obs.copy_from_slice(&self.last_obs);
            step = Step {
                reward: 0.0,
                terminated: true,
                truncated: false,
                diverged: true,
            };
            self.divergences += 1;
        } else {
            self.last_obs.copy_from_slice(obs);
            if !step.terminated && self.elapsed >= self.inner.spec().horizon {
                step.truncated = true;
            }
        }
        if step.done() {
            self.in_episode = false;
        }
        Ok(step)
    }
}

/// A task as the registry hands it out: any task behind a box, inside [`Checked`], so that its
/// actions are validated and clipped and its episodes end at the horizon.
pub type BoxedEnv = Checked<Box<dyn crate::Env>>;

/// Makes fresh copies of one task, each a [`BoxedEnv`] (e.g. `envs::factory("cartpole")`). The
/// type, not a comment, guarantees that every copy a learner steps has the time limit: a raw
/// task that never terminates (the swimmer) cannot reach an episode loop.
pub type EnvFactory = std::sync::Arc<dyn Fn() -> BoxedEnv + Send + Sync>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TaskFamily;

    /// A one-dimensional integrator x' = x + a that "blows up" when x passes 3.
    struct Integrator {
        spec: EnvSpec,
        x: f32,
    }

    impl Integrator {
        fn new() -> Self {
            Self {
                spec: EnvSpec {
                    name: "integrator",
                    family: TaskFamily::Basic,
                    obs_dim: 1,
                    act_dim: 1,
                    action_scale: vec![1.0],
                    horizon: 5,
                    control_dt: 1.0,
                },
                x: 0.0,
            }
        }
    }

    impl Env for Integrator {
        fn spec(&self) -> &EnvSpec {
            &self.spec
        }
        fn reset(&mut self, _seed: u64, obs: &mut [f32]) {
            self.x = 0.0;
            obs[0] = 0.0;
        }
        fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
            self.x += action[0];
            obs[0] = if self.x > 3.0 { f32::NAN } else { self.x };
            Ok(Step {
                reward: self.x,
                terminated: false,
                truncated: false,
                diverged: false,
            })
        }
    }

    #[test]
    fn clips_actions_and_truncates_at_the_horizon() {
        let mut env = Checked::new(Integrator::new());
        let mut obs = [0.0];
        env.reset(0, &mut obs);
        for t in 1..=5 {
            let step = env
                .step(&[if t % 2 == 0 { -7.0 } else { 0.25 }], &mut obs)
                .unwrap();
            assert!(!step.terminated);
            assert_eq!(step.truncated, t == 5, "step {t}");
        }
        // 0.25 - 1 + 0.25 - 1 + 0.25: the -7 was clipped to -1.
        assert_eq!(obs[0], -1.25);
        assert_eq!(
            env.step(&[0.0], &mut obs),
            Err(EnvError::NotInEpisode { task: "integrator" })
        );
    }

    #[test]
    fn bad_actions_are_errors_that_leave_the_episode_usable() {
        let mut env = Checked::new(Integrator::new());
        let mut obs = [0.0];
        env.reset(0, &mut obs);
        let e = env.step(&[0.5, 0.5], &mut obs).unwrap_err();
        assert!(e.to_string().contains("integrator"), "{e}");
        assert!(e.to_string().contains("2 components"), "{e}");
        let e = env.step(&[f32::NAN], &mut obs).unwrap_err();
        assert!(matches!(e, EnvError::ActionNotFinite { index: 0, .. }));
        let step = env.step(&[0.5], &mut obs).unwrap();
        assert_eq!((obs[0], step.reward), (0.5, 0.5));
        assert_eq!(env.elapsed(), 1);
    }

    #[test]
    fn a_blow_up_ends_the_episode_and_keeps_the_last_finite_observation() {
        let mut env = Checked::new(Integrator::new());
        let mut obs = [0.0];
        env.reset(0, &mut obs);
        for _ in 0..3 {
            assert!(!env.step(&[1.0], &mut obs).unwrap().done());
        }
        let step = env.step(&[1.0], &mut obs).unwrap();
        assert!(step.diverged && step.terminated && !step.truncated);
        assert_eq!(obs[0], 3.0);
        assert_eq!(env.divergences(), 1);
    }
}
