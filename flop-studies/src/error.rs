//! What can go wrong in a study, as one typed error: each variant is a family a caller
//! (the command line, a test, a user's program) can tell apart, and its message says
//! what to write instead.

use std::fmt;

/// A bad scenario file or scenario setting: where and what.
///
/// Printed as `FILE:LINE:COLUMN: key `KEY`: MESSAGE`, leaving out what is not known (a
/// setting the file did not write has no line; a syntax error may have no key).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// The file, or `scenario NAME` for a built-in scenario's own value.
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column (in characters), when known.
    pub column: Option<usize>,
    /// The key's path (`mission.ships[1].speed`), when known.
    pub key: Option<String>,
    /// What is wrong, and what is allowed.
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        if let Some(key) = &self.key {
            write!(f, ": key `{key}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ConfigError {}

/// A setting a study refuses, named by its key path in the scenario file
/// (`Study::check` returns it; the scenario loader adds the file, line and column).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Setting {
    /// The key's path, as a scenario file writes it (`tuning.dtau`, `wind`); `None` when
    /// the fault is in no one key.
    pub key: Option<String>,
    /// What is wrong, with the allowed range.
    pub message: String,
}

impl Setting {
    /// The setting `key` is wrong: `message` says how, and what is allowed.
    pub fn new(key: &str, message: impl Into<String>) -> Self {
        Setting {
            key: Some(key.to_string()),
            message: message.into(),
        }
    }

    /// A fault of the scenario as a whole (no one key).
    pub fn whole(message: impl Into<String>) -> Self {
        Setting {
            key: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.key {
            Some(key) => write!(f, "key `{key}`: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for Setting {}

/// Why a study stopped.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// No study of that name.
    #[error("unknown model `{name}`; the models are: {known}")]
    UnknownStudy {
        /// The name asked for.
        name: String,
        /// The names there are, comma-separated.
        known: String,
    },
    /// No scenario of that name.
    #[error("unknown {study} scenario `{name}`; the scenarios are: {known}")]
    UnknownScenario {
        /// The study.
        study: String,
        /// The name asked for.
        name: String,
        /// The names there are, comma-separated.
        known: String,
    },
    /// A bad scenario file or setting.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A command-line option out of range (`--runs 0`), with what to write.
    #[error("`{option}`: {message}")]
    Option {
        /// The option as written (`--runs`).
        option: &'static str,
        /// What is wrong and what to write.
        message: String,
    },
    /// A verb this study (or this scenario) does not offer, with the reason.
    #[error("{study}: `{verb}` {reason}")]
    Refused {
        /// The study.
        study: String,
        /// The verb refused (`compare`, `sweep`, `tune`).
        verb: &'static str,
        /// Why, and what to do instead.
        reason: String,
    },
    /// The run itself failed (the controller or the simulator refused a step).
    #[error("the run failed: {0}")]
    Run(String),
    /// A shard file that cannot be merged.
    #[error(transparent)]
    Shard(#[from] ShardError),
    /// Writing a result failed.
    #[error("{0}")]
    Output(String),
    /// The search of `flop tune` found nothing.
    #[error("{0}")]
    Tune(String),
    /// `flop expand` could not read or expand the source.
    #[error("{0}")]
    Expand(String),
    /// `new` could not write the crate.
    #[error("new: {0}")]
    New(String),
}

impl StudyError {
    /// The run failed with `e`.
    pub fn run(e: impl fmt::Display) -> Self {
        StudyError::Run(e.to_string())
    }

    /// Writing a result failed with `e`.
    pub fn output(e: impl fmt::Display) -> Self {
        StudyError::Output(e.to_string())
    }
}

impl From<Setting> for StudyError {
    fn from(s: Setting) -> Self {
        StudyError::Config(ConfigError {
            file: "the scenario".into(),
            line: None,
            column: None,
            key: s.key,
            message: s.message,
        })
    }
}

/// A shard file that cannot be used: where and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}{}: {message}", line.map_or(String::new(), |l| format!(":{l}")))]
pub struct ShardError {
    /// The file (or the files, for a mismatch between two).
    pub file: String,
    /// The 1-based line, when one line is at fault.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}
