//! The cart-pole swing-up study of thesis §2.8: the four cases under FLOP, FLOP against
//! the energy method from θ0 = π and 3π/4 and against NMPC from θ0 = π, and the
//! 1,000-run campaigns of FLOP and the energy method; prints
//! the tables of `docs/models/cartpole.md` and writes its plots and CSV files.
//!
//! Usage: `cartpole [--out DIR] [--runs N]` (defaults `out/cartpole`, 1000; `--help` says more).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use models::say;

use flop_runtime::Trajectory;
use flop_studies::report::{report, Context};
use flop_studies::{runs, scenario, Output, Study};
use models::cartpole::{Case, Law, Run};
use models::studies::cartpole::{stage_plots, table_header, table_row, CartPoleStudy, Controller};

/// Writes the plots of `runs` into `dir` ([`stage_plots`]).
fn plots(
    dir: &Path,
    prefix: &str,
    title: &str,
    runs: &[(&str, &Trajectory<4, 1>)],
) -> Result<(), String> {
    let mut out = Output::new(dir.to_path_buf()).map_err(|e| e.to_string())?;
    stage_plots(&mut out, prefix, title, runs).map_err(|e| e.to_string())?;
    out.commit().map_err(|e| e.to_string())
}

/// The campaign of `controller` round case 1, seed 0, into `dir/NAME_campaign/`: its
/// figures printed, its CSV and histograms, and the scenario file the replay commands
/// name.
fn campaign_of(dir: &Path, controller: Controller, name: &str, runs: u64) -> Result<(), String> {
    let e = |e: flop_studies::StudyError| e.to_string();
    let study = CartPoleStudy;
    let mut loaded = scenario::load(&study, Some("hanging"), None).map_err(e)?;
    loaded.scenario.controller = controller;
    let sub = dir.join(format!("{name}_campaign"));
    let config = sub.join(format!("{name}.toml"));
    loaded.config = Some(config.display().to_string());
    let plan = study.campaign(&loaded.scenario)?;
    let mut out = Output::new(sub).map_err(e)?;
    out.add(
        &format!("{name}.toml"),
        scenario::print_config(&loaded).map_err(e)?.as_bytes(),
    )
    .map_err(e)?;
    let start = std::time::Instant::now();
    let records = runs::fly(&study, &loaded, &plan, 0, 0..runs);
    let cx = Context {
        program: "flop",
        study: "cartpole",
        scenario: loaded.name,
        config: loaded.config.as_deref(),
        runs,
        seed: 0,
    };
    report(&plan, &cx, &records, &mut out).map_err(e)?;
    say!("{:.1} s wall clock", start.elapsed().as_secs_f64());
    out.commit().map_err(e)
}

/// The cart-pole study's command line.
#[derive(Parser)]
#[command(
    name = "cartpole",
    version,
    about = "The cart-pole swing-up study of thesis §2.8",
    long_about = "The cart-pole swing-up study of thesis §2.8: the four cases under FLOP, \
FLOP against the energy method from θ0 = π and 3π/4 and against NMPC from θ0 = π, and the \
seeded campaigns of FLOP and the energy method. Prints the tables of \
docs/models/cartpole.md and writes its plots and CSV files into DIR."
)]
struct Args {
    /// Where to write the plots and CSV files.
    #[arg(long = "out", value_name = "DIR", default_value = "out/cartpole")]
    dir: PathBuf,
    /// Runs per campaign, at least 1.
    #[arg(long, default_value_t = 1000, value_parser = at_least_one)]
    runs: u64,
}

/// `--runs`: a whole number of at least 1.
fn at_least_one(text: &str) -> Result<u64, String> {
    match text.parse::<u64>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("`{text}`: give a whole number of runs, at least 1")),
    }
}

fn args() -> Result<Args, String> {
    Ok(Args::parse())
}

