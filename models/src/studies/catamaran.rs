//! The rescue catamaran of chapter 4 as a study: the mission of §4.4 flown by FLOP or
//! by the line-of-sight baseline, the two compared, a campaign of drawn missions, the
//! bumps tuned.
//!
//! A scenario file sets what it changes; tables are merged key by key and an array
//! (the ships) is replaced whole:
//!
//! ```toml
//! scenario = "thesis"
//! pilot = "flop"            # or "line-of-sight"
//! [mission]
//! current = [0.0, 0.5]      # north, east (m/s): the velocity the water moves with
//! wind = [0.0, -10.0]       # the velocity the air moves with
//! [[mission.ships]]
//! x = 500.0
//! y = 40.0
//! heading = 1.5707963267948966
//! length = 100.0
//! beam = 16.0
//! speed = 0.0
//! ```

use flop_runtime::Trajectory;
use flop_studies::output::fixed;
use flop_studies::{
    About, CampaignPlan, Knob, Limit, Metric, Outcome, Output, RunSeed, ScenarioInfo, Series,
    Setting, Study, StudyError, TunePlan, TuningSeeds, Worse,
};
use serde::{Deserialize, Serialize};

use crate::catamaran::baseline::LineOfSight;
use crate::catamaran::campaign::{self, MARGIN};
use crate::catamaran::flight::{run_with, Pilot};
use crate::catamaran::mission::{
    Mission, MissionError, MissionOutcome as Flight, Ship, ShipTerm, M, N,
};
use crate::catamaran::Catamaran;
use crate::catamaran::S;
use crate::say;

/// The catamaran's study.
#[derive(Clone, Copy, Debug, Default)]
pub struct CatamaranStudy;

/// Who flies a scenario, as a file names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PilotName {
    /// FLOP.
    Flop,
    /// The line-of-sight baseline with its `[baseline]` settings.
    LineOfSight,
}

/// A catamaran scenario: who flies (`run` and `sweep`; `compare` flies both), the
/// mission, the baseline's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CatamaranScenario {
    /// Who flies it.
    pub pilot: PilotName,
    /// The mission.
    pub mission: Mission,
    /// The baseline's settings.
    pub baseline: LineOfSight,
}

impl CatamaranScenario {
    fn pilot(&self, name: PilotName) -> Pilot {
        match name {
            PilotName::Flop => Pilot::Flop,
            PilotName::LineOfSight => Pilot::LineOfSight(self.baseline.clone()),
        }
    }
}

const PLANTS: [flop_studies::PlantInfo; 1] = [flop_studies::plant_info!(
    Catamaran,
    include_str!("../catamaran/plant.rs")
)];

const SCENARIOS: [ScenarioInfo; 4] = [
    ScenarioInfo {
        name: "thesis",
        about: "§4.4: to a target 1.5 km north past two ships lying across the route",
    },
    ScenarioInfo {
        name: "moving",
        about: "the same with both ships under way across the route",
    },
    ScenarioInfo {
        name: "position",
        about: "the same with the position-based obstacle term instead of eq 125's azimuth",
    },
    ScenarioInfo {
        name: "weather",
        about: "the same in a 0.5 m/s current and a 10 m/s wind across the route",
    },
];

const ABOUT: About = About {
    name: "catamaran",
    title: "the rescue catamaran",
    section: "§4",
    plants: &PLANTS,
    scenarios: &SCENARIOS,
};

const LIMITS: [Limit; 19] = [
    Limit::within("mission.target", -1e5, 1e5, "m, north and east"),
    Limit::within("mission.start", -1e5, 1e5, "m, north and east"),
    Limit::within("mission.start_heading", -1e3, 1e3, "rad from north"),
    Limit::within("mission.ships[*].x", -1e5, 1e5, "m, north"),
    Limit::within("mission.ships[*].y", -1e5, 1e5, "m, east"),
    Limit::within("mission.ships[*].heading", -1e3, 1e3, "rad from north"),
    Limit::above(
        "mission.ships[*].length",
        0.0,
        500.0,
        "m, the hull's length",
    ),
    Limit::above("mission.ships[*].beam", 0.0, 100.0, "m, the hull's beam"),
    Limit::within("mission.ships[*].speed", -20.0, 20.0, "m/s"),
    Limit::above("mission.arrival_radius", 0.0, 1e4, "m"),
    Limit::within("mission.ship_weight", 0.0, 1e12, "eq 125's K"),
    Limit::above(
        "mission.width_factor",
        0.0,
        100.0,
        "× the hull's half-angle",
    ),
    Limit::within("mission.sensing_range", 0.0, 1e5, "m"),
    Limit::above("mission.horizon", 0.0, 3600.0, "s"),
    Limit::within(
        "mission.current",
        -5.0,
        5.0,
        "m/s, north and east; at most 5 m/s in all",
    ),
    Limit::within(
        "mission.wind",
        -30.0,
        30.0,
        "m/s, north and east; at most 30 m/s in all",
    ),
    Limit::within(
        "mission.term.weight",
        0.0,
        1e12,
        "the position bump's height",
    ),
    Limit::within("mission.term.margin", 0.0, 1e4, "m"),
    Limit::within(
        "baseline",
        0.0,
        1e6,
        "the baseline's distances, speed and gains",
    ),
];

