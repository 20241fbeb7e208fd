//! The rocket of chapter 5 as a study: the landing burn (FLOP or the profile-tracking
//! baseline, and the two compared) and the whole descent from the flip at 100 km, each
//! with its campaign and its tuning.
//!
//! A scenario file names its flight and sets what it changes, tables merged key by key:
//!
//! ```toml
//! scenario = "calm"
//! flight = "landing-burn"
//! pilot = "flop"          # or "baseline"
//! [landing]
//! wind = [19.4, 0.0]      # north, east (m/s): the velocity the air moves with
//! tilt = 0.05             # rad off upright at ignition, towards north
//! [landing.tuning]
//! guidance_time = 5.0
//! ```

use flop_studies::output::fixed;
use flop_studies::{
    About, CampaignPlan, Knob, Limit, Metric, Outcome, Output, RunSeed, ScenarioInfo, Series,
    Setting, Study, StudyError, TunePlan, TuningSeeds, Worse,
};
use serde::{Deserialize, Serialize};

use crate::rocket::baseline::Hoverslam;
use crate::rocket::campaign::{drawn, drawn_descent};
use crate::rocket::flight::{run_with, Pilot};
use crate::rocket::landing::{
    base_altitude, ignition_altitude, plant, Landing, LandingError, Touchdown, TouchdownLimits,
    LIMITS,
};
use crate::rocket::mission::{fly as fly_mission, Mission, PHASES};
use crate::rocket::{rigid_body, Rocket, M, N};
use crate::rocket::{world_velocity, S};
use crate::say;
use flop_runtime::Trajectory;

/// The rocket's study.
#[derive(Clone, Copy, Debug, Default)]
pub struct RocketStudy;

/// Who flies a landing burn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RocketPilot {
    /// FLOP.
    Flop,
    /// The profile-tracking throttle with a PD attitude loop (`[baseline]`).
    Baseline,
}

/// A rocket scenario: a landing burn from ignition, or the whole descent from the flip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "flight", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RocketScenario {
    /// The landing burn from ignition.
    LandingBurn {
        /// Who flies `run` and `sweep` (`compare` flies both).
        pilot: RocketPilot,
        /// The burn.
        landing: Landing,
        /// The baseline's settings.
        baseline: Hoverslam,
    },
    /// The five phases from the flip, flown by FLOP.
    Descent {
        /// The descent.
        mission: Mission,
    },
}

const PLANTS: [flop_studies::PlantInfo; 1] = [flop_studies::plant_info!(
    Rocket,
    include_str!("../rigid_bodies.rs")
)];

const SCENARIOS: [ScenarioInfo; 7] = [
    ScenarioInfo {
        name: "calm",
        about: "the landing burn from ignition at 1.9 km and 230 m/s, no wind",
    },
    ScenarioInfo {
        name: "wind-50",
        about: "the same in a 50 km/h wind",
    },
    ScenarioInfo {
        name: "wind-70",
        about: "the same in a 70 km/h wind",
    },
    ScenarioInfo {
        name: "wind-90",
        about: "the same in a 90 km/h wind",
    },
    ScenarioInfo {
        name: "tilted",
        about: "lit 5° off upright",
    },
    ScenarioInfo {
        name: "descent",
        about: "the whole descent from the flip at 100 km and 10,000 km/h, five phases",
    },
    ScenarioInfo {
        name: "descent-wind-50",
        about: "the same in a 50 km/h tailwind",
    },
];

const ABOUT: About = About {
    name: "rocket",
    title: "the rocket's landing burn and whole descent",
    section: "§5",
    plants: &PLANTS,
    scenarios: &SCENARIOS,
};

