//! The obstacle scenarios of thesis §3.5-3.6 (`models::car::obstacles`), each run with
//! perfect state and again through the car's sensors and estimator (seed 0): prints one
//! row of figures per run (a markdown table); the corner's clearance against where the
//! car is parked (perfect sight); then seeded campaigns (seeds 0 and 1) of 200 runs per
//! scenario through the sensors and estimator, and again with perfect sight (about
//! 5 min on 2 cores).
//!
//! With a directory as its argument it also writes two plots per scenario there (the
//! docs' are `docs/models/car/obstacle_*.svg`):
//!
//! ```sh
//! cargo run --release -p models --example obstacles -- docs/models/car
//! ```

use std::io::Write;
use std::path::Path;

use models::car::campaign::{campaign, Sight};
use models::car::obstacles::{
    corner_obstacle, run, run_estimated, scenarios, ObstacleOutcome, ObstacleScenario,
};
use models::car::traffic::{footprint_distance, Motion, UP};
use models::plot::{line_chart, Series};

/// Two plots of a run: both cars' lateral offsets along the road with the lane lines,
/// and the distance between them with our speed, over time.
fn plots(
    dir: &Path,
    name: &str,
    scenario: &ObstacleScenario,
    outcome: &ObstacleOutcome,
) -> Result<(), String> {
    let road = &scenario.road;
    let every = 40; // 10 ms
    let samples = || {
        outcome
            .trajectory
            .t
            .iter()
            .zip(&outcome.trajectory.x)
            .step_by(every)
    };
    let ours: Vec<(f64, f64)> = samples()
        .map(|(_, x)| (road.arc_length(x[0], x[1]), road.offset(x[0], x[1])))
        .collect();
    let (s0, s1) = ours
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let theirs: Vec<(f64, f64)> = samples()
        .map(|(t, _)| {
            let p = scenario.other.pose_at(*t);
            (road.arc_length(p.x, p.y), road.offset(p.x, p.y))
        })
        .filter(|(s, off)| *s >= s0 && *s <= s1 && off.abs() < 20.0)
        .collect();
    let half = road.lane_width / 2.0;
    let line = |offset: f64| vec![(s0, offset), (s1, offset)];
    line_chart(
        &dir.join(format!("obstacle_{name}_path.svg")),
        &format!("{name}: lateral offsets along the road (the other car's centre, ours)"),
        "along the road (m)",
        "offset from our lane's centre, left > 0 (m)",
        &[
            Series {
                label: "our car",
                points: ours,
            },
            Series {
                label: "other car",
                points: theirs,
            },
            Series {
                label: "road edge, right",
                points: line(-half),
            },
            Series {
                label: "lane line",
                points: line(half),
            },
            Series {
                label: "road edge, left",
                points: line(3.0 * half),
            },
        ],
    )?;
    let distance: Vec<(f64, f64)> = samples()
        .map(|(t, x)| {
            let them = scenario.other.pose_at(*t);
            let me = models::car::obstacles::pose(x);
            (*t, footprint_distance(&me, &UP, &them, &UP).min(30.0))
        })
        .collect();
    let speed: Vec<(f64, f64)> = samples().map(|(t, x)| (*t, x[3].hypot(x[4]))).collect();
    line_chart(
        &dir.join(format!("obstacle_{name}_distance.svg")),
        &format!("{name}: distance between the footprints (up to 30 m) and our speed"),
        "t (s)",
        "distance (m), speed (m/s)",
        &[
            Series {
                label: "distance between the cars",
                points: distance,
            },
            Series {
                label: "our speed",
                points: speed,
            },
        ],
    )
}

/// One row of the table; `estimate` the estimate's RMS and worst position error.
fn row(name: &str, outcome: &ObstacleOutcome, estimate: Option<(f64, f64)>) -> String {
    let seen = outcome
        .detected_at
        .map_or("never".to_string(), |t| format!("{t:.2} s"));
    let back = match outcome.time_to_return {
        None => "–".to_string(),
        Some(t) if t.is_infinite() => "not by the end".to_string(),
        Some(t) => format!("{t:.2} s"),
    };
    format!(
        "| {name} | {seen} | {:.2} m | {:.2} s | {back} | {:.2} g | {:.2} m/s | {} | {} |",
        outcome.min_distance,
        outcome.time_out_of_lane,
        outcome.peak_lateral_g,
        outcome.min_speed,
        if outcome.contact() { "**yes**" } else { "no" },
        estimate.map_or("perfect state".to_string(), |(rms, worst)| format!(
            "{rms:.3} m RMS, {worst:.3} m worst"
        )),
    )
}

