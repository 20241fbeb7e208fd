//! The command line of a list of studies: `flop` for the thesis's, the same verbs for
//! a user's own ([`main`]). It parses and dispatches; it knows no study by name.
//!
//! ```text
//! PROGRAM list
//! PROGRAM run MODEL [--scenario NAME] [--config FILE.toml] [--out DIR] [--print-config] [--run K --seed B]
//! PROGRAM compare MODEL [--scenario NAME] [--config FILE.toml] [--out DIR]
//! PROGRAM sweep MODEL [--scenario NAME] [--config FILE.toml] [--runs N] [--seed S] [--shard i/n] [--out DIR]
//! PROGRAM merge MODEL SHARD_FILE… [--scenario NAME] [--config FILE.toml] [--out DIR]
//! PROGRAM tune MODEL [--scenario NAME] [--config FILE.toml] [--iterations 40] [--out DIR]
//! PROGRAM expand MODEL|PLANT
//! PROGRAM expand --file src/my_plant.rs [PLANT]
//! ```

use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::campaign::RunSeed;
use crate::error::StudyError;
use crate::say;
use crate::shard::Shard;
use crate::verbs::{find, AnyStudy, Command, Target};

#[derive(Parser)]
#[command(
    version,
    about = "FLOP controllers: run, compare, sweep, tune, inspect"
)]
struct Cli {
    #[command(subcommand)]
    command: Verb,
}