const LIMITS_OF_SETTINGS: [Limit; 14] = [
    Limit::within("landing.altitude", 20.0, 30_000.0, "m"),
    Limit::within("landing.descent_speed", 0.0, 1500.0, "m/s"),
    Limit::within("landing.drift", -1000.0, 1000.0, "m/s, north and east"),
    Limit::within("landing.offset", -1e5, 1e5, "m, north and east"),
    Limit::within("landing.tilt", -0.52, 0.52, "rad, under 30°"),
    Limit::within("landing.fuel", 0.0, 30_000.0, "kg"),
    Limit::within("landing.wind", -40.0, 40.0, "m/s, north and east"),
    Limit::above("landing.horizon", 0.0, 600.0, "s"),
    Limit::within("landing.uncertainty", 0.5, 1.5, "factors on the model"),
    Limit::within("mission.altitude", 40e3, 150e3, "m"),
    Limit::within("mission.speed", 0.0, 4000.0, "m/s"),
    Limit::within("mission.wind", -40.0, 40.0, "m/s, north and east"),
    Limit::above("mission.horizon", 0.0, 1800.0, "s"),
    Limit::within("mission.uncertainty", 0.5, 1.5, "factors on the model"),
];

const METRICS: [Metric; 11] = flop_studies::with_smoothness![
    Metric {
        key: "miss_m",
        label: "miss from the pad",
        unit: "m",
        decimals: 1,
        worse: Worse::Higher,
    },
    Metric {
        key: "down_mps",
        label: "speed down",
        unit: "m/s",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "across_mps",
        label: "speed across",
        unit: "m/s",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "tilt_deg",
        label: "tilt",
        unit: "°",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "rate_dps",
        label: "body rate",
        unit: "°/s",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "fuel_kg",
        label: "propellant burnt",
        unit: "kg",
        decimals: 0,
        worse: Worse::Higher,
    },
];

/// The scenario a name stands for.
pub fn defaults(name: &str) -> Option<RocketScenario> {
    let mut landing = Landing::nominal();
    match name {
        "calm" => {}
        "wind-50" => landing.wind = (50.0 / 3.6, 0.0),
        "wind-70" => landing.wind = (70.0 / 3.6, 0.0),
        "wind-90" => landing.wind = (90.0 / 3.6, 0.0),
        "tilted" => landing.tilt = 5f64.to_radians(),
        "descent" => {
            return Some(RocketScenario::Descent {
                mission: Mission::nominal(),
            })
        }
        "descent-wind-50" => {
            let mut mission = Mission::nominal();
            mission.wind = (50.0 / 3.6, 0.0);
            return Some(RocketScenario::Descent { mission });
        }
        _ => return None,
    }
    Some(RocketScenario::LandingBurn {
        pilot: RocketPilot::Flop,
        landing,
        baseline: Hoverslam::default(),
    })
}

fn pilot_of(pilot: RocketPilot, baseline: &Hoverslam) -> Pilot {
    match pilot {
        RocketPilot::Flop => Pilot::Flop,
        RocketPilot::Baseline => Pilot::Hoverslam(baseline.clone()),
    }
}

/// Flies a landing burn to touchdown (`None`: no touchdown within the horizon).
fn fly_landing(landing: &Landing, pilot: &Pilot) -> Result<Option<Touchdown>, StudyError> {
    run_with(landing, pilot).map_err(StudyError::run)
}

/// The touchdown's figures, printed.
fn report(label: &str, t: &Touchdown) {
    say!("{label:<9} {}", t.summary());
}

/// How a touchdown stands to the limits: within them, soft but off the pad, or over a
/// limit of speed, tilt or rate.
fn verdict(t: &Touchdown, limits: &TouchdownLimits) -> &'static str {
    let soft = t.vertical_speed <= limits.vertical_speed
        && t.horizontal_speed <= limits.horizontal_speed
        && t.tilt <= limits.tilt
        && t.rate <= limits.rate;
    match (soft, t.miss <= limits.miss) {
        (true, true) => "landed",
        (true, false) => "off the pad",
        (false, _) => "hard",
    }
}

/// A run's figures: the touchdown's (none without one), then how smooth the commands
/// were over `trajectory`, the whole run.
fn figures(t: Option<&Touchdown>, trajectory: &Trajectory<N, M>) -> Vec<Option<f64>> {
    let own = match t {
        None => vec![None; 6],
        Some(t) => vec![
            Some(t.miss),
            Some(t.vertical_speed),
            Some(t.horizontal_speed),
            Some(t.tilt.to_degrees()),
            Some(t.rate.to_degrees()),
            Some(t.fuel_used),
        ],
    };
    flop_studies::smoothness::appended(own, trajectory)
}

