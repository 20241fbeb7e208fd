//! The car study of thesis chapter 3: cruise control with torque limits (§3.3), the
//! 70 m corner, FLOP against LQR at 40 m and 140 m, the cornering speed against the grip
//! limit over a range of radii, and the two steering strategies (§3.4-3.5); prints the
//! tables of `docs/models/car.md` and writes its plots.
//!
//! Usage: `car [--out DIR]` (default `out/car`; `car --help` says what it prints and writes).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use models::say;

use flop_runtime::{SVector, Trajectory};
use models::car::bike::Bike;
use models::car::cornering::{self, Settled, Strategy, N};
use models::car::cruise::{self, Limits};
use models::car::plants::Cruise;
use models::plot::{line_chart, path_chart, Series};

/// The bike's states by name.
const BIKE: models::car::bike::BikeStates = Bike::STATE;

/// The car study's command line.
#[derive(Parser)]
#[command(
    name = "car",
    version,
    about = "The car study of thesis chapter 3: cruise control, cornering, FLOP against LQR",
    long_about = "The car study of thesis chapter 3: cruise control with torque limits \
(§3.3), the 70 m corner, FLOP against LQR at 40 m and 140 m, the cornering speed against \
the grip limit over radii of 30-200 m, and the two steering strategies (§3.4-3.5). Prints \
the tables of docs/models/car.md and writes its plots into DIR. The obstacle scenarios \
and the fair FLOP-LQR comparison are the examples `obstacles` and `cornering_fair`."
)]
struct Args {
    /// Where to write the plots.
    #[arg(long, value_name = "DIR", default_value = "out/car")]
    out: PathBuf,
}

fn args() -> Result<PathBuf, String> {
    Ok(Args::parse().out)
}

/// A time series of one trajectory.
fn over_time<'a, const K: usize, const L: usize>(
    label: &'a str,
    traj: &Trajectory<K, L>,
    pick: impl Fn(&SVector<f64, K>, &SVector<f64, L>) -> f64,
) -> Series<'a> {
    Series {
        label,
        points: traj
            .t
            .iter()
            .zip(traj.x.iter().zip(&traj.u))
            .map(|(&t, (x, u))| (t, pick(x, u)))
            .collect(),
    }
}

fn chart(dir: &Path, name: &str, title: &str, y: &str, series: &[Series]) -> Result<(), String> {
    let path = dir.join(name);
    line_chart(&path, title, "t [s]", y, series)?;
    say!("wrote {}", path.display());
    Ok(())
}

fn show(time: Option<f64>) -> String {
    time.map_or("never".into(), |t| format!("{t:.2} s"))
}

fn cruise_study(dir: &Path) -> Result<(), String> {
    let p = cruise::plant(Limits::Penalty).params;
    say!(
        "Cruise control (§3.3): 10 → 30 m/s, back to 10 m/s at {} s; limits per axle {} N m driving, {} N m braking",
        cruise::BRAKE_TIME, p.c_drive, p.c_brake
    );
    say!("| limits | reach 29.5 m/s | back to 10.5 m/s | max torque | min torque | peak acceleration | crossed |");
    say!("|---|---|---|---|---|---|---|");
    let mut runs = Vec::new();
    for (name, limits) in [
        ("eq 109 penalty", Limits::Penalty),
        ("ignored", Limits::Ignored),
        ("clipped", Limits::Clipped),
    ] {
        let traj = cruise::run(limits).map_err(|e| e.to_string())?;
        let f = cruise::figures(&cruise::plant(limits), &traj);
        let crossed = f.max_torque > p.c_drive || f.min_torque < p.c_brake;
        say!(
            "| {name} | {} | {} | {:.1} N m | {:.1} N m | {:.2} m/s² | {} |",
            show(f.up_time),
            show(f.down_time),
            f.max_torque,
            f.min_torque,
            f.max_acceleration,
            if crossed { "yes" } else { "no" }
        );
        runs.push((name, traj));
    }
    let speed: Vec<Series> = runs
        .iter()
        .map(|(n, t)| over_time(n, t, |x, _| x[Cruise::STATE.u]))
        .collect();
    chart(
        dir,
        "cruise_speed.svg",
        "cruise control: forward speed",
        "u [m/s]",
        &speed,
    )?;
    let horizon = cruise::HORIZON;
    let mut torque: Vec<Series> = runs
        .iter()
        .map(|(n, t)| over_time(n, t, |_, u| u[1]))
        .collect();
    torque.push(Series {
        label: "driving limit",
        points: vec![(0.0, p.c_drive), (horizon, p.c_drive)],
    });
    torque.push(Series {
        label: "braking limit",
        points: vec![(0.0, p.c_brake), (horizon, p.c_brake)],
    });
    chart(
        dir,
        "cruise_torque.svg",
        "cruise control: front axle torque",
        "C_f [N m]",
        &torque,
    )
}

