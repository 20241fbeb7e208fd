//! `flop`: list the models, run a scenario, print the code the macro generates.
//!
//! ```text
//! flop list
//! flop run scalar [--config FILE.toml] [--out DIR] [--print-config]
//! flop expand cartpole
//! ```

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use flop_runtime::{
    simulate_with, FlopController, Perturbations, Plant, SMatrix, SVector, SensorNoise, SimConfig,
};
use models::config::Scenario;
use models::plot::{line_chart, Series};
use models::scalar::{self, ScalarTanh};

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

/// The scalar scenario's built-in defaults.
fn scalar_defaults() -> Scenario {
    let cost = ScalarTanh::default_cost();
    Scenario {
        initial_state: vec![scalar::X0],
        target: vec![cost.target[0]],
        horizon: scalar::HORIZON,
        step: scalar::STEP,
        control_period: scalar::STEP,
        u_min: vec![f64::NEG_INFINITY],
        u_max: vec![f64::INFINITY],
        q: vec![cost.q[(0, 0)]],
        r: vec![cost.r[(0, 0)]],
        dtau: -1.0 / scalar::g0(),
        noise_std: vec![0.0],
        seed: 0,
    }
}

fn run_scalar(s: &Scenario, out: &std::path::Path) -> Result<(), String> {
    let plant = ScalarTanh::default();
    let mut cost = ScalarTanh::default_cost();
    cost.target = SVector::from([s.target[0]]);
    cost.q = SMatrix::from([[s.q[0]]]);
    cost.r = SMatrix::from([[s.r[0]]]);
    cost.dtau = s.dtau;
    let mut flop = FlopController::new(plant, cost).map_err(|e| e.to_string())?;
    let u_t = *flop.target_input();
    let config = SimConfig {
        control_period: s.control_period,
        u_min: SVector::from([s.u_min[0]]),
        u_max: SVector::from([s.u_max[0]]),
        ..SimConfig::new(s.horizon, s.step)
    };
    let extras = Perturbations {
        noise: (s.noise_std[0] > 0.0).then(|| SensorNoise {
            std_dev: SVector::from([s.noise_std[0]]),
            seed: s.seed,
        }),
        ..Perturbations::default()
    };
    let traj = simulate_with(
        &plant,
        &mut flop,
        SVector::from([s.initial_state[0]]),
        &cost,
        &u_t,
        &config,
        &extras,
    )
    .map_err(|e| e.to_string())?;
    let band = scalar::SETTLING_FRACTION * (s.initial_state[0] - s.target[0]).abs();
    let settle = traj.settling_time(&cost.target, band);
    println!(
        "scalar (thesis §2.5): x0 = {}, x_T = {}, dtau = {:.6}, horizon {} s",
        s.initial_state[0], s.target[0], s.dtau, s.horizon
    );
    println!("{:>10} {:>12} {:>10}", "J(T)", "settle [s]", "peak |u|");
    println!(
        "{:>10.5} {:>12} {:>10.4}",
        traj.final_cost(),
        settle.map_or("never".to_string(), |t| format!("{t:.3}")),
        traj.peak_input()[0]
    );
    let dir = out.join("scalar");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join("run.csv");
    let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    traj.write_csv(
        std::io::BufWriter::new(file),
        &ScalarTanh::STATE_NAMES,
        &ScalarTanh::INPUT_NAMES,
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    for (file, title, pick) in [
        ("states.svg", "scalar: state", 0usize),
        ("inputs.svg", "scalar: input", 1),
    ] {
        let points = traj
            .t
            .iter()
            .zip(traj.x.iter().zip(&traj.u))
            .map(|(&t, (x, u))| (t, if pick == 0 { x[0] } else { u[0] }))
            .collect();
        let label = if pick == 0 { "x" } else { "u" };
        let path = dir.join(file);
        line_chart(&path, title, "t [s]", label, &[Series { label, points }])?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn run(
    model: &str,
    config: Option<PathBuf>,
    out: PathBuf,
    print_config: bool,
) -> Result<(), String> {
    let m = find(model)?;
    if m.name != "scalar" {
        return Err(format!("`{}` has no scenario yet: {}", m.name, m.scenarios));
    }
    let defaults = scalar_defaults();
    // Read and check the whole file before anything is written.
    let scenario = match &config {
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
        print!("{}", scenario.to_toml());
        return Ok(());
    }
    run_scalar(&scenario, &out)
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
        } => run(&model, config, out, print_config),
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