/// A plot of one series over the run.
fn over_time(
    t: &Touchdown,
    title: &str,
    y_label: &str,
    f: &dyn Fn(&flop_runtime::SVector<f64, N>) -> f64,
) -> (String, String, Vec<Series<'static>>) {
    let traj = &t.trajectory;
    let points = (0..traj.t.len())
        .step_by(10)
        .map(|k| (traj.t[k], f(&traj.x[k])))
        .collect();
    (
        title.to_string(),
        y_label.to_string(),
        vec![Series {
            label: "the stage",
            points,
        }],
    )
}

/// Stages a landing burn's CSV and plots under names starting `prefix`.
fn stage_landing(
    out: &mut Output,
    prefix: &str,
    landing: &Landing,
    t: &Touchdown,
) -> Result<(), StudyError> {
    let rocket = plant(landing);
    out.trajectory::<Rocket, N, M>(&format!("{prefix}.csv"), &t.trajectory)?;
    let plots = [
        (
            "altitude",
            over_time(
                t,
                "rocket landing burn: the base's height over the pad",
                "height [m]",
                &|x| base_altitude(&rocket, x),
            ),
        ),
        (
            "speed",
            over_time(t, "rocket landing burn: speed down", "speed [m/s]", &|x| {
                world_velocity(x).2
            }),
        ),
        (
            "throttle",
            over_time(
                t,
                "rocket landing burn: throttle (its floor is 0.57)",
                "throttle",
                &|x| x[S.throttle],
            ),
        ),
        (
            "tilt",
            over_time(
                t,
                "rocket landing burn: tilt from upright",
                "tilt [deg]",
                &|x| {
                    let (_, _, up) =
                        rigid_body::to_world(x[S.q0], x[S.q1], x[S.q2], x[S.q3], 1.0, 0.0, 0.0);
                    (-up).clamp(-1.0, 1.0).acos().to_degrees()
                },
            ),
        ),
    ];
    for (name, (title, y, series)) in plots {
        out.chart(
            &format!("{prefix}_{name}.svg"),
            (&title, "t [s]", &y),
            &series,
        )?;
    }
    Ok(())
}

/// `flop run` of the whole descent: each phase's start, the touchdown, the CSV (its
/// `phase` column says which phase flew each sample) and plots coloured by phase.
fn run_descent(mission: &Mission, out: &mut Output) -> Result<(), StudyError> {
    let result = fly_mission(mission).map_err(StudyError::run)?;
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
    out.trajectory::<Rocket, N, M>("descent.csv", t)?;
    out.chart(
        "descent_altitude.svg",
        ("rocket descent: altitude", "t [s]", "altitude [km]"),
        &by_phase(&|x| -x[S.down] / 1e3),
    )?;
    out.chart(
        "descent_speed.svg",
        ("rocket descent: speed", "t [s]", "speed [m/s]"),
        &by_phase(&|x| (x[S.u] * x[S.u] + x[S.v] * x[S.v] + x[S.w] * x[S.w]).sqrt()),
    )?;
    out.chart(
        "descent_pitch.svg",
        (
            "rocket descent: pitch above the northern horizon",
            "t [s]",
            "pitch [deg]",
        ),
        &by_phase(&|x| {
            let (bx, _, bz) =
                rigid_body::to_world(x[S.q0], x[S.q1], x[S.q2], x[S.q3], 1.0, 0.0, 0.0);
            (-bz).atan2(bx).to_degrees().rem_euclid(360.0)
        }),
    )
}

impl Study for RocketStudy {
    type Scenario = RocketScenario;

    fn about(&self) -> &About {
        &ABOUT
    }

    fn scenario(&self, name: &str) -> Option<RocketScenario> {
        defaults(name)
    }

    fn limits(&self) -> &[Limit] {
        &LIMITS_OF_SETTINGS
    }

