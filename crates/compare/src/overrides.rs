//! `--set LEARNER.PATH=VALUE`: one hyperparameter of one learner changed for a sweep, e.g.
//! `--set gail.adversarial.reward_updates=2` or `--set ebgail.margin=10`.
//!
//! `PATH` names a field of the learner's config struct as it serialises (`GailConfig`,
//! `EbGailConfig`, `GclConfig`, `BcConfig`; nested structs by dots), and `VALUE` is JSON
//! (`2`, `0.01`, `true`, `[64, 64]`, `"Paper"`), or a bare word taken as a string. The
//! override is applied to the config's serialised form and read back, so the config's own
//! types decide what is accepted; a path that does not exist or a value of the wrong type is
//! an error naming the flag.

use anyhow::{Context, Result, anyhow, bail};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// One parsed `--set`.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// The learner it applies to (a name from `--learners`).
    pub learner: String,
    /// Field names from the config's root.
    pub path: Vec<String>,
    /// The new value.
    pub value: Value,
    /// The flag as given, for messages.
    pub text: String,
}

/// Parses `LEARNER.PATH=VALUE`.
///
/// # Errors
/// If the text has no `=`, no learner or no field.
pub fn parse(text: &str) -> Result<Override> {
    let form = "expected LEARNER.FIELD=VALUE, e.g. gail.adversarial.reward_updates=2";
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| anyhow!("--set {text}: {form}"))?;
    let mut parts = key.trim().split('.').map(str::to_owned);
    let learner = parts.next().unwrap_or_default();
    let path: Vec<String> = parts.collect();
    if learner.is_empty() || path.is_empty() || path.iter().any(String::is_empty) {
        bail!("--set {text}: {form}");
    }
    let value = value.trim();
    let value = serde_json::from_str(value).unwrap_or_else(|_| Value::String(value.to_owned()));
    Ok(Override {
        learner,
        path,
        value,
        text: text.to_owned(),
    })
}

/// `config` with every override addressed to `learner` applied, in order.
///
/// # Errors
/// If a path does not name a field of the config, or the value does not fit the field.
pub fn apply<T: Serialize + DeserializeOwned>(
    learner: &str,
    config: T,
    overrides: &[Override],
) -> Result<T> {
    let mine: Vec<&Override> = overrides.iter().filter(|o| o.learner == learner).collect();
    if mine.is_empty() {
        return Ok(config);
    }
    let mut tree = serde_json::to_value(&config)?;
    for o in mine {
        let mut node = &mut tree;
        for (depth, field) in o.path.iter().enumerate() {
            let Value::Object(fields) = node else {
                bail!(
                    "--set {}: `{}` is not a struct, it has no field `{field}`",
                    o.text,
                    o.path[..depth].join(".")
                );
            };
            let known: Vec<String> = fields.keys().cloned().collect();
            node = fields.get_mut(field).ok_or_else(|| {
                anyhow!(
                    "--set {}: {learner}'s config has no field `{field}` here (fields: {})",
                    o.text,
                    known.join(", ")
                )
            })?;
        }
        *node = o.value.clone();
    }
    serde_json::from_value(tree).with_context(|| {
        format!(
            "--set {}: the value does not fit {learner}'s config",
            overrides
                .iter()
                .filter(|o| o.learner == learner)
                .map(|o| o.text.as_str())
                .collect::<Vec<_>>()
                .join(" --set ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use envs::TaskFamily;

    fn set(texts: &[&str]) -> Vec<Override> {
        texts.iter().map(|t| parse(t).unwrap()).collect()
    }

    #[test]
    fn an_override_changes_exactly_its_field_of_its_learner() {
        let default = gail::GailConfig::for_family(TaskFamily::Basic);
        let overrides = set(&[
            "gail.adversarial.reward_updates=2",
            "gail.hidden=[64, 32]",
            "ebgail.margin=10",
        ]);
        let changed = apply("gail", default.clone(), &overrides).unwrap();
        assert_eq!(changed.adversarial.reward_updates, 2);
        assert_eq!(changed.hidden, vec![64, 32]);
        let rest = gail::GailConfig {
            hidden: default.hidden.clone(),
            adversarial: imitation::AdversarialConfig {
                reward_updates: default.adversarial.reward_updates,
                ..changed.adversarial.clone()
            },
            ..changed
        };
        assert_eq!(rest, default, "only the two named fields moved");
        let eb = apply(
            "ebgail",
            ebgail::EbGailConfig::for_family(TaskFamily::Basic),
            &overrides,
        )
        .unwrap();
        assert_eq!(eb.margin, 10.0);
        assert_eq!(
            eb.adversarial.reward_updates, 10,
            "gail's override stays gail's"
        );
        let paper = apply(
            "ebgail",
            ebgail::EbGailConfig::for_family(TaskFamily::Basic),
            &set(&["ebgail.reward=Paper"]),
        )
        .unwrap();
        assert_eq!(paper.reward, ebgail::RewardForm::Paper);
    }

    #[test]
    fn a_bad_override_names_the_flag_and_the_problem() {
        let default = || gail::GailConfig::for_family(TaskFamily::Basic);
        let err = |texts: &[&str]| apply("gail", default(), &set(texts)).unwrap_err();
        let unknown = format!("{:#}", err(&["gail.adversarial.reward_update=2"]));
        assert!(
            unknown.contains("--set gail.adversarial.reward_update=2")
                && unknown.contains("no field `reward_update`")
                && unknown.contains("reward_updates"),
            "{unknown}"
        );
        let mistyped = format!("{:#}", err(&["gail.lr=fast"]));
        assert!(
            mistyped.contains("--set gail.lr=fast") && mistyped.contains("does not fit"),
            "{mistyped}"
        );
        let too_deep = format!("{:#}", err(&["gail.lr.x=1"]));
        assert!(too_deep.contains("`lr` is not a struct"), "{too_deep}");
        for malformed in ["gail", "gail=2", ".lr=2", "gail..lr=1"] {
            let message = parse(malformed).unwrap_err().to_string();
            assert!(
                message.contains("LEARNER.FIELD=VALUE"),
                "{malformed}: {message}"
            );
        }
    }
}
