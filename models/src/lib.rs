//! The plants and scenarios of the FLOP thesis, each a `plant!` invocation, and the
//! scenarios the command-line programs run.
//!
//! With the default feature `studies`, the crate also holds the command-line programs
//! (`flop`, `scalar`, `cartpole`, `car`), scenario files, plots and parallel campaigns,
//! and with them clap, plotters, rayon, indicatif, toml and argmin. A crate that wants
//! only the plants (`CartPole`, the bike, their scenarios) depends on it without them:
//!
//! ```toml
//! models = { path = "../flop/models", default-features = false }
//! ```

// `!(a < b)` is the deliberate spelling of "not a number below b": it is also true for
// NaN, which `a >= b` would not be.
#![warn(missing_docs)]
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod car;
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "the car's study is `models::studies::car` (one `Study` of the registry)"
)]
pub mod car_cli {
    //! Replaced by [`crate::studies::car`]: its scenario type is
    //! [`crate::studies::car::CarScenario`]; its runs are the shared engine's `flop run
    //! car` (`flop_studies`).
    pub use crate::studies::car::CarScenario;
}
pub mod cartpole;
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "the cart-pole's study is `models::studies::cartpole` (one `Study` of the registry)"
)]
pub mod cartpole_cli {
    //! Replaced by [`crate::studies::cartpole`]: the study's table, its parameters that
    //! must be > 0, and its plots are there; its runs, campaigns, shards and tuning are
    //! the shared engine's (`flop_studies`).
    pub use crate::studies::cartpole::{table_header, table_row, POSITIVE_PARAMS};
}
pub mod catamaran;
pub mod checks;
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "the catamaran's study is `models::studies::catamaran` (one `Study` of the registry)"
)]
pub mod catamaran_cli {
    //! Replaced by [`crate::studies::catamaran`]: its scenario and pilot types are there
    //! (and its plots, staged in an `Output`); its runs, campaigns, shards and tuning
    //! are the shared engine's (`flop_studies`).
    pub use crate::studies::catamaran::{CatamaranScenario, PilotName};
}
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "scenario files are `flop_studies::scenario` (one dialect for every study)"
)]
pub mod config {
    //! Replaced by [`flop_studies::scenario`]: a study's named scenario with a file
    //! merged over it key by key, its errors [`flop_studies::ConfigError`].
    pub use flop_studies::scenario::toml_error;
    pub use flop_studies::ConfigError;
}
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "moved to the flop-studies crate: `flop_studies::expand`"
)]
pub mod expand {
    //! Moved to [`flop_studies::expand`].
    pub use flop_studies::expand::*;
}
pub mod geometry;
pub mod microrobot;
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "the micro-robot's study is `models::studies::microrobot` (one `Study` of the registry)"
)]
pub mod microrobot_cli {
    //! Replaced by [`crate::studies::microrobot`]: its plots are staged in an `Output`
    //! there ([`crate::studies::microrobot::stage_plots`]); its runs and comparisons are
    //! the shared engine's verbs (`flop_studies`).
    pub use crate::studies::microrobot::stage_plots;
}
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "moved to the flop-studies crate: `flop_studies::output`"
)]
pub mod output {
    //! Moved to [`flop_studies::output`].
    pub use flop_studies::output::*;
}
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "moved to the flop-studies crate: `flop_studies::plot`"
)]
pub mod plot {
    //! Moved to [`flop_studies::plot`].
    pub use flop_studies::plot::*;
}
pub mod rigid_bodies;
pub mod rocket;
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "the rocket's study is `models::studies::rocket` (one `Study` of the registry)"
)]
pub mod rocket_cli {
    //! Replaced by [`crate::studies::rocket`]: its scenario (the landing burn or the
    //! whole descent) is [`crate::studies::rocket::RocketScenario`]; its runs,
    //! campaigns, shards and tuning are the shared engine's (`flop_studies`).
    pub use crate::studies::rocket::RocketScenario as Scenario;
}
pub mod scalar;
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "the scalar plant's study is `models::studies::scalar` (one `Study` of the registry)"
)]
pub mod scalar_cli {
    //! Replaced by [`crate::studies::scalar`]: its simulation, figures and plots are
    //! there; its runs, campaigns, shards and tuning are the shared engine's
    //! (`flop_studies`).
    pub use crate::studies::scalar::{figures, simulate, Law, SWEEP_X0};
}
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "moved to the flop-studies crate: `flop_studies::shard`"
)]
pub mod shard {
    //! Moved to [`flop_studies::shard`].
    pub use flop_studies::shard::*;
}
#[cfg(feature = "studies")]
pub mod studies;
#[cfg(feature = "studies")]
#[deprecated(
    since = "0.1.0",
    note = "moved to the flop-studies crate: `flop_studies::tune`"
)]
pub mod tune {
    //! Moved to [`flop_studies::tune`].
    pub use flop_studies::tune::*;
}

/// Prints a line to stdout, a closed stdout ending the printing quietly
/// (`flop_studies::say!`).
#[cfg(feature = "studies")]
pub use flop_studies::say;
