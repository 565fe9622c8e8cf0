//! Sampling a batch of experience from many environment copies with one policy.

use envs_core::{Env, EpisodeSummary, VecEnv};
use faer::Mat;
use nn::{ActionMode, GaussianPolicy, MlpCache, Normalizer, rows_to_mat};

use crate::Boundary;

/// One batch of experience, trajectory by trajectory: the rows of each environment copy are
/// contiguous and in time order, so GAE can run over the whole batch at once.
#[derive(Clone, Debug, Default)]
pub struct Rollouts {
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// Raw (unnormalised) observations, `len() x obs_dim`.
    pub obs: Vec<f32>,
    /// The sampled actions before the environment clipped them, `len() x act_dim`: the policy's
    /// log-probabilities are of these.
    pub acts: Vec<f32>,
    /// The environment's true reward per step (learners may relabel it).
    pub rewards: Vec<f32>,
    /// How each row continues.
    pub boundaries: Vec<Boundary>,
    /// Raw observations a cut episode bootstraps from, `num_cuts x obs_dim`.
    pub cut_obs: Vec<f32>,
    /// Episodes that ended inside this batch, with their true returns.
    pub finished: Vec<EpisodeSummary>,
    /// Wall seconds spent stepping the environments (the physics), of the whole collection;
    /// the rest is the policy's forward passes and bookkeeping.
    pub physics_seconds: f64,
}

impl Rollouts {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether there are no steps.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// The observations as a matrix (rows = steps), normalised by `normalizer`.
    pub fn normalized_obs(&self, normalizer: &Normalizer) -> Mat<f32> {
        rows_to_mat(&self.obs, self.obs_dim, Some(normalizer))
    }

    /// The actions as a matrix (rows = steps).
    pub fn acts_mat(&self) -> Mat<f32> {
        rows_to_mat(&self.acts, self.act_dim, None)
    }
}

/// Runs `policy` (on observations normalised by `normalizer`) in every copy of `envs` for
/// `steps_per_env` steps and returns the batch, trajectory by trajectory.
///
/// The policy is evaluated once per step for all copies together (one batched forward pass),
/// while the copies step in parallel inside [`VecEnv::step`]; `mode` says whether it samples
/// its actions (training) or takes the mean.
///
/// # Errors
/// Only if the environment rejects an action, which a finite policy cannot cause; a non-finite
/// policy output is reported as such.
pub fn collect<E: Env>(
    envs: &mut VecEnv<E>,
    policy: &GaussianPolicy,
    normalizer: &Normalizer,
    steps_per_env: usize,
    mode: ActionMode,
    rng: &mut nn::Rng,
) -> Result<Rollouts, envs_core::EnvError> {
    let n = envs.num_envs();
    let (obs_dim, act_dim) = (envs.spec().obs_dim, envs.spec().act_dim);
    // Time-major scratch, reordered to trajectory-major at the end.
    let mut obs_t = Vec::with_capacity(steps_per_env * n * obs_dim);
    let mut acts_t = Vec::with_capacity(steps_per_env * n * act_dim);
    let mut rew_t = Vec::with_capacity(steps_per_env * n);
    let mut done_t: Vec<Option<(bool, Vec<f32>)>> = Vec::with_capacity(steps_per_env * n);
    let mut finished = Vec::new();
    let mut cache = MlpCache::new();
    let mut actions = vec![0.0f32; n * act_dim];
    let mut physics_seconds = 0.0;

    for _ in 0..steps_per_env {
        let current = envs.observations();
        obs_t.extend_from_slice(current);
        let x = rows_to_mat(current, obs_dim, Some(normalizer));
        let a = match mode {
            ActionMode::Deterministic => policy.mean_action_with(x.as_ref(), &mut cache).to_owned(),
            ActionMode::Stochastic => policy.sample_with(x.as_ref(), rng, &mut cache),
        };
        for i in 0..n {
            for j in 0..act_dim {
                actions[i * act_dim + j] = a[(i, j)];
            }
        }
        acts_t.extend_from_slice(&actions);
        let stepping = std::time::Instant::now();
        let out = envs.step(&actions)?;
        physics_seconds += stepping.elapsed().as_secs_f64();
        rew_t.extend_from_slice(&out.rewards);
        for (i, step) in out.steps.iter().enumerate() {
            done_t.push(if step.terminated {
                Some((true, Vec::new()))
            } else if step.truncated {
                Some((
                    false,
                    out.final_obs[i * obs_dim..(i + 1) * obs_dim].to_vec(),
                ))
            } else {
                None
            });
        }
        finished.extend_from_slice(&out.finished);
    }

    let mut batch = Rollouts {
        obs_dim,
        act_dim,
        finished,
        physics_seconds,
        ..Rollouts::default()
    };
    let last_obs = envs.observations();
    for i in 0..n {
        for t in 0..steps_per_env {
            let k = t * n + i;
            batch
                .obs
                .extend_from_slice(&obs_t[k * obs_dim..(k + 1) * obs_dim]);
            batch
                .acts
                .extend_from_slice(&acts_t[k * act_dim..(k + 1) * act_dim]);
            batch.rewards.push(rew_t[k]);
            let boundary = match &done_t[k] {
                Some((true, _)) => Boundary::Terminated,
                Some((false, final_obs)) => {
                    batch.cut_obs.extend_from_slice(final_obs);
                    Boundary::Cut(batch.cut_obs.len() / obs_dim - 1)
                }
                None if t + 1 == steps_per_env => {
                    // The window ends mid-episode: bootstrap from where the copy stands now.
                    batch
                        .cut_obs
                        .extend_from_slice(&last_obs[i * obs_dim..(i + 1) * obs_dim]);
                    Boundary::Cut(batch.cut_obs.len() / obs_dim - 1)
                }
                None => Boundary::Continues,
            };
            batch.boundaries.push(boundary);
        }
    }
    Ok(batch)
}

