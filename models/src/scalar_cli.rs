//! The scalar plant's scenarios as the `flop` command line runs them: one run, FLOP
//! against LQR, and a Monte Carlo sweep over initial states.

use std::path::Path;

use flop_runtime::{
    lqr_design, simulate_with, Controller, CostSpec, FlopController, FlopError, Perturbations,
    Plant, SMatrix, SVector, SensorNoise, SimConfig, Trajectory,
};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::config::Scenario;
use crate::output::write_trajectory;
use crate::plot::{histogram, line_chart, Series};
use crate::scalar::{self, ScalarTanh};

/// The scalar scenario's built-in defaults.
pub fn defaults() -> Scenario {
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

fn cost_of(s: &Scenario) -> CostSpec<1, 1> {
    let mut cost = ScalarTanh::default_cost();
    cost.target = SVector::from([s.target[0]]);
    cost.q = SMatrix::from([[s.q[0]]]);
    cost.r = SMatrix::from([[s.r[0]]]);
    cost.dtau = s.dtau;
    cost
}

/// Which controller a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// FLOP (eq 84) with the scenario's Δτ.
    Flop,
    /// LQR linearised at the target.
    Lqr,
}

/// Simulates the scenario from `x0` under `law`.
pub fn simulate(s: &Scenario, x0: f64, law: Law) -> Result<Trajectory<1, 1>, String> {
    let plant = ScalarTanh::default();
    let cost = cost_of(s);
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
    let mut flop = FlopController::new(plant, cost).map_err(|e| e.to_string())?;
    let u_t = *flop.target_input();
    let mut lqr;
    let mut controller: &mut dyn Controller<1, 1, Error = FlopError> = match law {
        Law::Flop => &mut flop,
        Law::Lqr => {
            lqr = lqr_design(&plant, &cost)
                .map_err(|e| e.to_string())?
                .controller;
            &mut lqr
        }
    };
    simulate_with(
        &plant,
        &mut controller,
        SVector::from([x0]),
        &cost,
        &u_t,
        &config,
        &extras,
    )
    .map_err(|e| e.to_string())
}

/// J(T), settling time (2 % of |x0 − x_T|, `None` if never) and peak |u| of a run.
pub type Figures = (f64, Option<f64>, f64);

/// The [`Figures`] of a run from `x0`.
pub fn figures(s: &Scenario, x0: f64, traj: &Trajectory<1, 1>) -> Figures {
    let band = scalar::SETTLING_FRACTION * (x0 - s.target[0]).abs();
    (
        traj.final_cost(),
        traj.settling_time(&SVector::from([s.target[0]]), band),
        traj.peak_input()[0],
    )
}

fn settle_text(t: Option<f64>) -> String {
    t.map_or("never".to_string(), |t| format!("{t:.3}"))
}

