//! Experts distilled from a model-based teacher by DAgger (Ross, Gordon and Bagnell 2011), for
//! the tasks where TRPO on the true reward plateaus before the criterion (the acrobot).
//!
//! ```text
//! D = teacher's own episodes, its actions perturbed by Gaussian noise (so D covers recoveries)
//! for round = 1, 2, ...:
//!     student = BC(D)                       // the BC learner
//!     stop once the student has met the task's criterion in `solved_streak` rounds in a row
//!         (the same staged selection, and the same streak, as a TRPO expert's)
//!     D += the student's own (stochastic) episodes, every visited state labelled by the teacher
//! ```
//! The expert is the student, an MLP policy like any other: the learners never see the teacher.
//! A student that has not met the criterion after `max_rounds` is handed to TRPO on the true
//! reward as its starting point ([`crate::train_expert`]); the acrobot's expert was made that
//! way. Why DAgger lives here and not beside the compared learners: see the crate's doc.

use std::time::Instant;

use anyhow::{Context, Result};
use envs::{BoxedEnv, Controller, Env, EnvSpec, derive_seed};
use imitation::{Demonstrations, LearnerContext, PolicySnapshot, run_episode, run_episode_with};
use nn::ActionMode;
use nn::{ConfigError, check};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use crate::recipe::Recipe;
use crate::select::select;

/// DAgger's settings.
#[derive(Clone, Debug)]
pub struct DaggerConfig {
    /// Upper bound on rounds (one BC fit each).
    pub max_rounds: usize,
    /// Consecutive rounds whose student meets the criterion before stopping; one lucky
    /// selection evaluation is not a robust expert (measured: a student that passed once then
    /// failed 1 of the final 50 episodes).
    pub solved_streak: usize,
    /// Episodes added to the dataset per round.
    pub episodes_per_round: usize,
    /// Standard deviation of the noise added to the teacher's actions in the first round.
    pub teacher_noise: f32,
    /// The student's learner.
    pub bc: bc::BcConfig,
}

impl Default for DaggerConfig {
    fn default() -> Self {
        Self {
            max_rounds: 10,
            solved_streak: 3,
            episodes_per_round: 20,
            teacher_noise: 0.2,
            // Wider than the learners' 2x100: the teachers switch between two laws, and the
            // expert's size is not part of the comparison (every learner gets the same demos).
            bc: bc::BcConfig {
                hidden: vec![256, 256],
                patience: 20,
                ..bc::BcConfig::default()
            },
        }
    }
}

impl DaggerConfig {
    /// Checks every field, naming the first one outside its range (no round would leave no
    /// student to return).
    ///
    /// # Errors
    /// [`ConfigError`] naming the field (`bc.*` for the student's).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::at_least_one("max_rounds", self.max_rounds)?;
        check::at_least_one("solved_streak", self.solved_streak)?;
        check::at_least_one("episodes_per_round", self.episodes_per_round)?;
        check::non_negative("teacher_noise", self.teacher_noise)?;
        self.bc.validate().map_err(|e| e.within("bc"))
    }
}

/// What a distillation run did.
pub struct Distilled {
    /// The student that met the criterion, or the last one.
    pub snapshot: PolicySnapshot,
    /// Whether it met the criterion (`solved_streak` rounds in a row).
    pub solved: bool,
    /// Rounds run.
    pub rounds: usize,
    /// Environment steps sampled (teacher's and students' episodes).
    pub env_steps: u64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
}

/// Who acts in a dataset episode.
#[derive(Clone, Copy)]
enum Actor<'a> {
    NoisyTeacher(f32),
    Student(&'a PolicySnapshot),
}

