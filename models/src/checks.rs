//! A setting a model refuses, as a typed error naming the setting: its key (the field's
//! path in the model's settings, as a scenario file writes it: `altitude`,
//! `tuning.dtau`, `drift[0]`, `ships[1].speed`) and what is allowed. The checks of the
//! models' settings (`Landing::check`, `Mission::check`, …) build it with the helpers
//! here; the studies place it at its line and column in the scenario file.

use std::fmt;

/// A setting out of its range, or in conflict with another.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{key}` {message}")]
pub struct BadSetting {
    /// The setting's key path.
    pub key: String,
    /// What is wrong and what is allowed ("must be 20-30000 m, found 1e9").
    pub message: String,
}

impl BadSetting {
    /// `key` is wrong: `message` says how.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        BadSetting {
            key: key.into(),
            message: message.into(),
        }
    }

    /// The same fault with `prefix.` before its key (the settings of a part: the
    /// landing's `tuning`, the mission's `landing`).
    pub fn within(self, prefix: &str) -> Self {
        BadSetting {
            key: format!("{prefix}.{}", self.key),
            ..self
        }
    }
}

/// A number in its shortest readable form, for messages.
fn number(v: f64) -> impl fmt::Display {
    struct Shortest(f64);
    impl fmt::Display for Shortest {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            let x = self.0;
            if x.is_finite() && x != 0.0 && !(1e-5..1e9).contains(&x.abs()) {
                write!(f, "{x:e}")
            } else {
                write!(f, "{x}")
            }
        }
    }
    Shortest(v)
}

/// `value` is finite and within `[min, max]` (`unit` for the message).
pub fn within(key: &str, value: f64, min: f64, max: f64, unit: &str) -> Result<(), BadSetting> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(BadSetting::new(
            key,
            format!(
                "must be {}-{}{unit}, found {}",
                number(min),
                number(max),
                number(value)
            ),
        ))
    }
}

/// `value` is finite and above `min`, at most `max`.
pub fn above(key: &str, value: f64, min: f64, max: f64, unit: &str) -> Result<(), BadSetting> {
    if value.is_finite() && value > min && value <= max {
        Ok(())
    } else {
        Err(BadSetting::new(
            key,
            format!(
                "must be above {} and at most {}{unit}, found {}",
                number(min),
                number(max),
                number(value)
            ),
        ))
    }
}

/// `value` is finite and ≥ 0 (a weight).
pub fn non_negative(key: &str, value: f64) -> Result<(), BadSetting> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(BadSetting::new(
            key,
            format!("must be finite and ≥ 0, found {}", number(value)),
        ))
    }
}

/// `value` is finite and > 0.
pub fn positive(key: &str, value: f64) -> Result<(), BadSetting> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BadSetting::new(
            key,
            format!("must be finite and > 0, found {}", number(value)),
        ))
    }
}

/// `value` is finite.
pub fn finite(key: &str, value: f64) -> Result<(), BadSetting> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(BadSetting::new(
            key,
            format!("must be a finite number, found {}", number(value)),
        ))
    }
}

/// A vector's magnitude, finite and at most `max` (its key names the vector).
pub fn magnitude_at_most(key: &str, v: (f64, f64), max: f64, unit: &str) -> Result<(), BadSetting> {
    let size = v.0.hypot(v.1);
    if v.0.is_finite() && v.1.is_finite() && size <= max {
        Ok(())
    } else {
        Err(BadSetting::new(
            key,
            format!(
                "must be at most {}{unit} in size, found ({}, {})",
                number(max),
                number(v.0),
                number(v.1)
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_name_the_key_and_the_range() {
        assert!(within("altitude", 100.0, 20.0, 30e3, " m").is_ok());
        let e = within("altitude", 1e9, 20.0, 30e3, " m").unwrap_err();
        assert_eq!(e.to_string(), "`altitude` must be 20-30000 m, found 1e9");
        assert_eq!(
            e.within("landing").key,
            "landing.altitude",
            "a part's settings prefix their keys"
        );
        assert!(within("x", f64::NAN, 0.0, 1.0, "").is_err());
        assert!(above("h", 0.0, 0.0, 1.0, " s").is_err());
        assert!(non_negative("w", -1.0).is_err() && non_negative("w", 0.0).is_ok());
        assert!(positive("r", 0.0).is_err() && positive("r", f64::INFINITY).is_err());
        assert!(finite("v", f64::NEG_INFINITY).is_err());
        assert!(magnitude_at_most("wind", (30.0, 30.0), 40.0, " m/s").is_err());
        assert!(magnitude_at_most("wind", (3.0, 4.0), 5.0, " m/s").is_ok());
    }
}