#[cfg(test)]
mod tests {
    use envs_core::{EnvError, EnvSpec, Step, TaskFamily};
    use nn::{GaussianPolicyConfig, NormalizerConfig};
    use rand::SeedableRng;

    use super::*;
    use crate::gae;

    /// Copy `id` observes `(id, t)` at step `t` of its episode and earns `10 id + t` for
    /// stepping from it; its episodes last `length` steps and end by termination or, if not
    /// `terminates`, by truncation (a time limit).
    struct Counter {
        spec: EnvSpec,
        id: usize,
        t: usize,
        length: usize,
        terminates: bool,
    }

    impl Env for Counter {
        fn spec(&self) -> &EnvSpec {
            &self.spec
        }
        fn reset(&mut self, _seed: u64, obs: &mut [f32]) {
            self.t = 0;
            obs.copy_from_slice(&[self.id as f32, 0.0]);
        }
        fn step(&mut self, _action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
            let reward = (10 * self.id + self.t) as f32;
            self.t += 1;
            obs.copy_from_slice(&[self.id as f32, self.t as f32]);
            let over = self.t == self.length;
            Ok(Step {
                reward,
                terminated: over && self.terminates,
                truncated: over && !self.terminates,
                diverged: false,
            })
        }
    }

    /// Two copies for five steps each: copy 0's episodes terminate after 2 steps, copy 1's are
    /// truncated after 3. Time-major, the copies' steps interleave; the batch must hold copy
    /// 0's five steps, then copy 1's, each with its own boundary and bootstrap row.
    fn rollouts() -> (Rollouts, GaussianPolicy, Normalizer) {
        let spec = EnvSpec {
            name: "counter",
            family: TaskFamily::Basic,
            obs_dim: 2,
            act_dim: 1,
            action_scale: vec![1.0],
            horizon: 100,
            control_dt: 1.0,
        };
        let mut next_id = 0;
        let mut envs = VecEnv::new(2, 0, || {
            let id = next_id;
            next_id += 1;
            Counter {
                spec: spec.clone(),
                id,
                t: 0,
                length: [2, 3][id],
                terminates: id == 0,
            }
        });
        let mut rng = nn::Rng::seed_from_u64(1);
        let policy = GaussianPolicy::new(&GaussianPolicyConfig::new(2, 1), &mut rng);
        let normalizer = Normalizer::new(2, NormalizerConfig::default());
        let batch = collect(
            &mut envs,
            &policy,
            &normalizer,
            5,
            ActionMode::Deterministic,
            &mut rng,
        )
        .unwrap();
        (batch, policy, normalizer)
    }

