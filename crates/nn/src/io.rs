//! Save and load: the crate's error type and the versioned JSON envelope.
//!
//! Every file is one JSON object
//! `{ "format": "ebgail-nn", "version": 1, "kind": "<kind>", "data": { ... } }`.
//! The header is checked before the payload is decoded, so a file of another kind or version is
//! reported as such rather than as a confusing missing-field error. The payload is then checked
//! for internal consistency ([`Persist::validate`]), so a file whose weight count does not match
//! its layer sizes is rejected at load time, not at the first forward pass. `f32` values
//! round-trip bit for bit (serde_json's `float_roundtrip` feature, shortest representation).

use std::ffi::OsString;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The value of the envelope's `format` field.
pub const FORMAT: &str = "ebgail-nn";
/// The envelope version this build writes and reads.
pub const VERSION: u32 = 1;

/// Everything that can go wrong in this crate. Each file variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum NnError {
    /// The file could not be read, written or renamed.
    #[error("{}: I/O error: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not valid JSON of the expected structure (truncated, corrupted, or a
    /// field of the wrong type).
    #[error("{}: not a readable ebgail-nn file (truncated or corrupted?): {source}", path.display())]
    Parse {
        /// The file concerned.
        path: PathBuf,
        /// The JSON error, with line and column.
        source: serde_json::Error,
    },
    /// The `format` field is not `"ebgail-nn"`: the file was not written by this crate.
    #[error("{}: format is {found:?}, expected {FORMAT:?}; this is not an ebgail-nn file", path.display())]
    WrongFormat {
        /// The file concerned.
        path: PathBuf,
        /// The format found.
        found: String,
    },
    /// The object could not be encoded (serde_json refuses nothing we write, except that a NaN
    /// or infinite `f32` would be written as `null` and fail to load, so it is rejected here).
    #[error("{}: cannot encode: {what}", path.display())]
    Encode {
        /// The file concerned.
        path: PathBuf,
        /// What could not be encoded.
        what: String,
    },
    /// The file was written by a build with another envelope version.
    #[error(
        "{}: format version {found}, but this build reads version {VERSION}; \
         re-save it with a matching build",
        path.display()
    )]
    WrongVersion {
        /// The file concerned.
        path: PathBuf,
        /// The version found.
        found: u64,
    },
    /// The file holds another kind of object (e.g. an optimiser state where a policy was
    /// expected).
    #[error("{}: the file holds a {found:?}, but a {expected:?} was requested", path.display())]
    WrongKind {
        /// The file concerned.
        path: PathBuf,
        /// The kind found.
        found: String,
        /// The kind requested.
        expected: &'static str,
    },
    /// The payload decoded but is inconsistent (e.g. the weight count does not match the layer
    /// sizes).
    #[error("{}: inconsistent {kind}: {what}", path.display())]
    Inconsistent {
        /// The file concerned.
        path: PathBuf,
        /// The kind of object.
        kind: &'static str,
        /// What is wrong.
        what: String,
    },
}

/// An object that can be saved to and loaded from a versioned ebgail-nn file.
pub trait Persist: Serialize + DeserializeOwned {
    /// The envelope's `kind` field, e.g. `"mlp"`.
    const KIND: &'static str;

    /// Checks internal consistency after decoding; `Err` says what is wrong.
    fn validate(&self) -> Result<(), String>;
}

/// Only the header; serde ignores the payload while decoding it.
#[derive(Deserialize)]
struct Header {
    format: String,
    version: u64,
    kind: String,
}

#[derive(Serialize)]
struct EnvelopeOut<'a, T> {
    format: &'static str,
    version: u32,
    kind: &'static str,
    data: &'a T,
}

#[derive(Deserialize)]
struct EnvelopeIn<T> {
    data: T,
}

