//! Range checks for configuration fields, and the error that names the field.
//!
//! Every learner's config (and the TRPO and network configs inside it) checks its fields with
//! these before anything is built, so that a bad value from a file or a `--set` flag is reported
//! as `adversarial.trpo.max_kl must be positive and finite, got 0` instead of reaching a panic
//! or a silent NaN. Nested configs prefix the field with [`ConfigError::within`].

use std::fmt::Display;

/// A configuration field outside its valid range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field} must be {valid}, got {got}")]
pub struct ConfigError {
    /// The field's path from the config that was checked, e.g. `adversarial.trpo.max_kl`.
    pub field: String,
    /// The valid range, e.g. `positive and finite`.
    pub valid: String,
    /// The value found.
    pub got: String,
}

impl ConfigError {
    /// `field` is not `valid`: it holds `got`.
    pub fn new(field: &str, valid: impl Into<String>, got: impl Display) -> Self {
        Self {
            field: field.to_owned(),
            valid: valid.into(),
            got: got.to_string(),
        }
    }

    /// The same error seen from the config that holds this one as its field `parent`
    /// (`max_kl` inside `trpo` becomes `trpo.max_kl`).
    #[must_use]
    pub fn within(mut self, parent: &str) -> Self {
        self.field = format!("{parent}.{}", self.field);
        self
    }
}

fn ensure(ok: bool, field: &str, valid: &str, got: impl Display) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError::new(field, valid, got))
    }
}

/// `value > 0` and finite (step sizes, KL bounds, margins).
///
/// # Errors
/// [`ConfigError`] naming `field` otherwise.
pub fn positive<T: Into<f64> + Copy + Display>(field: &str, value: T) -> Result<(), ConfigError> {
    let v = value.into();
    ensure(
        v.is_finite() && v > 0.0,
        field,
        "positive and finite",
        value,
    )
}

/// `value >= 0` and finite (damping, tolerances, bonus weights).
///
/// # Errors
/// [`ConfigError`] naming `field` otherwise.
pub fn non_negative<T: Into<f64> + Copy + Display>(
    field: &str,
    value: T,
) -> Result<(), ConfigError> {
    let v = value.into();
    ensure(
        v.is_finite() && v >= 0.0,
        field,
        "non-negative and finite",
        value,
    )
}

/// Any finite value.
///
/// # Errors
/// [`ConfigError`] naming `field` if `value` is NaN or infinite.
pub fn finite<T: Into<f64> + Copy + Display>(field: &str, value: T) -> Result<(), ConfigError> {
    ensure(value.into().is_finite(), field, "finite", value)
}

/// `0 <= value <= 1` (discounts, GAE's lambda).
///
/// # Errors
/// [`ConfigError`] naming `field` otherwise (NaN included).
pub fn unit_interval(field: &str, value: f64) -> Result<(), ConfigError> {
    ensure((0.0..=1.0).contains(&value), field, "in [0, 1]", value)
}

/// `0 < value <= 1` (a share of a batch that must not be empty).
///
/// # Errors
/// [`ConfigError`] naming `field` otherwise (NaN included).
pub fn fraction(field: &str, value: f64) -> Result<(), ConfigError> {
    ensure(value > 0.0 && value <= 1.0, field, "in (0, 1]", value)
}

/// `0 < value < 1` (a shrink factor, a train/validation split).
///
/// # Errors
/// [`ConfigError`] naming `field` otherwise (NaN included).
pub fn open_unit_interval(field: &str, value: f64) -> Result<(), ConfigError> {
    ensure(value > 0.0 && value < 1.0, field, "in (0, 1)", value)
}

/// `value >= 1` (batch sizes, epochs, iterations, update counts).
///
/// # Errors
/// [`ConfigError`] naming `field` if `value` is 0.
pub fn at_least_one(field: &str, value: usize) -> Result<(), ConfigError> {
    ensure(value >= 1, field, "at least 1", value)
}

/// The widest hidden layer a config may ask for: 40 times the widest any learner or expert
/// here uses (100), and far below what exhausts memory (a layer of 4,096 between two of the
/// same width is 16.8M weights, 268 MB with Adam's moments and the gradient).
pub const MAX_WIDTH: usize = 4096;

/// The most hidden layers a config may ask for: twice the deepest here (4), and with
/// [`MAX_WIDTH`] at most 117M weights, a few GB at worst.
pub const MAX_HIDDEN_LAYERS: usize = 8;

/// The largest step size a config may ask for. Adam moves every weight by about `lr` a step,
/// so beyond 1 a tanh network's weights leave any useful range in a step or two; the defaults
/// are 1e-3.
pub const MAX_STEP_SIZE: f64 = 1.0;