const METRICS: [Metric; 7] = flop_studies::with_smoothness![
    Metric {
        key: "arrival_s",
        label: "arrival",
        unit: "s",
        decimals: 1,
        worse: Worse::Higher,
    },
    Metric {
        key: "clearance_m",
        label: "least clearance to a hull",
        unit: "m",
        decimals: 2,
        worse: Worse::Lower,
    },
];

/// The scenario a name stands for.
pub fn defaults(name: &str) -> Option<CatamaranScenario> {
    let mission = match name {
        "thesis" => Mission::thesis(),
        "moving" => Mission::moving(),
        "position" => Mission {
            term: ShipTerm::Position {
                weight: 3.0e5,
                margin: 30.0,
            },
            ..Mission::thesis()
        },
        "weather" => Mission::weather(),
        _ => return None,
    };
    Some(CatamaranScenario {
        pilot: PilotName::Flop,
        mission,
        baseline: LineOfSight::default(),
    })
}

fn label(name: PilotName) -> (&'static str, &'static str) {
    match name {
        PilotName::Flop => ("FLOP", "flop"),
        PilotName::LineOfSight => ("line of sight", "line_of_sight"),
    }
}

fn fly(s: &CatamaranScenario, pilot: PilotName) -> Result<Flight, StudyError> {
    run_with(&s.mission, &s.pilot(pilot)).map_err(StudyError::run)
}

/// The samples of a run until its arrival (all of it if it did not arrive).
fn until_arrival(flight: &Flight) -> usize {
    let end = flight.arrival.unwrap_or(f64::INFINITY);
    flight
        .trajectory
        .t
        .iter()
        .take_while(|t| **t <= end)
        .count()
}

