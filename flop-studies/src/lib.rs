//! Studies of flop controllers from the command line, for the thesis's plants (`flop`,
//! in the `models` crate) and for a user's own.
//!
//! A model is one implementation of [`Study`]: what it is ([`About`]), its scenarios
//! by name, what it checks, and what each verb does: `run` (FLOP), `compare` (FLOP
//! against the model's baseline), one campaign run ([`Study::draw`],
//! [`Study::outcome`]), and what `tune` varies ([`Study::tuning`]). Everything else is
//! shared and the same for every model:
//!
//! - scenario files ([`scenario`]): a named scenario with a TOML file merged over it
//!   key by key, `--print-config`, errors at file:line:column with the key and the
//!   allowed range, nothing written when a run is refused;
//! - campaigns ([`campaign`], [`runs`]): in parallel, every run seeded by the campaign's
//!   seed and its index alone, progress on a terminal or as plain lines in a batch log;
//! - their figures ([`report`]): success rates with 95 % Wilson intervals, quantiles,
//!   the worst runs with the command that replays each, whether the seeds are held out
//!   from those the study was tuned on, a CSV per run and a histogram per metric;
//! - shards ([`shard`]): a campaign split across machines and merged bit for bit;
//! - tuning ([`tune`]), output written as one set ([`output`]), plots ([`plot`]),
//!   and `expand` ([`expand`]).
//!
//! A user's crate implements [`Study`] for its plant and gets the whole command line
//! from one call, [`main`] (`examples/own-study` in the repository; `docs/studies.md`).

#![warn(missing_docs)]
// `!(a < b)` is the deliberate spelling of "not a number below b": it is also true for
// NaN, which `a >= b` would not be.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod campaign;
pub mod cli;
pub mod error;
pub mod expand;
pub mod files;
pub mod new_crate;
pub mod output;
pub mod plot;
pub mod report;
pub mod runs;
pub mod scenario;
pub mod shard;
pub mod smoothness;
pub mod study;
pub mod tune;
pub mod verbs;

pub use campaign::{CampaignPlan, Metric, Outcome, RunSeed, TuningSeeds, Worse};
pub use cli::main;
pub use error::{ConfigError, Setting, StudyError};
pub use output::Output;
pub use plot::Series;
pub use study::{About, Limit, PlantInfo, ScenarioInfo, Study};
pub use tune::{Knob, TunePlan};
pub use verbs::{AnyStudy, Command, Offers, Target};

/// The [`PlantInfo`] of a generated plant type: its name, its state and input names,
/// and the source of its `plant!` invocation (for `expand`).
///
/// ```text
/// const CARTPOLE: PlantInfo = flop_studies::plant_info!(CartPole, include_str!("../cartpole.rs"));
/// ```
#[macro_export]
macro_rules! plant_info {
    ($plant:ident, $source:expr) => {{
        #[allow(unused_imports)]
        use ::flop_runtime::Plant as _;
        $crate::PlantInfo {
            name: stringify!($plant),
            states: &$plant::STATE_NAMES,
            inputs: &$plant::INPUT_NAMES,
            source: $source,
        }
    }};
}

/// A campaign's metrics: the study's own, then the five smoothness metrics
/// ([`smoothness::METRICS`]) whose values [`smoothness::appended`] adds to a run's.
///
/// ```
/// use flop_studies::{Metric, Worse};
/// const METRICS: [Metric; 6] = flop_studies::with_smoothness![Metric {
///     key: "miss_m",
///     label: "miss",
///     unit: "m",
///     decimals: 2,
///     worse: Worse::Higher,
/// }];
/// assert_eq!(METRICS[1].key, "sign_changes_hz");
/// ```
#[macro_export]
macro_rules! with_smoothness {
    ($($metric:expr),* $(,)?) => {
        [
            $($metric,)*
            $crate::smoothness::METRICS[0],
            $crate::smoothness::METRICS[1],
            $crate::smoothness::METRICS[2],
            $crate::smoothness::METRICS[3],
            $crate::smoothness::METRICS[4],
        ]
    };
}
