//! Sampling a batch of experience from many environment copies with one policy.

use envs_core::{Env, EpisodeSummary, VecEnv};
use faer::Mat;
use nn::{GaussianPolicy, MlpCache, Normalizer};

/// How step `t` of a [`Rollouts`] batch continues; see [`crate::StepEnd`], which this becomes
/// once values are known.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boundary {
    /// The next row is the next step of the same episode.
    Continues,
    /// The episode terminated: no bootstrap.
    Terminated,
    /// The episode was cut (time limit or end of the sampling window): bootstrap from the value
    /// of row `.0` of [`Rollouts::cut_obs`].
    Cut(usize),
}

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

/// Copies row-major data into a (column-major) faer matrix, normalising each row if asked.
pub fn rows_to_mat(rows: &[f32], dim: usize, normalizer: Option<&Normalizer>) -> Mat<f32> {
    let n = rows.len() / dim.max(1);
    let mut m = Mat::from_fn(n, dim, |i, j| rows[i * dim + j]);
    if let Some(norm) = normalizer {
        norm.normalize(m.as_mut());
    }
    m
}

/// Runs `policy` (on observations normalised by `normalizer`) in every copy of `envs` for
/// `steps_per_env` steps and returns the batch, trajectory by trajectory.
///
/// The policy is evaluated once per step for all copies together (one batched forward pass),
/// while the copies step in parallel inside [`VecEnv::step`]. With `deterministic` the mean
/// action is taken instead of a sample.
///
/// # Errors
/// Only if the environment rejects an action, which a finite policy cannot cause; a non-finite
/// policy output is reported as such.
pub fn collect<E: Env>(
    envs: &mut VecEnv<E>,
    policy: &GaussianPolicy,
    normalizer: &Normalizer,
    steps_per_env: usize,
    deterministic: bool,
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
        let a = if deterministic {
            policy.mean_action_with(x.as_ref(), &mut cache).to_owned()
        } else {
            policy.sample_with(x.as_ref(), rng, &mut cache)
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