    fn check(&self, s: &RocketScenario) -> Result<(), Setting> {
        // The model's own checks, each fault at its key in the scenario file.
        let at = |table: &'static str| {
            move |e: LandingError| match e {
                LandingError::Setting(b) => Setting::new(&format!("{table}.{}", b.key), b.message),
                other => Setting::whole(other.to_string()),
            }
        };
        match s {
            RocketScenario::LandingBurn {
                landing, baseline, ..
            } => {
                landing.check().map_err(at("landing"))?;
                baseline.check().map_err(at("baseline"))
            }
            RocketScenario::Descent { mission } => mission.check().map_err(at("mission")),
        }
    }

    fn run(&self, s: &RocketScenario, out: &mut Output) -> Result<(), StudyError> {
        match s {
            RocketScenario::LandingBurn {
                pilot,
                landing,
                baseline,
            } => {
                let t = fly_landing(landing, &pilot_of(*pilot, baseline))?.ok_or_else(|| {
                    StudyError::Run(format!(
                        "the stage did not touch down within the horizon of {} s",
                        landing.horizon
                    ))
                })?;
                say!(
                    "rocket (thesis §5.3), the landing burn from {} m at {} m/s",
                    fixed(landing.altitude, 0),
                    fixed(landing.descent_speed, 0)
                );
                let label = match pilot {
                    RocketPilot::Flop => "FLOP",
                    RocketPilot::Baseline => "baseline",
                };
                report(label, &t);
                stage_landing(out, "landing", landing, &t)
            }
            RocketScenario::Descent { mission } => run_descent(mission, out),
        }
    }

    fn baseline(&self, s: &RocketScenario) -> Result<&'static str, String> {
        match s {
            RocketScenario::LandingBurn { .. } => {
                Ok("a profile-tracking throttle with a PD attitude loop")
            }
            RocketScenario::Descent { .. } => Err("takes the landing burn's scenarios: the baseline (a profile-tracking throttle with a PD attitude loop) flies the landing burn only, and no baseline flies the whole descent".into()),
        }
    }

    fn compare(&self, s: &RocketScenario, out: &mut Output) -> Result<(), StudyError> {
        let RocketScenario::LandingBurn {
            landing, baseline, ..
        } = s
        else {
            return Err(self.refuse("compare", &self.baseline(s).unwrap_err()));
        };
        let touch = |pilot: &Pilot| {
            fly_landing(landing, pilot)?.ok_or_else(|| {
                StudyError::Run(format!(
                    "the stage did not touch down within the horizon of {} s",
                    landing.horizon
                ))
            })
        };
        let flop = touch(&Pilot::Flop)?;
        let base = touch(&Pilot::Hoverslam(baseline.clone()))?;
        say!(
            "rocket (thesis §5.3): FLOP against a profile-tracking throttle with a PD attitude loop, from {} m at {} m/s",
            fixed(landing.altitude, 0),
            fixed(landing.descent_speed, 0)
        );
        report("FLOP", &flop);
        report("baseline", &base);
        stage_landing(out, "landing", landing, &flop)?;
        stage_landing(out, "baseline", landing, &base)
    }

    fn campaign(&self, s: &RocketScenario) -> Result<CampaignPlan, String> {
        let success = format!(
            "touchdown at most {} m/s down, {} m/s across, {}° of tilt, {}°/s, within {} m of the pad",
            LIMITS.vertical_speed,
            LIMITS.horizontal_speed,
            fixed(LIMITS.tilt.to_degrees(), 0),
            fixed(LIMITS.rate.to_degrees(), 0),
            LIMITS.miss
        );
        let draws = match s {
            RocketScenario::LandingBurn { .. } => "a wind of 0-50 km/h from any direction; 200-260 m/s down at ignition with 5-9 t of propellant, lit where the schedule says; a drift of 0-3 m/s and an offset of 0-20 m in any direction; a tilt of ±2°; the dry mass ±5 %, the axial and cross-flow coefficients ±20 %, the thrust ±3 %, which the controller does not know",
            RocketScenario::Descent { .. } => "a wind of 0-50 km/h from any direction at every height; the dry mass ±5 %, the axial and cross-flow coefficients ±20 %, the thrust ±3 %, which the controller does not know",
        };
        Ok(CampaignPlan {
            draws: draws.into(),
            success,
            metrics: &METRICS,
            rank_by: 0,
            // The landing's and the descent's constants (the schedule, the guidance's
            // times and bounds, the approach speed, the velocity weight) were chosen
            // on the first 200 runs of seed 0 (`rocket/mission.rs`, `docs/models/rocket.md`).
            tuning_seeds: Some(TuningSeeds { base: 0, runs: 200 }),
            default_runs: 200,
        })
    }

    fn draw(&self, s: &RocketScenario, run: RunSeed) -> RocketScenario {
        match s {
            RocketScenario::LandingBurn {
                pilot,
                landing,
                baseline,
            } => {
                let d = drawn(run.base, run.index);
                RocketScenario::LandingBurn {
                    pilot: *pilot,
                    landing: Landing {
                        altitude: ignition_altitude(d.descent_speed, d.fuel, &landing.tuning),
                        tuning: landing.tuning.clone(),
                        horizon: landing.horizon,
                        ..d
                    },
                    baseline: baseline.clone(),
                }
            }
            RocketScenario::Descent { mission } => {
                let d = drawn_descent(run.base, run.index);
                RocketScenario::Descent {
                    mission: Mission {
                        wind: d.wind,
                        uncertainty: d.uncertainty,
                        ..mission.clone()
                    },
                }
            }
        }
    }

    fn outcome(&self, s: &RocketScenario) -> Result<Outcome, StudyError> {
        let (touchdown, values) = match s {
            RocketScenario::LandingBurn {
                pilot,
                landing,
                baseline,
            } => {
                let touchdown = fly_landing(landing, &pilot_of(*pilot, baseline))?;
                let values = match &touchdown {
                    Some(t) => figures(Some(t), &t.trajectory),
                    None => vec![None; METRICS.len()],
                };
                (touchdown, values)
            }
            RocketScenario::Descent { mission } => {
                // The descent keeps its whole run beside the touchdown's figures.
                let result = fly_mission(mission).map_err(StudyError::run)?;
                let values = figures(result.touchdown.as_ref(), &result.trajectory);
                (result.touchdown, values)
            }
        };
        let verdict = touchdown
            .as_ref()
            .map_or("no touchdown", |t| verdict(t, &LIMITS));
        Ok(Outcome {
            success: verdict == "landed",
            verdict,
            values,
        })
    }

    fn tuning(&self, s: &RocketScenario) -> Result<TunePlan, String> {
        let knobs = match s {
            RocketScenario::LandingBurn { pilot, .. } => {
                if *pilot != RocketPilot::Flop {
                    return Err("tunes FLOP's guidance; this scenario's pilot is the baseline (write `pilot = \"flop\"`)".into());
                }
                vec![
                    Knob {
                        key: "landing.tuning.guidance_time",
                        min: 1.0,
                        max: 30.0,
                        log: true,
                    },
                    Knob {
                        key: "landing.tuning.dtau",
                        min: 0.05,
                        max: 20.0,
                        log: true,
                    },
                ]
            }
            RocketScenario::Descent { .. } => vec![
                Knob {
                    key: "mission.tuning.guidance_time",
                    min: 0.5,
                    max: 30.0,
                    log: true,
                },
                Knob {
                    key: "mission.tuning.max_lean",
                    min: 1f64.to_radians(),
                    max: 45f64.to_radians(),
                    log: true,
                },
            ],
        };
        Ok(TunePlan {
            knobs,
            score: "the miss from the pad (m), among touchdowns within the limits of speed, tilt and rate".into(),
        })
    }

    fn score(&self, s: &RocketScenario) -> Result<Option<f64>, StudyError> {
        let o = self.outcome(s)?;
        Ok(match o.verdict {
            "landed" | "off the pad" => o.values[0],
            _ => None,
        })
    }
}
