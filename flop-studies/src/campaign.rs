//! What a campaign is, for every study: each run seeded by the campaign's seed and its
//! index alone ([`RunSeed`]), so that a run is the same alone, in any shard and in any
//! order; what a study's campaign draws, measures and counts as a success
//! ([`CampaignPlan`]); how a run ended ([`Record`]), which the runs
//! ([`crate::runs`]), the figures ([`crate::report`]) and the shard files
//! ([`crate::shard`]) share.

use rand::SeedableRng;

/// The most runs one campaign may have: each run's record is kept in memory for the
/// statistics (about 100 bytes with a few metrics), so ten million runs take about a
/// gigabyte; a larger campaign is split with `--shard` and its shards merged.
pub const MAX_RUNS: u64 = 10_000_000;

/// The multiplier that spreads run indices over the seed space (2⁶⁴ divided by the
/// golden ratio, odd): `base ^ index × GOLDEN` is distinct for every index of a base.
pub const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// Which run of which campaign: the campaign's seed and the run's index. Everything a
/// run draws comes from these two numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RunSeed {
    /// The campaign's seed (`--seed`).
    pub base: u64,
    /// The run's index, from 0.
    pub index: u64,
}

impl RunSeed {
    /// The run's own 64-bit seed: `base ^ index × GOLDEN`.
    pub fn mixed(&self) -> u64 {
        self.base ^ self.index.wrapping_mul(GOLDEN)
    }

    /// A seed for the run's noise generators, as a scenario file can hold it: the
    /// low 63 bits of [`RunSeed::mixed`] (TOML's integers are signed 64-bit).
    pub fn noise_seed(&self) -> u64 {
        self.mixed() & (i64::MAX as u64)
    }

    /// The run's own random stream, seeded by [`RunSeed::mixed`].
    pub fn rng(&self) -> rand_chacha::ChaCha8Rng {
        rand_chacha::ChaCha8Rng::seed_from_u64(self.mixed())
    }
}

/// Which way a metric gets worse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Worse {
    /// A larger value is worse (a miss distance, a time).
    Higher,
    /// A smaller value is worse (a clearance).
    Lower,
}

/// One figure each campaign run measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Metric {
    /// Its column in the CSV files (`miss_m`): letters, digits and `_`.
    pub key: &'static str,
    /// What it is, for the printed table (`miss from the pad`).
    pub label: &'static str,
    /// Its unit (`m`), empty for none.
    pub unit: &'static str,
    /// Decimals to print.
    pub decimals: usize,
    /// Which way it gets worse.
    pub worse: Worse,
}

/// What one campaign run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Whether the run met the campaign's success criterion.
    pub success: bool,
    /// One word for how it ended (`landed`, `contact`, `not up`): the tally's rows.
    /// Letters, digits, `-` and spaces.
    pub verdict: &'static str,
    /// Each metric's value (in the order of [`CampaignPlan::metrics`]), `None` when
    /// the run did not measure it (no touchdown, no arrival). Finite.
    pub values: Vec<Option<f64>>,
}

/// The seeds a study's constants were chosen on: runs `0..runs` of the campaign seeded
/// `base`. A figure measured on them is the tuning set's, not a held-out one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TuningSeeds {
    /// The campaign seed.
    pub base: u64,
    /// The runs `0..runs` of it.
    pub runs: u64,
}

impl TuningSeeds {
    /// Whether run `run` is one of these.
    pub fn contains(&self, run: RunSeed) -> bool {
        run.base == self.base && run.index < self.runs
    }
}

/// What a study's campaign draws, measures and counts as a success.
#[derive(Clone, Debug, PartialEq)]
pub struct CampaignPlan {
    /// What varies from run to run, for the report.
    pub draws: String,
    /// The success criterion, for the report.
    pub success: String,
    /// What each run measures.
    pub metrics: &'static [Metric],
    /// The metric the worst runs are ranked by (an index into `metrics`); failures
    /// come first whatever it says.
    pub rank_by: usize,
    /// The seeds the study's constants were chosen on, if any.
    pub tuning_seeds: Option<TuningSeeds>,
    /// The runs of `flop sweep` without `--runs`.
    pub default_runs: u64,
}

/// How one campaign run ended, as a shard file and the CSV keep it.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The run's index.
    pub index: u64,
    /// A fingerprint of the run's drawn scenario ([`fingerprint`] of its
    /// TOML), so that a merge can check that a shard drew what this build draws.
    pub draw: String,
    /// Whether it met the success criterion.
    pub success: bool,
    /// How it ended; `error` when the run stopped with an error.
    pub verdict: String,
    /// Its metrics (`None`: not measured).
    pub values: Vec<Option<f64>>,
    /// The error's message, when it stopped with one (not kept in shard files).
    pub error: Option<String>,
}

/// The verdict of a run that stopped with an error.
pub const ERROR_VERDICT: &str = "error";

/// A 64-bit FNV-1a hash of `text`, in hex: shards of different scenarios must not
/// be merged. (Hand-written: eight lines, where a hashing crate would be a dependency
/// for one call; it needs to detect mistakes, not resist attacks.)
pub fn fingerprint(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_seeds_follow_the_base_and_the_index_alone() {
        let a = RunSeed { base: 0, index: 3 };
        assert_eq!(a.mixed(), 3u64.wrapping_mul(GOLDEN));
        assert_ne!(a.mixed(), RunSeed { base: 1, index: 3 }.mixed());
        use rand::Rng;
        let x: f64 = a.rng().gen();
        let y: f64 = RunSeed { base: 0, index: 3 }.rng().gen();
        assert_eq!(x, y);
    }

    #[test]
    fn tuning_seeds_are_the_first_runs_of_their_base() {
        let t = TuningSeeds { base: 0, runs: 200 };
        assert!(t.contains(RunSeed {
            base: 0,
            index: 199
        }));
        assert!(!t.contains(RunSeed {
            base: 0,
            index: 200
        }));
        assert!(!t.contains(RunSeed { base: 1, index: 0 }));
    }
}