fn settled_row(label: &str, s: &Settled) -> String {
    format!(
        "| {label} | {:.2} m/s | {:.2} m | {:.1e} | {:.3} g |",
        s.speed, s.radius, s.radius_spread, s.lateral_g
    )
}

fn corner_study(dir: &Path) -> Result<(), String> {
    let radius = 70.0;
    let plant = cornering::plant_for(radius);
    let traj = cornering::corner(radius).map_err(|e| e.to_string())?;
    let s = cornering::settled(&traj, plant.params.g);
    say!(
        "\nThe 70 m corner (§3.5, Figure 21): turning-radius strategy, from straight at {} m/s; last {} s of {} s",
        cornering::START_SPEED,
        cornering::SETTLED_WINDOW,
        cornering::HORIZON
    );
    say!("| run | speed | radius of mean curvature | radius spread | lateral acc. |");
    say!("|---|---|---|---|---|");
    say!("{}", settled_row("FLOP", &s));
    say!(
        "grip speed √(D_y g R) = {:.2} m/s; highest steady turn the actuators hold: {:.2} m/s",
        cornering::grip_speed(&plant, radius),
        cornering::steady_speed_limit(&plant, radius)
    );
    let path = dir.join("corner70_path.svg");
    path_chart(
        &path,
        "70 m corner: the path",
        &[Series {
            label: "FLOP",
            points: traj
                .x
                .iter()
                .map(|x| (x[BIKE.x_pos], x[BIKE.y_pos]))
                .collect(),
        }],
    )?;
    say!("wrote {}", path.display());
    chart(
        dir,
        "corner70_speed.svg",
        "70 m corner: speed and turning radius / 10",
        "V [m/s], t_r / 10 [m]",
        &[
            over_time("V", &traj, |x, _| cornering::speed(x)),
            over_time("t_r / 10", &traj, |x, _| {
                (cornering::turning_radius(x) / 10.0).clamp(-20.0, 20.0)
            }),
        ],
    )?;
    chart(
        dir,
        "corner70_inputs.svg",
        "70 m corner: inputs",
        "δ [deg] ×10, C [N m] / 10",
        &[
            over_time("steering δ [deg] × 10", &traj, |x, _| {
                x[BIKE.steer].to_degrees() * 10.0
            }),
            over_time("rear torque / 10", &traj, |_, u| u[1] / 10.0),
            over_time("front torque / 10", &traj, |_, u| u[2] / 10.0),
        ],
    )?;
    let forces = |pick: fn(&models::car::bike::TyreForces) -> f64| {
        move |x: &SVector<f64, N>, u: &SVector<f64, 3>| pick(&plant.tyre_forces(x, u[1], u[2]))
    };
    chart(
        dir,
        "corner70_forces.svg",
        "70 m corner: tyre forces (Pacejka)",
        "force [N]",
        &[
            over_time("front lateral", &traj, forces(|f| f.lat_front)),
            over_time("rear lateral", &traj, forces(|f| f.lat_rear)),
            over_time("front longitudinal", &traj, forces(|f| f.long_front)),
            over_time("rear longitudinal", &traj, forces(|f| f.long_rear)),
            over_time("front normal", &traj, forces(|f| f.normal_front)),
            over_time("rear normal", &traj, forces(|f| f.normal_rear)),
        ],
    )
}

/// FLOP's settled figures on a radius, and the fastest LQR's operating speed and figures.
struct Comparison {
    radius: f64,
    flop: Settled,
    flop_run: Trajectory<N, 3>,
    lqr: Option<(f64, Settled)>,
    grip: f64,
    steady_limit: f64,
}

fn compare(radius: f64) -> Result<Comparison, String> {
    let plant = cornering::plant_for(radius);
    let flop_run = cornering::corner(radius).map_err(|e| e.to_string())?;
    Ok(Comparison {
        radius,
        flop: cornering::settled(&flop_run, plant.params.g),
        flop_run,
        lqr: cornering::best_lqr(radius),
        grip: cornering::grip_speed(&plant, radius),
        steady_limit: cornering::steady_speed_limit(&plant, radius),
    })
}

