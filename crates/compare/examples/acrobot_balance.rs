//! Why the imitation learners do not hold the acrobot up: a diagnostic, about a minute on one
//! core.
//!
//! ```text
//! cargo run --release -p compare --example acrobot_balance
//! ```
//!
//! Every episode here starts a few hundredths of a radian from upright and nearly still, so the
//! swing-up is taken away and only the balance is left. It prints the mean reward per step
//! (minus the tip's distance to the target: about -0.02 when held, -2.4 hanging) over a 300-step
//! episode for
//! 1. the committed expert and behavioural cloning trained on its 10 demonstrations, each run
//!    deterministically from 20 such starts; and
//! 2. the expert again, sampling its actions with the log-stds TRPO's policies reach (is
//!    exploration noise what breaks the balance?);
//! 3. TRPO with the task's *true* reward and the learners' default settings, trained on these
//!    upright starts only, every 20 iterations of 5,000 steps; and
//! 4. the same TRPO started from the expert's weights with the learners' initial log-std of 0.
//!
//! If TRPO cannot learn to balance from upright with the true reward, the adversarial learners,
//! which run the same TRPO on a learned reward and must also swing up first, cannot be expected
//! to hold the links up either.

use anyhow::Result;
use envs::{Checked, Env, EnvError, EnvSpec, Step, VecEnv};
use envs_classic::{Acrobot, AcrobotState};
use imitation::{Expert, LearnerContext, PolicySnapshot, evaluate};
use nn::ActionMode;
use rand::{Rng, SeedableRng};
use trpo::{Agent, TrpoConfig, collect, steps_per_env, trpo_step};

/// Largest start offset of each angle (rad) and angular velocity (rad/s) from upright and still.
const START_OFFSET: f32 = 0.05;
/// Episode length (steps of 0.02 s) of the balancing task.
const HORIZON: usize = 300;
/// TRPO iterations of the balancing run.
const ITERATIONS: usize = 200;

/// The acrobot, reset near upright instead of hanging.
struct UprightStart {
    acrobot: Acrobot,
    spec: EnvSpec,
}

impl UprightStart {
    fn boxed() -> Checked<Box<dyn Env>> {
        let acrobot = Acrobot::new();
        let mut spec = acrobot.spec().clone();
        spec.horizon = HORIZON;
        Checked::new(Box::new(Self { acrobot, spec }))
    }
}

impl Env for UprightStart {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64, obs: &mut [f32]) {
        self.acrobot.reset(seed, obs);
        let mut rng = nn::Rng::seed_from_u64(seed);
        let mut offset = || rng.random_range(-START_OFFSET..START_OFFSET);
        let pi = std::f32::consts::PI;
        let state = AcrobotState {
            theta1: pi + offset(),
            theta2: pi + offset(),
            omega1: offset(),
            omega2: offset(),
        };
        self.acrobot.set_state(state);
        let (s1, c1) = state.theta1.sin_cos();
        let (s2, c2) = state.theta2.sin_cos();
        obs.copy_from_slice(&[s1, c1, state.omega1, s2, c2, state.omega2]);
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<Step, EnvError> {
        self.acrobot.step(action, obs)
    }
}

/// Mean reward per step and the number of episodes held (a mean above -0.1 per step) over
/// 20 deterministic upright starts.
fn balance(snapshot: &PolicySnapshot) -> Result<String> {
    let eval = evaluate(
        snapshot,
        UprightStart::boxed,
        20,
        1_000_000,
        ActionMode::Deterministic,
    )?;
    Ok(format!(
        "{:.3} per step ({} of 20 episodes above -0.1 per step)",
        eval.mean_return / HORIZON as f64,
        eval.returns
            .iter()
            .filter(|&&r| r / HORIZON as f64 > -0.1)
            .count()
    ))
}

fn main() -> Result<()> {
    let spec = envs::make("acrobot")?.spec().clone();
    let expert = Expert::load(std::path::Path::new("experts/acrobot"), &spec)?;
    println!("expert from upright: {}", balance(&expert.snapshot)?);
    for log_std in [-3.0, -2.5, -2.0] {
        let mut noisy = expert.snapshot.clone();
        noisy.policy.log_std_mut()[0] = log_std;
        let eval = evaluate(&noisy, UprightStart::boxed, 20, 7, ActionMode::Stochastic)?;
        println!(
            "expert sampling its actions with log-std {log_std}: {:.3} per step",
            eval.mean_return / HORIZON as f64
        );
    }

    let demos = expert.demos.first_episodes(10)?;
    let make_env = envs::factory("acrobot")?;
    let ctx = LearnerContext::with_protocol(spec, demos, 0, make_env);
    let cloned = bc::fit(&bc::BcConfig::default(), &ctx)?;
    println!("behavioural cloning from upright: {}", balance(&cloned)?);

    let config = TrpoConfig::default();
    let from_scratch = Agent::new(6, 1, &config, 0);
    train_upright("TRPO on the true reward", from_scratch, &config, ITERATIONS)?;

    // The expert's weights and observation statistics with the learners' initial log-std: if
    // TRPO could not keep a balance it is handed, the fault would be in the update itself.
    let mut from_expert = Agent::new(6, 1, &config, 0);
    from_expert.policy = expert.snapshot.policy.clone();
    from_expert.policy.log_std_mut()[0] = config.init_log_std;
    from_expert.obs_normalizer = expert.snapshot.obs_normalizer.clone();
    train_upright(
        "TRPO on the true reward from the expert's weights",
        from_expert,
        &config,
        ITERATIONS / 2,
    )
}

/// Trains `agent` by TRPO on the true reward from upright starts, printing the balance every
/// 20 iterations.
fn train_upright(
    label: &str,
    mut agent: Agent,
    config: &TrpoConfig,
    iterations: usize,
) -> Result<()> {
    let mut envs = VecEnv::new(10, 1, UprightStart::boxed);
    let mut rng = nn::Rng::seed_from_u64(2);
    let steps = steps_per_env(&envs, 5_000);
    for iteration in 1..=iterations {
        let batch = collect(
            &mut envs,
            &agent.policy,
            &agent.obs_normalizer,
            steps,
            nn::ActionMode::Stochastic,
            &mut rng,
        )?;
        trpo_step(&mut agent, &batch, &batch.rewards, config, &mut rng);
        if iteration % 20 == 0 {
            let snapshot = PolicySnapshot {
                policy: agent.policy.clone(),
                obs_normalizer: agent.obs_normalizer.clone(),
            };
            println!(
                "{label}, iteration {iteration} ({} steps, log-std {:.2}): {}",
                iteration * steps * 10,
                agent.policy.log_std()[0],
                balance(&snapshot)?
            );
        }
    }
    Ok(())
}
