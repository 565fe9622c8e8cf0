//! The paper's comparison: every learner on the same demonstrations with the same environment
//! budget over several seeds, scored as `(R - R_random) / (R_expert - R_random)`, for each
//! dataset size of a grid (the x axis of the paper's Figure 2).
//!
//! A grid is a list of [`Cell`]s, one per (task, number of expert trajectories), each with its
//! own directory `trajectories-N/`. Each finished run is written at once to
//! `trajectories-N/runs/LEARNER-seedK.json` (atomically), so a killed sweep loses only the run
//! in flight and a rerun skips what is done: a run is reused by any later grid whose settings
//! shape it the same way (task, dataset size, budget, warm start, its learner's config).
//! Each cell's `summary.json`, `summary.csv` and figures `scores.svg`/`.png` and
//! `curves.svg`/`.png` are rewritten at the end; [`crate::grid`] combines the cells.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use envs::{Env, EnvSpec, Fnv, StartingPolicy, TaskFamily};
use imitation::{
    Adversarial, EVALUATION_EPISODES, EVALUATION_SEED, Expert, ExpertMeta, Learner, LearnerContext,
    PolicySnapshot, RewardModel, evaluate, write_atomically,
};
use indicatif::{ProgressBar, ProgressStyle};
use nn::ActionMode;
use serde::{Deserialize, Serialize};

use crate::learners::{self, LearnerName};
use crate::overrides::{self, Override};

/// Options of one sweep over one task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSettings {
    /// Task name.
    pub task: String,
    /// Learners to run.
    pub learners: Vec<LearnerName>,
    /// Seeds `0..seeds`.
    pub seeds: u64,
    /// Expert trajectories given to every learner.
    pub trajectories: usize,
    /// Environment steps per learner run.
    pub budget: u64,
    /// Iterations between learning-curve points.
    pub eval_every: usize,
    /// Episodes per learning-curve point (the final score always uses 50).
    pub curve_episodes: usize,
    /// Where the adversarial learners' policies start (BC uses no environment steps, so the
    /// budget is unchanged). Runs written before this setting existed started from scratch.
    #[serde(default)]
    pub warm_start: WarmStart,
    /// `--set LEARNER.FIELD=VALUE` changes to the learners' default configs, as given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<String>,
}

/// The starting policy of the adversarial learners (GCL, GAIL, EB-GAIL and their variants).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum WarmStart {
    /// A randomly initialised policy, as in the paper's Algorithm 1.
    #[default]
    None,
    /// The policy behavioural cloning fits to the same demonstrations with the run's seed (the
    /// `bc` learner's result), as OpenAI baselines' GAIL does with `--pretrained`.
    Bc,
}

impl SweepSettings {
    /// The protocol's defaults for a task ([`envs::protocol`]): its one-size comparison's
    /// dataset size, its budget and its starting policy, 5 seeds.
    ///
    /// # Errors
    /// [`envs::EnvError::UnknownTask`] for a task without a protocol.
    pub fn defaults(spec: &EnvSpec) -> Result<Self, envs::EnvError> {
        let protocol = envs::protocol(spec.name)?;
        Ok(Self {
            task: spec.name.to_owned(),
            learners: LearnerName::DEFAULT.to_vec(),
            seeds: 5,
            trajectories: protocol.default_trajectories,
            budget: protocol.budget,
            eval_every: 5,
            curve_episodes: 10,
            warm_start: match protocol.start {
                StartingPolicy::Random => WarmStart::None,
                StartingPolicy::Cloned => WarmStart::Bc,
            },
            overrides: Vec::new(),
        })
    }
}

/// The format of the run files this version writes. Format 2 added [`RunResult::expert`]; a
/// file of another format is neither reused nor reported (`compare migrate` brings format-1
/// files whose scores check out against the current expert to format 2).
pub const RUN_FORMAT: u32 = 2;

/// One (learner, seed) run, as written to `runs/LEARNER-seedK.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// The file's format, [`RUN_FORMAT`] when written by this version; files written before
    /// formats were numbered are format 1.
    #[serde(default = "first_format")]
    pub format: u32,
    /// What the run was scored against: [`expert_fingerprint`] of the expert's files. Empty in
    /// format 1.
    #[serde(default)]
    pub expert: String,
    /// Learner name.
    pub learner: LearnerName,
    /// Seed.
    pub seed: u64,
    /// The settings it ran under (a rerun with other settings does not reuse it).
    pub settings: SweepSettings,
    /// Mean true return of the final policy over 50 deterministic evaluation episodes.
    pub final_return: f64,
    /// Its scaled score.
    pub final_score: f64,
    /// Environment steps used.
    pub env_steps: u64,
    /// Iterations run.
    pub iterations: usize,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// CPU seconds of the process over the run, all threads (training, curve points and the
    /// final evaluation). Runs written before it was recorded have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_seconds: Option<f64>,
    /// Threads of the run's pool (results do not depend on it; costs do).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    /// The build of the physics that stepped it ([`envs::PHYSICS_BUILD`]; results do not depend
    /// on it, costs do). Runs written before it was recorded have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics_build: Option<u32>,
    /// The CPU model of the machine that ran it ([`cpu_model`]; results do not depend on it,
    /// CPU seconds do). Runs written before it was recorded have none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu: Option<String>,
    /// Wall seconds by part: the learner's own split of training (for learners that measure
    /// it) and the evaluations (learning-curve points and the final 50 episodes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_spent: Option<RunTime>,
    /// Learning curve: (environment steps, scaled score over `curve_episodes` episodes).
    pub curve: Vec<(u64, f64)>,
    /// The learner's whole config (its defaults with the overrides applied), so that a rerun
    /// after a default has changed does not reuse the run. Runs written before this field
    /// existed have none and are reused as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<serde_json::Value>,
    /// BC's config, for an adversarial run whose policy started from BC's (`--warm-start bc`):
    /// BC's defaults and data shape such a run as much as its own config does. Runs written
    /// before it was recorded have none, and are not reused by a warm-started sweep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start_config: Option<serde_json::Value>,
}

fn first_format() -> u32 {
    1
}

/// The most seeds a sweep runs (`--seeds`), and so the bound on a run file's seed count: a
/// report lists the missing seeds of every learner, so a corrupt count must not ask for 2^64.
pub const MAX_SEEDS: u64 = 100_000;

/// The largest magnitude a run file's returns, scores and times may have. No task reaches it
/// (a return is a sum of f32 rewards, below 1e46 over any horizon, and `meta.json` keeps the
/// expert-random gap that divides it from being a rounding error), and below it every sum, mean
/// and square the summaries and figures take over any number of runs stays finite.
const MAX_MAGNITUDE: f64 = 1e100;

/// The largest step count a run file may record (budget, steps used, curve points): exact in an
/// f64, and far from overflowing the products the summaries and figures take (`5 * steps`).
const MAX_STEPS: u64 = 1 << 53;

impl RunResult {
    /// The budget that shaped this run: none for BC, which takes no environment steps, so that
    /// its runs are the same under any budget.
    pub fn shaping_budget(&self) -> Option<u64> {
        self.learner
            .takes_env_steps()
            .then_some(self.settings.budget)
    }

    /// Parses a run file's bytes and checks what they hold: a sweep resuming, `compare report`,
    /// `compare migrate` and the cost estimate all read run files through it.
    ///
    /// # Errors
    /// Not JSON of a run, or a field outside its range (naming it): an unknown task or learner,
    /// a seed outside `0..settings.seeds`, a count of 0 where a run needs one, a step count
    /// above 2^53 or a curve point past the steps used, a return, score or time that is not a
    /// finite number of magnitude at most 1e100, a negative time.
    pub fn from_json(bytes: &[u8]) -> Result<RunResult> {
        let run: RunResult = serde_json::from_slice(bytes).context("not JSON of a run")?;
        run.check()?;
        Ok(run)
    }

