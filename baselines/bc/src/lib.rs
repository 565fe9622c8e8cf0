//! Behavioural cloning, the EB-GAIL paper's supervised baseline (Appendix A.2).
//!
//! The Gaussian policy's mean network `μ(s)` (two hidden layers of 100 tanh units, the same
//! policy every learner trains) is fitted to the expert's `(s, a)` pairs by supervised learning,
//! without any environment interaction:
//! ```text
//! pairs = one in `subsample` of each expert trajectory        // GAIL's pipeline
//! (train, valid) = split(pairs, 70 / 30)                      // Appendix A.2
//! normalise observations with statistics of `train` (frozen)
//! every epoch: Adam (lr 1e-3) over shuffled minibatches of 64 of
//!     L = mean_i mean_j (μ_j(s_i) - a_ij)²
//! keep the policy of the lowest validation loss; stop when it has not fallen for `patience`
//! epochs ("until validation error stops falling")
//! ```
//!
//! ## Why the squared error of the mean
//! Scoring runs the policy deterministically, on its mean action, so the mean is what must
//! match the expert; the squared error is the Gaussian negative log-likelihood at a fixed
//! standard deviation, the standard BC loss, and it does not let a learned variance trade off
//! against the fit of the mean. The policy's log-std is then set, per action dimension, to the
//! log of the root-mean-squared validation residual of the best snapshot, so sampling from the
//! snapshot spreads about as much as the cloning error.
//!
//! ## Why subsample
//! The paper's experiments follow GAIL's pipeline, which gives behavioural cloning the same
//! subsampled demonstrations as GAIL (`data_subsamp_freq`: 20 on locomotion, 10 on cart-pole,
//! 5 on mountain car and the acrobot), then splits those pairs 70/30. Trained on every pair, BC
//! sees 20 times the paper's data on locomotion, and its scores say nothing about the paper's
//! comparison. The pairs are [`LearnerContext::demonstration_pairs`], the adversarial learners'
//! expert pairs for the same seed; `subsample = 1` is BC on every pair.

use envs_core::derive_seed;
use faer::{Mat, MatRef};
use imitation::{
    IterationReport, Learner, LearnerContext, LearnerError, Pairs, PolicySnapshot, SupervisedStats,
};
use nn::check::{self, ConfigError};
use nn::{
    Adam, AdamConfig, GaussianPolicy, GaussianPolicyConfig, MlpCache, Normalizer, NormalizerConfig,
};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

/// BC's hyperparameters; defaults from the EB-GAIL paper's Appendix A.2 unless stated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BcConfig {
    /// The demonstration step: one pair in this many of each trajectory, from a random offset.
    /// Default 1 (every pair) for [`Default`], the supervised fit that other tools use (the
    /// experts' distillation); [`BcConfig::for_family`] gives the family's protocol step, and the
    /// harness the task's own ([`envs_core::TaskProtocol::demonstration_step`]).
    pub subsample: usize,
    /// Hidden layers of the policy's mean network. Default two of 100 (tanh), the policy of
    /// every learner (Appendix A.2).
    pub hidden: Vec<usize>,
    /// Adam step size. Default 1e-3.
    pub lr: f32,
    /// Minibatch size. Default 64 (Appendix A.2).
    pub minibatch: usize,
    /// Share of the pairs trained on; the rest validates. Default 0.7 (Appendix A.2's 70/30).
    pub train_fraction: f64,
    /// Epochs without a new best validation loss before training stops. Default 10 (ours: the
    /// paper says only "until validation error stops falling"); the validation loss of a
    /// small demonstration set is noisy, so do not go much lower.
    pub patience: usize,
    /// Hard cap on epochs. Default 500 (ours); with patience 10, cart-pole stops long before.
    pub max_epochs: usize,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self {
            subsample: 1,
            hidden: vec![100, 100],
            lr: 1e-3,
            minibatch: 64,
            train_fraction: 0.7,
            patience: 10,
            max_epochs: 500,
        }
    }
}

impl BcConfig {
    /// Defaults for a task family: its demonstration step
    /// ([`envs_core::TaskFamily::demonstration_step`]); nothing else depends on it.
    pub fn for_family(family: envs_core::TaskFamily) -> Self {
        Self {
            subsample: family.demonstration_step(),
            ..Self::default()
        }
    }

    /// Checks every field, naming the first one outside its range. [`bc`] calls it; a harness
    /// can call it for every run before a sweep starts.
    ///
    /// # Errors
    /// [`ConfigError`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::at_least_one("subsample", self.subsample)?;
        check::widths("hidden", &self.hidden)?;
        check::step_size("lr", self.lr)?;
        check::at_least_one("minibatch", self.minibatch)?;
        check::open_unit_interval("train_fraction", self.train_fraction)?;
        check::at_least_one("patience", self.patience)?;
        check::at_least_one("max_epochs", self.max_epochs)
    }
}