/// Writes `value` to `path` atomically: to `<path>.tmp` first, then renamed over `path`, so a
/// crash mid-write never leaves a truncated file under the real name.
pub fn save<T: Persist>(value: &T, path: impl AsRef<Path>) -> Result<(), NnError> {
    let path = path.as_ref();
    let envelope = EnvelopeOut {
        format: FORMAT,
        version: VERSION,
        kind: T::KIND,
        data: value,
    };
    // JSON has no NaN or infinity: serde_json would write `null`, and the file would not load.
    if let Err(what) = value.validate() {
        return Err(NnError::Encode {
            path: path.to_path_buf(),
            what,
        });
    }
    let text = serde_json::to_vec(&envelope).map_err(|e| NnError::Encode {
        path: path.to_path_buf(),
        what: e.to_string(),
    })?;
    let mut tmp: OsString = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let io_err = |p: &Path| {
        let p = p.to_path_buf();
        move |source| NnError::Io { path: p, source }
    };
    {
        let mut file = fs::File::create(&tmp).map_err(io_err(&tmp))?;
        file.write_all(&text).map_err(io_err(&tmp))?;
        file.sync_all().map_err(io_err(&tmp))?;
    }
    fs::rename(&tmp, path).map_err(io_err(path))
}

/// Reads a `T` from `path`, checking format, version, kind and consistency, in that order.
pub fn load<T: Persist>(path: impl AsRef<Path>) -> Result<T, NnError> {
    let path = path.as_ref();
    let text = fs::read(path).map_err(|source| NnError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let parse_err = |source| NnError::Parse {
        path: path.to_path_buf(),
        source,
    };
    let header: Header = serde_json::from_slice(&text).map_err(parse_err)?;
    if header.format != FORMAT {
        return Err(NnError::WrongFormat {
            path: path.to_path_buf(),
            found: header.format,
        });
    }
    if header.version != VERSION as u64 {
        return Err(NnError::WrongVersion {
            path: path.to_path_buf(),
            found: header.version,
        });
    }
    if header.kind != T::KIND {
        return Err(NnError::WrongKind {
            path: path.to_path_buf(),
            found: header.kind,
            expected: T::KIND,
        });
    }
    let envelope: EnvelopeIn<T> = serde_json::from_slice(&text).map_err(parse_err)?;
    envelope
        .data
        .validate()
        .map_err(|what| NnError::Inconsistent {
            path: path.to_path_buf(),
            kind: T::KIND,
            what,
        })?;
    Ok(envelope.data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Activation, Adam, AdamConfig, Mlp, MlpConfig, Normalizer, NormalizerConfig};
    use rand::SeedableRng;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("nn-io-unit-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// Writes `text` to `name` and loads it as a `T`.
    fn load_text<T: Persist>(name: &str, text: &str) -> (PathBuf, Result<T, NnError>) {
        let path = temp(name);
        fs::write(&path, text).unwrap();
        let loaded = load(&path);
        (path, loaded)
    }

    fn saved_text<T: Persist>(name: &str, value: &T) -> String {
        let path = temp(name);
        save(value, &path).unwrap();
        fs::read_to_string(&path).unwrap()
    }

    fn mlp_text() -> String {
        saved_text(
            "mlp.json",
            &Mlp::new(
                &MlpConfig::new(vec![2, 3, 1], Activation::Tanh),
                &mut crate::Rng::seed_from_u64(0),
            ),
        )
    }

    #[test]
    fn layer_sizes_whose_parameter_count_overflows_are_inconsistent() {
        // Counting the parameters of these sizes overflowed (a panic in debug builds).
        for sizes in [
            "[18446744073709551615,2]",
            "[2,18446744073709551615]",
            "[4294967296,4294967296,1]",
        ] {
            let text = mlp_text().replacen("\"sizes\":[2,3,1]", &format!("\"sizes\":{sizes}"), 1);
            let (path, loaded) = load_text::<Mlp>("huge-sizes.json", &text);
            let e = loaded.unwrap_err();
            assert!(matches!(e, NnError::Inconsistent { .. }), "{sizes}: {e}");
            assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        }
    }

    #[test]
    fn normalisers_that_would_panic_or_give_nan_are_inconsistent() {
        let mut norm = Normalizer::new(2, NormalizerConfig::default());
        norm.update(faer::Mat::from_fn(4, 2, |i, j| (i + j) as f32).as_ref());
        let saved: serde_json::Value =
            serde_json::from_str(&saved_text("norm.json", &norm)).unwrap();
        let edits: [(&str, &str, f64, &str); 5] = [
            // `f32::clamp` panics when its bounds cross.
            ("config", "clip", -1.0, "clip"),
            // A constant dimension divided by a zero std: (x - mean) * inf is NaN at the mean.
            ("config", "min_std", 0.0, "min_std"),
            ("config", "min_std", -1.0, "min_std"),
            // The mean is applied in f32, where this is infinite: x - inf is -inf, and times a
            // 1 / std that rounds to 0 in f32, NaN.
            ("mean", "0", 1e300, "f32"),
            // A std beyond f32 divides to 0, and (x - mean) * 0 is NaN for an infinite x - mean.
            ("m2", "0", 1e300, "f32"),
        ];
        for (parent, field, value, why) in edits {
            let mut edited = saved.clone();
            let slot = &mut edited["data"][parent];
            match field.parse::<usize>() {
                Ok(i) => slot[i] = value.into(),
                Err(_) => slot[field] = value.into(),
            }
            let (path, loaded) = load_text::<Normalizer>("bad-norm.json", &edited.to_string());
            let e = loaded
                .err()
                .unwrap_or_else(|| panic!("{parent}.{field} = {value} loaded"));
            assert!(matches!(e, NnError::Inconsistent { .. }), "{field}: {e}");
            assert!(e.to_string().contains(&path.display().to_string()), "{e}");
            assert!(e.to_string().contains(why), "{field} = {value}: {e}");
        }
        // A tiny positive floor is fine while the data vary, not on a constant dimension, where
        // 1 / std overflows f32.
        let mut tiny_floor = saved.clone();
        tiny_floor["data"]["config"]["min_std"] = 1e-300.into();
        let (_, loaded) = load_text::<Normalizer>("tiny-floor.json", &tiny_floor.to_string());
        assert!(loaded.is_ok());
        tiny_floor["data"]["m2"][1] = 0.0.into();
        let (_, loaded) = load_text::<Normalizer>("constant.json", &tiny_floor.to_string());
        assert!(loaded.unwrap_err().to_string().contains("dimension 1"));
    }

    #[test]
    fn adam_states_that_give_nan_or_overflow_are_inconsistent() {
        let mut adam = Adam::new(AdamConfig::default(), 3);
        let mut params = [0.5f32, -1.0, 2.0];
        adam.step(&mut params, &[0.1, -0.2, 0.3]);
        let saved: serde_json::Value =
            serde_json::from_str(&saved_text("adam.json", &adam)).unwrap();
        let edits: [(&str, serde_json::Value, &str); 7] = [
            // sqrt of a negative second moment is NaN.
            ("v", serde_json::json!([0.1, -2.5, 0.3]), "second moment"),
            // Bias correction 1 / (1 - beta^t) divides by 0 at beta = 1.
            ("beta1", 1.0.into(), "beta1"),
            ("beta2", (-0.5).into(), "beta2"),
            ("eps", 0.0.into(), "eps"),
            ("lr", (-1e-3).into(), "lr"),
            // `t += 1` overflows (a panic in debug builds), and `t as i32` wraps long before.
            ("t", u64::MAX.into(), "steps"),
            ("t", (1u64 << 31).into(), "steps"),
        ];
        for (field, value, why) in edits {
            let mut edited = saved.clone();
            let data = &mut edited["data"];
            match field {
                "beta1" | "beta2" | "eps" | "lr" => data["config"][field] = value.clone(),
                _ => data[field] = value.clone(),
            }
            let (path, loaded) = load_text::<Adam>("bad-adam.json", &edited.to_string());
            let e = loaded
                .err()
                .unwrap_or_else(|| panic!("{field} = {value} loaded"));
            assert!(matches!(e, NnError::Inconsistent { .. }), "{field}: {e}");
            assert!(e.to_string().contains(&path.display().to_string()), "{e}");
            assert!(e.to_string().contains(why), "{field} = {value}: {e}");
        }
    }
}