    fn check(&self) -> Result<()> {
        let s = &self.settings;
        if !envs::task_names().contains(&s.task.as_str()) {
            bail!("settings.task {:?} is not a task of this compare", s.task);
        }
        if !(1..=MAX_SEEDS).contains(&s.seeds) {
            bail!("settings.seeds is {}, outside 1..={MAX_SEEDS}", s.seeds);
        }
        if self.seed >= s.seeds {
            bail!(
                "seed {} is not below settings.seeds = {}",
                self.seed,
                s.seeds
            );
        }
        for (name, count) in [
            ("settings.trajectories", s.trajectories),
            ("settings.eval_every", s.eval_every),
            ("settings.curve_episodes", s.curve_episodes),
        ] {
            if count == 0 {
                bail!("{name} is 0");
            }
        }
        for (name, steps) in [("settings.budget", s.budget), ("env_steps", self.env_steps)] {
            if steps > MAX_STEPS {
                bail!("{name} is {steps}, above 2^53");
            }
        }
        if s.budget == 0 {
            bail!("settings.budget is 0");
        }
        if self.curve.len() > self.iterations {
            bail!(
                "{} curve points from {} iterations (at most one per iteration)",
                self.curve.len(),
                self.iterations
            );
        }
        let mut previous = 0;
        for (k, &(steps, score)) in self.curve.iter().enumerate() {
            if steps < previous || steps > self.env_steps {
                bail!(
                    "curve[{k}] is at step {steps}: the points must be in order, at most \
                     env_steps = {}",
                    self.env_steps
                );
            }
            previous = steps;
            number(&format!("curve[{k}]'s score"), score)?;
        }
        number("final_return", self.final_return)?;
        number("final_score", self.final_score)?;
        let mut times = vec![("wall_seconds", self.wall_seconds)];
        times.extend(self.cpu_seconds.map(|c| ("cpu_seconds", c)));
        if let Some(t) = &self.time_spent {
            let (u, p) = (&t.training, &t.training.trpo_parts);
            times.extend([
                ("time_spent.physics", u.physics),
                ("time_spent.policy", u.policy),
                ("time_spent.reward_model", u.reward_model),
                ("time_spent.relabel", u.relabel),
                ("time_spent.trpo", u.trpo),
                ("time_spent.trpo_parts.advantages", p.advantages),
                ("time_spent.trpo_parts.natural_gradient", p.natural_gradient),
                ("time_spent.trpo_parts.line_search", p.line_search),
                ("time_spent.trpo_parts.value_fit", p.value_fit),
                ("time_spent.evaluation", t.evaluation),
            ]);
        }
        for (name, seconds) in times {
            number(name, seconds)?;
            if seconds < 0.0 {
                bail!("{name} is {seconds}, a negative time");
            }
        }
        if self.threads == Some(0) {
            bail!("threads is 0");
        }
        Ok(())
    }
}

/// A run file's real number: finite, of magnitude at most [`MAX_MAGNITUDE`].
fn number(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v.abs() <= MAX_MAGNITUDE {
        Ok(())
    } else {
        bail!("{name} is {v:e}, not a number of magnitude at most {MAX_MAGNITUDE:e}")
    }
}

/// Where a run's wall time went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunTime {
    /// Training, by part (zero for learners that do not measure it, such as BC).
    #[serde(flatten)]
    pub training: imitation::TimeSpent,
    /// The learning-curve points and the final evaluation.
    pub evaluation: f64,
}

impl RunTime {
    fn add(&mut self, o: &RunTime, weight: f64) {
        let (t, u) = (&mut self.training, &o.training);
        t.physics += weight * u.physics;
        t.policy += weight * u.policy;
        t.reward_model += weight * u.reward_model;
        t.relabel += weight * u.relabel;
        t.trpo += weight * u.trpo;
        let (p, q) = (&mut t.trpo_parts, &u.trpo_parts);
        p.advantages += weight * q.advantages;
        p.natural_gradient += weight * q.natural_gradient;
        p.line_search += weight * q.line_search;
        p.value_fit += weight * q.value_fit;
        self.evaluation += weight * o.evaluation;
    }
}

/// Per-learner aggregate in `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LearnerSummary {
    /// Learner name.
    pub name: LearnerName,
    /// One scaled score per seed.
    pub scores: Vec<f64>,
    /// Mean of `scores`.
    pub mean: f64,
    /// Population standard deviation of `scores`.
    pub std: f64,
    /// One raw final return per seed.
    pub returns: Vec<f64>,
    /// Mean wall seconds per run.
    pub mean_wall_seconds: f64,
    /// Mean wall seconds per run by part, over the runs that recorded them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_time_spent: Option<RunTime>,
    /// Interquartile mean of `scores` with its 95% bootstrap interval over seeds
    /// ([`stats::Bootstrap::default`]: 10,000 resamples, seeded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iqm: Option<stats::Interval>,
    /// How much the seeds' mean learning curve moved over the last fifth of the budget (its
    /// last point minus its first point at or after 80% of the budget): a learner still
    /// rising has not reached its plateau. None for learners without a curve (BC).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last_fifth_change: Option<f64>,
    /// How fast each seed learned, from its curve ([`crate::speed`]). None for learners
    /// without a curve (BC).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<crate::speed::Speed>,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    /// Task name.
    pub task: String,
    /// Environment steps per run.
    pub budget: u64,
    /// Expert trajectories per run.
    pub trajectories: usize,
    /// The expert's and the random policy's returns (the 1 and the 0).
    pub expert_return: f64,
    /// The random policy's return.
    pub random_return: f64,
    /// One entry per learner.
    pub learners: Vec<LearnerSummary>,
}

/// A learner's settings: its family's defaults (with the reward form its name selects) and the
/// `--set` overrides for that name applied. Serialised as the inner config alone.
#[derive(Clone, Serialize)]
#[serde(untagged)]
enum LearnerConfig {
    Bc(bc::BcConfig),
    Gcl(gcl::GclConfig),
    Gail(gail::GailConfig),
    EbGail(ebgail::EbGailConfig),
}

impl LearnerConfig {
    /// The learner's own range checks (its fields and the TRPO config inside it).
    fn validate(&self) -> Result<(), nn::ConfigError> {
        use imitation::RewardModelConfig as _;
        match self {
            LearnerConfig::Bc(c) => c.validate(),
            LearnerConfig::Gcl(c) => c.validate(),
            LearnerConfig::Gail(c) => c.validate(),
            LearnerConfig::EbGail(c) => c.validate(),
        }
    }
}

/// What a learner's defaults depend on beside its name: the task's family and the step at
/// which the protocol subsamples the task's demonstrations for every learner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskDefaults {
    /// Basic or locomotion.
    pub family: TaskFamily,
    /// [`envs_core::TaskProtocol::demonstration_step`].
    pub demonstration_step: usize,
}

impl TaskDefaults {
    /// The defaults of the registered task `task`.
    ///
    /// # Errors
    /// An unknown task.
    pub fn of(task: &str) -> Result<Self> {
        let family = envs::make(task)
            .with_context(|| format!("--task {task}"))?
            .spec()
            .family;
        let protocol = envs::protocol(task).with_context(|| format!("--task {task}"))?;
        Ok(Self {
            family,
            demonstration_step: protocol.demonstration_step,
        })
    }

    /// BC's defaults on the task.
    fn bc(self) -> bc::BcConfig {
        bc::BcConfig {
            subsample: self.demonstration_step,
            ..bc::BcConfig::for_family(self.family)
        }
    }
}

/// The config of the learner `name`: its family's defaults with the task's demonstration step
/// (BC's `subsample`, the adversarial learners' `expert_thinning`: the same pairs for all
/// four), the reward form that the variants `gail-logit` and `ebgail-paper` stand for, and
/// `name`'s overrides applied.
///
/// # Errors
/// An override that does not fit the config (naming the `--set` flag).
fn learner_config(
    name: LearnerName,
    task: TaskDefaults,
    overrides: &[Override],
) -> Result<LearnerConfig> {
    let TaskDefaults {
        family,
        demonstration_step,
    } = task;
    let adversarial = || imitation::AdversarialConfig {
        expert_thinning: demonstration_step,
        ..imitation::AdversarialConfig::for_family(family)
    };
    let gail_with = |reward| -> Result<LearnerConfig> {
        let default = gail::GailConfig {
            reward,
            adversarial: adversarial(),
            ..gail::GailConfig::for_family(family)
        };
        Ok(LearnerConfig::Gail(overrides::apply(
            name, default, overrides,
        )?))
    };
    let ebgail_with = |reward| -> Result<LearnerConfig> {
        let default = ebgail::EbGailConfig {
            reward,
            adversarial: adversarial(),
            ..ebgail::EbGailConfig::for_family(family)
        };
        Ok(LearnerConfig::EbGail(overrides::apply(
            name, default, overrides,
        )?))
    };
    match name {
        LearnerName::Bc => Ok(LearnerConfig::Bc(overrides::apply(
            name,
            task.bc(),
            overrides,
        )?)),
        LearnerName::Gcl => Ok(LearnerConfig::Gcl(overrides::apply(
            name,
            gcl::GclConfig {
                adversarial: adversarial(),
                ..gcl::GclConfig::for_family(family)
            },
            overrides,
        )?)),
        LearnerName::Gail => gail_with(gail::RewardForm::Auto),
        LearnerName::GailLogit => gail_with(gail::RewardForm::Fixed(gail::RewardMap::Logit)),
        LearnerName::Ebgail => ebgail_with(ebgail::RewardForm::Auto),
        LearnerName::EbgailPaper => {
            ebgail_with(ebgail::RewardForm::Fixed(ebgail::RewardMap::Paper))
        }
    }
}

