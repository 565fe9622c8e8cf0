//! The paper's comparison: every learner on the same demonstrations with the same environment
//! budget over several seeds, scored as `(R - R_random) / (R_expert - R_random)`.
//!
//! Each finished run is written at once to `OUT/runs/LEARNER-seedK.json` (atomically), so a
//! killed sweep loses only the run in flight and a rerun with the same settings skips what is
//! done. `OUT/summary.json`, `OUT/summary.csv` and the figures `OUT/scores.svg`/`.png` (the
//! paper's Figure 2 for the task) and `OUT/curves.svg`/`.png` (learning curves) are rewritten
//! at the end.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use envs::{Env, EnvSpec, TaskFamily};
use imitation::{
    ActionMode, Adversarial, EVALUATION_EPISODES, EVALUATION_SEED, Expert, Learner, LearnerContext,
    PolicySnapshot, RewardModel, evaluate, write_atomically,
};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::overrides::{self, Override};

/// Every learner the harness knows, in the order results are shown. `ebgail-paper` is EB-GAIL
/// with the paper's reward `-D` instead of the default (see the `ebgail` crate docs), and
/// `gail-logit` GAIL with the sign-neutral logit reward; neither is in the default set.
pub const LEARNERS: &[&str] = &["bc", "gcl", "gail", "ebgail", "ebgail-paper", "gail-logit"];

/// The learners a sweep runs when `--learners` is not given: the paper's four.
pub const DEFAULT_LEARNERS: &[&str] = &["bc", "gcl", "gail", "ebgail"];

/// Options of one sweep over one task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSettings {
    /// Task name.
    pub task: String,
    /// Learners to run.
    pub learners: Vec<String>,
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
    /// The protocol's defaults for a task: the largest trajectory count of the protocol
    /// (10 basic, 25 locomotion) and a budget that lets every learner reach its plateau.
    pub fn defaults(spec: &EnvSpec) -> Self {
        // Acrobot's pump and balance take every learner 3M steps to plateau. From a random
        // policy no adversarial learner held the cart-pole's pole up in 3M steps either
        // (scaled scores 0.14-0.60 over 5 seeds); started from BC's policy, which swings the
        // pole up but lets it fall, GAIL and EB-GAIL held it within 100k steps, so that task
        // warm-starts and gets 1M.
        let (trajectories, budget, warm_start) = match spec.family {
            TaskFamily::Basic if spec.name == "acrobot" => (10, 3_000_000, WarmStart::None),
            TaskFamily::Basic if spec.name == "cartpole-swingup" => (10, 1_000_000, WarmStart::Bc),
            TaskFamily::Basic => (10, 300_000, WarmStart::None),
            TaskFamily::Locomotion => (25, 5_000_000, WarmStart::None),
        };
        Self {
            task: spec.name.to_owned(),
            learners: DEFAULT_LEARNERS.iter().map(|s| s.to_string()).collect(),
            seeds: 5,
            trajectories,
            budget,
            eval_every: 5,
            curve_episodes: 10,
            warm_start,
            overrides: Vec::new(),
        }
    }
}

/// One (learner, seed) run, as written to `runs/LEARNER-seedK.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// Learner name.
    pub learner: String,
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
    /// Learning curve: (environment steps, scaled score over `curve_episodes` episodes).
    pub curve: Vec<(u64, f64)>,
    /// The learner's whole config (its defaults with the overrides applied), so that a rerun
    /// after a default has changed does not reuse the run. Runs written before this field
    /// existed have none and are reused as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<serde_json::Value>,
}

/// Per-learner aggregate in `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LearnerSummary {
    /// Learner name.
    pub name: String,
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
#[derive(Serialize)]
#[serde(untagged)]
enum LearnerConfig {
    Bc(bc::BcConfig),
    Gcl(gcl::GclConfig),
    Gail(gail::GailConfig),
    EbGail(ebgail::EbGailConfig),
}

