//! The catamaran's missions (`models::catamaran`): the §4.4 mission, the ships under
//! way, the current and the wind, each under FLOP and the line-of-sight baseline, and a
//! seeded campaign of 200 missions flown by both. Prints the figures and, with a
//! directory as its argument, writes the plots there (the docs' are
//! `docs/models/catamaran/*.svg`):
//!
//! ```sh
//! cargo run --release -p models --example catamaran -- docs/models/catamaran
//! ```

use std::path::Path;

use flop_studies::Output;
use models::catamaran::baseline::LineOfSight;
use models::catamaran::campaign::{campaign, MARGIN};
use models::catamaran::flight::{run_with, Pilot};
use models::catamaran::mission::{Mission, MissionOutcome};
use models::studies::catamaran::{stage_path, stage_time_plots};

/// The figures of a run, printed.
fn report(name: &str, mission: &Mission, outcome: &MissionOutcome) {
    let arrival = outcome
        .arrival
        .map_or("not reached".to_string(), |t| format!("{t:.1} s"));
    let clearance: Vec<String> = outcome
        .clearance
        .iter()
        .map(|c| format!("{c:.1}"))
        .collect();
    models::say!(
        "{name:<26} target within {} m: {arrival:<12} clearance to the hulls {} m",
        mission.arrival_radius,
        clearance.join(" / ")
    );
}

/// The thesis mission's own figures: the cruise, the sway, the heading's swings, the
/// commands.
fn thesis_figures(outcome: &MissionOutcome) {
    let Some(arrival) = outcome.arrival else {
        return;
    };
    let traj = &outcome.trajectory;
    let until = || {
        traj.t
            .iter()
            .zip(&traj.x)
            .zip(&traj.u)
            .take_while(move |((t, _), _)| **t <= arrival)
    };
    let cruise: Vec<f64> = until()
        .filter(|((t, _), _)| **t > 15.0)
        .map(|((_, x), _)| x[3])
        .collect();
    let mean = cruise.iter().sum::<f64>() / cruise.len() as f64;
    let peak_sway = until().map(|((_, x), _)| x[4].abs()).fold(0.0, f64::max);
    models::say!(
        "  mean surge speed after 15 s: {mean:.2} m/s; peak sway speed {peak_sway:.2} m/s"
    );
    let (west, east) = until().fold((0.0f64, 0.0f64), |(w, e), ((_, x), _)| {
        (w.min(x[2]), e.max(x[2]))
    });
    models::say!(
        "  heading: {west:.2} rad at the most westerly, {east:.2} rad at the most easterly"
    );
    let nozzle = until()
        .map(|(_, u)| u[2].abs().max(u[3].abs()))
        .fold(0.0, f64::max);
    let (low, high) = until()
        .filter(|((t, _), _)| **t > 15.0)
        .fold((f64::INFINITY, 0.0f64), |(l, h), (_, u)| {
            (l.min(u[0].min(u[1])), h.max(u[0].max(u[1])))
        });
    models::say!(
        "  largest nozzle command {nozzle:.3} rad; currents after 15 s {low:.0}-{high:.0} A"
    );
}

fn main() -> Result<(), String> {
    let los = Pilot::LineOfSight(LineOfSight::default());
    let missions = [
        ("thesis", Mission::thesis()),
        ("moving", Mission::moving()),
        ("weather", Mission::weather()),
    ];
    let mut flown = Vec::new();
    for (name, mission) in &missions {
        let flop = run_with(mission, &Pilot::Flop).map_err(|e| e.to_string())?;
        let baseline = run_with(mission, &los).map_err(|e| e.to_string())?;
        report(&format!("{name}, FLOP"), mission, &flop);
        if *name == "thesis" {
            thesis_figures(&flop);
        }
        report(&format!("{name}, line of sight"), mission, &baseline);
        flown.push((*name, mission.clone(), flop, baseline));
    }
    let runs = 200;
    models::say!(
        "campaign of {runs} missions round the thesis's, seed 0 (success: the target within 10 m in 300 s, {MARGIN} m from every hull):"
    );
    for (name, pilot) in [("FLOP", &Pilot::Flop), ("line of sight", &los)] {
        let c = campaign(&Mission::thesis(), 0, runs, pilot);
        models::say!(
            "  {name:<14} succeeded {} ({:.1} %), arrived {}, contacts {}, errors {}, least clearance {:.2} m, median arrival {:.1} s",
            c.succeeded,
            100.0 * c.success_rate(),
            c.arrived,
            c.contacts,
            c.errors,
            c.min_clearance,
            c.median_arrival
        );
    }
    let Some(dir) = std::env::args().nth(1) else {
        return Ok(());
    };
    let dir = Path::new(&dir);
    let e = |e: flop_studies::StudyError| e.to_string();
    let mut out = Output::new(dir.to_path_buf()).map_err(e)?;
    for (name, mission, flop, baseline) in &flown {
        stage_path(
            &mut out,
            &format!("{name}_path.svg"),
            mission,
            &[("FLOP", flop), ("line of sight", baseline)],
        )
        .map_err(e)?;
    }
    let (_, _, thesis, _) = &flown[0];
    stage_time_plots(&mut out, "mission", thesis).map_err(e)?;
    out.commit().map_err(e)?;
    Ok(())
}
