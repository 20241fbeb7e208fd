//! Scenario files: the settings of a run as TOML, with errors that name the file, the
//! line and the key, and nothing written when a file is bad.
//!
//! Every key is optional: a missing key keeps the model's built-in default
//! (`flop run MODEL --print-config` writes them all out). Unknown keys, wrong types,
//! wrong vector lengths and out-of-range values are errors.

use serde::{Deserialize, Serialize};
use toml::Spanned;

/// A scenario as written in a file: every field optional, with its place in the file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Initial state.
    pub initial_state: Option<Spanned<Vec<f64>>>,
    /// Target state x_T.
    pub target: Option<Spanned<Vec<f64>>>,
    /// Length of the run, in seconds.
    pub horizon: Option<Spanned<f64>>,
    /// Integrator step, in seconds.
    pub step: Option<Spanned<f64>>,
    /// Control period, in seconds, a whole multiple of `step`.
    pub control_period: Option<Spanned<f64>>,
    /// Lower input limits.
    pub u_min: Option<Spanned<Vec<f64>>>,
    /// Upper input limits.
    pub u_max: Option<Spanned<Vec<f64>>>,
    /// The diagonal of Q.
    pub q: Option<Spanned<Vec<f64>>>,
    /// The diagonal of R.
    pub r: Option<Spanned<Vec<f64>>>,
    /// Δτ.
    pub dtau: Option<Spanned<f64>>,
    /// Sensor noise standard deviation per state.
    pub noise_std: Option<Spanned<Vec<f64>>>,
    /// Seed of the noise generator.
    pub seed: Option<Spanned<u64>>,
}

/// A complete scenario, as the simulator takes it (all fields set).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scenario {
    /// Initial state.
    pub initial_state: Vec<f64>,
    /// Target state x_T.
    pub target: Vec<f64>,
    /// Length of the run, in seconds.
    pub horizon: f64,
    /// Integrator step, in seconds.
    pub step: f64,
    /// Control period, in seconds.
    pub control_period: f64,
    /// Lower input limits (a very large magnitude for none).
    pub u_min: Vec<f64>,
    /// Upper input limits.
    pub u_max: Vec<f64>,
    /// The diagonal of Q.
    pub q: Vec<f64>,
    /// The diagonal of R.
    pub r: Vec<f64>,
    /// Δτ.
    pub dtau: f64,
    /// Sensor noise standard deviation per state.
    pub noise_std: Vec<f64>,
    /// Seed of the noise generator.
    pub seed: u64,
}

