//! What ARCHITECTURE.md's "Where to add things" promises, shown on a toy task and a toy
//! learner defined here and nowhere else: a task is an `Env` with a `TaskEntry` (the one line a
//! task crate's `TASKS` table would hold), and every learner, GAIL among them, runs on it
//! unchanged; a learner is an `imitation::Learner`, and the protocol's evaluation scores it
//! unchanged.

use envs::{
    BoxedEnv, Checked, Env, EnvError, EnvFactory, EnvSpec, ExpertCriterion, StartingPolicy, Step,
    TaskEntry, TaskFamily, TaskProtocol,
};
use imitation::{
    Demonstrations, IterationReport, Learner, LearnerContext, LearnerError, PolicySnapshot,
    evaluate, evaluate_random, run_episode_with, scaled_score,
};
use nn::{ActionMode, GaussianPolicy, Mlp, Normalizer, NormalizerConfig};
use rand::{Rng, SeedableRng};

/// A point on a line that should reach the origin: observation `[x]`, action a velocity in
/// `[-1, 1]` scaled to 0.1 per step, reward `-|x|`, ended by the time limit only.
struct Reach {
    spec: EnvSpec,
    x: f32,
}

impl Reach {
    fn new() -> Self {
        Self {
            spec: EnvSpec {
                name: "reach",
                family: TaskFamily::Basic,
                obs_dim: 1,
                act_dim: 1,
                action_scale: vec![0.1],
                horizon: 40,
                control_dt: 0.1,
            },
            x: 0.0,
        }
    }
}

impl Env for Reach {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        self.x = envs::EnvRng::seed_from_u64(seed).random_range(-2.0..2.0);
        obs[0] = self.x;
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        self.x += 0.1 * action[0];
        obs[0] = self.x;
        Ok(Step {
            reward: -self.x.abs(),
            terminated: false,
            truncated: false,
            diverged: false,
        })
    }
}

/// The line a task crate's `TASKS` table would hold for it.
const REACH: TaskEntry = TaskEntry {
    name: "reach",
    make: || Box::new(Reach::new()),
    protocol: TaskProtocol {
        dataset_sizes: &[1, 4],
        default_trajectories: 4,
        budget: 2_000,
        demonstration_step: 5,
        paper_budget: 2_000,
        start: StartingPolicy::Random,
        expert: ExpertCriterion::FullHorizon(1.0),
    },
};

fn factory() -> EnvFactory {
    std::sync::Arc::new(|| -> BoxedEnv { Checked::new((REACH.make)()) })
}

/// The expert: full speed towards the origin, then hold.
fn expert_action(obs: &[f32], action: &mut [f32]) {
    action[0] = (-10.0 * obs[0]).clamp(-1.0, 1.0);
}

fn demonstrations(episodes: usize) -> Demonstrations {
    let mut d = Demonstrations {
        obs_dim: 1,
        act_dim: 1,
        obs: Vec::new(),
        acts: Vec::new(),
        rews: Vec::new(),
        episode_starts: Vec::new(),
        episode_terminated: Vec::new(),
    };
    let mut env = factory()();
    for seed in 0..episodes as u64 {
        d.episode_starts.push(d.acts.len());
        let episode = run_episode_with(&mut env, seed, expert_action, |obs, act, r| {
            d.obs.extend_from_slice(obs);
            d.acts.extend_from_slice(act);
            d.rews.push(r);
        })
        .unwrap();
        d.episode_terminated.push(episode.terminated);
    }
    d
}

/// A toy learner: the linear policy `a = k x` fitted by least squares to the demonstrations'
/// steps whose action is inside the limits (the task clips the rest), in one iteration without
/// environment steps.
struct LeastSquares {
    demos: Demonstrations,
    gain: f32,
}

impl Learner for LeastSquares {
    fn name(&self) -> &'static str {
        "least-squares"
    }

    fn train_iteration(&mut self) -> Result<IterationReport, LearnerError> {
        let (xa, xx) = self
            .demos
            .obs
            .iter()
            .zip(&self.demos.acts)
            .filter(|(_, a)| a.abs() < 1.0)
            .fold((0.0f64, 0.0f64), |(xa, xx), (&x, &a)| {
                (xa + f64::from(x * a), xx + f64::from(x * x))
            });
        self.gain = (xa / xx) as f32;
        Ok(IterationReport {
            env_steps: 0,
            finished: true,
            policy: None,
            reward_model: None,
            supervised: None,
            train_return: None,
        })
    }

    fn snapshot(&self) -> PolicySnapshot {
        let mean = Mlp::from_parts(vec![1, 1], nn::Activation::Tanh, vec![self.gain, 0.0]).unwrap();
        PolicySnapshot {
            policy: GaussianPolicy::from_parts(mean, vec![-3.0]).unwrap(),
            obs_normalizer: Normalizer::new(1, NormalizerConfig::default()),
        }
    }
}

#[test]
fn a_task_and_a_learner_defined_outside_the_workspace_s_crates_run_through_it_unchanged() {
    let demos = demonstrations(REACH.protocol.default_trajectories);
    let ctx =
        LearnerContext::with_protocol(Reach::new().spec().clone(), demos.clone(), 0, factory());
    let random = evaluate_random(&*ctx.make_env, 20, 1_000)
        .unwrap()
        .mean_return;
    let mut env = factory()();
    let expert = (0..20u64)
        .map(|seed| {
            run_episode_with(&mut env, 1_000 + seed, expert_action, |_, _, _| {})
                .unwrap()
                .ret
        })
        .sum::<f64>()
        / 20.0;

    // The toy learner, scored by the protocol's evaluation.
    let mut toy = LeastSquares { demos, gain: 0.0 };
    assert!(toy.train_iteration().unwrap().finished);
    let stats = evaluate(
        &toy.snapshot(),
        &*ctx.make_env,
        20,
        1_000,
        ActionMode::Deterministic,
    )
    .unwrap();
    let score = scaled_score(stats.mean_return, random, expert);
    assert!(
        score > 0.9,
        "scaled score {score} (random {random}, expert {expert})"
    );

    // GAIL, unchanged, trains on the toy task for the protocol's budget.
    let mut gail = gail::gail(&gail::GailConfig::for_family(TaskFamily::Basic), &ctx).unwrap();
    let mut steps = 0;
    while steps < REACH.protocol.budget {
        let report = gail.train_iteration().unwrap();
        assert!(report.reward_model.unwrap().loss.is_finite());
        steps += report.env_steps;
    }
    let after = evaluate(
        &gail.snapshot(),
        &*ctx.make_env,
        5,
        1_000,
        ActionMode::Deterministic,
    )
    .unwrap();
    assert!(after.mean_return.is_finite());
}