/// The scenario options every verb takes.
#[derive(Args, Clone)]
struct ScenarioArgs {
    /// The model (see `list`).
    model: String,
    /// A named scenario of the model (see `list`); the default is its first, or the
    /// one a --config file names (`scenario = ".."`).
    #[arg(long)]
    scenario: Option<String>,
    /// A scenario file (TOML) merged key by key over the named scenario.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Where to write the results: DIR/MODEL/SCENARIO.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

impl ScenarioArgs {
    fn target(&self) -> Target {
        Target {
            scenario: self.scenario.clone(),
            config: self.config.clone(),
            out: self.out.clone(),
        }
    }
}

#[derive(Subcommand)]
enum Verb {
    /// The models: thesis section, states and inputs, each scenario and what it offers.
    List,
    /// Fly a scenario under FLOP: a summary, the trajectory as CSV and SVG plots.
    Run {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Print the scenario's settings as TOML (a starting point for --config) and
        /// stop.
        #[arg(long)]
        print_config: bool,
        /// Fly run K of the campaign seeded --seed (as `sweep` drew it), with its files.
        #[arg(long, value_name = "K")]
        run: Option<u64>,
        /// The campaign's seed for --run.
        #[arg(long, default_value_t = 0, requires = "run")]
        seed: u64,
    },
    /// FLOP against the model's baseline on the same scenario: one table, overlaid
    /// plots.
    Compare {
        #[command(flatten)]
        scenario: ScenarioArgs,
    },
    /// A seeded campaign round the scenario, in parallel: the success rate with its
    /// 95 % interval, quantiles, the worst runs and how to replay each, CSV and
    /// histograms.
    Sweep {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Runs (the default is the model's).
        #[arg(long)]
        runs: Option<u64>,
        /// The campaign's seed: run K draws from (seed, K) alone.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Fly only the i-th of n shares (0 ≤ i < n) and write its records to
        /// DIR/MODEL/SCENARIO/sweep_shard_i_of_n.csv for `merge`.
        #[arg(long, value_parser = Shard::parse)]
        shard: Option<Shard>,
    },
    /// Join the shard files of `sweep --shard` into the files and figures of one run
    /// of the whole campaign, bit for bit.
    Merge {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// The shard files, one per share, in any order.
        #[arg(required = true, num_args = 1..)]
        files: Vec<PathBuf>,
    },
    /// Search the model's tunable settings for the lowest score (argmin's
    /// Nelder-Mead) and write the scenario with them as DIR/MODEL/SCENARIO/tuned.toml.
    Tune {
        #[command(flatten)]
        scenario: ScenarioArgs,
        /// Nelder-Mead iterations at most, at least 1.
        #[arg(long, default_value_t = 40)]
        iterations: u64,
    },
    /// A crate of your own: one `plant!`, a closed loop with a plot, a snapshot test of
    /// its generated code, the profiles a control loop needs, and a README.
    New {
        /// The crate's name (lower-case letters, digits, `-`, `_`).
        name: String,
        /// Where to write it [default: ./NAME]; it must be new or empty.
        #[arg(long)]
        dir: Option<PathBuf>,
        /// The flop checkout to depend on by path (the directory holding
        /// flop-runtime) [default: the one this program was built from].
        #[arg(long)]
        flop: Option<PathBuf>,
    },
    /// Print the code `plant!` generates, formatted: for a model's plant (a model's
    /// name, or a plant's), or for the plants of any Rust source file (`--file`).
    Expand {
        /// A model (its first plant) or a plant's name; with --file, the plant to
        /// print (all when omitted).
        name: Option<String>,
        /// A Rust source file holding `plant! { .. }` invocations.
        #[arg(long)]
        file: Option<PathBuf>,
    },
}

/// `list`: each study with its thesis section and its plant's sizes; then, per study,
/// its states, inputs and each scenario with the verbs it offers.
fn list(studies: &[&dyn AnyStudy]) -> Result<(), StudyError> {
    let width = |f: &dyn Fn(&&dyn AnyStudy) -> usize, title: &str| {
        studies
            .iter()
            .map(f)
            .max()
            .unwrap_or(0)
            .max(title.chars().count())
    };
    let wm = width(&|s| s.about().name.chars().count(), "model");
    let wt = width(&|s| s.about().section.chars().count(), "thesis");
    say!(
        "{:<wm$} {:<wt$} {:>6} {:>6}  what",
        "model",
        "thesis",
        "states",
        "inputs"
    );
    for s in studies {
        let about = s.about();
        let (n, m) = about
            .plants
            .first()
            .map_or((0, 0), |p| (p.states.len(), p.inputs.len()));
        say!(
            "{:<wm$} {:<wt$} {n:>6} {m:>6}  {}",
            about.name,
            about.section,
            about.title
        );
    }
    for s in studies {
        let about = s.about();
        say!();
        say!("{} ({}, thesis {})", about.name, about.title, about.section);
        for p in about.plants {
            say!(
                "  plant {}: states {}; inputs {}",
                p.name,
                p.states.join(", "),
                p.inputs.join(", ")
            );
        }
        say!("  scenarios (the first is the default), and the verbs each offers:");
        let wn = about
            .scenarios
            .iter()
            .map(|c| c.name.chars().count())
            .max()
            .unwrap_or(0);
        for c in about.scenarios {
            let offers = s.offers(c.name)?;
            let mut verbs = vec!["run"];
            if offers.compare.is_ok() {
                verbs.push("compare");
            }
            if offers.sweep.is_ok() {
                verbs.push("sweep");
            }
            if offers.tune.is_ok() {
                verbs.push("tune");
            }
            say!("    {:<wn$}  [{}] {}", c.name, verbs.join(" "), c.about);
        }
    }
    Ok(())
}

/// `expand`.
fn expand(
    studies: &[&dyn AnyStudy],
    name: Option<&str>,
    file: Option<&PathBuf>,
) -> Result<(), StudyError> {
    let code = match (file, name) {
        (Some(path), name) => {
            let source = std::fs::read_to_string(path)
                .map_err(|e| StudyError::Expand(format!("{}: {e}", path.display())))?;
            crate::expand::expand_source(&source, name)
                .map_err(|e| StudyError::Expand(format!("{}: {e}", path.display())))?
        }
        (None, Some(name)) => {
            // A study's first plant, or any study's plant of that name.
            let plant = match find(studies, name) {
                Ok(study) => study.about().plants.first().copied(),
                Err(_) => studies
                    .iter()
                    .flat_map(|s| s.about().plants.iter())
                    .find(|p| p.name.eq_ignore_ascii_case(name))
                    .copied(),
            };
            let Some(plant) = plant else {
                let plants: Vec<&str> = studies
                    .iter()
                    .flat_map(|s| s.about().plants.iter().map(|p| p.name))
                    .collect();
                let models: Vec<&str> = studies.iter().map(|s| s.about().name).collect();
                return Err(StudyError::Expand(format!(
                    "no model or plant `{name}`; the models are: {}; the plants: {}",
                    models.join(", "),
                    plants.join(", ")
                )));
            };
            crate::expand::expand_source(plant.source, Some(plant.name))
                .map_err(StudyError::Expand)?
        }
        (None, None) => {
            return Err(StudyError::Expand(
                "`expand` takes a model or plant (`list`) or `--file PATH [PLANT]`".into(),
            ))
        }
    };
    // A closed pipe (`expand … | head`) ends the output quietly.
    crate::output::print_text(&code);
    Ok(())
}

/// `new`: writes the crate and says what to do next.
fn new_crate(name: &str, dir: Option<PathBuf>, flop: Option<PathBuf>) -> Result<(), StudyError> {
    let dir = dir.unwrap_or_else(|| PathBuf::from(name));
    let flop = flop.unwrap_or_else(crate::new_crate::default_flop);
    let written =
        crate::new_crate::create(name, &dir, &flop).map_err(|e| StudyError::New(e.to_string()))?;
    say!("wrote the crate `{name}` in {}:", dir.display());
    for file in &written {
        say!("  {}", file.display());
    }
    say!(
        "then: cd {} && cargo run --release && cargo test",
        dir.display()
    );
    Ok(())
}

/// Carries out the command line `args` (without the program's name) over `studies`.
/// Errors of the arguments themselves (clap's, with `--help` and `--version`) come
/// back as `Err(clap::Error)`, for the caller to print and exit with.
pub fn execute<I, T>(
    program: &str,
    studies: &[&dyn AnyStudy],
    args: I,
) -> Result<Result<(), StudyError>, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let args = std::iter::once(OsString::from(program)).chain(args.into_iter().map(Into::into));
    let cli = Cli::try_parse_from(args)?;
    let study = |a: &ScenarioArgs| find(studies, &a.model);
    Ok(match cli.command {
        Verb::List => list(studies),
        Verb::Expand { name, file } => expand(studies, name.as_deref(), file.as_ref()),
        Verb::New { name, dir, flop } => new_crate(&name, dir, flop),
        Verb::Run {
            scenario,
            print_config,
            run,
            seed,
        } => study(&scenario).and_then(|s| {
            s.execute(
                program,
                &Command::Run {
                    target: scenario.target(),
                    print_config,
                    replay: run.map(|index| RunSeed { base: seed, index }),
                },
            )
        }),
        Verb::Compare { scenario } => study(&scenario).and_then(|s| {
            s.execute(
                program,
                &Command::Compare {
                    target: scenario.target(),
                },
            )
        }),
        Verb::Sweep {
            scenario,
            runs,
            seed,
            shard,
        } => study(&scenario).and_then(|s| {
            s.execute(
                program,
                &Command::Sweep {
                    target: scenario.target(),
                    runs,
                    seed,
                    shard,
                },
            )
        }),
        Verb::Merge { scenario, files } => study(&scenario).and_then(|s| {
            s.execute(
                program,
                &Command::Merge {
                    target: scenario.target(),
                    files,
                },
            )
        }),
        Verb::Tune {
            scenario,
            iterations,
        } => study(&scenario).and_then(|s| {
            s.execute(
                program,
                &Command::Tune {
                    target: scenario.target(),
                    iterations,
                },
            )
        }),
    })
}

/// Everything is printed with [`say!`], which treats a closed stdout as the quiet end
/// of the printed output (the files are still written, and the program ends with
/// success). Should a `println!` remain, it panics when stdout is closed: end quietly
/// then too, as Unix tools do, and keep every other panic's report.
fn quiet_on_closed_stdout() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied());
        if message.is_some_and(|m| m.starts_with("failed printing to stdout")) {
            std::process::exit(141); // 128 + SIGPIPE, what a shell reports
        }
        default(info);
    }));
}

/// The whole program: parses the process's arguments, carries out the command over
/// `studies`, prints an error (never panicking, even on a full stderr) and returns
/// the exit code. A user's own `main`:
///
/// ```no_run
/// # struct MyStudy;
/// # fn studies() -> Vec<&'static dyn flop_studies::AnyStudy> { Vec::new() }
/// fn main() -> std::process::ExitCode {
///     flop_studies::main("my-plant", &studies())
/// }
/// ```
pub fn main(program: &str, studies: &[&dyn AnyStudy]) -> ExitCode {
    quiet_on_closed_stdout();
    let result = match execute(program, studies, std::env::args_os().skip(1)) {
        Err(e) => {
            // clap's own output: --help and --version on stdout, errors on stderr.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
        Ok(result) => result,
    };
    // A failure to print (other than a closed stdout) did not stop the run or its
    // files: it is reported now.
    let result = result.and_then(|()| {
        crate::output::stdout_error().map_or(Ok(()), |e| Err(StudyError::Output(e)))
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::FAILURE
        }
    }
}