fn main() {
    let dir = std::env::args().nth(1).map(std::path::PathBuf::from);
    if let Some(dir) = &dir {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("cannot create {}: {e}", dir.display());
            std::process::exit(1);
        }
    }
    let mut out = std::io::stdout().lock();
    let header = "| scenario | first seen | min distance | out of lane | back in lane after | peak lateral | lowest speed | contact | position estimate |\n|---|---|---|---|---|---|---|---|---|";
    // A closed stdout (the table piped into `head`) ends the program quietly.
    if writeln!(out, "{header}").is_err() {
        return;
    }
    for (name, scenario) in scenarios() {
        let line = match run(&scenario) {
            Ok(outcome) => {
                if let Some(dir) = &dir {
                    if let Err(e) = plots(dir, name, &scenario, &outcome) {
                        eprintln!("{e}");
                        std::process::exit(1);
                    }
                }
                row(name, &outcome, None)
            }
            Err(e) => format!("| {name} | failed: {e} | | | | | | | |"),
        };
        let estimated = match run_estimated(&scenario, 0) {
            Ok(e) => row(
                &format!("{name}, estimated"),
                &e.outcome,
                Some((e.rms_position_error, e.worst_position_error)),
            ),
            Err(e) => format!("| {name}, estimated | failed: {e} | | | | | | | |"),
        };
        if writeln!(out, "{line}\n{estimated}").is_err() {
            return;
        }
    }
    // The corner's clearance, perfect sight, against where the car is parked: along the
    // bend and across the lane (> 0 towards the side we pass on).
    let along = [60.0, 90.0, 120.0];
    let header = "\n| corner, parked at | 0.5 m right | centre | 0.5 m left |\n|---|---|---|---|";
    if writeln!(out, "{header}").is_err() {
        return;
    }
    for s in along {
        let cells: Vec<String> = [-0.5, 0.0, 0.5]
            .iter()
            .map(|&offset| {
                let mut scenario = corner_obstacle();
                scenario.other = Motion::Parked(scenario.road.pose_at(s, offset));
                run(&scenario).map_or_else(
                    |e| format!("failed: {e}"),
                    |o| format!("{:.2} m", o.min_distance),
                )
            })
            .collect();
        if writeln!(out, "| {s} m | {} |", cells.join(" | ")).is_err() {
            return;
        }
    }
    // The campaigns: 200 runs per scenario through the sensors and the estimator, and
    // the same runs with perfect sight, on the tuning set's seed 0 and the held-out 1.
    let runs = 200;
    let header = "\n| scenario | seed | sight | runs | clear by 0.5 m | no contact | of those, back in lane | never out of lane | refused | smallest clearance | median clearance |\n|---|---|---|---|---|---|---|---|---|---|---|";
    if writeln!(out, "{header}").is_err() {
        return;
    }
    for seed in [0, 1] {
        for (name, _) in scenarios() {
            for (sight, label) in [(Sight::Sensors, "sensors"), (Sight::Perfect, "perfect")] {
                let Some(c) = campaign(name, runs, seed, sight) else {
                    continue;
                };
                let line = format!(
                    "| {name} | {seed} | {label} | {} | {} ({:.1} %) | {} ({:.1} %) | {} | {} | {} | {:.2} m | {:.2} m |",
                    c.runs,
                    c.clear,
                    100.0 * c.clear_rate(),
                    c.no_contact,
                    100.0 * c.success_rate(),
                    c.rejoined,
                    c.in_lane,
                    c.errors,
                    c.min_clearance,
                    c.median_clearance
                );
                if writeln!(out, "{line}").is_err() {
                    return;
                }
            }
        }
    }
}