/// The config (as recorded in run files) of the learner `name` on a task of `family` with the
/// `--set` flags `overrides` (their text, as [`SweepSettings::overrides`] holds them).
///
/// # Errors
/// A flag that does not parse or fit the config.
pub fn config_json(
    name: LearnerName,
    task: TaskDefaults,
    overrides: &[String],
) -> Result<serde_json::Value> {
    let parsed = overrides
        .iter()
        .map(|t| overrides::parse(t))
        .collect::<Result<Vec<_>>>()?;
    Ok(serde_json::to_value(learner_config(name, task, &parsed)?)?)
}

/// Builds a learner from its config, its policy started as `warm_start` says (BC's policy with
/// the `bc.` overrides applied).
fn build(
    config: LearnerConfig,
    ctx: &LearnerContext,
    warm_start: WarmStart,
    overrides: &[Override],
) -> Result<Box<dyn Learner>> {
    let start = || -> Result<Option<PolicySnapshot>> {
        Ok(match warm_start {
            WarmStart::None => None,
            WarmStart::Bc => Some(behaviour_cloned(ctx, overrides)?),
        })
    };
    Ok(match config {
        LearnerConfig::Bc(config) => Box::new(bc::bc(&config, ctx)?),
        LearnerConfig::Gcl(config) => started(gcl::gcl(&config, ctx)?, start()?)?,
        LearnerConfig::Gail(config) => started(gail::gail(&config, ctx)?, start()?)?,
        LearnerConfig::EbGail(config) => started(ebgail::ebgail(&config, ctx)?, start()?)?,
    })
}

/// BC's config for `ctx` with the `bc.` overrides applied.
fn bc_config(ctx: &LearnerContext, overrides: &[Override]) -> Result<bc::BcConfig> {
    let task = TaskDefaults::of(ctx.spec.name)?;
    overrides::apply(LearnerName::Bc, task.bc(), overrides)
}

/// Checks `--set` before anything runs: each names a learner of this sweep and a field of its
/// config, with a value that fits.
pub fn check_overrides(settings: &SweepSettings) -> Result<Vec<Override>> {
    let parsed = settings
        .overrides
        .iter()
        .map(|t| overrides::parse(t))
        .collect::<Result<Vec<_>>>()?;
    for o in &parsed {
        if !settings.learners.contains(&o.learner) {
            bail!(
                "--set {}: `{}` is not one of this sweep's learners ({})",
                o.text,
                o.learner,
                learners::joined(&settings.learners, ", ")
            );
        }
    }
    let task = TaskDefaults::of(&settings.task)?;
    for &learner in &settings.learners {
        let config = learner_config(learner, task, &parsed)?;
        // The learners' own range checks, run here so that a bad `--set` fails in the first
        // second, not when its first run starts an hour into the sweep.
        if let Err(e) = config.validate() {
            let flagged = parsed.iter().find(|o| {
                o.learner == learner
                    && (e.field == o.path.join(".")
                        || e.field.starts_with(&format!("{}.", o.path.join("."))))
            });
            if let Some(o) = flagged {
                bail!("--set {}: {learner}.{e}", o.text);
            }
            bail!("{learner}'s config (its defaults and any --set flags): {e}");
        }
    }
    Ok(parsed)
}

/// An adversarial learner, boxed, its policy replaced by `start` if given.
fn started<R: RewardModel + 'static>(
    mut learner: Adversarial<R>,
    start: Option<PolicySnapshot>,
) -> Result<Box<dyn Learner>> {
    if let Some(snapshot) = start {
        learner.warm_start(&snapshot)?;
    }
    Ok(Box::new(learner))
}

/// The `bc` learner trained to completion on `ctx`'s demonstrations (no environment steps).
fn behaviour_cloned(ctx: &LearnerContext, overrides: &[Override]) -> Result<PolicySnapshot> {
    Ok(bc::fit(&bc_config(ctx, overrides)?, ctx)?)
}

/// `--learners`, checked: each learner once.
///
/// # Errors
/// A learner named twice (it would count twice in every mean).
pub fn learner_list(names: &[LearnerName]) -> Result<Vec<LearnerName>> {
    for (k, n) in names.iter().enumerate() {
        if names[..k].contains(n) {
            bail!("--learners names `{n}` twice; each learner runs once per seed");
        }
    }
    Ok(names.to_vec())
}

/// One comparison of a grid: one task at one dataset size, written under `out`
/// (`OUT/trajectories-N`, or `OUT/TASK/trajectories-N` for several tasks).
#[derive(Clone, Debug)]
pub struct Cell {
    /// What every run of the comparison shares.
    pub settings: SweepSettings,
    /// Its output directory.
    pub out: PathBuf,
}

/// The directory of one dataset size inside a task's output directory.
pub fn cell_dir(task_out: &Path, trajectories: usize) -> PathBuf {
    task_out.join(format!("trajectories-{trajectories}"))
}

/// One (learner, seed) run of a cell, finished or not.
struct PlannedRun {
    cell: usize,
    learner: LearnerName,
    seed: u64,
    path: PathBuf,
    /// The learner's config, built once: it is both what a finished run must match (as
    /// JSON) and what an unfinished one is built from.
    learner_config: LearnerConfig,
    config: serde_json::Value,
    /// BC's config where the run starts from BC's policy ([`RunResult::warm_start_config`]).
    warm_start_config: Option<serde_json::Value>,
    done: Option<RunResult>,
    /// Why the file at `path`, if there is one and it is not reusable, will be replaced.
    replaces: Option<Stale>,
}

/// Why a run file on disk cannot stand for a planned run, which is then run again and
/// replaces it (the plan says how many and why before anything runs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stale {
    /// Not a run file (truncated, not JSON of a run, or a field outside its range: see
    /// [`RunResult::from_json`]).
    Unreadable,
    /// Written by an older version, in another run-file format.
    OlderFormat,
    /// Scored against an expert whose files have changed since.
    OtherExpert,
    /// Made with another budget, warm start, evaluation schedule or dataset size.
    OtherSettings,
    /// Made with other `--set` flags for its learner (or BC's, when warm-started from it).
    OtherOverrides,
    /// Made with another learner config (a default has changed since).
    OtherConfig,
}

impl Stale {
    fn describe(self) -> &'static str {
        match self {
            Stale::Unreadable => "unreadable",
            Stale::OlderFormat => "written by an older compare (another run-file format)",
            Stale::OtherExpert => "scored against an expert whose files have changed",
            Stale::OtherSettings => "made with another budget, warm start or evaluation schedule",
            Stale::OtherOverrides => "made with other --set flags",
            Stale::OtherConfig => "made with another learner config (a default changed)",
        }
    }
}

/// A cell checked and ready: its expert, demonstrations and parsed overrides.
struct ReadyCell {
    spec: EnvSpec,
    expert: Arc<Expert>,
    /// [`expert_fingerprint`] of the expert's files, recorded with every run.
    expert_id: String,
    /// The cell's demonstrations; only when prepared for running.
    demos: Option<imitation::Demonstrations>,
    overrides: Vec<Override>,
}

/// Runs (or resumes) every comparison of a grid, one run at a time, and writes each cell's
/// results. Everything a run needs (the expert, enough demonstrations, the overrides, a
/// writable output directory) is checked for every cell before the first run starts, and the
/// plan (runs, finished runs, estimated CPU-hours) is printed first. Costs are estimated from
/// the cells' finished runs and those in `costs_from`.
pub fn run_grid(
    cells: &[Cell],
    experts_dir: &Path,
    costs_from: &[PathBuf],
) -> Result<Vec<Summary>> {
    let (ready, mut plan) = prepare(cells, experts_dir, true)?;
    let costs = cost_model(cells, costs_from);
    print_plan(cells, &plan, &costs);
    execute(cells, &ready, &mut plan, &costs)?;
    let mut summaries = Vec::with_capacity(cells.len());
    for (index, cell) in cells.iter().enumerate() {
        let results: Vec<RunResult> = plan
            .iter()
            .filter(|r| r.cell == index)
            .filter_map(|r| r.done.clone())
            .collect();
        let summary = summarize(&cell.settings, &ready[index].expert.meta, &results);
        write_cell(cell, &summary, &results)?;
        summaries.push(summary);
    }
    Ok(summaries)
}

