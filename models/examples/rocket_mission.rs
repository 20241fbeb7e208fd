//! The rocket's whole descent (`models::rocket::mission`): the five phases of thesis eq
//! 134 from the flip at 100 km and 10,000 km/h to touchdown. Prints each phase's start,
//! length and peak accelerations, the touchdown, the touchdowns in wind and with the
//! pad moved, and a seeded campaign of 200 descents; with a directory as its argument, writes the plots there, each phase in its
//! own colour (the docs' are `docs/models/rocket/mission_*.svg`):
//!
//! ```sh
//! cargo run --release -p models --example rocket_mission -- docs/models/rocket
//! ```

use std::path::Path;

use flop_runtime::SVector;
use models::plot::{line_chart, Series};
use models::rocket::campaign::descent_campaign;
use models::rocket::landing::Touchdown;
use models::rocket::mission::{fly, Aiming, Mission, MissionResult, PHASES, PHASE_ENGINES};
use models::rocket::{rigid_body, Rocket, N};

/// A plotted point (x, y) of the sample at time t, state x, index i.
type Point<'a> = dyn Fn(f64, &SVector<f64, N>, usize) -> (f64, f64) + 'a;

/// Prints a touchdown under `label`.
fn report(label: &str, touchdown: Option<&Touchdown>) {
    match touchdown {
        Some(t) => models::say!("{label:<24} {}", t.summary()),
        None => models::say!("{label:<24} no touchdown within the horizon"),
    }
}

/// Flies `mission`, or says why not.
fn flown(mission: &Mission) -> Result<MissionResult, String> {
    fly(mission).map_err(|e| e.to_string())
}

fn main() -> Result<(), String> {
    let nominal = Mission::nominal();
    let result = flown(&nominal)?;
    let end = result.trajectory.t.last().copied().unwrap_or(0.0);
    for (k, name) in PHASES.iter().enumerate() {
        let (Some(at), Some((altitude, speed))) = (result.entered[k], result.entry_state[k]) else {
            models::say!("{name:<10} never entered");
            continue;
        };
        let until = result.entered[k + 1..]
            .iter()
            .flatten()
            .next()
            .copied()
            .unwrap_or(end);
        models::say!(
            "{name:<10} from {at:6.2} s for {:5.2} s, entered at {:6.0} m and {:6.1} m/s; peak {:.2} g along the axis, {:.2} g across",
            until - at,
            altitude,
            speed,
            result.peak_axial[k],
            result.peak_lateral[k]
        );
    }
    report("calm", result.touchdown.as_ref());
    // The thesis's re-entry speed, 1,200 m/s: the pad 3 km further on, so that the aimed
    // burn cuts off near it.
    for kmh in [0.0, 50.0, -50.0] {
        let mut fast = nominal.clone();
        fast.entry_speed = 1200.0;
        fast.downrange += 3000.0;
        fast.wind = (kmh / 3.6, 0.0);
        let result = flown(&fast)?;
        if let Some((altitude, speed)) = result.entry_state[3] {
            models::say!(
                "re-entry at 1,200 m/s, pad 3 km on, wind {kmh:+.0} km/h: cut off at {speed:.0} m/s at {altitude:.0} m"
            );
        }
        report("  touchdown", result.touchdown.as_ref());
    }
    for aiming in [Aiming::Predicted, Aiming::StopPoint] {
        let mut nominal = nominal.clone();
        nominal.tuning.aiming = aiming;
        models::say!("the entry burn's aim: {aiming:?}");
        if aiming != Mission::nominal().tuning.aiming {
            report("calm", flown(&nominal)?.touchdown.as_ref());
        }
        for kmh in [50.0, 70.0, 90.0, -50.0] {
            let mut windy = nominal.clone();
            windy.wind = (kmh / 3.6, 0.0);
            let label = if kmh > 0.0 {
                format!("{kmh} km/h tailwind")
            } else {
                format!("{} km/h headwind", -kmh)
            };
            report(&label, flown(&windy)?.touchdown.as_ref());
        }
        let mut crosswind = nominal.clone();
        crosswind.wind = (0.0, 50.0 / 3.6);
        report("50 km/h crosswind", flown(&crosswind)?.touchdown.as_ref());
        for shift in [
            -5000.0, -1000.0, -500.0, -250.0, 250.0, 500.0, 1000.0, 5000.0,
        ] {
            let mut moved = nominal.clone();
            moved.downrange += shift;
            report(
                &format!("pad {shift:+.0} m"),
                flown(&moved)?.touchdown.as_ref(),
            );
        }
        let c = descent_campaign(0, 200, aiming);
        models::say!(
            "campaign of 200 descents, seed 0 (wind 0-50 km/h, mass, drag, thrust): {} within \
             the limits ({:.1} %), {} more soft but off the pad; over the limits (down, across, \
             tilt, rate, miss): {:?}; worst {:.1} m/s down, {:.2} m/s across, {:.0} m off; \
             median miss {:.0} m",
            c.landed,
            100.0 * c.success_rate(),
            c.off_the_pad(),
            c.over,
            c.worst[0],
            c.worst[1],
            c.worst[3],
            c.median_miss
        );
    }
    let Some(dir) = std::env::args().nth(1) else {
        return Ok(());
    };
    let dir = Path::new(&dir);
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let t = &result.trajectory;
    let rocket = Rocket::default();
    let p = rocket.params;
    // One series per phase, every 0.1 s.
    let by_phase = |f: &Point<'_>| -> Vec<Series> {
        (0..PHASES.len())
            .map(|k| Series {
                label: PHASES[k],
                points: (0..t.t.len())
                    .step_by(10)
                    .filter(|&i| t.phase[i] == k)
                    .map(|i| f(t.t[i], &t.x[i], i))
                    .collect(),
            })
            .filter(|s| !s.points.is_empty())
            .collect()
    };
    line_chart(
        &dir.join("mission_altitude.svg"),
        "rocket descent: altitude",
        "t [s]",
        "altitude [km]",
        &by_phase(&|s, x, _| (s, -x[2] / 1e3)),
    )?;
    line_chart(
        &dir.join("mission_speed.svg"),
        "rocket descent: speed",
        "t [s]",
        "speed [m/s]",
        &by_phase(&|s, x, _| (s, (x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt())),
    )?;
    line_chart(
        &dir.join("mission_pitch.svg"),
        "rocket descent: pitch (the body axis above the northern horizon)",
        "t [s]",
        "pitch [deg]",
        &by_phase(&|s, x, _| {
            let (bx, _, bz) = rigid_body::to_world(x[3], x[4], x[5], x[6], 1.0, 0.0, 0.0);
            (s, (-bz).atan2(bx).to_degrees().rem_euclid(360.0))
        }),
    )?;
    line_chart(
        &dir.join("mission_thrust.svg"),
        "rocket descent: the main engines' thrust",
        "t [s]",
        "thrust [kN]",
        &by_phase(&|s, x, i| {
            let (_, p_ratio) = rigid_body::atmosphere(-x[2]);
            let per_engine = p.thrust_vac - (p.thrust_vac - p.thrust_sl) * p_ratio;
            (s, PHASE_ENGINES[t.phase[i]] * x[14] * per_engine / 1e3)
        }),
    )?;
    line_chart(
        &dir.join("mission_track.svg"),
        "rocket descent: altitude over the distance to the pad",
        "distance to the pad [km]",
        "altitude [km]",
        &by_phase(&|_, x, _| (x[0].hypot(x[1]) / 1e3, -x[2] / 1e3)),
    )?;
    Ok(())
}
