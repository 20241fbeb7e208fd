//! The verbs of `flop` for any study: one load-then-dispatch for each, and
//! [`AnyStudy`], the study behind a trait object so that one list holds every study.

use std::path::PathBuf;

use crate::campaign::{CampaignPlan, RunSeed, MAX_RUNS};
use crate::error::StudyError;
use crate::output::Output;
use crate::report::{self, Context};
use crate::runs;
use crate::say;
use crate::scenario::{self, Loaded, Source};
use crate::shard::{self, Header, Shard};
use crate::study::{About, Study};
use crate::tune::{self, MAX_ITERATIONS};

/// Which scenario a command takes: a built-in name, a file merged over it, and where
/// its results go.
#[derive(Clone, Debug, Default)]
pub struct Target {
    /// `--scenario NAME` (the file's `scenario = ".."`, else the study's first).
    pub scenario: Option<String>,
    /// `--config FILE`.
    pub config: Option<PathBuf>,
    /// `--out DIR`: results go to `DIR/STUDY/SCENARIO`.
    pub out: PathBuf,
}

/// A command of `flop` for one study.
#[derive(Clone, Debug)]
pub enum Command {
    /// `flop run`: one run under FLOP, or run `replay.0` of the campaign seeded
    /// `replay.1`; `print_config` prints the scenario's settings instead.
    Run {
        /// The scenario.
        target: Target,
        /// Print the settings as TOML and stop.
        print_config: bool,
        /// Fly run K of the campaign seeded B (`--run K --seed B`).
        replay: Option<RunSeed>,
    },
    /// `flop compare`: FLOP against the study's baseline.
    Compare {
        /// The scenario.
        target: Target,
    },
    /// `flop sweep`: a campaign round the scenario (a share of it with `shard`).
    Sweep {
        /// The scenario.
        target: Target,
        /// Runs (`None`: the campaign's default).
        runs: Option<u64>,
        /// The campaign's seed.
        seed: u64,
        /// Fly only this share, written as a shard file.
        shard: Option<Shard>,
    },
    /// `flop merge`: the shard files of a campaign, joined.
    Merge {
        /// The scenario the shards flew.
        target: Target,
        /// The shard files.
        files: Vec<PathBuf>,
    },
    /// `flop tune`: the study's settings searched for the lowest score.
    Tune {
        /// The scenario.
        target: Target,
        /// Nelder-Mead iterations at most.
        iterations: u64,
    },
}

/// What a scenario offers beyond `run`: for `flop list` and the tests.
#[derive(Clone, Debug, PartialEq)]
pub struct Offers {
    /// The baseline `compare` flies, or why there is none.
    pub compare: Result<String, String>,
    /// Whether it has a campaign, or why not.
    pub sweep: Result<(), String>,
    /// Whether it can be tuned, or why not.
    pub tune: Result<(), String>,
}

/// A study behind a trait object: what the registry holds and the command line calls.
pub trait AnyStudy: Sync {
    /// What the study is.
    fn about(&self) -> &About;
    /// What the scenario `name` offers.
    fn offers(&self, name: &str) -> Result<Offers, StudyError>;
    /// The lines that make the scenario `name` quick to fly ([`Study::quick`]).
    fn quick(&self, name: &str) -> Result<&'static str, StudyError>;
    /// Carries out `command`; `program` is the command line's name, for the commands
    /// the reports print (`flop run … --run K --seed B`).
    fn execute(&self, program: &str, command: &Command) -> Result<(), StudyError>;
}

impl<T: Study> AnyStudy for T {
    fn about(&self) -> &About {
        Study::about(self)
    }

    fn offers(&self, name: &str) -> Result<Offers, StudyError> {
        let loaded = scenario::load(self, Some(name), None)?;
        Ok(Offers {
            compare: self.baseline(&loaded.scenario).map(str::to_string),
            sweep: self.campaign(&loaded.scenario).map(|_| ()),
            tune: self.tuning(&loaded.scenario).map(|_| ()),
        })
    }

    fn quick(&self, name: &str) -> Result<&'static str, StudyError> {
        let loaded = scenario::load(self, Some(name), None)?;
        Ok(Study::quick(self, &loaded.scenario))
    }

    fn execute(&self, program: &str, command: &Command) -> Result<(), StudyError> {
        match command {
            Command::Run {
                target,
                print_config,
                replay,
            } => run(self, target, *print_config, *replay),
            Command::Compare { target } => compare(self, target),
            Command::Sweep {
                target,
                runs,
                seed,
                shard,
            } => sweep(self, program, target, *runs, *seed, *shard),
            Command::Merge { target, files } => merge(self, program, target, files),
            Command::Tune { target, iterations } => tune(self, target, *iterations),
        }
    }
}

