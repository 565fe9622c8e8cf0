//! Each learner's config, as a run is built from it and its run file records it: its family's
//! defaults with the task's demonstration step and the reward form the learner's name stands
//! for ([`TaskDefaults`], [`config_json`]), the `--set` overrides checked and applied
//! ([`check_overrides`]), and the learner built from its config, its policy started from BC's
//! where the sweep says so.

use anyhow::{Context, Result, bail};
use envs::{Env, TaskFamily};
use imitation::{Adversarial, Learner, LearnerContext, PolicySnapshot, RewardModel};
use serde::Serialize;

use crate::learners::{self, LearnerName};
use crate::overrides::{self, Override};
use crate::settings::{SweepSettings, WarmStart};

/// A learner's settings: its family's defaults (with the reward form its name selects) and the
/// `--set` overrides for that name applied. Serialised as the inner config alone.
#[derive(Clone, Serialize)]
#[serde(untagged)]
pub(crate) enum LearnerConfig {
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
    /// [`envs::TaskProtocol::demonstration_step`].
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
    pub(crate) fn bc(self) -> bc::BcConfig {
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
pub(crate) fn learner_config(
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

/// BC's config (as recorded in run files) for a run of `learner` that starts from BC's policy
/// (`warm_start`), with the `bc.` flags among `overrides` applied; None for a run that does
/// not (BC itself, or a random start).
///
/// # Errors
/// A flag that does not parse or fit BC's config.
pub fn warm_start_json(
    learner: LearnerName,
    task: TaskDefaults,
    warm_start: WarmStart,
    overrides: &[Override],
) -> Result<Option<serde_json::Value>> {
    if warm_start != WarmStart::Bc || learner == LearnerName::Bc {
        return Ok(None);
    }
    let bc = overrides::apply(LearnerName::Bc, task.bc(), overrides)?;
    Ok(Some(serde_json::to_value(bc)?))
}

/// The `--set` flags that can change `learner`'s runs: its own, and BC's where the
/// adversarial learners start from BC's policy. A flag that does not parse (a run file may
/// hold anything) changes no learner's runs.
pub(crate) fn relevant_overrides(settings: &SweepSettings, learner: LearnerName) -> Vec<&str> {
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

/// Builds a learner from its config, its policy started as `warm_start` says (BC's policy with
/// the `bc.` overrides applied).
pub(crate) fn build(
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

#[cfg(test)]
mod tests {
    use std::path::Path;

    use imitation::Expert;
    use rand::SeedableRng;

    use super::*;

    fn cartpole_context() -> LearnerContext {
        let spec = envs::make("cartpole").unwrap().spec().clone();
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experts/cartpole");
        let expert = Expert::load(&dir, &spec).unwrap();
        let demos = expert.demos.first_episodes(2).unwrap();
        let make_env = envs::factory("cartpole").unwrap();
        LearnerContext::with_protocol(spec, demos, 3, make_env)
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
}
