//! The scalar plant of thesis §2.5 under FLOP with g0 (eq 45), FLOP with the best Δτ of a
//! sweep, and LQR linearised at the target: a table of J(T), settling time and peak
//! |u|, and the trajectories as CSV.
//!
//! Usage: `scalar [--out DIR]` (default `out/scalar`; `--help` says more).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use models::say;

use flop_studies::output::write_trajectory;
use models::scalar::{self, ScalarTanh, Summary};

/// The scalar study's command line.
#[derive(Parser)]
#[command(
    name = "scalar",
    version,
    about = "The scalar plant of thesis §2.5: FLOP with g0, FLOP at the best Δτ, and LQR",
    long_about = "The scalar plant of thesis §2.5 (ẋ = x tanh x + u): FLOP with g0 (eq 45), \
FLOP at the best Δτ of a sweep, and LQR linearised at the target. Prints the table of \
docs/models/scalar.md (J(T), settling time and peak |u| of each) and the pointwise \
check J_FLOP(t) < J_LQR(t), and writes each trajectory as CSV and the plots of the page \
(the cost against Δτ among them) into DIR."
)]
struct Args {
    /// Where to write the CSV files and plots.
    #[arg(long, value_name = "DIR", default_value = "out/scalar")]
    out: PathBuf,
}

fn out_dir() -> Result<PathBuf, String> {
    Ok(Args::parse().out)
}

fn row(name: &str, dtau: Option<f64>, s: &Summary) {
    let dtau = dtau.map_or("-".to_string(), |d| format!("{d:.4}"));
    let settle = s
        .settling_time
        .map_or("never".to_string(), |t| format!("{t:.3}"));
    say!(
        "{name:<18} {dtau:>8} {:>10.5} {settle:>10} {:>10.4}",
        s.final_cost,
        s.peak_input
    );
}

fn run() -> Result<(), String> {
    let dir = out_dir()?;
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (a, b) = scalar::linearisation();
    let g0 = scalar::g0();
    let k = scalar::lqr_gain().map_err(|e| e.to_string())?;
    say!(
        "Scalar plant of thesis §2.5: dx/dt = x tanh(x) + u, x_T = 1, x0 = {}, q = 1, r = 0.1",
        scalar::X0
    );
    say!("linearised at x_T: a = {a:.6}, b = {b}; g0 (eq 45) = {g0:.6}, dtau = -1/g0 = {:.6}; LQR gain k = {k:.6}", -1.0 / g0);
    say!(
        "horizon {} s, step {} s (RK4, control every step); settling band 2 % of |x0 - x_T|\n",
        scalar::HORIZON,
        scalar::STEP
    );

    let flop_g0 = scalar::run_flop(-1.0 / g0).map_err(|e| e.to_string())?;
    let lqr = scalar::run_lqr().map_err(|e| e.to_string())?;
    let sweep = scalar::sweep().ok_or("no dtau of the sweep settles")?;
    let flop_best = scalar::run_flop(sweep.best_dtau).map_err(|e| e.to_string())?;

    say!(
        "{:<18} {:>8} {:>10} {:>10} {:>10}",
        "controller",
        "dtau",
        "J(T)",
        "settle [s]",
        "peak |u|"
    );
    row(
        "FLOP g0 (eq 45)",
        Some(-1.0 / g0),
        &scalar::summary(&flop_g0),
    );
    row("FLOP best dtau", Some(sweep.best_dtau), &sweep.best);
    row("LQR", None, &scalar::summary(&lqr));
    let grid = scalar::sweep_grid();
    let settled: Vec<f64> = grid
        .iter()
        .copied()
        .filter(|d| !sweep.failed.contains(d) && !sweep.unsettled.contains(d))
        .collect();
    let (lo, hi) = (
        settled.first().copied().unwrap_or(f64::NAN),
        settled.last().copied().unwrap_or(f64::NAN),
    );
    say!(
        "\nsweep: {} dtau values log-spaced in [0.01, 2] s; runs settle for dtau in [{lo:.3}, {hi:.3}]. \
         Below, the gain is too weak to settle in {} s; above, Phi(x) - 1/dtau passes through 0 on the path \
         ({} runs stopped as singular, the others jumped past it with huge inputs).",
        grid.len(),
        scalar::HORIZON,
        sweep.failed.len()
    );
    for (name, traj) in [
        ("flop_g0", &flop_g0),
        ("flop_best", &flop_best),
        ("lqr", &lqr),
    ] {
        write_trajectory::<ScalarTanh, 1, 1>(&dir, &format!("{name}.csv"), traj)?;
    }
    let best_label = format!("FLOP, best dtau = {:.3}", sweep.best_dtau);
    let runs = [
        ("FLOP, g0 of eq 45", &flop_g0),
        (best_label.as_str(), &flop_best),
        ("LQR at x_T", &lqr),
    ];
    let mut out = flop_studies::Output::new(dir.clone()).map_err(|e| e.to_string())?;
    models::studies::scalar::stage_plots(&mut out, "", &runs).map_err(|e| e.to_string())?;
    out.commit().map_err(|e| e.to_string())?;
    cost_against_dtau(&dir, &sweep, -1.0 / g0, scalar::summary(&lqr).final_cost)?;
    Ok(())
}

/// The thesis's Fig 6: J(T) against Δτ over the runs of the sweep that settle, with LQR's
/// J(T) and the Δτ of g0 (eq 45) marked; the points as CSV beside it.
fn cost_against_dtau(
    dir: &std::path::Path,
    sweep: &scalar::Sweep,
    dtau_g0: f64,
    lqr_cost: f64,
) -> Result<(), String> {
    use flop_studies::plot::{line_chart, Series};
    let (lo, hi) = sweep
        .costs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, j)| {
            (lo.min(*j), hi.max(*j))
        });
    let (first, last) = (sweep.costs[0].0, sweep.costs[sweep.costs.len() - 1].0);
    let g0_label = format!("Δτ of g0 (eq 45) = {dtau_g0:.4}");
    let best_label = format!(
        "best Δτ = {:.4}, J = {:.5}",
        sweep.best_dtau, sweep.best.final_cost
    );
    let series = [
        Series {
            label: "FLOP J(T)",
            points: sweep.costs.clone(),
        },
        Series {
            label: "LQR J(T)",
            points: vec![(first, lqr_cost), (last, lqr_cost)],
        },
        Series {
            label: &g0_label,
            points: vec![(dtau_g0, lo), (dtau_g0, hi)],
        },
        Series {
            label: &best_label,
            points: vec![(sweep.best_dtau, lo), (sweep.best_dtau, hi)],
        },
    ];
    let path = dir.join("cost_vs_dtau.svg");
    line_chart(
        &path,
        "scalar plant (thesis Fig 6): J(T) against Δτ, the runs that settle",
        "Δτ [s]",
        "J(T)",
        &series,
    )?;
    say!("wrote {}", path.display());
    let csv: String = std::iter::once("dtau,J\n".to_string())
        .chain(sweep.costs.iter().map(|(d, j)| format!("{d},{j}\n")))
        .collect();
    let csv_path = dir.join("cost_vs_dtau.csv");
    std::fs::write(&csv_path, csv).map_err(|e| format!("{}: {e}", csv_path.display()))?;
    Ok(())
}

fn main() -> ExitCode {
    // A failure to print (other than a closed stdout) did not stop the study or its
    // files: it is reported now.
    let result = run().and_then(|()| flop_studies::output::stdout_error().map_or(Ok(()), Err));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {e}\n"));
            ExitCode::FAILURE
        }
    }
}