/// Runs DAgger for `spec`'s task with `teacher`, judging each round's student by `recipe`'s
/// selection and criterion; `seed` seeds every episode and every BC fit.
///
/// # Errors
/// An invalid `config` (naming the field), a diverging environment, or a failed BC fit.
pub fn distill(
    spec: &EnvSpec,
    recipe: &Recipe,
    teacher: &dyn Controller,
    config: &DaggerConfig,
    seed: u64,
) -> Result<Distilled> {
    let started = Instant::now();
    config.validate().context("DAgger's settings")?;
    // Checked once, so that the factory below cannot fail.
    envs::make(spec.name).with_context(|| format!("{}: cannot distil a teacher", spec.name))?;
    let make = || envs::make(spec.name).expect("task exists");
    let mut data = Demonstrations::empty(spec.obs_dim, spec.act_dim);
    let mut env_steps = 0u64;
    let mut student: Option<PolicySnapshot> = None;
    let mut streak = 0;
    for round in 0..config.max_rounds {
        let actor = match &student {
            None => Actor::NoisyTeacher(config.teacher_noise),
            Some(s) => Actor::Student(s),
        };
        for i in 0..config.episodes_per_round {
            let episode_seed = derive_seed(seed, (round * config.episodes_per_round + i) as u64);
            env_steps += labelled_episode(&mut make(), teacher, actor, episode_seed, &mut data)?;
        }
        let snapshot = fit_student(
            spec,
            &data,
            &config.bc,
            derive_seed(seed, 1_000 + round as u64),
        )?;
        let selection = select(&snapshot, make, recipe)?;
        eprintln!(
            "{} dagger round {:>2}: {} pairs, student eval {:>8.2} ({} ep){}",
            spec.name,
            round + 1,
            data.len(),
            selection.deterministic_mean,
            selection.deterministic_episodes,
            if selection.solved { " solved" } else { "" }
        );
        streak = if selection.solved { streak + 1 } else { 0 };
        student = Some(snapshot);
        if streak >= config.solved_streak {
            return Ok(Distilled {
                snapshot: student.take().expect("just set"),
                solved: true,
                rounds: round + 1,
                env_steps,
                wall_seconds: started.elapsed().as_secs_f64(),
            });
        }
    }
    Ok(Distilled {
        snapshot: student.expect("at least one round"),
        solved: false,
        rounds: config.max_rounds,
        env_steps,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// One episode acted by `actor`, appended to `data` with the teacher's action as the label of
/// every visited observation; returns its length.
fn labelled_episode(
    env: &mut BoxedEnv,
    teacher: &dyn Controller,
    actor: Actor<'_>,
    seed: u64,
    data: &mut Demonstrations,
) -> Result<u64> {
    let mut label = vec![0.0f32; env.spec().act_dim];
    let start = data.rews.len();
    let episode = match actor {
        Actor::Student(snapshot) => {
            run_episode(snapshot, env, seed, ActionMode::Stochastic, |obs, _, r| {
                teacher.act(obs, &mut label);
                data.obs.extend_from_slice(obs);
                data.acts.extend_from_slice(&label);
                data.rews.push(r);
            })?
        }
        Actor::NoisyTeacher(std) => {
            let mut rng = nn::Rng::seed_from_u64(seed);
            let noise = Normal::new(0.0, std).context("teacher noise")?;
            let noisy_teacher = |obs: &[f32], action: &mut [f32]| {
                teacher.act(obs, &mut label);
                data.acts.extend_from_slice(&label);
                for (a, &l) in action.iter_mut().zip(&label) {
                    *a = (l + noise.sample(&mut rng)).clamp(-1.0, 1.0);
                }
            };
            run_episode_with(env, seed, noisy_teacher, |obs, _, r| {
                data.obs.extend_from_slice(obs);
                data.rews.push(r);
            })?
        }
    };
    data.episode_starts.push(start);
    data.episode_terminated.push(episode.terminated);
    Ok(episode.length as u64)
}

/// The BC learner fitted to `data` until its validation loss stops falling.
fn fit_student(
    spec: &EnvSpec,
    data: &Demonstrations,
    config: &bc::BcConfig,
    seed: u64,
) -> Result<PolicySnapshot> {
    let make_env = envs::factory(spec.name)?;
    let ctx = LearnerContext::with_protocol(spec.clone(), data.clone(), seed, make_env);
    Ok(bc::fit(config, &ctx)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth teacher a small MLP can copy exactly: a saturated linear law of the cart-pole
    /// state.
    struct LinearTeacher;

    impl Controller for LinearTeacher {
        fn act(&self, obs: &[f32], action: &mut [f32]) {
            action[0] = (0.3 * obs[0] - 0.2 * obs[1] + 0.5 * obs[4].sin()).clamp(-1.0, 1.0);
        }
    }

    /// Every pair DAgger records carries the teacher's action for that observation, whoever
    /// acted, and the episode structure matches the episodes run.
    #[test]
    fn dataset_is_labelled_by_the_teacher_whoever_acts() {
        let mut env = envs::make("cartpole-swingup").unwrap();
        let spec = env.spec().clone();
        let mut data = Demonstrations::empty(spec.obs_dim, spec.act_dim);
        let len = labelled_episode(
            &mut env,
            &LinearTeacher,
            Actor::NoisyTeacher(0.5),
            1,
            &mut data,
        )
        .unwrap();
        let student = fit_student(&spec, &data, &bc::BcConfig::default(), 2).unwrap();
        let len2 = labelled_episode(
            &mut env,
            &LinearTeacher,
            Actor::Student(&student),
            3,
            &mut data,
        )
        .unwrap();
        assert_eq!(data.episode_starts, vec![0, len as usize]);
        assert_eq!(data.len(), (len + len2) as usize);
        let mut label = [0.0f32];
        for (obs, act) in data.obs.chunks(spec.obs_dim).zip(&data.acts) {
            LinearTeacher.act(obs, &mut label);
            assert_eq!(label[0], *act);
        }
    }

    /// A noisy-teacher episode and a student's episode give bit for bit the dataset they gave
    /// before the episode loops were shared (captured at commit eab04ac): every observation,
    /// label, reward, episode start and ending. The student is a fixed snapshot (no BC fit),
    /// so only the loops are under test.
    #[test]
    fn labelled_episodes_give_the_recorded_bits() {
        let mut env = envs::make("cartpole-swingup").unwrap();
        let spec = env.spec().clone();
        let student = PolicySnapshot {
            policy: nn::GaussianPolicy::new(
                &nn::GaussianPolicyConfig::new(spec.obs_dim, spec.act_dim),
                &mut nn::Rng::seed_from_u64(4),
            ),
            obs_normalizer: nn::Normalizer::new(spec.obs_dim, nn::NormalizerConfig::default()),
        };
        let mut data = Demonstrations::empty(spec.obs_dim, spec.act_dim);
        for (actor, seed) in [(Actor::NoisyTeacher(0.5), 1), (Actor::Student(&student), 3)] {
            labelled_episode(&mut env, &LinearTeacher, actor, seed, &mut data).unwrap();
        }
        let mut h = envs::Fnv::default();
        h.f32s(&data.obs);
        h.f32s(&data.acts);
        h.f32s(&data.rews);
        for (&s, &t) in data.episode_starts.iter().zip(&data.episode_terminated) {
            h.bytes(&(s as u64).to_le_bytes());
            h.bytes(&[u8::from(t)]);
        }
        let got = h.finish();
        eprintln!("labelled episodes: {got:#018x} ({} rows)", data.len());
        if testkit::same_float_paths_as_the_recording() {
            assert_eq!(got, 0xabf6_3259_d774_aeac, "{got:#018x}");
        }
    }

    /// On the states of a fresh noisy-teacher episode, the student fitted on 20 other episodes
    /// reproduces the teacher's actions to within 0.05 RMS (the actions span [-1, 1]).
    #[test]
    fn the_student_copies_a_smooth_teacher() {
        let mut env = envs::make("cartpole-swingup").unwrap();
        let spec = env.spec().clone();
        let mut train = Demonstrations::empty(spec.obs_dim, spec.act_dim);
        for seed in 0..20 {
            labelled_episode(
                &mut env,
                &LinearTeacher,
                Actor::NoisyTeacher(0.5),
                seed,
                &mut train,
            )
            .unwrap();
        }
        let student = fit_student(&spec, &train, &bc::BcConfig::default(), 7).unwrap();
        let mut test = Demonstrations::empty(spec.obs_dim, spec.act_dim);
        labelled_episode(
            &mut env,
            &LinearTeacher,
            Actor::NoisyTeacher(0.5),
            99,
            &mut test,
        )
        .unwrap();
        let d = spec.obs_dim;
        let mut obs = faer::Mat::from_fn(test.len(), d, |i, j| test.obs[d * i + j]);
        student.obs_normalizer.normalize(obs.as_mut());
        let mean = student.policy.mean_action(obs.as_ref());
        let mse = (0..test.len())
            .map(|i| (mean[(i, 0)] - test.acts[i]).powi(2))
            .sum::<f32>()
            / test.len() as f32;
        assert!(mse.sqrt() < 0.05, "RMS error {}", mse.sqrt());
    }
}