/// One of `count` shards of a grid: the runs whose index in the plan is `index` mod `count`.
///
/// Round-robin by index rather than balanced by estimated cost: the assignment must be the same
/// in every shard process and after any restart, and a cost estimate changes as runs finish.
/// The plan lists each comparison's runs learner by learner and seed by seed, so consecutive
/// runs (the seeds of one learner, of similar cost) land on different shards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let form = || {
            format!(
                "`{text}`: expected K/N with 0 <= K < N, e.g. 3/8 (Slurm: $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(form)?;
        let (index, count) = (
            k.trim().parse::<usize>().map_err(|_| form())?,
            n.trim().parse::<usize>().map_err(|_| form())?,
        );
        if count == 0 || index >= count {
            return Err(form());
        }
        Ok(Self { index, count })
    }
}

/// Runs one shard's share of a grid (see [`Shard`]) and writes only run files: with many
/// shards writing into one directory, the summaries come afterwards from `compare report`.
///
/// # Errors
/// As [`run_grid`].
pub fn run_shard(
    cells: &[Cell],
    experts_dir: &Path,
    shard: Shard,
    costs_from: &[PathBuf],
) -> Result<()> {
    let (ready, plan) = prepare(cells, experts_dir, true)?;
    let total = plan.len();
    let mut mine: Vec<PlannedRun> = plan
        .into_iter()
        .enumerate()
        .filter(|(index, _)| index % shard.count == shard.index)
        .map(|(_, run)| run)
        .collect();
    print!("shard {}/{} of {total} runs: ", shard.index, shard.count);
    let costs = cost_model(cells, costs_from);
    print_plan(cells, &mine, &costs);
    execute(cells, &ready, &mut mine, &costs)?;
    println!(
        "shard {}/{}: done; merge the shards with `compare report DIR`",
        shard.index, shard.count
    );
    Ok(())
}

/// How `compare plan` prints a grid's runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PlanFormat {
    /// One JSON object per run, then one with the totals.
    Json,
    /// The number of runs alone.
    Count,
}

/// Prints the runs of a grid without running anything or creating a directory: each run's
/// identity (task, learner, seed, dataset size, budget, a fingerprint of its learner config),
/// whether it is finished, and its estimated CPU seconds, then the total.
///
/// # Errors
/// As [`run_grid`]'s checks.
pub fn print_runs(
    cells: &[Cell],
    experts_dir: &Path,
    format: PlanFormat,
    costs_from: &[PathBuf],
) -> Result<()> {
    let (_, plan) = prepare(cells, experts_dir, false)?;
    if format == PlanFormat::Count {
        println!("{}", plan.len());
        return Ok(());
    }
    let costs = cost_model(cells, costs_from);
    let mut total = 0.0;
    let mut unknown = 0;
    for (index, run) in plan.iter().enumerate() {
        let s = &cells[run.cell].settings;
        let estimate = costs.run_seconds(&s.task, run.learner, s.budget);
        if run.done.is_none() {
            match estimate {
                Some(e) => total += e,
                None => unknown += 1,
            }
        }
        println!(
            "{}",
            serde_json::json!({
                "index": index,
                "task": s.task,
                "learner": run.learner,
                "seed": run.seed,
                "trajectories": s.trajectories,
                "budget": s.budget,
                "config": fingerprint(&run.config),
                "finished": run.done.is_some(),
                "replaces": run.replaces.map(Stale::describe),
                "estimated_cpu_seconds": estimate,
            })
        );
    }
    println!(
        "{}",
        serde_json::json!({
            "runs": plan.len(),
            "finished": plan.iter().filter(|r| r.done.is_some()).count(),
            "estimated_cpu_hours_to_run": total / 3600.0,
            "runs_without_an_estimate": unknown,
        })
    );
    Ok(())
}

/// FNV-1a (64 bits) of a learner config's JSON text, as 16 hex digits: equal configs, equal
/// fingerprints (serde_json writes an object's keys sorted).
fn fingerprint(config: &serde_json::Value) -> String {
    let mut hash = Fnv::default();
    hash.bytes(config.to_string().as_bytes());
    format!("{:016x}", hash.finish())
}

/// The files that make an expert what its runs are scored against: `meta.json` holds the
/// expert's and the random policy's returns (the 1 and the 0 of every score), `demos.npz` the
/// demonstrations, `policy.json` the policy that records any beyond them.
const EXPERT_FILES: [&str; 3] = ["meta.json", "policy.json", "demos.npz"];

/// Identifies the expert in `dir` by its files, byte for byte: FNV-1a (64 bits) over each of
/// [`EXPERT_FILES`]' name, length and contents, as 16 hex digits. A run records it, and a run
/// scored against other files is never reused or reported.
///
/// # Errors
/// A file that cannot be read, naming it.
pub fn expert_fingerprint(dir: &Path) -> Result<String> {
    let mut hash = Fnv::default();
    for name in EXPERT_FILES {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        hash.bytes(name.as_bytes());
        hash.bytes(&(bytes.len() as u64).to_le_bytes());
        hash.bytes(&bytes);
    }
    Ok(format!("{:016x}", hash.finish()))
}

/// Checks every cell (its overrides, expert, dataset size and budget) and lists its runs,
/// finished or not. To run them (`for_running`), also makes each output directory and gets the
/// demonstrations, recording those beyond the committed ones ([`experts::demonstrations`]).
fn prepare(
    cells: &[Cell],
    experts_dir: &Path,
    for_running: bool,
) -> Result<(Vec<ReadyCell>, Vec<PlannedRun>)> {
    type Loaded = (
        String,
        Arc<Expert>,
        String,
        Option<Arc<imitation::Demonstrations>>,
    );
    let mut experts: Vec<Loaded> = Vec::new();
    let mut ready = Vec::with_capacity(cells.len());
    let mut plan = Vec::new();
    for (index, cell) in cells.iter().enumerate() {
        let settings = &cell.settings;
        let overrides = check_overrides(settings)?;
        let spec = envs::make(&settings.task)
            .with_context(|| format!("--task {}", settings.task))?
            .spec()
            .clone();
        let found = experts.iter().find(|(t, ..)| *t == settings.task);
        let (expert, expert_id, all_demos) = match found {
            Some((_, e, id, d)) => (e.clone(), id.clone(), d.clone()),
            None => {
                let dir = experts_dir.join(spec.name);
                let e = Arc::new(Expert::load(&dir, &spec)?);
                let id = expert_fingerprint(&dir)?;
                // The largest dataset size any cell of this task asks for, recorded once.
                let largest = cells
                    .iter()
                    .filter(|c| c.settings.task == settings.task)
                    .map(|c| c.settings.trajectories)
                    .max()
                    .unwrap_or(settings.trajectories);
                let protocol = envs::protocol(spec.name)?.largest_dataset();
                if largest > e.demos.num_episodes().max(protocol) {
                    // Beyond the protocol's sizes nothing is recorded: the committed count is
                    // the limit, and the loader's error says so.
                    e.demos
                        .first_episodes(largest)
                        .with_context(|| format!("{}: --trajectories {largest}", spec.name))?;
                }
                let d = if for_running {
                    Some(Arc::new(experts::demonstrations(&e, &spec, largest)?))
                } else {
                    None
                };
                experts.push((settings.task.clone(), e.clone(), id.clone(), d.clone()));
                (e, id, d)
            }
        };
        let demos = all_demos
            .map(|d| d.first_episodes(settings.trajectories))
            .transpose()
            .with_context(|| format!("{}: --trajectories {}", spec.name, settings.trajectories))?;
        anyhow::ensure!(
            settings.budget > 0,
            "--budget must be a positive number of environment steps"
        );
        let runs_dir = cell.out.join("runs");
        if for_running {
            std::fs::create_dir_all(&runs_dir)
                .with_context(|| format!("creating the output directory {}", runs_dir.display()))?;
            // A directory that exists but takes no files would otherwise fail the first run's
            // write, after it has trained.
            // One name per process: shards of a grid probe the same directory at once.
            let probe = runs_dir.join(format!(".writable-{}", std::process::id()));
            write_atomically(&probe, b"")
                .and_then(|()| std::fs::remove_file(&probe))
                .with_context(|| format!("--out: cannot write in {}", runs_dir.display()))?;
        }
        for &learner in &settings.learners {
            let task = TaskDefaults::of(spec.name)?;
            let built = learner_config(learner, task, &overrides)?;
            let config = serde_json::to_value(&built)?;
            let warm_start_config = (settings.warm_start == WarmStart::Bc
                && learner != LearnerName::Bc)
                .then(|| {
                    overrides::apply(LearnerName::Bc, task.bc(), &overrides)
                        .and_then(|bc| Ok(serde_json::to_value(bc)?))
                })
                .transpose()?;
            for seed in 0..settings.seeds {
                let path = runs_dir.join(format!("{learner}-seed{seed}.json"));
                let planned = (&config, warm_start_config.as_ref());
                let (done, replaces) = match read_run(&path, settings, planned, &expert_id) {
                    OnDisk::Nothing => (None, None),
                    OnDisk::Finished(run) => (Some(*run), None),
                    OnDisk::Stale(why) => (None, Some(why)),
                };
                plan.push(PlannedRun {
                    cell: index,
                    learner,
                    seed,
                    path,
                    learner_config: built.clone(),
                    config: config.clone(),
                    warm_start_config: warm_start_config.clone(),
                    done,
                    replaces,
                });
            }
        }
        ready.push(ReadyCell {
            spec,
            expert,
            expert_id,
            demos,
            overrides,
        });
    }
    Ok((ready, plan))
}

