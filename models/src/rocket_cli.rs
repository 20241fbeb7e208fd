//! The rocket's landing burns as `flop` runs them: `flop run rocket` (one landing, its
//! touchdown figures, its run as CSV and its plots), `flop compare rocket` (FLOP and the
//! baseline on it) and `flop sweep rocket` (a seeded campaign of landings by both),
//! each from a built-in name or a TOML file.
//!
//! A file sets what it changes; every other key keeps the named scenario's value (`flop
//! run rocket --scenario NAME --print-config` writes them all). Tables are merged key by
//! key:
//!
//! ```toml
//! wind = [19.4, 0.0]      # north, east (m/s): the velocity the air moves with
//! tilt = 0.05             # rad off upright at ignition, towards north
//! [tuning]
//! guidance_time = 5.0
//! ```

use std::path::{Path, PathBuf};

use crate::config::merge_toml;
use crate::output::{fixed, prepare_dir, OutputSet};
use crate::plot::{line_chart_svg, Series};
use crate::rocket::baseline::Hoverslam;
use crate::rocket::campaign::{campaign, descent_campaign};
use crate::rocket::flight::{run_with, Pilot};
use crate::rocket::landing::{base_altitude, plant, Landing, Touchdown, LIMITS};
use crate::rocket::mission::{fly as fly_mission, Aiming, Mission, PHASES};
use crate::rocket::{rigid_body, Rocket, M, N};
use crate::say;

/// The names `--scenario` takes, with what each is.
pub const SCENARIOS: [(&str, &str); 7] = [
    (
        "calm",
        "the landing burn from ignition at 1.9 km and 230 m/s, no wind (default)",
    ),
    ("wind-50", "the same in a 50 km/h wind"),
    ("wind-70", "the same in a 70 km/h wind"),
    ("wind-90", "the same in a 90 km/h wind"),
    ("tilted", "lit 5° off upright"),
    (
        "descent",
        "the whole descent from the flip at 100 km and 10,000 km/h, five phases (`flop run` only)",
    ),
    ("descent-wind-50", "the same in a 50 km/h tailwind"),
];

/// What a `--scenario` name stands for: a landing burn, or the whole descent.
#[derive(Clone, Debug, PartialEq)]
pub enum Scenario {
    /// The landing burn from ignition ([`Landing`]).
    Landing(Landing),
    /// The five phases from the flip ([`Mission`]).
    Descent(Mission),
}

/// The scenario a `--scenario` name stands for.
pub fn defaults(name: &str) -> Result<Scenario, String> {
    let mut landing = Landing::nominal();
    match name {
        "calm" => {}
        "wind-50" => landing.wind = (50.0 / 3.6, 0.0),
        "wind-70" => landing.wind = (70.0 / 3.6, 0.0),
        "wind-90" => landing.wind = (90.0 / 3.6, 0.0),
        "tilted" => landing.tilt = 5f64.to_radians(),
        "descent" => return Ok(Scenario::Descent(Mission::nominal())),
        "descent-wind-50" => {
            let mut mission = Mission::nominal();
            mission.wind = (50.0 / 3.6, 0.0);
            return Ok(Scenario::Descent(mission));
        }
        other => {
            let names: Vec<&str> = SCENARIOS.iter().map(|s| s.0).collect();
            return Err(format!(
                "unknown rocket scenario `{other}`; the scenarios are: {}",
                names.join(", ")
            ));
        }
    }
    Ok(Scenario::Landing(landing))
}

impl Scenario {
    /// The scenario as TOML, the starting point `--print-config` writes.
    pub fn to_toml(&self) -> Result<String, String> {
        let written = match self {
            Scenario::Landing(landing) => toml::to_string_pretty(landing),
            Scenario::Descent(mission) => toml::to_string_pretty(mission),
        };
        written.map_err(|e| format!("cannot write the scenario as TOML: {e}"))
    }

    /// Applies a scenario file (its text and name, for errors) over the scenario, then
    /// checks the result whole.
    pub fn with_file(&self, text: &str, file: &str) -> Result<Scenario, String> {
        let at = |e: crate::rocket::landing::LandingError| format!("{file}: {e}");
        Ok(match self {
            Scenario::Landing(base) => {
                let landing: Landing = merge_toml(base, text, file)?;
                landing.check().map_err(at)?;
                Scenario::Landing(landing)
            }
            Scenario::Descent(base) => {
                let mission: Mission = merge_toml(base, text, file)?;
                mission.check().map_err(at)?;
                Scenario::Descent(mission)
            }
        })
    }
}

/// `out/rocket`, created and probed for writing.
fn out_dir(out: &Path) -> Result<PathBuf, String> {
    let dir = out.join("rocket");
    prepare_dir(&dir)?;
    Ok(dir)
}

/// A plot of one series over the run.
fn over_time(
    t: &Touchdown,
    title: &str,
    y_label: &str,
    f: &dyn Fn(&flop_runtime::SVector<f64, N>) -> f64,
) -> Result<String, String> {
    let traj = &t.trajectory;
    let points = (0..traj.t.len())
        .step_by(10)
        .map(|k| (traj.t[k], f(&traj.x[k])))
        .collect();
    line_chart_svg(
        title,
        "t [s]",
        y_label,
        &[Series {
            label: "the stage",
            points,
        }],
    )
}