/// BC trained on `ctx`'s demonstrations until its validation loss stops falling: the
/// best-validation policy, as [`Learner::snapshot`] gives it. No environment steps.
///
/// # Errors
/// As [`bc`].
pub fn fit(config: &BcConfig, ctx: &LearnerContext) -> Result<PolicySnapshot, LearnerError> {
    let mut learner = bc(config, ctx)?;
    while !learner.train_iteration()?.finished {}
    Ok(learner.snapshot())
}

/// The behavioural-cloning learner.
pub struct Bc {
    config: BcConfig,
    policy: GaussianPolicy,
    best: GaussianPolicy,
    obs_normalizer: Normalizer,
    train: Split,
    valid: Split,
    /// The split as drawn, unnormalised: (training, validation).
    pairs: (Pairs, Pairs),
    optimizer: Adam,
    grad: Vec<f32>,
    cache: MlpCache,
    rng: nn::Rng,
    epoch: usize,
    best_loss: f64,
    epochs_since_best: usize,
}

/// Normalised observations and actions of one side of the split, one pair per row.
struct Split {
    obs: Mat<f32>,
    acts: Mat<f32>,
}

/// Builds BC for a task.
///
/// # Errors
/// [`LearnerError::Config`] for a setting out of range ([`BcConfig::validate`] names it), or
/// demonstrations too small to split.
pub fn bc(config: &BcConfig, ctx: &LearnerContext) -> Result<Bc, LearnerError> {
    let bad = |e: ConfigError| LearnerError::Config {
        learner: "bc",
        reason: e.to_string(),
    };
    config.validate().map_err(bad)?;
    let (pairs, mut rng) = ctx.demonstration_pairs(config.subsample);
    let (train, valid) = pairs.split(config.train_fraction, &mut rng);
    if train.is_empty() || valid.is_empty() {
        return Err(LearnerError::Config {
            learner: "bc",
            reason: format!(
                "{} demonstration pairs (one in {} of {} steps) cannot be split {} / {} into two \
                 non-empty sets; use more trajectories or a smaller `bc.subsample`",
                pairs.len(),
                config.subsample,
                ctx.demos.len(),
                config.train_fraction,
                1.0 - config.train_fraction
            ),
        });
    }
    let mut obs_normalizer = Normalizer::new(ctx.spec.obs_dim, NormalizerConfig::default());
    let train_obs = nn::rows_to_mat(&train.obs, train.obs_dim, None);
    obs_normalizer.update(train_obs.as_ref());
    obs_normalizer.freeze();
    let split = |pairs: &Pairs| {
        let mut obs = nn::rows_to_mat(&pairs.obs, pairs.obs_dim, None);
        obs_normalizer.normalize(obs.as_mut());
        Split {
            obs,
            acts: nn::rows_to_mat(&pairs.acts, pairs.act_dim, None),
        }
    };
    let pairs = (split(&train), split(&valid));
    let (train, valid, pairs) = (pairs.0, pairs.1, (train, valid));

    let mut policy_config = GaussianPolicyConfig::new(ctx.spec.obs_dim, ctx.spec.act_dim);
    policy_config.hidden = config.hidden.clone();
    let mut init_rng = nn::Rng::seed_from_u64(derive_seed(ctx.seed, 3));
    let policy = GaussianPolicy::try_new(&policy_config, &mut init_rng).map_err(bad)?;
    let num_params = policy.mean_net().num_params();
    let optimizer = Adam::new(
        AdamConfig {
            lr: config.lr,
            ..AdamConfig::default()
        },
        num_params,
    );
    let best_loss = mean_squared_error(&policy, &valid).0;
    Ok(Bc {
        config: config.clone(),
        best: policy.clone(),
        grad: vec![0.0; num_params],
        policy,
        obs_normalizer,
        train,
        valid,
        pairs,
        optimizer,
        cache: MlpCache::new(),
        rng,
        epoch: 0,
        best_loss,
        epochs_since_best: 0,
    })
}

impl Bc {
    /// Validation loss of the current (not necessarily best) policy.
    pub fn validation_loss(&self) -> f64 {
        mean_squared_error(&self.policy, &self.valid).0
    }

    /// The demonstration pairs BC trains on and validates with, as drawn (before
    /// normalisation).
    pub fn split_pairs(&self) -> (&Pairs, &Pairs) {
        (&self.pairs.0, &self.pairs.1)
    }

    /// Epochs trained so far.
    pub fn epochs(&self) -> usize {
        self.epoch
    }

    fn is_finished(&self) -> bool {
        self.epochs_since_best >= self.config.patience || self.epoch >= self.config.max_epochs
    }