/// Runs every unfinished run of `plan`, one at a time, writing each as it finishes.
fn execute(
    cells: &[Cell],
    ready: &[ReadyCell],
    plan: &mut [PlannedRun],
    costs: &crate::cost::CostModel,
) -> Result<()> {
    // The bar counts estimated CPU milliseconds, from the measured cost of each task and
    // learner (per step; BC per run), so that its ETA weighs an Ant step above a cart-pole
    // step and a BC run at its own few seconds.
    let work: Vec<RunWork> = plan
        .iter()
        .map(|r| RunWork::of(costs, &cells[r.cell].settings, r.learner))
        .collect();
    let fallback = RunWork::fallback(&work);
    let work: Vec<RunWork> = work
        .iter()
        .zip(plan.iter())
        .map(|(w, r)| match (w.measured, r.learner.takes_env_steps()) {
            (true, _) => *w,
            // An unmeasured BC run: no steps, a second or so.
            (false, false) => RunWork {
                ms_per_step: 0.0,
                ms_per_run: 1e3,
                measured: false,
            },
            (false, true) => fallback,
        })
        .collect();
    let work_of = |k: usize| work[k];
    let total: f64 = (0..plan.len())
        .filter(|&k| plan[k].done.is_none())
        .map(|k| work_of(k).total_ms(cells[plan[k].cell].settings.budget))
        .sum();
    let bar = ProgressBar::new((total as u64).max(1));
    bar.set_style(
        ProgressStyle::with_template(
            "[{elapsed_precise}] {wide_bar} {percent}% of the estimated CPU time, ETA {eta}",
        )
        .expect("valid template"),
    );
    let mut finished_ms = 0.0;
    for (k, run) in plan.iter_mut().enumerate() {
        if run.done.is_some() {
            continue;
        }
        let (cell, ready) = (&cells[run.cell], &ready[run.cell]);
        let per_step = work_of(k).ms_per_step;
        let result = train_and_score(cell, ready, run, &bar, per_step)?;
        finished_ms += work_of(k).total_ms(cell.settings.budget);
        bar.set_position(finished_ms as u64);
        bar.suspend(|| {
            println!(
                "{} ({} traj.) {} seed {}: scaled score {:.3} (return {:.1}) in {:.0} s",
                ready.spec.name,
                cell.settings.trajectories,
                run.learner,
                run.seed,
                result.final_score,
                result.final_return,
                result.wall_seconds
            )
        });
        write_atomically(&run.path, serde_json::to_string_pretty(&result)?.as_bytes())
            .with_context(|| format!("writing {}", run.path.display()))?;
        run.done = Some(result);
    }
    bar.finish_and_clear();
    Ok(())
}

/// A run's estimated CPU milliseconds: per environment step, plus once per run (BC, which
/// takes no steps); `measured` is false for a task and learner with no finished run yet.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RunWork {
    ms_per_step: f64,
    ms_per_run: f64,
    measured: bool,
}

impl RunWork {
    fn of(costs: &crate::cost::CostModel, settings: &SweepSettings, learner: LearnerName) -> Self {
        let budget = settings.budget.max(1);
        let seconds = costs.run_seconds(&settings.task, learner, budget);
        match (learner.takes_env_steps(), seconds) {
            (false, Some(s)) => RunWork {
                ms_per_step: 0.0,
                ms_per_run: 1e3 * s,
                measured: true,
            },
            (true, Some(s)) => RunWork {
                ms_per_step: 1e3 * s / budget as f64,
                ms_per_run: 0.0,
                measured: true,
            },
            (_, None) => RunWork {
                ms_per_step: 0.0,
                ms_per_run: 0.0,
                measured: false,
            },
        }
    }

    /// For runs of tasks not yet measured: the mean per-step cost of the measured ones, or a
    /// millisecond per step if none is.
    fn fallback(all: &[RunWork]) -> RunWork {
        let stepped: Vec<f64> = all
            .iter()
            .filter(|w| w.measured && w.ms_per_step > 0.0)
            .map(|w| w.ms_per_step)
            .collect();
        let ms_per_step = if stepped.is_empty() {
            1.0
        } else {
            stepped.iter().sum::<f64>() / stepped.len() as f64
        };
        RunWork {
            ms_per_step,
            ms_per_run: 0.0,
            measured: false,
        }
    }

    fn total_ms(self, budget: u64) -> f64 {
        self.ms_per_run + self.ms_per_step * budget as f64
    }
}

/// Trains one learner for the cell's budget and scores its final policy.
fn train_and_score(
    cell: &Cell,
    ready: &ReadyCell,
    run: &PlannedRun,
    bar: &ProgressBar,
    bar_ms_per_step: f64,
) -> Result<RunResult> {
    let seed = run.seed;
    let settings = &cell.settings;
    let task = ready.spec.name;
    let make_env = envs::factory(task)?;
    let ctx = LearnerContext::with_protocol(
        ready.spec.clone(),
        ready.demos.clone().expect("cells are prepared for running"),
        seed,
        make_env.clone(),
    );
    let (started, cpu_started) = (Instant::now(), process_cpu_seconds());
    let mut learner = build(
        run.learner_config.clone(),
        &ctx,
        settings.warm_start,
        &ready.overrides,
    )?;
    let (mut steps, mut iterations, mut curve) = (0u64, 0usize, Vec::new());
    let mut evaluation = 0.0;
    while steps < settings.budget {
        let report = learner.train_iteration()?;
        steps += report.env_steps;
        iterations += 1;
        bar.inc((report.env_steps as f64 * bar_ms_per_step) as u64);
        if iterations % settings.eval_every == 0 || report.finished {
            let evaluating = Instant::now();
            let eval = evaluate(
                &learner.snapshot(),
                &*make_env,
                settings.curve_episodes,
                EVALUATION_SEED,
                ActionMode::Deterministic,
            )?;
            curve.push((steps, ready.expert.scaled_score(eval.mean_return)));
            evaluation += evaluating.elapsed().as_secs_f64();
        }
        if report.finished {
            break;
        }
    }
    let evaluating = Instant::now();
    let eval = evaluate(
        &learner.snapshot(),
        &*make_env,
        EVALUATION_EPISODES,
        EVALUATION_SEED,
        ActionMode::Deterministic,
    )?;
    evaluation += evaluating.elapsed().as_secs_f64();
    Ok(RunResult {
        format: RUN_FORMAT,
        expert: ready.expert_id.clone(),
        learner: run.learner,
        seed,
        settings: settings.clone(),
        final_return: eval.mean_return,
        final_score: ready.expert.scaled_score(eval.mean_return),
        env_steps: steps,
        iterations,
        wall_seconds: started.elapsed().as_secs_f64(),
        cpu_seconds: Some(process_cpu_seconds() - cpu_started),
        threads: Some(rayon::current_num_threads()),
        physics_build: Some(envs::PHYSICS_BUILD),
        cpu: cpu_model(),
        time_spent: Some(RunTime {
            training: learner.time_spent().unwrap_or_default(),
            evaluation,
        }),
        curve,
        config: Some(run.config.clone()),
        warm_start_config: run.warm_start_config.clone(),
    })
}