/// The config of the learner called `name` (see [`LEARNERS`]).
///
/// # Errors
/// An unknown name, or an override that does not fit the config (naming the `--set` flag).
fn learner_config(name: &str, family: TaskFamily, overrides: &[Override]) -> Result<LearnerConfig> {
    Ok(match name {
        "bc" => LearnerConfig::Bc(overrides::apply(
            name,
            bc::BcConfig::for_family(family),
            overrides,
        )?),
        "gcl" => LearnerConfig::Gcl(overrides::apply(
            name,
            gcl::GclConfig::for_family(family),
            overrides,
        )?),
        "gail" | "gail-logit" => {
            let default = gail::GailConfig {
                reward: match name {
                    "gail-logit" => gail::RewardForm::Logit,
                    _ => gail::RewardForm::Auto,
                },
                ..gail::GailConfig::for_family(family)
            };
            LearnerConfig::Gail(overrides::apply(name, default, overrides)?)
        }
        "ebgail" | "ebgail-paper" => {
            let default = ebgail::EbGailConfig {
                reward: match name {
                    "ebgail-paper" => ebgail::RewardForm::Paper,
                    _ => ebgail::RewardForm::Auto,
                },
                ..ebgail::EbGailConfig::for_family(family)
            };
            LearnerConfig::EbGail(overrides::apply(name, default, overrides)?)
        }
        other => bail!(
            "unknown learner `{other}`; valid learners: {}",
            LEARNERS.join(", ")
        ),
    })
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
    overrides::apply("bc", bc::BcConfig::for_family(ctx.spec.family), overrides)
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
                settings.learners.join(", ")
            );
        }
    }
    let family = envs::make(&settings.task)
        .with_context(|| format!("--task {}", settings.task))?
        .spec()
        .family;
    for learner in &settings.learners {
        learner_config(learner, family, &parsed)?;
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

/// Checks `--learners` before anything runs.
pub fn parse_learners(list: &str) -> Result<Vec<String>> {
    let names: Vec<String> = list
        .split(',')
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .collect();
    if names.is_empty() {
        bail!(
            "--learners is empty; valid learners: {}",
            LEARNERS.join(", ")
        );
    }
    for n in &names {
        if !LEARNERS.contains(&n.as_str()) {
            bail!(
                "--learners: unknown learner `{n}`; valid learners: {}",
                LEARNERS.join(", ")
            );
        }
    }
    Ok(names)
}

/// Runs (or resumes) the sweep for one task and writes its results under `out`.
pub fn run_sweep(settings: &SweepSettings, experts_dir: &Path, out: &Path) -> Result<Summary> {
    let overrides = check_overrides(settings)?;
    let probe = envs::make(&settings.task).with_context(|| format!("--task {}", settings.task))?;
    let spec = probe.spec().clone();
    let expert = Expert::load(&experts_dir.join(spec.name), &spec)?;
    let demos = expert
        .demos
        .first_episodes(settings.trajectories)
        .with_context(|| format!("--trajectories {}", settings.trajectories))?;
    anyhow::ensure!(
        settings.budget > 0,
        "--budget must be a positive number of environment steps"
    );
    let task = spec.name;
    let make_env: imitation::EnvFactory =
        Arc::new(move || Box::new(envs::make(task).expect("registered")) as Box<dyn Env>);

    let runs: Vec<(String, u64)> = settings
        .learners
        .iter()
        .flat_map(|l| (0..settings.seeds).map(move |s| (l.clone(), s)))
        .collect();
    let bar = ProgressBar::new(settings.budget * runs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} env steps, ETA {eta}",
        )
        .expect("valid template"),
    );
    bar.set_prefix(spec.name);
    let mut results = Vec::new();
    for (learner_name, seed) in runs {
        let path = out
            .join("runs")
            .join(format!("{learner_name}-seed{seed}.json"));
        let config = learner_config(&learner_name, spec.family, &overrides)?;
        let config_json = serde_json::to_value(&config)?;
        if let Some(done) = read_run(&path, settings, &config_json) {
            bar.inc(settings.budget);
            results.push(done);
            continue;
        }
        let ctx =
            LearnerContext::with_protocol(spec.clone(), demos.clone(), seed, make_env.clone());
        let started = Instant::now();
        let mut learner = build(config, &ctx, settings.warm_start, &overrides)?;
        let (mut steps, mut iterations, mut curve) = (0u64, 0usize, Vec::new());
        while steps < settings.budget {
            let report = learner.train_iteration()?;
            steps += report.env_steps;
            iterations += 1;
            bar.inc(report.env_steps);
            if iterations % settings.eval_every == 0 || report.finished {
                let eval = evaluate(
                    &learner.snapshot(),
                    &*make_env,
                    settings.curve_episodes,
                    EVALUATION_SEED,
                    ActionMode::Deterministic,
                )?;
                curve.push((steps, expert.scaled_score(eval.mean_return)));
            }
            if report.finished {
                break;
            }
        }
        // BC uses no environment steps and stops early: count its whole share as done.
        bar.inc(settings.budget.saturating_sub(steps));
        let eval = evaluate(
            &learner.snapshot(),
            &*make_env,
            EVALUATION_EPISODES,
            EVALUATION_SEED,
            ActionMode::Deterministic,
        )?;
        let result = RunResult {
            learner: learner_name.clone(),
            seed,
            settings: settings.clone(),
            final_return: eval.mean_return,
            final_score: expert.scaled_score(eval.mean_return),
            env_steps: steps,
            iterations,
            wall_seconds: started.elapsed().as_secs_f64(),
            curve,
            config: Some(config_json),
        };
        // Through `suspend`, so the line shows whether or not the bar is drawn (it is hidden
        // when stderr is not a terminal).
        bar.suspend(|| {
            println!(
                "{} {learner_name} seed {seed}: scaled score {:.3} (return {:.1}) in {:.0} s",
                spec.name, result.final_score, result.final_return, result.wall_seconds
            )
        });
        write_atomically(&path, serde_json::to_string_pretty(&result)?.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        results.push(result);
    }
    bar.finish_and_clear();

    let summary = summarize(settings, &expert, &results);
    write_atomically(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    write_atomically(&out.join("summary.csv"), summary_csv(&summary).as_bytes())?;
    let curves = crate::figure::curves_svg(
        &settings.task,
        settings.budget,
        &settings.learners,
        &results,
    );
    write_figure(out, "scores", &crate::figure::scores_svg(&summary))?;
    write_figure(out, "curves", &curves)?;
    Ok(summary)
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

/// A finished run at `path`, if it was made with the settings that shape a run (the learner
/// list and seed count of the sweep that made it do not: a run of `--learners ebgail` counts
/// for a later sweep of all four) and, where it recorded one, the same learner config.
fn read_run(
    path: &Path,
    settings: &SweepSettings,
    config: &serde_json::Value,
) -> Option<RunResult> {
    let bytes = std::fs::read(path).ok()?;
    let run: RunResult = serde_json::from_slice(&bytes).ok()?;
    let shaped_alike = SweepSettings {
        learners: settings.learners.clone(),
        seeds: settings.seeds,
        ..run.settings.clone()
    } == *settings;
    let configured_alike = run.config.as_ref().is_none_or(|c| c == config);
    (shaped_alike && configured_alike).then_some(run)
}

fn summarize(settings: &SweepSettings, expert: &Expert, results: &[RunResult]) -> Summary {
    let learners = settings
        .learners
        .iter()
        .map(|name| {
            let runs: Vec<&RunResult> = results.iter().filter(|r| &r.learner == name).collect();
            let scores: Vec<f64> = runs.iter().map(|r| r.final_score).collect();
            let n = scores.len().max(1) as f64;
            let mean = scores.iter().sum::<f64>() / n;
            let std = (scores.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n).sqrt();
            LearnerSummary {
                name: name.clone(),
                mean,
                std,
                returns: runs.iter().map(|r| r.final_return).collect(),
                mean_wall_seconds: runs.iter().map(|r| r.wall_seconds).sum::<f64>() / n,
                scores,
            }
        })
        .collect();
    Summary {
        task: settings.task.clone(),
        budget: settings.budget,
        trajectories: settings.trajectories,
        expert_return: expert.meta.expert.mean,
        random_return: expert.meta.random.mean,
        learners,
    }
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
        "{:<8} {:>12} {:>8} {:>14} {:>10}",
        "learner", "scaled score", "std", "mean return", "time (s)"
    );
    for l in &summary.learners {
        let mean_ret = l.returns.iter().sum::<f64>() / l.returns.len().max(1) as f64;
        println!(
            "{:<8} {:>12.3} {:>8.3} {:>14.1} {:>10.0}",
            l.name, l.mean, l.std, mean_ret, l.mean_wall_seconds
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
        let make_env: imitation::EnvFactory =
            Arc::new(|| Box::new(envs::make("cartpole").unwrap()) as Box<dyn Env>);
        LearnerContext::with_protocol(spec, demos, 3, make_env)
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
    fn a_bc_warm_start_hands_every_adversarial_learner_bc_s_policy() {
        let ctx = cartpole_context();
        let cloned = actions(&behaviour_cloned(&ctx, &[]).unwrap());
        for name in ["gcl", "gail", "ebgail"] {
            let config = || learner_config(name, ctx.spec.family, &[]).unwrap();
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
    fn a_finished_run_is_reused_only_under_the_same_learner_config() {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let settings = SweepSettings::defaults(&spec);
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
        let write = |config: Option<serde_json::Value>| {
            let run = RunResult {
                learner: "gcl".into(),
                seed: 0,
                settings: settings.clone(),
                final_return: 1.0,
                final_score: 0.5,
                env_steps: 10,
                iterations: 1,
                wall_seconds: 0.1,
                curve: Vec::new(),
                config,
            };
            std::fs::write(&path, serde_json::to_vec(&run).unwrap()).unwrap();
        };
        write(Some(config(1e-3)));
        assert!(read_run(&path, &settings, &config(1e-3)).is_some());
        // A changed default (here the cost's step size) makes the old run stale.
        assert!(read_run(&path, &settings, &config(2e-3)).is_none());
        // Runs from before configs were recorded are reused, as they always were.
        write(None);
        assert!(read_run(&path, &settings, &config(2e-3)).is_some());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
