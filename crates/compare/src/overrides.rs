//! `--set LEARNER.PATH=VALUE`: one hyperparameter of one learner changed for a sweep, e.g.
//! `--set gail.adversarial.reward_updates=2` or `--set ebgail.margin=10`.
//!
//! `LEARNER` is a [`LearnerName`]; an unknown one is an error naming the flag and listing the
//! valid names.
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

use crate::learners::LearnerName;

/// One parsed `--set`.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// The learner it applies to.
    pub learner: LearnerName,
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
/// If the text has no `=`, no learner or no field, or names no learner the harness knows.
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
    let learner: LearnerName = learner.parse().map_err(|e| anyhow!("--set {text}: {e}"))?;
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
    learner: LearnerName,
    config: T,
    overrides: &[Override],
) -> Result<T> {
    let mine: Vec<&Override> = overrides.iter().filter(|o| o.learner == learner).collect();
    if mine.is_empty() {
        return Ok(config);
    }
    let mut tree = serde_json::to_value(&config)?;
    let mut config = config;
    for o in mine {
        let before = tree.clone();
        let mut node = &mut tree;
        let mut inserted = false;
        for (depth, field) in o.path.iter().enumerate() {
            let Value::Object(fields) = node else {
                bail!(
                    "--set {}: `{}` is not a struct, it has no field `{field}`",
                    o.text,
                    o.path[..depth].join(".")
                );
            };
            let known = field_names::<T>(&before, &o.path[..depth], fields);
            // A field left out of the serialised config while it has its default (as
            // `adversarial.absorbing` is) may be set: insert it, and check below that the
            // config really has it.
            if depth + 1 == o.path.len() && !fields.contains_key(field) {
                inserted = true;
                fields.insert(field.clone(), Value::Null);
            }
            node = fields.get_mut(field).ok_or_else(|| {
                anyhow!(
                    "--set {}: {learner}'s config has no field `{field}` here (fields: {})",
                    o.text,
                    known.join(", ")
                )
            })?;
        }
        *node = o.value.clone();
        config = serde_json::from_value(tree.clone()).with_context(|| {
            format!(
                "--set {}: the value does not fit {learner}'s config",
                o.text
            )
        })?;
        let back = serde_json::to_value(&config)?;
        if inserted && !has_path(&back, &o.path) {
            // serde drops unknown fields silently, and also leaves out a real field set back
            // to its default. Tell them apart with a value no field of ours accepts (an array
            // of three nulls): a real field refuses it, an unknown one drops it.
            let mut probe = tree.clone();
            let slot = o
                .path
                .iter()
                .try_fold(&mut probe, |node, field| node.get_mut(field))
                .expect("the path was just inserted");
            *slot = Value::Array(vec![Value::Null; 3]);
            if serde_json::from_value::<T>(probe).is_ok() {
                let parent_path = &o.path[..o.path.len() - 1];
                let parent = parent_path
                    .iter()
                    .try_fold(&before, |node, field| node.get(field))
                    .and_then(Value::as_object);
                let known = match parent {
                    Some(fields) => field_names::<T>(&before, parent_path, fields),
                    None => Vec::new(),
                };
                bail!(
                    "--set {}: {learner}'s config has no field `{}` here (fields: {})",
                    o.text,
                    o.path[o.path.len() - 1],
                    known.join(", ")
                );
            }
        }
        tree = back;
    }
    Ok(config)
}

/// The names of the fields of the struct at `path` in `T`'s serialised `tree` (whose fields
/// there are `serialised`): every field its `Deserialize` declares, in their order, also those
/// the serialised form leaves out while they hold their defaults (`adversarial.absorbing`); the
/// serialised keys where the path does not lead through plain structs.
fn field_names<T: DeserializeOwned>(
    tree: &Value,
    path: &[String],
    serialised: &serde_json::Map<String, Value>,
) -> Vec<String> {
    match declared::fields_of::<T>(tree, path) {
        Some(fields) => fields.iter().map(|f| (*f).to_owned()).collect(),
        None => serialised.keys().cloned().collect(),
    }
}

/// What a struct's `Deserialize` declares about its fields, read by deserialising it from a
/// JSON tree through a deserializer that, at the struct it is asked about, keeps the field
/// list serde hands `deserialize_struct` and stops.
mod declared {
    use std::cell::Cell;

    use serde::de::{
        self, DeserializeOwned, DeserializeSeed, IntoDeserializer, MapAccess, Visitor,
    };
    use serde_json::Value;