/// This machine's CPU model as the kernel names it (`model name` in `/proc/cpuinfo`), so that a
/// later reader can tell which runs' CPU seconds compare; None where there is no such file.
pub fn cpu_model() -> Option<String> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    info.lines()
        .find_map(|l| l.strip_prefix("model name")?.split_once(':'))
        .map(|(_, name)| name.trim().to_owned())
}

/// `summary.json`, `summary.csv` and the two figures of one cell.
pub fn write_cell(cell: &Cell, summary: &Summary, results: &[RunResult]) -> Result<()> {
    let out = &cell.out;
    let path = out.join("summary.json");
    write_atomically(&path, serde_json::to_string_pretty(summary)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let path = out.join("summary.csv");
    write_atomically(&path, summary_csv(summary).as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let settings = &cell.settings;
    let curves =
        crate::figure::curves_svg(&settings.task, settings.budget, &settings.learners, results);
    write_figure(out, "scores", &crate::figure::scores_svg(summary))?;
    write_figure(out, "curves", &curves)
}

/// The plan, before anything runs: runs in all, finished, and the CPU-hours still to go,
/// estimated from the measured cost of finished runs of the same task and learner.
fn print_plan(cells: &[Cell], plan: &[PlannedRun], costs: &crate::cost::CostModel) {
    let finished = plan.iter().filter(|r| r.done.is_some()).count();
    let pending = plan.iter().filter(|r| r.done.is_none()).map(|r| {
        let s = &cells[r.cell].settings;
        (s.task.as_str(), r.learner, s.budget)
    });
    let estimate = costs.estimate(pending);
    let tasks: Vec<&str> = {
        let mut t: Vec<&str> = cells.iter().map(|c| c.settings.task.as_str()).collect();
        t.dedup();
        t
    };
    println!(
        "plan: {} runs over {} comparisons ({}), {finished} finished, {} to run; {}",
        plan.len(),
        cells.len(),
        tasks.join(", "),
        plan.len() - finished,
        estimate.describe()
    );
    for (why, count) in replacements(plan) {
        println!(
            "  {count} run file(s) will be run again and replaced: {}",
            why.describe()
        );
    }
}

/// How many of the plan's run files will be replaced, by reason.
fn replacements(plan: &[PlannedRun]) -> Vec<(Stale, usize)> {
    let mut counts: std::collections::BTreeMap<Stale, usize> = Default::default();
    for why in plan.iter().filter_map(|r| r.replaces) {
        *counts.entry(why).or_default() += 1;
    }
    counts.into_iter().collect()
}

/// The measured costs of every finished run in the grid's task directories (all their dataset
/// sizes) and under `extra` directories (a task's, `DIR/trajectories-N/`, a grid's,
/// `DIR/TASK/trajectories-N/`, or one level above, such as `docs/results`: short calibration
/// runs of tasks the grid has not run yet).
fn cost_model(cells: &[Cell], extra: &[PathBuf]) -> crate::cost::CostModel {
    let mut task_dirs: Vec<PathBuf> = cells
        .iter()
        .filter_map(|c| c.out.parent().map(Path::to_path_buf))
        .collect();
    // Every directory down to three levels (`docs/results/calibration/TASK/`) may be a
    // task's; those that are not hold no `trajectories-N/` and add nothing.
    fn below(dir: &Path, depth: usize, found: &mut Vec<PathBuf>) {
        found.push(dir.to_owned());
        if depth == 0 {
            return;
        }
        if let Ok(children) = std::fs::read_dir(dir) {
            for child in children.flatten().map(|e| e.path()).filter(|p| p.is_dir()) {
                below(&child, depth - 1, found);
            }
        }
    }
    for dir in extra {
        below(dir, 3, &mut task_dirs);
    }
    task_dirs.sort();
    task_dirs.dedup();
    crate::cost::CostModel::from_runs(task_dirs.iter().flat_map(|d| crate::cost::runs_under(d)))
}

/// CPU seconds this process has used so far, on every thread (user and system time).
pub fn process_cpu_seconds() -> f64 {
    // SAFETY: `getrusage` only writes the struct it is given, which is zeroed and ours.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        if libc::getrusage(libc::RUSAGE_SELF, &mut usage) != 0 {
            return f64::NAN;
        }
        usage
    };
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    seconds(usage.ru_utime) + seconds(usage.ru_stime)
}