fn lqr_study(dir: &Path) -> Result<(), String> {
    say!("\nFLOP against LQR (§3.5, Figures 26-27): settled speed and radius");
    say!("| radius | FLOP speed | FLOP radius | best LQR speed | LQR radius | FLOP − LQR | grip speed | steady limit |");
    say!("|---|---|---|---|---|---|---|---|");
    let radii = [30.0, 40.0, 55.0, 70.0, 100.0, 140.0, 200.0];
    let mut rows = Vec::new();
    for radius in radii {
        let c = compare(radius)?;
        let (lqr_speed, lqr_radius) = c.lqr.map_or(("none".into(), "–".into()), |(v, s)| {
            (format!("{v:.2} m/s"), format!("{:.2} m", s.radius))
        });
        let margin = c.lqr.map_or("–".into(), |(v, _)| {
            format!("{:+.2} m/s", c.flop.speed - v)
        });
        say!(
            "| {:.0} m | {:.2} m/s | {:.2} m | {lqr_speed} | {lqr_radius} | {margin} | {:.2} m/s | {:.2} m/s |",
            c.radius, c.flop.speed, c.flop.radius, c.grip, c.steady_limit
        );
        rows.push(c);
    }
    let line = |label, pick: fn(&Comparison) -> Option<f64>| Series {
        label,
        points: rows
            .iter()
            .filter_map(|c| pick(c).map(|v| (c.radius, v)))
            .collect(),
    };
    let path = dir.join("max_speed.svg");
    line_chart(
        &path,
        "cornering speed against the grip limit (eq 115)",
        "turning radius [m]",
        "speed [m/s]",
        &[
            line("FLOP, settled", |c| Some(c.flop.speed)),
            line("best LQR (its operating point)", |c| c.lqr.map(|l| l.0)),
            line("grip speed √(D_y g R)", |c| Some(c.grip)),
            line("highest steady turn within the actuator limits", |c| {
                Some(c.steady_limit)
            }),
        ],
    )?;
    say!("wrote {}", path.display());
    let mut speed = Vec::new();
    let mut labels = Vec::new();
    for c in rows
        .iter()
        .filter(|c| c.radius == 40.0 || c.radius == 140.0)
    {
        if let Some((v, _)) = c.lqr {
            let lqr_run = cornering::run_lqr(c.radius, v).map_err(|e| e.to_string())?;
            labels.push((format!("FLOP, {} m", c.radius), c.flop_run.clone()));
            labels.push((format!("LQR at {v} m/s, {} m", c.radius), lqr_run));
        }
    }
    for (label, traj) in &labels {
        speed.push(over_time(label, traj, |x, _| cornering::speed(x)));
    }
    chart(
        dir,
        "lqr_speed.svg",
        "FLOP against LQR: speed in the corner",
        "V [m/s]",
        &speed,
    )
}

fn strategy_study(dir: &Path) -> Result<(), String> {
    let plant = Bike::default();
    let (centre, radius) = ((plant.params.x_c, plant.params.y_c), plant.params.rho_ref);
    say!(
        "\nSteering strategies on the 70 m turn (§3.4): distance to the ring over the last {} s",
        cornering::SETTLED_WINDOW
    );
    say!("| strategy | speed | radius | largest ρ − 70 m | rms |");
    say!("|---|---|---|---|---|");
    let mut paths = Vec::new();
    for (name, strategy) in [
        ("turning radius (eq 112)", Strategy::TurningRadius),
        ("track potential (eq 114)", Strategy::Track),
        ("both", Strategy::TrackAndRadius),
    ] {
        match cornering::run_strategy(strategy) {
            Ok(traj) => {
                let s = cornering::settled(&traj, plant.params.g);
                let (max, rms) = cornering::ring_error(&traj, centre, radius);
                let radius = if s.radius.abs() < 1e4 {
                    format!("{:.2} m", s.radius)
                } else {
                    "straight".into()
                };
                say!(
                    "| {name} | {:.2} m/s | {radius} | {max:.2} m | {rms:.2} m |",
                    s.speed
                );
                paths.push((name, traj));
            }
            Err(e) => say!("| {name} | failed: {e} | | | |"),
        }
    }
    let ring: Vec<(f64, f64)> = (0..=360)
        .map(|k| {
            let a = (k as f64).to_radians();
            (centre.0 + radius * a.cos(), centre.1 + radius * a.sin())
        })
        .collect();
    let mut series = vec![Series {
        label: "the track's centre line",
        points: ring,
    }];
    for (name, traj) in &paths {
        // Up to where a run first leaves a box of twice the ring's radius (the
        // track-only run does, and would shrink the others to nothing).
        series.push(Series {
            label: name,
            points: traj
                .x
                .iter()
                .take_while(|x| cornering::ring_offset(x, centre, 0.0) < 2.0 * radius)
                .map(|x| (x[BIKE.x_pos], x[BIKE.y_pos]))
                .collect(),
        });
    }
    let path = dir.join("strategies_path.svg");
    path_chart(&path, "steering strategies on the 70 m turn", &series)?;
    say!("wrote {}", path.display());
    Ok(())
}

fn study() -> Result<(), String> {
    let dir = args()?;
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    cruise_study(&dir)?;
    corner_study(&dir)?;
    lqr_study(&dir)?;
    strategy_study(&dir)
}

fn main() -> ExitCode {
    // A failure to print (other than a closed stdout) did not stop the study or its
    // files: it is reported now.
    let result = study().and_then(|()| models::output::stdout_error().map_or(Ok(()), Err));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Not eprintln!, which panics (exit 101) on a full or closed stderr.
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::FAILURE
        }
    }
}