/// The least clearance over the ships (infinite with none).
fn least_clearance(flight: &Flight) -> f64 {
    flight
        .clearance
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

/// The figures of one run, printed.
fn report(label: &str, mission: &Mission, flight: &Flight) {
    let arrival = flight
        .arrival
        .map_or("not reached".to_string(), |t| format!("{} s", fixed(t, 1)));
    let clearance = if flight.clearance.is_empty() {
        "no ships".to_string()
    } else {
        let c: Vec<String> = flight.clearance.iter().map(|c| fixed(*c, 1)).collect();
        // A clearance is measured until the arrival: one still infinite was never
        // measured (a start within the arrival radius), and is not a result.
        if flight.clearance.iter().all(|c| c.is_finite()) {
            format!("{} m", c.join(" / "))
        } else {
            "not measured (arrived at the start)".to_string()
        }
    };
    let traj = &flight.trajectory;
    let n = until_arrival(flight);
    let cruise: Vec<f64> = (0..n)
        .filter(|&k| traj.t[k] > 15.0)
        .map(|k| traj.x[k][3])
        .collect();
    let mean_surge = cruise.iter().sum::<f64>() / cruise.len().max(1) as f64;
    let peak_sway = (0..n).map(|k| traj.x[k][4].abs()).fold(0.0, f64::max);
    say!(
        "{label:<14} target (within {} m): {arrival}; clearance to the hulls {clearance}; mean surge {} m/s; peak sway {} m/s",
        mission.arrival_radius,
        fixed(mean_surge, 2),
        fixed(peak_sway, 2)
    );
}

/// A ship's outline at time `t`, closed, as (east, north) points.
fn outline(ship: &Ship, t: f64) -> Vec<(f64, f64)> {
    let mut corners: Vec<(f64, f64)> = ship
        .pose(t)
        .corners(&ship.footprint())
        .iter()
        .map(|&(n, e)| (e, n))
        .collect();
    corners.push(corners[0]);
    corners
}

/// Stages the path plot `name`: each run's path, each ship at the start and, if it
/// moves, where it is when the first run arrives, and the target.
pub fn stage_path(
    out: &mut Output,
    name: &str,
    mission: &Mission,
    runs: &[(&'static str, &Flight)],
) -> Result<(), StudyError> {
    let every = 20; // 0.1 s
    let mut series = Vec::new();
    for (label, flight) in runs {
        let n = until_arrival(flight);
        series.push(Series {
            label,
            points: flight.trajectory.x[..n]
                .iter()
                .step_by(every)
                .map(|x| (x[S.y_pos], x[S.x_pos]))
                .collect(),
        });
    }
    let end = runs
        .first()
        .and_then(|(_, o)| o.arrival)
        .unwrap_or(mission.horizon);
    for (k, ship) in mission.ships.iter().enumerate() {
        let which = if k == 0 { "first ship" } else { "second ship" };
        series.push(Series {
            label: which,
            points: outline(ship, 0.0),
        });
        if ship.speed != 0.0 {
            series.push(Series {
                label: if k == 0 {
                    "first ship at the arrival"
                } else {
                    "second ship at the arrival"
                },
                points: outline(ship, end),
            });
        }
    }
    let (tn, te) = mission.target;
    series.push(Series {
        label: "target",
        points: vec![(te - 5.0, tn), (te + 5.0, tn)],
    });
    out.path_chart(
        name,
        "catamaran mission: the path past the ships (east across, north up)",
        &series,
    )
}

/// Stages a run's CSV, its path, speeds and commands under names starting `prefix`.
fn stage_run(
    out: &mut Output,
    prefix: &str,
    mission: &Mission,
    label: &'static str,
    flight: &Flight,
) -> Result<(), StudyError> {
    out.trajectory::<Catamaran, N, M>(&format!("{prefix}.csv"), &flight.trajectory)?;
    stage_path(
        out,
        &format!("{prefix}_path.svg"),
        mission,
        &[(label, flight)],
    )?;
    stage_time_plots(out, prefix, flight)
}

/// Stages a run's speeds and heading (`{prefix}_speed.svg`) and its commands
/// (`{prefix}_commands.svg`) until its arrival.
pub fn stage_time_plots(out: &mut Output, prefix: &str, flight: &Flight) -> Result<(), StudyError> {
    let traj: &Trajectory<N, M> = &flight.trajectory;
    let n = until_arrival(flight);
    let state = |k: usize, scale: f64| -> Vec<(f64, f64)> {
        (0..n)
            .step_by(20)
            .map(|s| (traj.t[s], traj.x[s][k] * scale))
            .collect()
    };
    let input = |k: usize, scale: f64| -> Vec<(f64, f64)> {
        (0..n)
            .step_by(20)
            .map(|s| (traj.t[s], traj.u[s][k] * scale))
            .collect()
    };
    out.chart(
        &format!("{prefix}_speed.svg"),
        (
            "catamaran mission: surge and sway speeds, heading",
            "t [s]",
            "u, v [m/s]; heading [rad × 10]",
        ),
        &[
            Series {
                label: "surge u",
                points: state(3, 1.0),
            },
            Series {
                label: "sway v",
                points: state(4, 1.0),
            },
            Series {
                label: "heading × 10",
                points: state(2, 10.0),
            },
        ],
    )?;
    let degrees_over_ten = 18.0 / std::f64::consts::PI;
    out.chart(
        &format!("{prefix}_commands.svg"),
        (
            "catamaran mission: currents, nozzle and reverser commands",
            "t [s]",
            "current [A / 100]; nozzle [deg / 10]; reverser",
        ),
        &[
            Series {
                label: "current, port",
                points: input(0, 0.01),
            },
            Series {
                label: "current, starboard",
                points: input(1, 0.01),
            },
            Series {
                label: "nozzle, port",
                points: input(2, degrees_over_ten),
            },
            Series {
                label: "nozzle, starboard",
                points: input(3, degrees_over_ten),
            },
            Series {
                label: "reverser, port",
                points: input(4, 1.0),
            },
            Series {
                label: "reverser, starboard",
                points: input(5, 1.0),
            },
        ],
    )
}

impl Study for CatamaranStudy {
    type Scenario = CatamaranScenario;

    fn about(&self) -> &About {
        &ABOUT
    }

    fn scenario(&self, name: &str) -> Option<CatamaranScenario> {
        defaults(name)
    }

    fn quick(&self, _: &Self::Scenario) -> &'static str {
        "[mission]\nhorizon = 3.0\n"
    }

    fn limits(&self) -> &[Limit] {
        &LIMITS
    }

    fn check(&self, s: &CatamaranScenario) -> Result<(), Setting> {
        if s.mission.ships.len() > 2 {
            return Err(Setting::new(
                "mission.ships",
                format!(
                    "{} ships: the supervisor handles at most two",
                    s.mission.ships.len()
                ),
            ));
        }
        // The model's own checks, each fault at its key in the scenario file.
        let at = |table: &'static str| {
            move |e: MissionError| match e {
                MissionError::Setting(b) => Setting::new(&format!("{table}.{}", b.key), b.message),
                other => Setting::whole(other.to_string()),
            }
        };
        s.mission.check().map_err(at("mission"))?;
        s.baseline.check().map_err(at("baseline"))
    }

    fn run(&self, s: &CatamaranScenario, out: &mut Output) -> Result<(), StudyError> {
        let flight = fly(s, s.pilot)?;
        say!("catamaran (thesis §4.4), {} ships", s.mission.ships.len());
        let (label, prefix) = label(s.pilot);
        report(label, &s.mission, &flight);
        stage_run(out, prefix, &s.mission, label, &flight)
    }

    fn baseline(&self, _: &CatamaranScenario) -> Result<&'static str, String> {
        Ok("line-of-sight guidance along a route planned round the ships, with PID heading and PI speed loops")
    }

    fn compare(&self, s: &CatamaranScenario, out: &mut Output) -> Result<(), StudyError> {
        let flop = fly(s, PilotName::Flop)?;
        let los = fly(s, PilotName::LineOfSight)?;
        say!("catamaran (thesis §4.4): FLOP against line-of-sight guidance with PID loops");
        report("FLOP", &s.mission, &flop);
        report("line of sight", &s.mission, &los);
        stage_run(out, "flop", &s.mission, "FLOP", &flop)?;
        stage_run(out, "line_of_sight", &s.mission, "line of sight", &los)?;
        stage_path(
            out,
            "compare_path.svg",
            &s.mission,
            &[("FLOP", &flop), ("line of sight", &los)],
        )
    }

    fn campaign(&self, s: &CatamaranScenario) -> Result<CampaignPlan, String> {
        Ok(CampaignPlan {
            draws: "the start 0-30 m across the line to the target, heading ±0.5 rad; each ship ±50 m along the line, across it ±0.3 rad, at 0-2.5 m/s to either side, timed to be 10-70 m off the line when the craft gets there; a current of 0-0.5 m/s and a wind of 0-10 m/s from any direction".into(),
            success: format!(
                "the target within {} m in {} s, and at least {MARGIN} m from every hull until then",
                s.mission.arrival_radius, s.mission.horizon
            ),
            metrics: &METRICS,
            rank_by: 1,
            // The bumps' height, width and range were chosen on a scan of seed 0's
            // first 200 missions (`docs/models/catamaran.md`).
            tuning_seeds: Some(TuningSeeds { base: 0, runs: 200 }),
            default_runs: 200,
        })
    }

    fn draw(&self, s: &CatamaranScenario, run: RunSeed) -> CatamaranScenario {
        CatamaranScenario {
            mission: campaign::drawn(&s.mission, run.base, run.index),
            ..s.clone()
        }
    }

    fn outcome(&self, s: &CatamaranScenario) -> Result<Outcome, StudyError> {
        let flight = fly(s, s.pilot)?;
        let clearance = least_clearance(&flight);
        let arrived = flight.arrival.is_some();
        let verdict = match (arrived, clearance) {
            (_, c) if c <= 0.0 => "contact",
            (true, c) if c < MARGIN => "too close",
            (true, _) => "arrived",
            (false, _) => "not arrived",
        };
        Ok(Outcome {
            success: verdict == "arrived",
            verdict,
            values: flop_studies::smoothness::appended(
                vec![flight.arrival, clearance.is_finite().then_some(clearance)],
                &flight.trajectory,
            ),
        })
    }

    fn tuning(&self, s: &CatamaranScenario) -> Result<TunePlan, String> {
        if s.pilot != PilotName::Flop {
            return Err(
                "tunes FLOP's ship bumps; this scenario's pilot is the line-of-sight baseline (write `pilot = \"flop\"`)"
                    .into(),
            );
        }
        let mut knobs = vec![
            Knob {
                key: "mission.width_factor",
                min: 0.2,
                max: 5.0,
                log: true,
            },
            Knob {
                key: "mission.sensing_range",
                min: 30.0,
                max: 1000.0,
                log: true,
            },
        ];
        match s.mission.term {
            ShipTerm::Azimuth => knobs.insert(
                0,
                Knob {
                    key: "mission.ship_weight",
                    min: 1e2,
                    max: 1e7,
                    log: true,
                },
            ),
            ShipTerm::Position { .. } => knobs.insert(
                0,
                Knob {
                    key: "mission.term.weight",
                    min: 1e3,
                    max: 1e8,
                    log: true,
                },
            ),
        }
        Ok(TunePlan {
            knobs,
            score: format!(
                "the time to the target, among runs that keep {MARGIN} m from every hull"
            ),
        })
    }

    fn score(&self, s: &CatamaranScenario) -> Result<Option<f64>, StudyError> {
        let flight = fly(s, s.pilot)?;
        Ok(flight
            .arrival
            .filter(|_| least_clearance(&flight) >= MARGIN))
    }
}
