//! `flop`: list the models, run a scenario, compare FLOP with LQR, sweep initial
//! states, print the code the macro generates.
//!
//! ```text
//! flop list
//! flop run scalar [--config FILE.toml] [--out DIR] [--print-config]
//! flop compare scalar [--config FILE.toml] [--out DIR]
//! flop sweep scalar [--runs 1000] [--seed 0] [--config FILE.toml] [--out DIR]
//! flop expand cartpole
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use flop_runtime::Plant;
use models::config::Scenario;
use models::scalar::ScalarTanh;
use models::scalar_cli;

#[derive(Parser)]
#[command(
    name = "flop",
    version,
    about = "FLOP controllers for the thesis's plants: run, inspect, compare"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The models, their states, inputs, thesis section and scenarios.
    List,
    /// Simulate a model's scenario under FLOP: a summary, the trajectory as CSV, and SVG
    /// plots of the states and inputs.
    Run {
        /// The model (see `flop list`).
        model: String,
        /// A scenario file (TOML) overriding the built-in defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Where to write the results.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Print the scenario's settings as TOML (a starting point for --config) and stop.
        #[arg(long)]
        print_config: bool,
    },
    /// FLOP against LQR on the same scenario: one table, overlay plots.
    Compare {
        /// The model (see `flop list`).
        model: String,
        /// A scenario file (TOML) overriding the built-in defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Where to write the results.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// A Monte Carlo campaign over random initial states, in parallel: statistics and
    /// a histogram of J.
    Sweep {
        /// The model (see `flop list`).
        model: String,
        /// Number of runs.
        #[arg(long, default_value_t = 1000)]
        runs: usize,
        /// Seed of the initial-state generator.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A scenario file (TOML) overriding the built-in defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Where to write the results.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Print the code `plant!` generates for a model, formatted.
    Expand {
        /// The model (see `flop list`).
        model: String,
    },
}

/// What `flop` knows of a model.
struct ModelInfo {
    name: &'static str,
    section: &'static str,
    states: &'static [&'static str],
    inputs: &'static [&'static str],
    scenarios: &'static str,
    source: &'static str,
}

const MODELS: &[ModelInfo] = &[
    ModelInfo {
        name: "scalar",
        section: "§2.5",
        states: &ScalarTanh::STATE_NAMES,
        inputs: &ScalarTanh::INPUT_NAMES,
        scenarios: "default: x0 = -1 to x_T = 1, FLOP with g0 of eq 45",
        source: include_str!("../scalar.rs"),
    },
    ModelInfo {
        name: "cartpole",
        section: "§2.8",
        states: &models::cartpole::CartPole::STATE_NAMES,
        inputs: &models::cartpole::CartPole::INPUT_NAMES,
        scenarios: "none yet (the swing-up study is open work); `flop expand cartpole` works",
        source: include_str!("../cartpole.rs"),
    },
];

fn find(model: &str) -> Result<&'static ModelInfo, String> {
    MODELS.iter().find(|m| m.name == model).ok_or_else(|| {
        let names: Vec<&str> = MODELS.iter().map(|m| m.name).collect();
        format!(
            "unknown model `{model}`; the models are: {}",
            names.join(", ")
        )
    })
}

fn list() {
    println!(
        "{:<10} {:<7} {:<28} {:<10} scenarios",
        "model", "thesis", "states", "inputs"
    );
    for m in MODELS {
        println!(
            "{:<10} {:<7} {:<28} {:<10} {}",
            m.name,
            m.section,
            m.states.join(", "),
            m.inputs.join(", "),
            m.scenarios
        );
    }
}

fn expand(model: &str) -> Result<(), String> {
    let m = find(model)?;
    let file = syn::parse_file(m.source).map_err(|e| e.to_string())?;
    for item in file.items {
        if let syn::Item::Macro(mac) = item {
            if mac.mac.path.is_ident("plant") {
                let out = flop_engine::expand(mac.mac.tokens);
                let code: syn::File = syn::parse2(out).map_err(|e| e.to_string())?;
                print!("{}", prettyplease::unparse(&code));
            }
        }
    }
    Ok(())
}

/// What to do with a scenario.
enum Action {
    Run,
    Compare,
    Sweep { runs: usize, seed: u64 },
}

/// Loads the scenario (defaults, then the file, checked whole before anything is
/// written) and carries out `action`.
fn scenario(
    model: &str,
    config: Option<PathBuf>,
    out: PathBuf,
    print_config: bool,
    action: Action,
) -> Result<(), String> {
    let m = find(model)?;
    if m.name != "scalar" {
        return Err(format!("`{}` has no scenario yet: {}", m.name, m.scenarios));
    }
    let defaults = scalar_cli::defaults();
    let scenario: Scenario = match &config {
        None => defaults,
        Some(path) => {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            defaults
                .with_file(
                    &text,
                    &path.display().to_string(),
                    m.states.len(),
                    m.inputs.len(),
                )
                .map_err(|e| e.to_string())?
        }
    };
    if print_config {
        print!("{}", scenario.to_toml()?);
        return Ok(());
    }
    match action {
        Action::Run => scalar_cli::run(&scenario, &out),
        Action::Compare => scalar_cli::compare(&scenario, &out),
        Action::Sweep { runs, seed } => scalar_cli::sweep(&scenario, runs, seed, &out),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::List => {
            list();
            Ok(())
        }
        Command::Run {
            model,
            config,
            out,
            print_config,
        } => scenario(&model, config, out, print_config, Action::Run),
        Command::Compare { model, config, out } => {
            scenario(&model, config, out, false, Action::Compare)
        }
        Command::Sweep {
            model,
            runs,
            seed,
            config,
            out,
        } => scenario(&model, config, out, false, Action::Sweep { runs, seed }),
        Command::Expand { model } => expand(&model),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