/// A bad scenario file: where and what.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    /// The file.
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// The key, when known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(key) = &self.key {
            write!(f, ": key `{key}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ConfigError {}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

impl Scenario {
    /// The scenario as TOML, the starting point `--print-config` writes.
    pub fn to_toml(&self) -> Result<String, String> {
        toml::to_string_pretty(self).map_err(|e| format!("cannot write the scenario as TOML: {e}"))
    }

    /// Applies a scenario file (its text and name, for errors) over `self`, the model's
    /// defaults, checking every value against the model's `states` and `inputs` counts.
    pub fn with_file(
        &self,
        text: &str,
        file: &str,
        states: usize,
        inputs: usize,
    ) -> Result<Scenario, ConfigError> {
        let parsed: ScenarioFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s.start));
            // The key is the left side of the line the error points at.
            let key = line
                .and_then(|l| text.lines().nth(l - 1))
                .and_then(|l| l.split_once('='))
                .map(|(k, _)| k.trim().to_string())
                .filter(|k| !k.is_empty() && k.chars().all(|c| c.is_alphanumeric() || c == '_'));
            ConfigError {
                file: file.to_string(),
                line,
                key,
                message: e.message().to_string(),
            }
        })?;
        let err = |span: std::ops::Range<usize>, key: &str, message: String| ConfigError {
            file: file.to_string(),
            line: Some(line_of(text, span.start)),
            key: Some(key.to_string()),
            message,
        };
        let mut out = self.clone();
        let vector = |v: &Option<Spanned<Vec<f64>>>,
                      key: &str,
                      len: usize,
                      min: f64,
                      slot: &mut Vec<f64>|
         -> Result<(), ConfigError> {
            if let Some(v) = v {
                let values = v.get_ref();
                if values.len() != len {
                    return Err(err(
                        v.span(),
                        key,
                        format!("needs {len} entries, found {}", values.len()),
                    ));
                }
                if let Some(bad) = values.iter().find(|x| x.is_nan() || **x < min) {
                    return Err(err(
                        v.span(),
                        key,
                        format!("entries must be ≥ {min}, found {bad}"),
                    ));
                }
                *slot = values.clone();
            }
            Ok(())
        };
        let any = f64::NEG_INFINITY;
        vector(
            &parsed.initial_state,
            "initial_state",
            states,
            any,
            &mut out.initial_state,
        )?;
        vector(&parsed.target, "target", states, any, &mut out.target)?;
        vector(&parsed.u_min, "u_min", inputs, any, &mut out.u_min)?;
        vector(&parsed.u_max, "u_max", inputs, any, &mut out.u_max)?;
        vector(&parsed.q, "q", states, 0.0, &mut out.q)?;
        vector(&parsed.r, "r", inputs, 0.0, &mut out.r)?;
        vector(
            &parsed.noise_std,
            "noise_std",
            states,
            0.0,
            &mut out.noise_std,
        )?;
        for (v, key) in [
            (&parsed.horizon, "horizon"),
            (&parsed.step, "step"),
            (&parsed.control_period, "control_period"),
            (&parsed.dtau, "dtau"),
        ] {
            if let Some(v) = v {
                let x = *v.get_ref();
                if !(x.is_finite() && x > 0.0) {
                    return Err(err(
                        v.span(),
                        key,
                        format!("must be a finite number > 0, found {x}"),
                    ));
                }
                // G = −I/Δτ: a subnormal Δτ would make it infinite.
                if key == "dtau" && !(1.0 / x).is_finite() {
                    return Err(err(
                        v.span(),
                        key,
                        format!("must be a number whose 1/dtau is finite (above about 5.6e-309), found {x:e}"),
                    ));
                }
            }
        }
        if let Some(v) = &parsed.horizon {
            out.horizon = *v.get_ref();
        }
        if let Some(v) = &parsed.step {
            out.step = *v.get_ref();
        }
        if let Some(v) = &parsed.control_period {
            out.control_period = *v.get_ref();
        }
        if let Some(v) = &parsed.dtau {
            out.dtau = *v.get_ref();
        }
        if let Some(v) = &parsed.seed {
            out.seed = *v.get_ref();
        }
        if let Some(r) = &parsed.r {
            if r.get_ref().iter().any(|v| *v <= 0.0) {
                return Err(err(
                    r.span(),
                    "r",
                    "R must be positive definite: every entry > 0".into(),
                ));
            }
        }
        let ratio = out.control_period / out.step;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio || ratio.round() < 1.0 {
            let span = parsed
                .control_period
                .as_ref()
                .or(parsed.step.as_ref())
                .map(|s| s.span())
                .unwrap_or(0..0);
            let key = if parsed.control_period.is_some() {
                "control_period"
            } else {
                "step"
            };
            return Err(err(
                span,
                key,
                format!(
                    "the control period {} is not a whole multiple of the step {}",
                    out.control_period, out.step
                ),
            ));
        }
        for j in 0..inputs {
            if out.u_min[j] > out.u_max[j] {
                let span = parsed
                    .u_min
                    .as_ref()
                    .or(parsed.u_max.as_ref())
                    .map(|s| s.span())
                    .unwrap_or(0..0);
                return Err(err(
                    span,
                    "u_min",
                    format!(
                        "u_min[{j}] = {} is above u_max[{j}] = {}",
                        out.u_min[j], out.u_max[j]
                    ),
                ));
            }
        }
        Ok(out)
    }
}
