//! The [`Study`] trait: what one model offers the command line, written once per model
//! (the thesis's six, or a user's own). It names no model; the engine (scenario files,
//! campaigns, shards, tuning, output) is shared.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::campaign::{CampaignPlan, Outcome, RunSeed};
use crate::error::{Setting, StudyError};
use crate::output::Output;
use crate::tune::TunePlan;

/// A plant of a study: its names, for `flop list`, and its source, for `flop expand`.
#[derive(Clone, Copy, Debug)]
pub struct PlantInfo {
    /// The plant's type name in its `plant!` invocation (`CartPole`).
    pub name: &'static str,
    /// Its state names (`Plant::STATE_NAMES`).
    pub states: &'static [&'static str],
    /// Its input names (`Plant::INPUT_NAMES`).
    pub inputs: &'static [&'static str],
    /// The Rust source holding its `plant!` invocation (`include_str!`).
    pub source: &'static str,
}

/// A named scenario: its name (as `--scenario` takes it) and what it is, in one line.
#[derive(Clone, Copy, Debug)]
pub struct ScenarioInfo {
    /// The name.
    pub name: &'static str,
    /// What it is, for `flop list`.
    pub about: &'static str,
}

/// A range a numeric setting must lie in, checked by the scenario loader before the
/// study sees the scenario: an error names the key, its place in the file and the
/// range.
#[derive(Clone, Copy, Debug)]
pub struct Limit {
    /// The key's path; `[*]` stands for every element of an array of tables
    /// (`mission.ships[*].speed`). A number, or every number of an array at that key,
    /// is checked.
    pub key: &'static str,
    /// The least value.
    pub min: f64,
    /// The greatest value.
    pub max: f64,
    /// Whether `min` itself is refused (a step, a mass: `> 0`).
    pub exclusive_min: bool,
    /// The unit and what the value is, for the message (`m/s, the wind`).
    pub what: &'static str,
}

impl Limit {
    /// `key` within `[min, max]`.
    pub const fn within(key: &'static str, min: f64, max: f64, what: &'static str) -> Self {
        Limit {
            key,
            min,
            max,
            exclusive_min: false,
            what,
        }
    }

    /// `key` within `(min, max]`: above `min`.
    pub const fn above(key: &'static str, min: f64, max: f64, what: &'static str) -> Self {
        Limit {
            key,
            min,
            max,
            exclusive_min: true,
            what,
        }
    }

    /// Whether `v` is allowed.
    pub fn allows(&self, v: f64) -> bool {
        let low = if self.exclusive_min {
            v > self.min
        } else {
            v >= self.min
        };
        low && v <= self.max
    }
}

/// What a study is: shown by `flop list`, read by the engine and the tests.
#[derive(Clone, Copy, Debug)]
pub struct About {
    /// The name the command line takes (`cartpole`).
    pub name: &'static str,
    /// What it is, in a few words (`the cart-pole swing-up`).
    pub title: &'static str,
    /// Where in the thesis (`§2.8`), or where it comes from.
    pub section: &'static str,
    /// Its plants; the first is the one `flop list` shows and `flop expand MODEL` prints.
    pub plants: &'static [PlantInfo],
    /// Its scenarios; the first is the default.
    pub scenarios: &'static [ScenarioInfo],
}

/// One model's studies, as `flop` runs them.
///
/// Each implementation says what it is ([`About`]), what its scenarios are (built-in
/// settings by name, checked before any run) and what each verb does. Verbs it does
/// not offer keep their default, which refuses with the reason the study gives.
///
/// The engine does the rest: scenario files merged key by key over a named scenario
/// (errors at file:line:column with the key), `--print-config`, campaigns in parallel
/// with per-run seeds, shards and their merge, statistics, the worst runs and the
/// command that replays each, tuning, output written as one set.
pub trait Study: Sync + Send {
    /// The settings of one scenario. Serialized, it is the scenario file: every key
    /// written by `--print-config`, every key a file may set. It must not have a
    /// top-level key `scenario` (the file's choice of its base scenario).
    type Scenario: Serialize + DeserializeOwned + Clone + Send + Sync;