    #[test]
    fn collect_reorders_by_copy_and_marks_every_boundary_and_bootstrap_row() {
        use Boundary::{Continues, Cut, Terminated};
        let (batch, policy, normalizer) = rollouts();
        let obs: Vec<[f32; 2]> = batch.obs.chunks(2).map(|o| o.try_into().unwrap()).collect();
        #[rustfmt::skip]
        assert_eq!(obs, [
            [0.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 1.0], [0.0, 0.0],
            [1.0, 0.0], [1.0, 1.0], [1.0, 2.0], [1.0, 0.0], [1.0, 1.0],
        ]);
        assert_eq!(
            batch.rewards,
            [0.0, 1.0, 0.0, 1.0, 0.0, 10.0, 11.0, 12.0, 10.0, 11.0]
        );
        // Copy 0's window ends mid-episode in (0, 1): bootstrap row 0. Copy 1 is truncated in
        // (1, 3), row 1, and its window ends in (1, 2), row 2.
        #[rustfmt::skip]
        assert_eq!(batch.boundaries, [
            Continues, Terminated, Continues, Terminated, Cut(0),
            Continues, Continues, Cut(1), Continues, Cut(2),
        ]);
        assert_eq!(batch.cut_obs, [0.0, 1.0, 1.0, 3.0, 1.0, 2.0]);
        let summary = |env_index, episode_return, length| EpisodeSummary {
            env_index,
            episode_return,
            length,
            diverged: false,
        };
        assert_eq!(
            batch.finished,
            [summary(0, 1.0, 2), summary(1, 33.0, 3), summary(0, 1.0, 2)]
        );
        // Each action is the policy's mean at its own row's observation, as evaluated at its
        // time step for both copies together (one forward pass per step).
        for t in 0..5 {
            let mut x = Mat::from_fn(2, 2, |i, j| obs[5 * i + t][j]);
            normalizer.normalize(x.as_mut());
            let mean = policy.mean_action(x.as_ref());
            assert_eq!(
                batch.acts[t].to_bits(),
                mean[(0, 0)].to_bits(),
                "copy 0, t {t}"
            );
            assert_eq!(
                batch.acts[5 + t].to_bits(),
                mean[(1, 0)].to_bits(),
                "copy 1, t {t}"
            );
        }
        assert_ne!(batch.acts[0], batch.acts[5]);
    }

    /// The batch's boundaries as GAE sees them, with `V(s) = t` (the second observation):
    /// with lambda 1 the value targets are the discounted returns, worked by hand (gamma 0.5).
    /// Copy 0: G = 0 + 0.5 * 1 = 0.5 and 1 per terminated episode; its last step bootstraps
    /// from V(0, 1) = 1: 0 + 0.5 * 1. Copy 1: G_2 = 12 + 0.5 * V(1, 3) = 13.5, G_1 = 11 + 0.5 *
    /// 13.5 = 17.75, G_0 = 10 + 0.5 * 17.75 = 18.875; then 11 + 0.5 * V(1, 2) = 12 and 10 + 0.5
    /// * 12 = 16.
    #[test]
    fn the_boundaries_give_the_returns_worked_by_hand() {
        let (batch, _, _) = rollouts();
        let value = |o: &[f32]| o[1];
        let values: Vec<f32> = batch.obs.chunks(2).map(value).collect();
        let cut_values: Vec<f32> = batch.cut_obs.chunks(2).map(value).collect();
        let ends: Vec<Boundary<f32>> = batch
            .boundaries
            .iter()
            .map(|b| b.map_cut(|k| cut_values[k]))
            .collect();
        let adv = gae(&batch.rewards, &values, &ends, 0.5, 1.0);
        assert_eq!(
            adv.returns,
            [0.5, 1.0, 0.5, 1.0, 0.5, 18.875, 17.75, 13.5, 16.0, 12.0]
        );
        for ((&a, &g), &v) in adv.advantages.iter().zip(&adv.returns).zip(&values) {
            assert_eq!(a, g - v);
        }
    }
}