fn study() -> Result<(), String> {
    let a = args()?;
    std::fs::create_dir_all(&a.dir).map_err(|e| format!("{}: {e}", a.dir.display()))?;
    let sim = |run: &Run| run.figures().map_err(|e| e.to_string());

    say!("FLOP, the thesis's cases (τ = 0.1 s, |u| ≤ 5 N)");
    say!("{}", table_header());
    let mut case_runs = Vec::new();
    for (name, case) in [
        ("case 1: hanging", Case::Hanging),
        ("case 2: θ0 = π/2", Case::Horizontal),
        ("case 3: ±10 % parameters", Case::Perturbed(1)),
        ("case 4: impulse at 15 s", Case::Impulse),
    ] {
        let (traj, f) = sim(&Run::case(Law::Flop, case))?;
        say!("{}", table_row(name, &f, &traj));
        case_runs.push((name, traj));
    }
    let p = Run::case(Law::Flop, Case::Perturbed(1)).truth;
    say!(
        "case 3's true plant: M = {:.4} kg, m = {:.4} kg, l = {:.4} m",
        p.m_cart,
        p.m_pole,
        p.l
    );
    let labelled: Vec<_> = case_runs.iter().map(|(n, t)| (*n, t)).collect();
    plots(
        &a.dir,
        "cases_",
        "cart-pole swing-up under FLOP: the thesis's cases",
        &labelled,
    )?;

    for (tag, theta0, title) in [
        ("pi", std::f64::consts::PI, "θ0 = π"),
        ("3pi4", 0.75 * std::f64::consts::PI, "θ0 = 3π/4"),
    ] {
        say!("\nFLOP (τ = 0.1 s) against energy + LQR catch (τ = 0.01 s), {title}, |u| ≤ 5 N");
        say!("{}", table_header());
        let (tf, ff) = sim(&Run::from_angle(Law::Flop, theta0))?;
        let (te, fe) = sim(&Run::from_angle(Law::Energy, theta0))?;
        say!("{}", table_row("FLOP (eq 97)", &ff, &tf));
        say!("{}", table_row("energy + LQR (eq 98)", &fe, &te));
        plots(
            &a.dir,
            &format!("compare_{tag}_"),
            &format!("cart-pole, {title}: FLOP against the energy method"),
            &[("FLOP", &tf), ("energy + LQR", &te)],
        )?;
    }

    say!(
        "\nFLOP against NMPC (1 s of {} intervals, ≤ 50 L-BFGS iterations per step), θ0 = π; both τ = 0.1 s, |u| ≤ 5 N",
        models::cartpole::NMPC_INTERVALS
    );
    say!("{}", table_header());
    let timed = |law| {
        let start = std::time::Instant::now();
        let out = sim(&Run::case(law, Case::Hanging));
        (out, start.elapsed().as_secs_f64())
    };
    let ((tf, ff), flop_wall) = match timed(Law::Flop) {
        (Ok(r), w) => (r, w),
        (Err(e), _) => return Err(e),
    };
    let ((tn, fn_), nmpc_wall) = match timed(Law::Nmpc) {
        (Ok(r), w) => (r, w),
        (Err(e), _) => return Err(e),
    };
    say!("{}", table_row("FLOP (eq 97)", &ff, &tf));
    say!("{}", table_row("NMPC", &fn_, &tn));
    say!(
        "wall clock of the 30 s runs (RK4 at 1 ms included): FLOP {:.3} s, NMPC {:.1} s (per control step {:.2} ms)",
        flop_wall,
        nmpc_wall,
        1e3 * nmpc_wall / (models::cartpole::HORIZON / models::cartpole::CONTROL_PERIOD)
    );
    plots(
        &a.dir,
        "compare_nmpc_",
        "cart-pole, θ0 = π: FLOP against NMPC",
        &[("FLOP", &tf), ("NMPC", &tn)],
    )?;

    for (controller, name) in [(Controller::Flop, "flop"), (Controller::Energy, "energy")] {
        say!();
        campaign_of(&a.dir, controller, name, a.runs)?;
    }
    Ok(())
}

fn main() -> ExitCode {
    // A failure to print (other than a closed stdout) did not stop the study or its
    // files: it is reported now.
    let result = study().and_then(|()| flop_studies::output::stdout_error().map_or(Ok(()), Err));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::FAILURE
        }
    }
}