/// Loads the target's scenario (the file read and merged, checked whole).
fn load<T: Study>(study: &T, target: &Target) -> Result<Loaded<T::Scenario>, StudyError> {
    let source = target.config.as_deref().map(Source::read).transpose()?;
    scenario::load(study, target.scenario.as_deref(), source.as_ref())
}

/// `DIR/STUDY/SCENARIO`, created and probed.
fn output<T: Study>(study: &T, target: &Target, name: &str) -> Result<Output, StudyError> {
    Output::new(target.out.join(study.about().name).join(name))
}

/// `flop run`.
fn run<T: Study>(
    study: &T,
    target: &Target,
    print_config: bool,
    replay: Option<RunSeed>,
) -> Result<(), StudyError> {
    let loaded = load(study, target)?;
    let loaded = match replay {
        None => loaded,
        Some(run) => {
            study
                .campaign(&loaded.scenario)
                .map_err(|reason| study.refuse("run --run", &reason))?;
            check_replay(run)?;
            let (scenario, _) = runs::drawn(study, &loaded, run);
            scenario::check_drawn(study, &scenario)?;
            say!(
                "run {} of the {} campaign of `{}` seeded {}",
                run.index,
                study.about().name,
                loaded.name,
                run.base
            );
            Loaded { scenario, ..loaded }
        }
    };
    if print_config {
        crate::output::print_text(&scenario::print_config(&loaded)?);
        return Ok(());
    }
    let mut out = output(study, target, loaded.name)?;
    study.run(&loaded.scenario, &mut out)?;
    out.commit()
}

/// A replayed run's index within the campaign's bounds.
fn check_replay(run: RunSeed) -> Result<(), StudyError> {
    if run.index >= MAX_RUNS {
        return Err(StudyError::Option {
            option: "--run",
            message: format!(
                "run {} is past the largest campaign ({MAX_RUNS} runs): write --run K with K < {MAX_RUNS}",
                run.index
            ),
        });
    }
    Ok(())
}

/// `flop compare`.
fn compare<T: Study>(study: &T, target: &Target) -> Result<(), StudyError> {
    let loaded = load(study, target)?;
    study
        .baseline(&loaded.scenario)
        .map_err(|reason| study.refuse("compare", &reason))?;
    let mut out = output(study, target, loaded.name)?;
    study.compare(&loaded.scenario, &mut out)?;
    out.commit()
}

/// The campaign's runs, checked.
fn campaign_runs(plan: &CampaignPlan, runs: Option<u64>) -> Result<u64, StudyError> {
    let runs = runs.unwrap_or(plan.default_runs);
    if runs == 0 || runs > MAX_RUNS {
        return Err(StudyError::Option {
            option: "--runs",
            message: format!(
                "{runs}: a campaign has 1 to {MAX_RUNS} runs; split a larger one with --shard i/n and merge the shards (the default is {})",
                plan.default_runs
            ),
        });
    }
    Ok(runs)
}

/// The campaign of a loaded scenario, or the study's refusal.
fn plan<T: Study>(study: &T, loaded: &Loaded<T::Scenario>) -> Result<CampaignPlan, StudyError> {
    study
        .campaign(&loaded.scenario)
        .map_err(|reason| study.refuse("sweep", &reason))
}

fn metric_keys(plan: &CampaignPlan) -> Vec<&'static str> {
    plan.metrics.iter().map(|m| m.key).collect()
}

/// `flop sweep`.
fn sweep<T: Study>(
    study: &T,
    program: &str,
    target: &Target,
    runs: Option<u64>,
    seed: u64,
    shard: Option<Shard>,
) -> Result<(), StudyError> {
    let loaded = load(study, target)?;
    let plan = plan(study, &loaded)?;
    let runs = campaign_runs(&plan, runs)?;
    if let Some(s) = shard {
        if s.count > runs {
            return Err(StudyError::Option {
                option: "--shard",
                message: format!(
                    "{}/{} of {runs} runs: a campaign has at most as many shares as runs",
                    s.index, s.count
                ),
            });
        }
    }
    let mut out = output(study, target, loaded.name)?;
    match shard {
        None => {
            let records = runs::fly(study, &loaded, &plan, seed, 0..runs);
            let cx = context(study, program, &loaded, runs, seed);
            report::report(&plan, &cx, &records, &mut out)?;
        }
        Some(s) => {
            let range = s.range(runs);
            let records = runs::fly(study, &loaded, &plan, seed, range.clone());
            let header = Header {
                model: study.about().name.to_string(),
                scenario: loaded.name.to_string(),
                settings: shard::fingerprint(&scenario::settings_text(&loaded.scenario)),
                runs,
                seed,
                shard: s,
            };
            let text = shard::write(&header, &metric_keys(&plan), &records);
            out.add(&s.file_name(), text.as_bytes())?;
            say!(
                "{} sweep of `{}`, shard {}/{}: runs {}..{} of {runs}, seed {seed}",
                study.about().name,
                loaded.name,
                s.index,
                s.count,
                range.start,
                range.end
            );
        }
    }
    out.commit()
}