    /// One pass over the shuffled training pairs in minibatches; returns the mean loss.
    fn epoch(&mut self) -> f64 {
        let n = self.train.obs.nrows();
        let act_dim = self.train.acts.ncols();
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut self.rng);
        let mut total = 0.0f64;
        for chunk in order.chunks(self.config.minibatch) {
            let obs = Mat::from_fn(chunk.len(), self.train.obs.ncols(), |i, j| {
                self.train.obs[(chunk[i], j)]
            });
            let acts = Mat::from_fn(chunk.len(), act_dim, |i, j| self.train.acts[(chunk[i], j)]);
            let net = self.policy.mean_net();
            let mu = net.forward(obs.as_ref(), &mut self.cache);
            // L = mean over rows and dimensions of (μ - a)²; dL/dμ = 2 (μ - a) / (B d).
            let scale = 2.0 / (chunk.len() * act_dim) as f32;
            let d_mu = Mat::from_fn(chunk.len(), act_dim, |i, j| {
                scale * (mu[(i, j)] - acts[(i, j)])
            });
            total += squared_error(mu, acts.as_ref()) * chunk.len() as f64;
            self.grad.fill(0.0);
            net.backward(&mut self.cache, d_mu.as_ref(), &mut self.grad, None);
            self.optimizer
                .step(self.policy.mean_net_mut().params_mut(), &self.grad);
        }
        total / n.max(1) as f64
    }
}

impl Learner for Bc {
    fn name(&self) -> &'static str {
        "bc"
    }

    /// One epoch; BC never touches the environment, so `env_steps` is 0.
    fn train_iteration(&mut self) -> Result<IterationReport, LearnerError> {
        if self.is_finished() {
            let loss = self.validation_loss();
            return Ok(IterationReport {
                finished: true,
                supervised: Some(SupervisedStats {
                    train_loss: f64::NAN,
                    validation_loss: loss,
                    best_validation_loss: self.best_loss,
                }),
                ..IterationReport::default()
            });
        }
        let train_loss = self.epoch();
        self.epoch += 1;
        let (validation_loss, per_dim) = mean_squared_error(&self.policy, &self.valid);
        if validation_loss < self.best_loss {
            self.best_loss = validation_loss;
            self.epochs_since_best = 0;
            self.best = self.policy.clone();
            for (l, &mse) in self.best.log_std_mut().iter_mut().zip(&per_dim) {
                // log std = log RMS residual, kept within [e^-5, 1].
                *l = (0.5 * mse.max(1e-12).ln()).clamp(-5.0, 0.0) as f32;
            }
        } else {
            self.epochs_since_best += 1;
        }
        Ok(IterationReport {
            env_steps: 0,
            finished: self.is_finished(),
            supervised: Some(SupervisedStats {
                train_loss,
                validation_loss,
                best_validation_loss: self.best_loss,
            }),
            ..IterationReport::default()
        })
    }

    /// The best-validation policy with the frozen training-set observation statistics.
    fn snapshot(&self) -> PolicySnapshot {
        PolicySnapshot {
            policy: self.best.clone(),
            obs_normalizer: self.obs_normalizer.clone(),
        }
    }
}

// ---- math helpers ----------------------------------------------------------------------------

/// Mean squared error of the policy's mean action over a split, overall and per action
/// dimension.
fn mean_squared_error(policy: &GaussianPolicy, split: &Split) -> (f64, Vec<f64>) {
    let mu = policy.mean_action(split.obs.as_ref());
    let (n, d) = (mu.nrows().max(1) as f64, mu.ncols());
    let per_dim: Vec<f64> = (0..d)
        .map(|j| {
            (0..mu.nrows())
                .map(|i| f64::from(mu[(i, j)] - split.acts[(i, j)]).powi(2))
                .sum::<f64>()
                / n
        })
        .collect();
    (per_dim.iter().sum::<f64>() / d.max(1) as f64, per_dim)
}