/// Writes `DIR/NAME.svg` and `DIR/NAME.png`, each atomically.
pub fn write_figure(dir: &Path, name: &str, svg: &str) -> Result<()> {
    let path = dir.join(format!("{name}.svg"));
    write_atomically(&path, svg.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    let path = dir.join(format!("{name}.png"));
    let png = crate::figure::png(svg).with_context(|| format!("rendering {}", path.display()))?;
    write_atomically(&path, &png).with_context(|| format!("writing {}", path.display()))
}

/// What is on disk for a planned run.
enum OnDisk {
    Nothing,
    Finished(Box<RunResult>),
    Stale(Stale),
}

/// The run file at `path`, if there is one, and whether it stands for the planned run: it must
/// be of this version's format, scored against the same expert files (`expert_id`), made with
/// the settings that shape a run (the learner list and seed count of the sweep that made it do
/// not: a run of `--learners ebgail` counts for a later sweep of all four; nor do `--set` flags
/// addressed to other learners) and with the same learner config, and where it started from
/// BC's policy, the same BC config: `planned` is (learner config, BC's config if warm-started).
fn read_run(
    path: &Path,
    settings: &SweepSettings,
    planned: (&serde_json::Value, Option<&serde_json::Value>),
    expert_id: &str,
) -> OnDisk {
    let (config, warm_start_config) = planned;
    let Ok(bytes) = std::fs::read(path) else {
        return OnDisk::Nothing;
    };
    let Ok(run) = RunResult::from_json(&bytes) else {
        return OnDisk::Stale(Stale::Unreadable);
    };
    let shaped_alike = SweepSettings {
        learners: settings.learners.clone(),
        seeds: settings.seeds,
        overrides: settings.overrides.clone(),
        budget: run.shaping_budget().unwrap_or(settings.budget),
        ..run.settings.clone()
    } == *settings;
    let stale = if run.format != RUN_FORMAT {
        Stale::OlderFormat
    } else if run.expert != expert_id {
        Stale::OtherExpert
    } else if !shaped_alike {
        Stale::OtherSettings
    } else if relevant_overrides(&run.settings, run.learner)
        != relevant_overrides(settings, run.learner)
    {
        Stale::OtherOverrides
    } else if run.config.as_ref() != Some(config)
        || run.warm_start_config.as_ref() != warm_start_config
    {
        Stale::OtherConfig
    } else {
        return OnDisk::Finished(Box::new(run));
    };
    OnDisk::Stale(stale)
}

/// The `--set` flags that can change `learner`'s runs: its own, and BC's where the
/// adversarial learners start from BC's policy. A flag that does not parse (a run file may
/// hold anything) changes no learner's runs.
fn relevant_overrides(settings: &SweepSettings, learner: LearnerName) -> Vec<&str> {
    let from_bc = settings.warm_start == WarmStart::Bc;
    settings
        .overrides
        .iter()
        .filter(|text| match overrides::parse(text) {
            Ok(o) => o.learner == learner || (o.learner == LearnerName::Bc && from_bc),
            Err(_) => false,
        })
        .map(String::as_str)
        .collect()
}

/// The summary of one comparison: per learner of `settings`, its runs among `results`, scored
/// against `meta`'s expert and random returns.
pub fn summarize(settings: &SweepSettings, meta: &ExpertMeta, results: &[RunResult]) -> Summary {
    let learners = settings
        .learners
        .iter()
        .map(|&name| {
            let runs: Vec<&RunResult> = results.iter().filter(|r| r.learner == name).collect();
            let scores: Vec<f64> = runs.iter().map(|r| r.final_score).collect();
            let n = scores.len().max(1) as f64;
            let mean = scores.iter().sum::<f64>() / n;
            let std = (scores.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n).sqrt();
            LearnerSummary {
                name,
                mean,
                std,
                returns: runs.iter().map(|r| r.final_return).collect(),
                mean_wall_seconds: runs.iter().map(|r| r.wall_seconds).sum::<f64>() / n,
                iqm: stats::Bootstrap::default()
                    .iqm(std::slice::from_ref(&scores))
                    .ok(),
                last_fifth_change: last_fifth_change(&runs, settings.budget),
                // BC's curve points are its epochs, at zero environment steps: no speed.
                speed: runs
                    .iter()
                    .any(|r| r.env_steps > 0)
                    .then(|| crate::speed::Speed::of(runs.iter().map(|r| r.curve.as_slice())))
                    .flatten(),
                mean_time_spent: {
                    let timed: Vec<&RunTime> =
                        runs.iter().filter_map(|r| r.time_spent.as_ref()).collect();
                    (!timed.is_empty()).then(|| {
                        let mut mean = RunTime::default();
                        for t in &timed {
                            mean.add(t, 1.0 / timed.len() as f64);
                        }
                        mean
                    })
                },
                scores,
            }
        })
        .collect();
    Summary {
        task: settings.task.clone(),
        budget: settings.budget,
        trajectories: settings.trajectories,
        expert_return: meta.expert.mean,
        random_return: meta.random.mean,
        learners,
    }
}

/// The seeds' mean learning curve at its last point minus at its first point at or after 80% of
/// `budget`; None without curve points there.
fn last_fifth_change(runs: &[&RunResult], budget: u64) -> Option<f64> {
    let points = mean_curve(runs);
    let start = points.iter().find(|p| p.0 * 5 >= budget * 4)?;
    let end = points.last()?;
    (end.0 > start.0).then_some(end.1 - start.1)
}

/// The mean over seeds of each learning-curve point (seeds of one learner share their
/// evaluation steps); a point is at the largest step count any seed reached for it.
pub fn mean_curve(runs: &[&RunResult]) -> Vec<(u64, f64)> {
    let longest = runs.iter().map(|r| r.curve.len()).max().unwrap_or(0);
    (0..longest)
        .map(|i| {
            let at: Vec<(u64, f64)> = runs
                .iter()
                .filter_map(|r| r.curve.get(i).copied())
                .collect();
            let steps = at.iter().map(|p| p.0).max().unwrap_or(0);
            (steps, at.iter().map(|p| p.1).sum::<f64>() / at.len() as f64)
        })
        .collect()
}

fn summary_csv(summary: &Summary) -> String {
    let mut out = String::from("task,learner,seed,scaled_score,return,budget,trajectories\n");
    for l in &summary.learners {
        for (seed, (score, ret)) in l.scores.iter().zip(&l.returns).enumerate() {
            out += &format!(
                "{},{},{seed},{score},{ret},{},{}\n",
                summary.task, l.name, summary.budget, summary.trajectories
            );
        }
    }
    out
}

/// The table printed at the end of a sweep.
pub fn print_table(summary: &Summary) {
    println!(
        "{}: {} env steps per run, {} expert trajectories (expert return {:.1}, random {:.1})",
        summary.task,
        summary.budget,
        summary.trajectories,
        summary.expert_return,
        summary.random_return
    );
    println!(
        "{:<8} {:>6} {:>7} {:>17} {:>7} {:>7} {:>12} {:>9}",
        "learner", "seeds", "IQM", "95% CI", "mean", "std", "mean return", "time (s)"
    );
    for l in &summary.learners {
        let mean_ret = l.returns.iter().sum::<f64>() / l.returns.len().max(1) as f64;
        let (iqm, ci) = l.iqm.map_or((f64::NAN, String::new()), |i| {
            (i.point, format!("[{:.3}, {:.3}]", i.lo, i.hi))
        });
        println!(
            "{:<8} {:>6} {:>7.3} {:>17} {:>7.3} {:>7.3} {:>12.1} {:>9.0}",
            l.name,
            l.scores.len(),
            iqm,
            ci,
            l.mean,
            l.std,
            mean_ret,
            l.mean_wall_seconds
        );
    }
}

/// The default output directory for a task.
pub fn default_out(task: &str) -> PathBuf {
    PathBuf::from("results").join(task)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn cartpole_context() -> LearnerContext {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experts/cartpole");
        let expert = Expert::load(&dir, &spec).unwrap();
        let demos = expert.demos.first_episodes(2).unwrap();
        let make_env = envs::factory("cartpole").unwrap();
        LearnerContext::with_protocol(spec, demos, 3, make_env)
    }

    #[test]
    fn a_run_records_the_cpu_model_where_the_kernel_names_it() {
        if std::path::Path::new("/proc/cpuinfo").exists() {
            let name = cpu_model().expect("a model name in /proc/cpuinfo");
            assert!(!name.is_empty() && !name.contains('\n'), "{name:?}");
        }
    }

    /// The rows of `pairs` as bit patterns, sorted: the pairs as a multiset.
    fn rows(pairs: &imitation::Pairs) -> Vec<Vec<u32>> {
        let mut rows: Vec<Vec<u32>> = (0..pairs.len())
            .map(|i| {
                let obs = &pairs.obs[i * pairs.obs_dim..(i + 1) * pairs.obs_dim];
                let acts = &pairs.acts[i * pairs.act_dim..(i + 1) * pairs.act_dim];
                obs.iter().chain(acts).map(|x| x.to_bits()).collect()
            })
            .collect();
        rows.sort();
        rows
    }

    #[test]
    fn bc_trains_and_validates_on_exactly_the_adversarial_learners_expert_pairs() {
        let ctx = cartpole_context();
        let task = TaskDefaults::of("cartpole").unwrap();
        assert_eq!(task.demonstration_step, 10, "GAIL's cart-pole step");
        let config = |name| learner_config(name, task, &[]).unwrap();
        let LearnerConfig::Bc(bc_defaults) = config(LearnerName::Bc) else {
            panic!("BC's config")
        };
        let bc = bc::bc(&bc_defaults, &ctx).unwrap();
        let (train, valid) = bc.split_pairs();
        let mut together = train.clone();
        for i in 0..valid.len() {
            together.push_row(valid, i);
        }
        assert_eq!(train.len(), (0.7 * together.len() as f64).round() as usize);
        // Two 500-step demonstrations, one pair in 10 of each.
        assert_eq!((ctx.demos.len(), together.len()), (1000, 100));
        let expert = match (config(LearnerName::Gail), config(LearnerName::Ebgail)) {
            (LearnerConfig::Gail(g), LearnerConfig::EbGail(e)) => [
                gail::gail(&g, &ctx).unwrap().expert_pairs(),
                ebgail::ebgail(&e, &ctx).unwrap().expert_pairs(),
            ],
            _ => panic!("GAIL's and EB-GAIL's configs"),
        };
        let LearnerConfig::Gcl(gcl_config) = config(LearnerName::Gcl) else {
            panic!("GCL's config")
        };
        let gcl = gcl::gcl(&gcl_config, &ctx).unwrap().expert_pairs();
        for pairs in expert.iter().chain([&gcl]) {
            assert_eq!(rows(pairs), rows(&together));
        }
        // `bc.subsample=1` is BC on every pair, as before the protocol thinned its data.
        let every = [overrides::parse("bc.subsample=1").unwrap()];
        let all = bc::bc(&bc_config(&ctx, &every).unwrap(), &ctx).unwrap();
        let (train, valid) = all.split_pairs();
        assert_eq!(train.len() + valid.len(), ctx.demos.len());
    }

    /// Mean actions of a snapshot on a few fixed raw observations.
    fn actions(snapshot: &PolicySnapshot) -> Vec<f32> {
        let obs = faer::Mat::from_fn(4, 4, |i, j| 0.05 * (i as f32 - 1.5) * (j as f32 + 1.0));
        let mut normalized = obs.clone();
        snapshot.obs_normalizer.normalize(normalized.as_mut());
        let mean = snapshot.policy.mean_action(normalized.as_ref());
        (0..mean.nrows()).map(|i| mean[(i, 0)]).collect()
    }

    #[test]
    fn the_progress_bar_weighs_each_run_by_its_measured_cost() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let settings = SweepSettings::defaults(&spec).unwrap();
        let run = |learner: LearnerName, cpu: f64, steps: u64| RunResult {
            format: RUN_FORMAT,
            expert: String::new(),
            learner,
            seed: 0,
            settings: SweepSettings {
                budget: steps,
                ..settings.clone()
            },
            final_return: 0.0,
            final_score: 0.0,
            env_steps: steps,
            iterations: 1,
            wall_seconds: cpu,
            cpu_seconds: Some(cpu),
            threads: None,
            physics_build: None,
            cpu: None,
            time_spent: None,
            curve: Vec::new(),
            config: None,
            warm_start_config: None,
        };
        let costs = crate::cost::CostModel::from_runs([
            run(LearnerName::Bc, 2.0, 0),
            run(LearnerName::Gail, 30.0, 300_000),
        ]);
        let gail = RunWork::of(&costs, &settings, LearnerName::Gail);
        assert!((gail.ms_per_step - 0.1).abs() < 1e-12, "{gail:?}");
        assert!((gail.total_ms(settings.budget) - 30_000.0).abs() < 1e-6);
        // BC takes no steps: its bar share is its own measured time, whatever the budget.
        let bc = RunWork::of(&costs, &settings, LearnerName::Bc);
        assert_eq!((bc.ms_per_step, bc.ms_per_run), (0.0, 2_000.0));
        // A learner with no run of its own is priced at its task's other learners' cost.
        assert_eq!(RunWork::of(&costs, &settings, LearnerName::Ebgail), gail);
        let unmeasured = RunWork::of(
            &crate::cost::CostModel::default(),
            &settings,
            LearnerName::Gail,
        );
        assert!(!unmeasured.measured);
        let fallback = RunWork::fallback(&[gail, bc, unmeasured]);
        assert_eq!(fallback.ms_per_step, gail.ms_per_step);
    }

    #[test]
    fn a_learner_s_runs_depend_on_its_own_flags_and_bc_s_when_started_from_bc() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let mut settings = SweepSettings {
            overrides: ["gail.lr=0.1", " bc.lr=0.002", "gcl.lr=0.1", "no-such.lr=1"]
                .map(String::from)
                .to_vec(),
            ..SweepSettings::defaults(&spec).unwrap()
        };
        // A flag counts for the learner `--set` applies it to (names trimmed, as it parses
        // them); one that names no learner counts for none.
        settings.warm_start = WarmStart::None;
        assert_eq!(
            relevant_overrides(&settings, LearnerName::Gail),
            ["gail.lr=0.1"]
        );
        assert_eq!(
            relevant_overrides(&settings, LearnerName::Bc),
            [" bc.lr=0.002"]
        );
        assert!(relevant_overrides(&settings, LearnerName::GailLogit).is_empty());
        settings.warm_start = WarmStart::Bc;
        assert_eq!(
            relevant_overrides(&settings, LearnerName::Gail),
            ["gail.lr=0.1", " bc.lr=0.002"]
        );
    }

    #[test]
    fn a_bc_warm_start_hands_every_adversarial_learner_bc_s_policy() {
        let ctx = cartpole_context();
        let cloned = actions(&behaviour_cloned(&ctx, &[]).unwrap());
        for name in [LearnerName::Gcl, LearnerName::Gail, LearnerName::Ebgail] {
            let task = TaskDefaults::of(ctx.spec.name).unwrap();
            let config = || learner_config(name, task, &[]).unwrap();
            let warm = build(config(), &ctx, WarmStart::Bc, &[]).unwrap();
            assert_eq!(actions(&warm.snapshot()), cloned, "{name}");
            let cold = build(config(), &ctx, WarmStart::None, &[]).unwrap();
            assert_ne!(actions(&cold.snapshot()), cloned, "{name}");
        }
    }

    #[test]
    fn a_warm_start_from_another_architecture_names_the_setting() {
        let ctx = cartpole_context();
        let mut snapshot = behaviour_cloned(&ctx, &[]).unwrap();
        let mut config = nn::GaussianPolicyConfig::new(4, 1);
        config.hidden = vec![32];
        snapshot.policy = nn::GaussianPolicy::new(&config, &mut nn::Rng::seed_from_u64(1));
        let learner = gail::gail(&gail::GailConfig::for_family(ctx.spec.family), &ctx).unwrap();
        let err = started(learner, Some(snapshot)).err().unwrap().to_string();
        assert!(
            err.contains("policy_hidden") && err.contains("[4, 32, 1]"),
            "{err}"
        );
    }

    #[test]
    fn a_finished_run_is_reused_only_under_the_same_format_expert_settings_and_config() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let settings = SweepSettings::defaults(&spec).unwrap();
        let config = |lr: f32| {
            let gcl = gcl::GclConfig {
                lr,
                ..gcl::GclConfig::for_family(spec.family)
            };
            serde_json::to_value(LearnerConfig::Gcl(gcl)).unwrap()
        };
        let dir = std::env::temp_dir().join(format!("compare-reuse-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("gcl-seed0.json");
        let run = RunResult {
            format: RUN_FORMAT,
            expert: "e1".into(),
            learner: LearnerName::Gcl,
            seed: 0,
            settings: settings.clone(),
            final_return: 1.0,
            final_score: 0.5,
            env_steps: 10,
            iterations: 1,
            wall_seconds: 0.1,
            cpu_seconds: None,
            threads: None,
            physics_build: None,
            cpu: None,
            time_spent: None,
            curve: Vec::new(),
            config: Some(config(1e-3)),
            warm_start_config: None,
        };
        let write = |run: &RunResult| std::fs::write(&path, serde_json::to_vec(run).unwrap());
        let warm_verdict =
            |config: &serde_json::Value, warm: Option<&serde_json::Value>, expert: &str| {
                match read_run(&path, &settings, (config, warm), expert) {
                    OnDisk::Nothing => "nothing".to_owned(),
                    OnDisk::Finished(_) => "finished".to_owned(),
                    OnDisk::Stale(why) => format!("{why:?}"),
                }
            };
        let verdict = |config: &serde_json::Value, expert: &str| warm_verdict(config, None, expert);
        assert_eq!(verdict(&config(1e-3), "e1"), "nothing");
        write(&run).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "finished");
        // A run started from BC's policy is stale once BC's config (here its data) differs
        // from the one it started from, or when it recorded none.
        let bc_json = |subsample: usize| {
            serde_json::to_value(bc::BcConfig {
                subsample,
                ..bc::BcConfig::default()
            })
            .unwrap()
        };
        assert_eq!(
            warm_verdict(&config(1e-3), Some(&bc_json(10)), "e1"),
            "OtherConfig"
        );
        write(&RunResult {
            warm_start_config: Some(bc_json(10)),
            ..run.clone()
        })
        .unwrap();
        assert_eq!(
            warm_verdict(&config(1e-3), Some(&bc_json(10)), "e1"),
            "finished"
        );
        assert_eq!(
            warm_verdict(&config(1e-3), Some(&bc_json(1)), "e1"),
            "OtherConfig"
        );
        write(&run).unwrap();
        // A changed default (here the cost's step size) makes the old run stale, and so does a
        // changed expert: the table would print the new expert's return beside old scores.
        assert_eq!(verdict(&config(2e-3), "e1"), "OtherConfig");
        assert_eq!(verdict(&config(1e-3), "e2"), "OtherExpert");
        let other_budget = RunResult {
            settings: SweepSettings {
                budget: settings.budget / 2,
                ..settings.clone()
            },
            ..run.clone()
        };
        write(&other_budget).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OtherSettings");
        // BC's runs take no environment steps: another budget leaves them reusable.
        write(&RunResult {
            learner: LearnerName::Bc,
            ..other_budget.clone()
        })
        .unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "finished");
        let with_flag = RunResult {
            settings: SweepSettings {
                overrides: vec!["gcl.lr=0.001".into()],
                ..settings.clone()
            },
            ..run.clone()
        };
        write(&with_flag).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OtherOverrides");
        // A file from before run-file formats (no `format`, no `expert`) is never reused, even
        // with the same config: it was scored against an expert nobody recorded.
        let mut old = serde_json::to_value(&run).unwrap();
        old.as_object_mut().unwrap().remove("format");
        old.as_object_mut().unwrap().remove("expert");
        std::fs::write(&path, old.to_string()).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "OlderFormat");
        std::fs::write(&path, &b"{\"learner\": \"gcl\", \"se"[..]).unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "Unreadable");
        // So is a file that parses but holds what no run makes (a score of 1e300 would make
        // the summary's standard deviation infinite).
        write(&RunResult {
            final_score: 1e300,
            ..run.clone()
        })
        .unwrap();
        assert_eq!(verdict(&config(1e-3), "e1"), "Unreadable");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_expert_s_fingerprint_changes_with_any_of_its_files() {
        let dir = std::env::temp_dir().join(format!("compare-expert-id-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for name in EXPERT_FILES {
            std::fs::write(dir.join(name), name).unwrap();
        }
        let first = expert_fingerprint(&dir).unwrap();
        assert_eq!(expert_fingerprint(&dir).unwrap(), first);
        for name in EXPERT_FILES {
            std::fs::write(dir.join(name), format!("{name} changed")).unwrap();
            assert_ne!(expert_fingerprint(&dir).unwrap(), first, "{name}");
            std::fs::write(dir.join(name), name).unwrap();
        }
        assert_eq!(expert_fingerprint(&dir).unwrap(), first);
        std::fs::remove_file(dir.join("demos.npz")).unwrap();
        let err = format!("{:#}", expert_fingerprint(&dir).unwrap_err());
        assert!(err.contains("demos.npz"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