fn context<'a, T: Study>(
    study: &'a T,
    program: &'a str,
    loaded: &'a Loaded<T::Scenario>,
    runs: u64,
    seed: u64,
) -> Context<'a> {
    Context {
        program,
        study: study.about().name,
        scenario: loaded.name,
        config: loaded.config.as_deref(),
        runs,
        seed,
    }
}

/// `flop merge`.
fn merge<T: Study>(
    study: &T,
    program: &str,
    target: &Target,
    files: &[PathBuf],
) -> Result<(), StudyError> {
    let loaded = load(study, target)?;
    let plan = plan(study, &loaded)?;
    let keys = metric_keys(&plan);
    let read = files
        .iter()
        .map(|f| {
            Ok((
                f.display().to_string(),
                shard::read(f, study.about().name, &keys)?,
            ))
        })
        .collect::<Result<Vec<_>, StudyError>>()?;
    let (header, records) = shard::join(read)?;
    let mismatch = |message: String| {
        StudyError::Shard(shard::ShardError {
            file: files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            line: None,
            message,
        })
    };
    if header.scenario != loaded.name {
        return Err(mismatch(format!(
            "the shards flew the scenario `{}`, not `{}`: give `flop merge` the same --scenario and --config as `flop sweep`",
            header.scenario, loaded.name
        )));
    }
    if header.settings != shard::fingerprint(&scenario::settings_text(&loaded.scenario)) {
        return Err(mismatch(
            "the shards flew other settings of the scenario: give `flop merge` the same --config as `flop sweep`".into(),
        ));
    }
    // Each run's draw is this build's: the shards drew the same scenarios.
    for r in &records {
        let (_, draw) = runs::drawn(
            study,
            &loaded,
            RunSeed {
                base: header.seed,
                index: r.index,
            },
        );
        if draw != r.draw {
            return Err(mismatch(format!(
                "run {}'s drawn scenario differs from what this build draws for it (another version of the study?): its draw is {}, expected {draw}",
                r.index, r.draw
            )));
        }
    }
    let mut out = output(study, target, loaded.name)?;
    let cx = context(study, program, &loaded, header.runs, header.seed);
    report::report(&plan, &cx, &records, &mut out)?;
    out.commit()
}

/// `flop tune`.
fn tune<T: Study>(study: &T, target: &Target, iterations: u64) -> Result<(), StudyError> {
    if iterations == 0 || iterations > MAX_ITERATIONS {
        return Err(StudyError::Option {
            option: "--iterations",
            message: format!(
                "{iterations}: the search takes 1 to {MAX_ITERATIONS} iterations (the default is 40)"
            ),
        });
    }
    let loaded = load(study, target)?;
    let plan = study
        .tuning(&loaded.scenario)
        .map_err(|reason| study.refuse("tune", &reason))?;
    let table = match toml::Value::try_from(&loaded.scenario) {
        Ok(toml::Value::Table(t)) => t,
        _ => return Err(StudyError::output("cannot write the scenario as TOML")),
    };
    let start: Vec<f64> = plan
        .knobs
        .iter()
        .map(|k| {
            tune::get(&table, k.key).ok_or_else(|| {
                StudyError::Tune(format!(
                    "the study tunes `{}`, which its scenario has no number at",
                    k.key
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let at = |values: &[f64]| -> Option<T::Scenario> {
        let mut t = table.clone();
        for (k, v) in plan.knobs.iter().zip(values) {
            if !tune::set(&mut t, k.key, *v) {
                return None;
            }
        }
        let s: T::Scenario = toml::Value::Table(t).try_into().ok()?;
        scenario::check_drawn(study, &s).ok().map(|()| s)
    };
    let mut out = output(study, target, loaded.name)?;
    let score = |values: &[f64]| match at(values).map(|s| study.score(&s)) {
        Some(Ok(Some(j))) if j.is_finite() => j,
        _ => tune::FAILED_RUN,
    };
    let result = tune::search(&plan.knobs, &start, score, iterations)?;
    tune::print(study.about().name, &plan, &result);
    let best = at(&result.best.0)
        .ok_or_else(|| StudyError::Tune("the tuned settings do not make a scenario".into()))?;
    let tuned = Loaded {
        scenario: best,
        ..loaded
    };
    out.add("tuned.toml", scenario::print_config(&tuned)?.as_bytes())?;
    out.commit()
}

/// The study named `name` in `studies`.
pub fn find<'a>(studies: &[&'a dyn AnyStudy], name: &str) -> Result<&'a dyn AnyStudy, StudyError> {
    studies
        .iter()
        .copied()
        .find(|s| s.about().name == name)
        .ok_or_else(|| StudyError::UnknownStudy {
            name: name.to_string(),
            known: studies
                .iter()
                .map(|s| s.about().name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}