/// Plots x(t) and u(t) of `runs` into `dir/{prefix}x.svg` and `dir/{prefix}u.svg`.
pub fn plots(dir: &Path, prefix: &str, runs: &[(&str, &Trajectory<1, 1>)]) -> Result<(), String> {
    for (axis, pick) in [("x", 0usize), ("u", 1)] {
        let series: Vec<Series> = runs
            .iter()
            .map(|(label, t)| Series {
                label,
                points: t
                    .t
                    .iter()
                    .zip(t.x.iter().zip(&t.u))
                    .map(|(&time, (x, u))| (time, if pick == 0 { x[0] } else { u[0] }))
                    .collect(),
            })
            .collect();
        let path = dir.join(format!("{prefix}{axis}.svg"));
        line_chart(
            &path,
            &format!("scalar plant (thesis §2.5): {axis}(t)"),
            "t [s]",
            axis,
            &series,
        )?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn out_dir(out: &Path) -> Result<std::path::PathBuf, String> {
    let dir = out.join("scalar");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    Ok(dir)
}

/// `flop run scalar`: one FLOP run.
pub fn run(s: &Scenario, out: &Path) -> Result<(), String> {
    let x0 = s.initial_state[0];
    let traj = simulate(s, x0, Law::Flop)?;
    let (j, settle, peak) = figures(s, x0, &traj);
    println!(
        "scalar (thesis §2.5): x0 = {x0}, x_T = {}, dtau = {:.6}, horizon {} s",
        s.target[0], s.dtau, s.horizon
    );
    println!("{:>10} {:>12} {:>10}", "J(T)", "settle [s]", "peak |u|");
    println!("{j:>10.5} {:>12} {peak:>10.4}", settle_text(settle));
    let dir = out_dir(out)?;
    write_trajectory::<ScalarTanh, 1, 1>(&dir, "run.csv", &traj)?;
    plots(&dir, "run_", &[("FLOP", &traj)])
}

/// `flop compare scalar`: FLOP against LQR on the same scenario.
pub fn compare(s: &Scenario, out: &Path) -> Result<(), String> {
    let x0 = s.initial_state[0];
    let flop = simulate(s, x0, Law::Flop)?;
    let lqr = simulate(s, x0, Law::Lqr)?;
    println!(
        "scalar (thesis §2.5): x0 = {x0}, x_T = {}, horizon {} s",
        s.target[0], s.horizon
    );
    println!(
        "{:<22} {:>10} {:>12} {:>10}",
        "controller", "J(T)", "settle [s]", "peak |u|"
    );
    for (name, t) in [
        (format!("FLOP dtau = {:.4}", s.dtau), &flop),
        ("LQR at x_T".to_string(), &lqr),
    ] {
        let (j, settle, peak) = figures(s, x0, t);
        println!(
            "{name:<22} {j:>10.5} {:>12} {peak:>10.4}",
            settle_text(settle)
        );
    }
    let dir = out_dir(out)?;
    write_trajectory::<ScalarTanh, 1, 1>(&dir, "compare_flop.csv", &flop)?;
    write_trajectory::<ScalarTanh, 1, 1>(&dir, "compare_lqr.csv", &lqr)?;
    plots(&dir, "compare_", &[("FLOP", &flop), ("LQR", &lqr)])
}

/// The range of initial states of the sweep.
pub const SWEEP_X0: (f64, f64) = (-2.5, 0.5);

/// `flop sweep scalar --runs N --seed S`: FLOP from N initial states drawn uniformly in
/// [−2.5, 0.5] (seeded), in parallel; summary statistics and a histogram of J.
pub fn sweep(s: &Scenario, runs: usize, seed: u64, out: &Path) -> Result<(), String> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let starts: Vec<f64> = (0..runs)
        .map(|_| rng.gen_range(SWEEP_X0.0..=SWEEP_X0.1))
        .collect();
    let bar = indicatif::ProgressBar::new(runs as u64);
    let results: Vec<(f64, Result<Figures, String>)> = starts
        .par_iter()
        .map(|&x0| {
            let r = simulate(s, x0, Law::Flop).map(|t| figures(s, x0, &t));
            bar.inc(1);
            (x0, r)
        })
        .collect();
    bar.finish_and_clear();
    let ok: Vec<(f64, f64, Option<f64>, f64)> = results
        .iter()
        .filter_map(|(x0, r)| r.as_ref().ok().map(|&(j, t, p)| (*x0, j, t, p)))
        .collect();
    let settled: Vec<f64> = ok.iter().filter_map(|r| r.2).collect();
    let mut costs: Vec<f64> = ok.iter().map(|r| r.1).collect();
    costs.sort_by(f64::total_cmp);
    let quantile = |v: &[f64], q: f64| {
        if v.is_empty() {
            f64::NAN
        } else {
            v[((v.len() - 1) as f64 * q).round() as usize]
        }
    };
    let mut times = settled.clone();
    times.sort_by(f64::total_cmp);
    println!(
        "scalar sweep: {runs} runs, x0 uniform in [{}, {}], seed {seed}, dtau = {:.4}",
        SWEEP_X0.0, SWEEP_X0.1, s.dtau
    );
    println!(
        "failed {} | settled {} of {} ({:.1} %)",
        runs - ok.len(),
        settled.len(),
        runs,
        100.0 * settled.len() as f64 / runs.max(1) as f64
    );
    println!(
        "J(T): median {:.4}, 5 % {:.4}, 95 % {:.4}, max {:.4}",
        quantile(&costs, 0.5),
        quantile(&costs, 0.05),
        quantile(&costs, 0.95),
        quantile(&costs, 1.0)
    );
    println!(
        "settling time [s]: median {:.3}, 95 % {:.3}, max {:.3}",
        quantile(&times, 0.5),
        quantile(&times, 0.95),
        quantile(&times, 1.0)
    );
    let dir = out_dir(out)?;
    let path = dir.join("sweep.csv");
    let mut text = String::from("x0,J,settling_time,peak_u\n");
    for (x0, j, t, p) in &ok {
        text.push_str(&format!(
            "{x0},{j},{},{p}\n",
            t.map_or(String::new(), |t| t.to_string())
        ));
    }
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    let path = dir.join("sweep_J.svg");
    histogram(
        &path,
        "scalar sweep: J(T) over random initial states",
        "J(T)",
        &costs,
        30,
    )?;
    println!("wrote {}", path.display());
    Ok(())
}

/// `flop tune scalar`: the Δτ with the lowest J(T) among runs that settle, from the
/// scenario's Δτ (argmin's Nelder-Mead, [`crate::tune`]); writes the scenario with it as
/// `DIR/scalar/tuned.toml`.
pub fn tune(s: &Scenario, iterations: u64, out: &Path) -> Result<(), String> {
    let x0 = s.initial_state[0];
    crate::tune::tune_scenario(
        "scalar",
        s,
        iterations,
        &out_dir(out)?,
        |tuned| match simulate(tuned, x0, Law::Flop) {
            Ok(traj) => match figures(tuned, x0, &traj) {
                (j, Some(_), _) => j,
                _ => crate::tune::FAILED_RUN,
            },
            Err(_) => crate::tune::FAILED_RUN,
        },
    )
}