    type Fields = &'static [&'static str];

    /// The fields of the struct at `path` inside `T` (deserialised from `tree`), if the path
    /// leads there through structs.
    pub(super) fn fields_of<T: DeserializeOwned>(tree: &Value, path: &[String]) -> Option<Fields> {
        let found = Cell::new(None);
        // Stopped on purpose once found: the error is how the walk ends.
        let _ = T::deserialize(Walk {
            value: tree,
            path,
            found: &found,
        });
        found.get()
    }

    /// Deserialises `value`, descending along `path`.
    struct Walk<'de> {
        value: &'de Value,
        path: &'de [String],
        found: &'de Cell<Option<Fields>>,
    }

    impl<'de> de::Deserializer<'de> for Walk<'de> {
        type Error = serde_json::Error;

        fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
            self.value.deserialize_any(visitor)
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            name: &'static str,
            fields: Fields,
            visitor: V,
        ) -> Result<V::Value, Self::Error> {
            match (self.path, self.value) {
                ([], _) => {
                    self.found.set(Some(fields));
                    Err(de::Error::custom("found"))
                }
                (_, Value::Object(map)) => visitor.visit_map(WalkMap {
                    entries: map.iter(),
                    pending: None,
                    path: self.path,
                    found: self.found,
                }),
                _ => self.value.deserialize_struct(name, fields, visitor),
            }
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }

    /// A struct's fields from its JSON object, the one on the path walked further.
    struct WalkMap<'de> {
        entries: serde_json::map::Iter<'de>,
        pending: Option<(&'de String, &'de Value)>,
        path: &'de [String],
        found: &'de Cell<Option<Fields>>,
    }

    impl<'de> MapAccess<'de> for WalkMap<'de> {
        type Error = serde_json::Error;

        fn next_key_seed<K: DeserializeSeed<'de>>(
            &mut self,
            seed: K,
        ) -> Result<Option<K::Value>, Self::Error> {
            let Some((key, value)) = self.entries.next() else {
                return Ok(None);
            };
            self.pending = Some((key, value));
            let key: de::value::StrDeserializer<'_, serde_json::Error> =
                key.as_str().into_deserializer();
            seed.deserialize(key).map(Some)
        }

        fn next_value_seed<V: DeserializeSeed<'de>>(
            &mut self,
            seed: V,
        ) -> Result<V::Value, Self::Error> {
            let (key, value) = self.pending.take().expect("a key before its value");
            if *key == self.path[0] {
                seed.deserialize(Walk {
                    value,
                    path: &self.path[1..],
                    found: self.found,
                })
            } else {
                seed.deserialize(value)
            }
        }
    }
}

/// Whether `path` names a value inside `tree`.
fn has_path(tree: &Value, path: &[String]) -> bool {
    path.iter()
        .try_fold(tree, |node, field| node.get(field))
        .is_some()
}

#[cfg(test)]
mod tests {
    use super::*;
    use envs::TaskFamily;

    fn set(texts: &[&str]) -> Vec<Override> {
        texts.iter().map(|t| parse(t).unwrap()).collect()
    }

    #[test]
    fn a_field_left_out_at_its_default_can_still_be_set_and_a_typo_cannot() {
        let default = gail::GailConfig::for_family(TaskFamily::Basic);
        assert!(
            serde_json::to_value(&default).unwrap()["adversarial"]
                .get("absorbing")
                .is_none(),
            "absorbing is left out while off"
        );
        let on = apply(
            LearnerName::Gail,
            default.clone(),
            &set(&["gail.adversarial.absorbing=true"]),
        )
        .unwrap();
        assert!(on.adversarial.absorbing);
        let off = apply(
            LearnerName::Gail,
            default.clone(),
            &set(&["gail.adversarial.absorbing=false"]),
        )
        .unwrap();
        assert_eq!(off, default);
        let err = apply(
            LearnerName::Gail,
            default,
            &set(&["gail.adversarial.absorbin=true"]),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("no field `absorbin`") && err.contains("reward_updates"),
            "{err}"
        );
    }

    /// The fields an unknown one's message lists are all the struct's, also those its
    /// serialised form leaves out while they hold their defaults (the absorbing-state fields
    /// and the policy steps per reward update).
    #[test]
    fn an_unknown_field_s_message_lists_every_field_of_its_struct() {
        let default = || gail::GailConfig::for_family(TaskFamily::Basic);
        for text in ["gail.adversarial.foo=1", "gail.adversarial.foo.bar=1"] {
            let err = apply(LearnerName::Gail, default(), &set(&[text]))
                .unwrap_err()
                .to_string();
            assert!(
                err.contains(&format!(
                    "--set {text}: gail's config has no field `foo` here"
                )) && err.contains(
                    "(fields: minibatch, reward_updates, expert_thinning, \
                         input_normalization, absorbing, absorbing_weight, \
                         policy_steps_per_reward_update, trpo)"
                ),
                "{err}"
            );
        }
        let err = apply(LearnerName::Gail, default(), &set(&["gail.foo=1"]))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("adversarial") && err.contains("hidden"),
            "{err}"
        );
    }

    #[test]
    fn an_override_changes_exactly_its_field_of_its_learner() {
        let default = gail::GailConfig::for_family(TaskFamily::Basic);
        let overrides = set(&[
            "gail.adversarial.reward_updates=2",
            "gail.hidden=[64, 32]",
            "ebgail.margin=10",
        ]);
        let changed = apply(LearnerName::Gail, default.clone(), &overrides).unwrap();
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
            LearnerName::Ebgail,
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
            LearnerName::Ebgail,
            ebgail::EbGailConfig::for_family(TaskFamily::Basic),
            &set(&["ebgail.reward=Paper"]),
        )
        .unwrap();
        assert_eq!(
            paper.reward,
            ebgail::RewardForm::Fixed(ebgail::RewardMap::Paper)
        );
    }

    #[test]
    fn a_bad_override_names_the_flag_and_the_problem() {
        let default = || gail::GailConfig::for_family(TaskFamily::Basic);
        let err = |texts: &[&str]| apply(LearnerName::Gail, default(), &set(texts)).unwrap_err();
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
        let unknown = parse("dagger.lr=2").unwrap_err().to_string();
        assert!(
            unknown.starts_with("--set dagger.lr=2: unknown learner `dagger`")
                && unknown.contains("bc, gcl, gail, ebgail, ebgail-paper, gail-logit"),
            "{unknown}"
        );
        assert_eq!(
            parse(" gail-logit.lr=2").unwrap().learner,
            LearnerName::GailLogit
        );
    }
}