/// Every layer width positive (an empty list, a network without hidden layers, is fine), at
/// most [`MAX_WIDTH`], and at most [`MAX_HIDDEN_LAYERS`] of them: a width of 10^12 would
/// abort the process on allocation instead of naming the field.
///
/// # Errors
/// [`ConfigError`] naming `field` if a width is 0 or above [`MAX_WIDTH`], or there are more
/// than [`MAX_HIDDEN_LAYERS`] widths.
pub fn widths(field: &str, widths: &[usize]) -> Result<(), ConfigError> {
    let got = format_args!("{widths:?}");
    ensure(
        !widths.contains(&0),
        field,
        "a list of positive layer widths",
        got,
    )?;
    ensure(
        widths.iter().all(|&w| w <= MAX_WIDTH) && widths.len() <= MAX_HIDDEN_LAYERS,
        field,
        &format!("at most {MAX_HIDDEN_LAYERS} layer widths of at most {MAX_WIDTH} each"),
        got,
    )
}

/// A step size: positive and at most [`MAX_STEP_SIZE`].
///
/// # Errors
/// [`ConfigError`] naming `field` otherwise (NaN included).
pub fn step_size<T: Into<f64> + Copy + Display>(field: &str, value: T) -> Result<(), ConfigError> {
    let v = value.into();
    ensure(
        v > 0.0 && v <= MAX_STEP_SIZE,
        field,
        &format!("positive and at most {MAX_STEP_SIZE}"),
        value,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_refuses_the_edges_of_its_range_and_names_the_field() {
        assert!(positive("lr", 1e-3f32).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(positive("lr", bad).unwrap_err().field, "lr");
        }
        assert!(non_negative("damping", 0.0).is_ok());
        assert!(non_negative("damping", -1e-9).is_err());
        assert!(non_negative("damping", f32::NAN).is_err());
        assert!(finite("init_log_std", -3.0f32).is_ok());
        assert!(finite("init_log_std", f32::NEG_INFINITY).is_err());
        for ok in [0.0, 0.5, 1.0] {
            assert!(unit_interval("gamma", ok).is_ok());
        }
        for bad in [-0.1, 1.0 + 1e-12, f64::NAN] {
            assert!(unit_interval("gamma", bad).is_err());
        }
        assert!(fraction("fisher_fraction", 1.0).is_ok());
        assert!(fraction("fisher_fraction", 0.0).is_err());
        assert!(fraction("fisher_fraction", f64::NAN).is_err());
        assert!(open_unit_interval("shrink", 0.5).is_ok());
        assert!(open_unit_interval("shrink", 1.0).is_err());
        assert!(open_unit_interval("shrink", 0.0).is_err());
        assert!(at_least_one("epochs", 1).is_ok());
        assert!(at_least_one("epochs", 0).is_err());
        assert!(widths("hidden", &[]).is_ok());
        assert!(widths("hidden", &[100, 0]).is_err());
        assert!(widths("hidden", &[MAX_WIDTH; MAX_HIDDEN_LAYERS]).is_ok());
        assert!(widths("hidden", &[MAX_WIDTH + 1]).is_err());
        assert!(widths("hidden", &[1_000_000_000_000]).is_err());
        assert!(widths("hidden", &[1; MAX_HIDDEN_LAYERS + 1]).is_err());
        assert!(step_size("lr", 1e-3f32).is_ok());
        assert!(step_size("lr", 1.0f32).is_ok());
        for bad in [0.0, -1e-3, 1.5, 1e30, f64::NAN, f64::INFINITY] {
            assert_eq!(step_size("lr", bad).unwrap_err().field, "lr");
        }
    }

    #[test]
    fn the_message_names_the_nested_field_the_range_and_the_value() {
        let e = positive("max_kl", 0.0)
            .unwrap_err()
            .within("trpo")
            .within("adversarial");
        assert_eq!(e.field, "adversarial.trpo.max_kl");
        assert_eq!(
            e.to_string(),
            "adversarial.trpo.max_kl must be positive and finite, got 0"
        );
        let e = widths("hidden", &[100, 0]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "hidden must be a list of positive layer widths, got [100, 0]"
        );
        let e = widths("hidden", &[1_000_000_000_000]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "hidden must be at most 8 layer widths of at most 4096 each, got [1000000000000]"
        );
        let e = step_size("lr", 1e30f32).unwrap_err();
        assert_eq!(
            e.to_string(),
            "lr must be positive and at most 1, got 1000000000000000000000000000000"
        );
    }
}