/// Flies `landing` with `pilot` to touchdown.
fn fly(landing: &Landing, pilot: &Pilot) -> Result<Touchdown, String> {
    run_with(landing, pilot)
        .map_err(|e| e.to_string())?
        .ok_or_else(|| {
            format!(
                "the stage did not touch down within the horizon of {} s",
                landing.horizon
            )
        })
}

/// The touchdown's figures, printed.
fn report(label: &str, t: &Touchdown) {
    say!(
        "{label:<9} touchdown after {} s: {} m/s down, {} m/s across, tilt {}°, rate {}°/s, {} m off the pad; {} kg burnt; peak {} g along the axis, {} g across; within the limits: {}",
        fixed(t.time, 2),
        fixed(t.vertical_speed, 2),
        fixed(t.horizontal_speed, 2),
        fixed(t.tilt.to_degrees(), 2),
        fixed(t.rate.to_degrees(), 2),
        fixed(t.miss, 1),
        fixed(t.fuel_used, 0),
        fixed(t.peak_axial, 2),
        fixed(t.peak_lateral, 2),
        if t.within(&LIMITS) { "yes" } else { "no" }
    );
}

/// Stages a run's CSV and plots under `dir`, their names starting `prefix`.
fn stage(
    set: &mut OutputSet,
    dir: &Path,
    prefix: &str,
    landing: &Landing,
    t: &Touchdown,
) -> Result<(), String> {
    let rocket = plant(landing);
    set.add_trajectory::<Rocket, N, M>(dir.join(format!("{prefix}.csv")), &t.trajectory)?;
    let plots = [
        (
            "altitude",
            over_time(
                t,
                "rocket landing burn: the base's height over the pad",
                "height [m]",
                &|x| base_altitude(&rocket, x),
            )?,
        ),
        (
            "speed",
            over_time(t, "rocket landing burn: speed down", "speed [m/s]", &|x| {
                rigid_body::to_world(x[3], x[4], x[5], x[6], x[7], x[8], x[9]).2
            })?,
        ),
        (
            "throttle",
            over_time(
                t,
                "rocket landing burn: throttle (its floor is 0.57)",
                "throttle",
                &|x| x[14],
            )?,
        ),
        (
            "tilt",
            over_time(
                t,
                "rocket landing burn: tilt from upright",
                "tilt [deg]",
                &|x| {
                    let (_, _, up) = rigid_body::to_world(x[3], x[4], x[5], x[6], 1.0, 0.0, 0.0);
                    (-up).clamp(-1.0, 1.0).acos().to_degrees()
                },
            )?,
        ),
    ];
    for (name, svg) in plots {
        set.add(dir.join(format!("{prefix}_{name}.svg")), svg.as_bytes())?;
    }
    Ok(())
}

/// `flop run rocket`: flies the landing under FLOP, prints its touchdown, and writes the
/// run as CSV and its plots as SVG to `out/rocket` (`landing.csv`, `landing_*.svg`).
pub fn run_landing(landing: &Landing, out: &Path) -> Result<(), String> {
    landing.check().map_err(|e| e.to_string())?;
    let dir = out_dir(out)?;
    let t = fly(landing, &Pilot::Flop)?;
    say!(
        "rocket (thesis §5.3), the landing burn from {} m at {} m/s",
        fixed(landing.altitude, 0),
        fixed(landing.descent_speed, 0)
    );
    report("FLOP", &t);
    let mut set = OutputSet::new();
    stage(&mut set, &dir, "landing", landing, &t)?;
    set.commit()
}

/// `flop compare rocket`: FLOP and the baseline (`rocket::baseline`) on the same landing,
/// side by side; each run's CSV and plots (`landing*` and `baseline*`).
pub fn compare(landing: &Landing, out: &Path) -> Result<(), String> {
    landing.check().map_err(|e| e.to_string())?;
    let dir = out_dir(out)?;
    let flop = fly(landing, &Pilot::Flop)?;
    let baseline = fly(landing, &Pilot::Hoverslam(Hoverslam::default()))?;
    say!(
        "rocket (thesis §5.3): FLOP against a profile-tracking throttle with a PD attitude loop, from {} m at {} m/s",
        fixed(landing.altitude, 0),
        fixed(landing.descent_speed, 0)
    );
    report("FLOP", &flop);
    report("baseline", &baseline);
    let mut set = OutputSet::new();
    stage(&mut set, &dir, "landing", landing, &flop)?;
    stage(&mut set, &dir, "baseline", landing, &baseline)?;
    set.commit()
}