    /// What the study is.
    fn about(&self) -> &About;

    /// The built-in settings of the scenario `name` (one of [`About::scenarios`]);
    /// `None` for another name.
    fn scenario(&self, name: &str) -> Option<Self::Scenario>;

    /// A scenario file's lines that make this scenario quick to fly (a short horizon):
    /// what the tests that walk every study, scenario and verb merge over it. Empty
    /// when the scenario is quick as it is (or cannot be shortened and still mean
    /// something).
    fn quick(&self, scenario: &Self::Scenario) -> &'static str {
        let _ = scenario;
        ""
    }

    /// The ranges the scenario's numbers must lie in (checked before [`Study::check`]).
    fn limits(&self) -> &[Limit] {
        &[]
    }

    /// Checks what [`Study::limits`] cannot: settings that depend on each other, names,
    /// sizes. The error names the key at fault.
    fn check(&self, scenario: &Self::Scenario) -> Result<(), Setting> {
        let _ = scenario;
        Ok(())
    }

    /// `flop run`: flies the scenario under FLOP, prints its figures and writes its
    /// CSV and plots into `out`.
    fn run(&self, scenario: &Self::Scenario, out: &mut Output) -> Result<(), StudyError>;

    /// What `flop compare` flies against FLOP on this scenario (`the energy method with
    /// an LQR catch`), or why it flies nothing (then `compare` is refused with that
    /// reason, which completes "`compare` …").
    fn baseline(&self, scenario: &Self::Scenario) -> Result<&'static str, String> {
        let _ = scenario;
        Err("has no baseline in this study".into())
    }

    /// `flop compare`: FLOP and the study's baseline ([`Study::baseline`]) on the
    /// same scenario, one table and overlaid plots.
    fn compare(&self, scenario: &Self::Scenario, out: &mut Output) -> Result<(), StudyError> {
        let _ = out;
        let reason = match self.baseline(scenario) {
            Err(reason) => reason,
            Ok(_) => "is not written for this study".to_string(),
        };
        Err(self.refuse("compare", &reason))
    }

    /// `flop sweep`: what a campaign round `scenario` draws, measures and counts as a
    /// success; `Err` with the reason when the scenario has no campaign.
    fn campaign(&self, scenario: &Self::Scenario) -> Result<CampaignPlan, String> {
        let _ = scenario;
        Err("has no campaign in this study".into())
    }

    /// The scenario of one campaign run: `scenario` with what the campaign draws,
    /// from the run's own seed (so a run is the same alone, in any shard, in any
    /// order). `flop run --run K --seed B` flies it with its files.
    fn draw(&self, scenario: &Self::Scenario, run: RunSeed) -> Self::Scenario {
        let _ = run;
        scenario.clone()
    }

    /// What one campaign run measured, on its drawn scenario ([`Study::draw`]), in
    /// the order of [`CampaignPlan::metrics`]. An `Err` counts as a failure, with its
    /// message.
    fn outcome(&self, scenario: &Self::Scenario) -> Result<Outcome, StudyError> {
        let _ = scenario;
        Err(self.refuse("sweep", "has no campaign in this study"))
    }

    /// `flop tune`: the settings the search may vary and what it minimises; `Err`
    /// with the reason when the scenario cannot be tuned.
    fn tuning(&self, scenario: &Self::Scenario) -> Result<TunePlan, String> {
        let _ = scenario;
        Err("has nothing to tune in this study".into())
    }

    /// The score `flop tune` minimises for one scenario ([`TunePlan`]); `None` for a
    /// run that fails the study's requirement (it scores as failed).
    fn score(&self, scenario: &Self::Scenario) -> Result<Option<f64>, StudyError> {
        let _ = scenario;
        Err(self.refuse("tune", "has nothing to tune in this study"))
    }

    /// A refusal of `verb` by this study, with its reason.
    fn refuse(&self, verb: &'static str, reason: &str) -> StudyError {
        StudyError::Refused {
            study: self.about().name.to_string(),
            verb,
            reason: reason.to_string(),
        }
    }
}