/// Mean over rows and columns of `(y - t)²`.
fn squared_error(y: MatRef<'_, f32>, t: MatRef<'_, f32>) -> f64 {
    let mut s = 0.0f64;
    for i in 0..y.nrows() {
        for j in 0..y.ncols() {
            s += f64::from(y[(i, j)] - t[(i, j)]).powi(2);
        }
    }
    s / (y.nrows() * y.ncols()).max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use envs_core::{EnvSpec, TaskFamily};
    use imitation::Demonstrations;
    use rand::Rng;
    use std::sync::Arc;

    /// 600 pairs of a smooth map from 3 observations to 2 actions, observations far from
    /// zero mean and unit scale (so the normaliser matters).
    fn context(seed: u64) -> LearnerContext {
        let mut rng = nn::Rng::seed_from_u64(seed);
        let n = 600;
        let mut obs = Vec::new();
        let mut acts = Vec::new();
        for _ in 0..n {
            let s: [f32; 3] = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ];
            obs.extend([10.0 + 5.0 * s[0], -3.0 + 0.1 * s[1], s[2]]);
            acts.extend([(s[0] + 0.5 * s[1]).tanh(), 0.8 * s[2] * s[0]]);
        }
        let spec = EnvSpec {
            name: "toy",
            family: TaskFamily::Basic,
            obs_dim: 3,
            act_dim: 2,
            action_scale: vec![1.0, 1.0],
            horizon: 100,
            control_dt: 0.1,
        };
        LearnerContext {
            spec,
            demos: Demonstrations {
                obs_dim: 3,
                act_dim: 2,
                obs,
                acts,
                rews: vec![0.0; n],
                episode_starts: vec![0, 300],
                episode_terminated: vec![false, false],
            },
            seed,
            steps_per_iteration: 0,
            num_envs: 1,
            make_env: Arc::new(|| panic!("BC must not make environments")),
        }
    }

    #[test]
    fn validation_error_falls_and_training_stops() {
        let config = BcConfig::default();
        let mut learner = bc(&config, &context(5)).unwrap();
        let initial = learner.validation_loss();
        let mut last = None;
        for _ in 0..=config.max_epochs {
            let report = learner.train_iteration().unwrap();
            assert_eq!(report.env_steps, 0);
            let finished = report.finished;
            last = Some(report);
            if finished {
                break;
            }
        }
        let report = last.unwrap();
        let stats = report.supervised.unwrap();
        eprintln!(
            "validation MSE {initial} -> {stats:?} after {} epochs",
            learner.epochs()
        );
        // Measured: 0.17 -> 2.6e-5, and stopped by patience after 191 of the 500 epochs allowed.
        assert!(report.finished);
        assert!(learner.epochs() < config.max_epochs);
        assert_eq!(learner.epochs_since_best, config.patience);
        assert!(
            stats.best_validation_loss < 1e-3 * initial,
            "validation MSE {initial} -> {}",
            stats.best_validation_loss
        );
        // The snapshot is the best-validation policy with the frozen training statistics.
        let snap = learner.snapshot();
        assert!(snap.obs_normalizer.is_frozen());
        let best = mean_squared_error(&snap.policy, &learner.valid).0;
        assert!((best - stats.best_validation_loss).abs() < 1e-9);
        assert!(snap.policy.log_std().iter().all(|&l| l < -1.0));
    }

    #[test]
    fn training_stops_after_patience_without_improvement() {
        // Actions that are pure noise: nothing generalises, so validation stops improving
        // within a few epochs and patience, not the cap, ends training.
        let mut ctx = context(6);
        let mut rng = nn::Rng::seed_from_u64(9);
        for a in &mut ctx.demos.acts {
            *a = rng.random_range(-1.0..1.0);
        }
        let config = BcConfig {
            patience: 2,
            max_epochs: 30,
            ..BcConfig::default()
        };
        let mut learner = bc(&config, &ctx).unwrap();
        while !learner.train_iteration().unwrap().finished {}
        let epochs = learner.epochs();
        assert!(
            epochs < config.max_epochs,
            "the cap stopped it ({epochs} epochs)"
        );
        assert_eq!(learner.epochs_since_best, config.patience);
        // Finished stays finished, without training another epoch.
        let report = learner.train_iteration().unwrap();
        assert!(report.finished);
        assert_eq!(learner.epochs(), epochs);
    }

    #[test]
    fn the_same_seed_gives_the_same_policy() {
        let run = || {
            let mut learner = bc(&BcConfig::default(), &context(3)).unwrap();
            for _ in 0..3 {
                learner.train_iteration().unwrap();
            }
            learner.snapshot()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn bad_configs_name_the_field() {
        type Edit = fn(&mut BcConfig);
        let cases: [(Edit, &str); 8] = [
            (|c| c.minibatch = 0, "minibatch"),
            (|c| c.lr = f32::NAN, "lr"),
            (|c| c.train_fraction = 1.0, "train_fraction"),
            (|c| c.train_fraction = f64::NAN, "train_fraction"),
            (|c| c.patience = 0, "patience"),
            (|c| c.max_epochs = 0, "max_epochs"),
            (|c| c.hidden = vec![100, 0], "hidden"),
            (|c| c.hidden = vec![0], "hidden"),
        ];
        assert!(BcConfig::default().validate().is_ok());
        for (edit, field) in cases {
            let mut config = BcConfig::default();
            edit(&mut config);
            assert_eq!(config.validate().unwrap_err().field, field);
            match bc(&config, &context(1)) {
                Err(LearnerError::Config { learner, reason }) => {
                    assert_eq!(learner, "bc");
                    assert!(reason.starts_with(&format!("{field} must be")), "{reason}");
                }
                Err(other) => panic!("expected a config error naming {field}, got {other}"),
                Ok(_) => panic!("expected a config error naming {field}"),
            }
        }
    }
}