/// `flop sweep rocket`: a seeded campaign of `runs` landings
/// ([`crate::rocket::campaign::drawn`]) flown by FLOP and by the baseline, and one of
/// `runs` whole descents ([`crate::rocket::campaign::drawn_descent`]) flown by FLOP with
/// the entry burn unaimed and aimed ([`Aiming`]), tallied.
pub fn sweep(runs: usize, seed: u64) -> Result<(), String> {
    crate::config::check_runs(runs)?;
    say!(
        "rocket landing campaign: {runs} landings, seed {seed} (wind 0-50 km/h, the state at ignition, mass, drag and thrust errors)"
    );
    for (label, pilot) in [
        ("FLOP", Pilot::Flop),
        ("baseline", Pilot::Hoverslam(Hoverslam::default())),
    ] {
        let c = campaign(seed, runs, &pilot);
        tally_line(
            &format!(
                "{label:<9} within the limits: {} ({} %);",
                c.landed,
                fixed(100.0 * c.success_rate(), 1)
            ),
            &c,
        );
    }
    say!(
        "rocket descent campaign: {runs} descents from the flip, seed {seed} (wind 0-50 km/h at every height, mass, drag and thrust errors)"
    );
    for (label, aiming) in [("no aim", Aiming::StopPoint), ("aimed", Aiming::Predicted)] {
        let c = descent_campaign(seed, runs, aiming);
        tally_line(
            &format!(
                "FLOP, entry burn {label:<6} descents within the limits: {} ({} %); soft but off the pad: {};",
                c.landed,
                fixed(100.0 * c.success_rate(), 1),
                c.off_the_pad()
            ),
            &c,
        );
    }
    Ok(())
}

/// Prints a campaign's tally after `head` (who flew, and what landed).
fn tally_line(head: &str, c: &crate::rocket::campaign::Campaign) {
    say!(
        "{head} touched down {}; errors {}; over the limits: down {}, across {}, tilt {}, rate {}, miss {}; worst {} m/s down, {} m/s across, {}°, {} m off",
        c.touched_down,
        c.errors,
        c.over[0],
        c.over[1],
        c.over[2],
        c.over[3],
        c.over[4],
        fixed(c.worst[0], 2),
        fixed(c.worst[1], 2),
        fixed(c.worst[2].to_degrees(), 2),
        fixed(c.worst[3], 1)
    );
}

/// `flop run rocket --scenario descent`: flies the whole descent under FLOP, prints each
/// phase's start and the touchdown, and writes the run as CSV (its `phase` column says
/// which phase flew each sample) and its plots, each phase in its own colour, to
/// `out/rocket` (`descent.csv`, `descent_*.svg`).
pub fn run_descent(mission: &Mission, out: &Path) -> Result<(), String> {
    mission.check().map_err(|e| e.to_string())?;
    let dir = out_dir(out)?;
    let result = fly_mission(mission).map_err(|e| e.to_string())?;
    say!(
        "rocket (thesis §5.3-5.4), the descent from {} km at {} m/s: five phases",
        fixed(mission.altitude / 1e3, 0),
        fixed(mission.speed, 0)
    );
    for (k, name) in PHASES.iter().enumerate() {
        match (result.entered[k], result.entry_state[k]) {
            (Some(at), Some((altitude, speed))) => say!(
                "{name:<10} from {} s, entered at {} m and {} m/s; peak {} g along the axis",
                fixed(at, 2),
                fixed(altitude, 0),
                fixed(speed, 1),
                fixed(result.peak_axial[k], 2)
            ),
            _ => say!("{name:<10} not reached"),
        }
    }
    match &result.touchdown {
        Some(t) => report("FLOP", t),
        None => say!(
            "FLOP      the stage did not touch down within the horizon of {} s",
            mission.horizon
        ),
    }
    let t = &result.trajectory;
    let by_phase = |f: &dyn Fn(&flop_runtime::SVector<f64, N>) -> f64| -> Vec<Series> {
        PHASES
            .iter()
            .enumerate()
            .map(|(k, name)| Series {
                label: name,
                points: (0..t.t.len())
                    .step_by(10)
                    .filter(|&i| t.phase[i] == k)
                    .map(|i| (t.t[i], f(&t.x[i])))
                    .collect(),
            })
            .filter(|s| !s.points.is_empty())
            .collect()
    };
    let mut set = OutputSet::new();
    set.add_trajectory::<Rocket, N, M>(dir.join("descent.csv"), t)?;
    let plots = [
        (
            "altitude",
            line_chart_svg(
                "rocket descent: altitude",
                "t [s]",
                "altitude [km]",
                &by_phase(&|x| -x[2] / 1e3),
            )?,
        ),
        (
            "speed",
            line_chart_svg(
                "rocket descent: speed",
                "t [s]",
                "speed [m/s]",
                &by_phase(&|x| (x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt()),
            )?,
        ),
        (
            "pitch",
            line_chart_svg(
                "rocket descent: pitch above the northern horizon",
                "t [s]",
                "pitch [deg]",
                &by_phase(&|x| {
                    let (bx, _, bz) = rigid_body::to_world(x[3], x[4], x[5], x[6], 1.0, 0.0, 0.0);
                    (-bz).atan2(bx).to_degrees().rem_euclid(360.0)
                }),
            )?,
        ),
    ];
    for (name, svg) in plots {
        set.add(dir.join(format!("descent_{name}.svg")), svg.as_bytes())?;
    }
    set.commit()
}
