//! The car of chapter 3 as a study: cruise control with torque limits (§3.3), a corner
//! under the turning-radius strategy or the track potential (§3.4-3.5) against LQR, the
//! four obstacle scenarios through the car's sensors and estimator (§3.5-3.6) with
//! their campaigns, and the laps of §3.7.
//!
//! A scenario file names its study (`study = "obstacle"`) and sets what it changes:
//!
//! ```toml
//! scenario = "crossing"
//! study = "obstacle"
//! sight = "sensors"      # or "perfect"
//! seed = 4               # the sensors' noise
//! [other]                # the red-light runner, in the road's frame
//! speed = 12.0
//! ```

mod plots;
mod run;

use flop_studies::output::shortest;
use flop_studies::{
    About, CampaignPlan, Limit, Metric, Outcome, Output, RunSeed, ScenarioInfo, Setting, Study,
    StudyError, TuningSeeds, Worse,
};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::car::bike::Bike;
use crate::car::campaign::drawn_placement;
use crate::car::cornering;
use crate::car::cruise::{Cruise, Limits};
use crate::car::laps;
use crate::car::obstacles::{placement, Placement, RunError};

/// The car's study.
#[derive(Clone, Copy, Debug, Default)]
pub struct CarStudy;

/// Which obstacle scenario of §3.5-3.6.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Obstacle {
    /// (a) A car parked on the 70 m corner.
    Corner,
    /// (b) An oncoming car in our lane.
    Frontal,
    /// (c) A faster car from behind.
    RearEnd,
    /// (d) A red-light runner.
    Crossing,
}

impl Obstacle {
    /// Its name in `car::obstacles::scenarios`.
    pub fn name(self) -> &'static str {
        match self {
            Obstacle::Corner => "corner",
            Obstacle::Frontal => "frontal",
            Obstacle::RearEnd => "rear-end",
            Obstacle::Crossing => "crossing",
        }
    }
}

/// How a command outside the actuators' limits is brought back (the scenario key
/// `saturation`): `flop_runtime::Saturation`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SaturationKey {
    /// Each command clamped to its own limits (the thesis's runs).
    Clamp,
    /// The law's push scaled as a whole into the limits, its direction kept.
    Scale,
    /// The steering's push and the torques' scaled each on its own.
    ScaleApart,
}

impl SaturationKey {
    /// The runtime's setting, and the groups scaled together (steering, rear and front
    /// torque).
    pub fn saturation(self) -> (flop_runtime::Saturation, [u8; 3]) {
        match self {
            SaturationKey::Clamp => (flop_runtime::Saturation::Clamp, [0, 0, 0]),
            SaturationKey::Scale => (flop_runtime::Saturation::Scale, [0, 0, 0]),
            SaturationKey::ScaleApart => (flop_runtime::Saturation::Scale, [0, 1, 1]),
        }
    }
}

/// How the car sees in an obstacle scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sight {
    /// Through its sensors and its estimator, and the other vehicle through its range
    /// sensors and a track.
    Sensors,
    /// Perfect state, and the other vehicle exactly within the sensors' field of view.
    Perfect,
}

/// Which steering strategy of §3.4 a corner is driven with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Steering {
    /// The turning-radius penalty (eq 112-113), at any radius.
    TurningRadius,
    /// The track potential (eq 114) alone, on the 70 m turn.
    Track,
}

/// Which track a lap study drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrackName {
    /// The 180° hairpin of §3.7, driven once.
    Hairpin,
    /// Monza, built from straights and arcs.
    Monza,
}

/// How the cruise controller meets its torque limits (§3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CruiseLimits {
    /// Eq 109's Gaussian penalty on the torques.
    Penalty,
    /// No penalty, no limit.
    Ignored,
    /// No penalty; the torques clipped at the limits.
    Clipped,
}

impl CruiseLimits {
    fn limits(self) -> Limits {
        match self {
            CruiseLimits::Penalty => Limits::Penalty,
            CruiseLimits::Ignored => Limits::Ignored,
            CruiseLimits::Clipped => Limits::Clipped,
        }
    }
}

/// A car scenario: one of the car's studies with every setting it takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "study", rename_all = "kebab-case", deny_unknown_fields)]
pub enum CarScenario {
    /// Cruise control from 10 to 30 m/s and back (eq 107-110).
    Cruise {
        /// How the torque limits are met.
        limits: CruiseLimits,
    },
    /// A corner from straight running.
    Cornering {
        /// The strategy.
        steering: Steering,
        /// The corner's radius (m, > 0 turning left; the track potential's is 70 m).
        radius: f64,
        /// Straight running at this speed at the start (m/s).
        start_speed: f64,
        /// The run's length (s).
        horizon: f64,
        /// `compare`'s weight q_V on (V − V_T)² in the cost FLOP and LQR share
        /// (`car::comparison`).
        speed_weight: f64,
    },
    /// An obstacle scenario of §3.5-3.6.
    Obstacle {
        /// Which.
        obstacle: Obstacle,
        /// How the car sees.
        sight: Sight,
        /// The sensors' noise seed.
        seed: u64,
        /// Our car's speed at the start (m/s).
        start_speed: f64,
        /// The run's length (s).
        horizon: f64,
        /// The other vehicle.
        other: Placement,
        /// How a command outside the limits is brought back.
        saturation: SaturationKey,
    },
    /// Laps of a track under its plan.
    Laps {
        /// The track.
        track: TrackName,
        /// Laps to drive (the hairpin is driven once).
        laps: usize,
        /// Straight running at this speed on the line at the start (m/s).
        start_speed: f64,
    },
}

const PLANTS: [flop_studies::PlantInfo; 2] = [
    flop_studies::plant_info!(Bike, include_str!("../../car/plants.rs")),
    flop_studies::plant_info!(Cruise, include_str!("../../car/plants.rs")),
];

const SCENARIOS: [ScenarioInfo; 9] = [
    ScenarioInfo {
        name: "cornering",
        about: "the 70 m corner under the turning-radius strategy, from 15 m/s",
    },
    ScenarioInfo {
        name: "track",
        about: "the 70 m corner with the track potential (eq 114) instead",
    },
    ScenarioInfo {
        name: "cruise",
        about:
            "cruise control 10 → 30 → 10 m/s within the torque limits of eq 109 (the 3-state model)",
    },
    ScenarioInfo {
        name: "parked",
        about: "obstacle (a): a car parked on the 70 m corner, through the estimator",
    },
    ScenarioInfo {
        name: "frontal",
        about: "obstacle (b): an oncoming car in our lane, through the estimator",
    },
    ScenarioInfo {
        name: "rear-end",
        about: "obstacle (c): a faster car from behind, through the estimator",
    },
    ScenarioInfo {
        name: "crossing",
        about: "obstacle (d): a red-light runner, through the estimator",
    },
    ScenarioInfo {
        name: "hairpin",
        about: "laps: the 180° hairpin of §3.7 with the searched plan",
    },
    ScenarioInfo {
        name: "monza",
        about: "laps: ten laps of Monza from 20 m/s",
    },
];

const ABOUT: About = About {
    name: "car",
    title: "the car: cruise, cornering, obstacles, laps",
    section: "§3",
    plants: &PLANTS,
    scenarios: &SCENARIOS,
};

const LIMITS: [Limit; 7] = [
    Limit::within("start_speed", 1.0, 60.0, "m/s"),
    Limit::above("horizon", 0.0, 3600.0, "s"),
    Limit::within("speed_weight", 0.0, 1e6, "q_V"),
    Limit::within("other.along", -1e4, 1e4, "m along our lane"),
    Limit::within("other.offset", -1e4, 1e4, "m to its left"),
    Limit::within("other.heading", -7.0, 7.0, "rad from the road's heading"),
    Limit::within("other.speed", -60.0, 60.0, "m/s"),
];

/// The cornering runs' and their campaign's figures.
const CORNER_METRICS: [Metric; 9] = flop_studies::with_smoothness![
    Metric {
        key: "speed_mps",
        label: "settled speed",
        unit: "m/s",
        decimals: 2,
        worse: Worse::Lower,
    },
    Metric {
        key: "radius_error_pct",
        label: "settled radius off the corner's",
        unit: "%",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "lateral_g",
        label: "lateral acceleration",
        unit: "g",
        decimals: 3,
        worse: Worse::Lower,
    },
    Metric {
        key: "radius",
        label: "the corner's radius",
        unit: "m",
        decimals: 1,
        worse: Worse::Lower,
    },
];

/// The obstacle campaigns' figures.
const OBSTACLE_METRICS: [Metric; 9] = flop_studies::with_smoothness![
    Metric {
        key: "clearance_m",
        label: "least distance between the cars",
        unit: "m",
        decimals: 3,
        worse: Worse::Lower,
    },
    Metric {
        key: "out_of_lane_s",
        label: "time out of our lane",
        unit: "s",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "peak_lateral_g",
        label: "peak lateral acceleration",
        unit: "g",
        decimals: 3,
        worse: Worse::Higher,
    },
    Metric {
        key: "lowest_speed_mps",
        label: "lowest speed",
        unit: "m/s",
        decimals: 2,
        worse: Worse::Lower,
    },
];

/// The range a cornering campaign draws the radius from (m).
pub const CAMPAIGN_RADII: (f64, f64) = (30.0, 200.0);
/// ... and the start speed (m/s).
pub const CAMPAIGN_START_SPEEDS: (f64, f64) = (10.0, 20.0);

/// The scenario a name stands for.
pub fn defaults(name: &str) -> Option<CarScenario> {
    let obstacle = |obstacle: Obstacle| {
        let built = crate::car::obstacles::scenarios()
            .into_iter()
            .find(|(n, _)| *n == obstacle.name())?
            .1;
        Some(CarScenario::Obstacle {
            obstacle,
            sight: Sight::Sensors,
            seed: 0,
            start_speed: built.start_speed,
            horizon: built.horizon,
            other: placement(obstacle.name())?,
            saturation: SaturationKey::Clamp,
        })
    };
    let corner = |steering| CarScenario::Cornering {
        steering,
        radius: 70.0,
        start_speed: cornering::START_SPEED,
        horizon: cornering::HORIZON,
        speed_weight: crate::car::comparison::SPEED_WEIGHTS[1],
    };
    match name {
        "cornering" => Some(corner(Steering::TurningRadius)),
        "track" => Some(corner(Steering::Track)),
        "cruise" => Some(CarScenario::Cruise {
            limits: CruiseLimits::Penalty,
        }),
        "parked" => obstacle(Obstacle::Corner),
        "frontal" => obstacle(Obstacle::Frontal),
        "rear-end" => obstacle(Obstacle::RearEnd),
        "crossing" => obstacle(Obstacle::Crossing),
        "hairpin" => Some(CarScenario::Laps {
            track: TrackName::Hairpin,
            laps: 1,
            start_speed: laps::HAIRPIN_START_SPEED,
        }),
        "monza" => Some(CarScenario::Laps {
            track: TrackName::Monza,
            laps: laps::MONZA_LAPS,
            start_speed: laps::MONZA_START_SPEED,
        }),
        _ => None,
    }
}

impl Study for CarStudy {
    type Scenario = CarScenario;

    fn about(&self) -> &About {
        &ABOUT
    }

    fn scenario(&self, name: &str) -> Option<CarScenario> {
        defaults(name)
    }

    fn quick(&self, s: &CarScenario) -> &'static str {
        match s {
            CarScenario::Cornering { .. } | CarScenario::Obstacle { .. } => "horizon = 1.0\n",
            CarScenario::Laps {
                track: TrackName::Monza,
                ..
            } => "laps = 1\n",
            _ => "",
        }
    }

    fn limits(&self) -> &[Limit] {
        &LIMITS
    }

    fn check(&self, s: &CarScenario) -> Result<(), Setting> {
        match s {
            CarScenario::Cornering {
                steering, radius, ..
            } => {
                if !(radius.is_finite() && radius.abs() >= 5.0 && radius.abs() <= 1e4) {
                    return Err(Setting::new(
                        "radius",
                        format!(
                            "must be finite with 5 m ≤ |radius| ≤ 10 km (> 0 turns left), found {}",
                            shortest(*radius)
                        ),
                    ));
                }
                if *steering == Steering::Track && *radius != 70.0 {
                    return Err(Setting::new(
                        "radius",
                        "the track potential is laid on the 70 m turn: write radius = 70.0, or steering = \"turning-radius\"",
                    ));
                }
                Ok(())
            }
            CarScenario::Obstacle {
                obstacle, other, ..
            } => {
                if *obstacle == Obstacle::Corner && other.speed != 0.0 {
                    return Err(Setting::new(
                        "other.speed",
                        "the corner's car is parked: its speed is 0 (a car under way on the bend would drive straight off it)",
                    ));
                }
                let built = run::obstacle_scenario(s).map_err(|e| Setting::whole(e.to_string()))?;
                // The model's own checks: the keys this scenario has, at their place.
                built.check().map_err(|e| match e {
                    RunError::Setting(b) => match b.key.as_str() {
                        "start_speed" => Setting::new("start_speed", b.message),
                        "other_speed" => Setting::new("other.speed", b.message),
                        _ => Setting::whole(b.to_string()),
                    },
                    other => Setting::whole(other.to_string()),
                })
            }
            CarScenario::Laps { track, laps, .. } => {
                if *track == TrackName::Hairpin && *laps != 1 {
                    return Err(Setting::new(
                        "laps",
                        "the hairpin is an open track, driven once: write 1, or `track = \"monza\"` for laps",
                    ));
                }
                if !(1..=100).contains(laps) {
                    return Err(Setting::new("laps", format!("must be 1-100, found {laps}")));
                }
                Ok(())
            }
            CarScenario::Cruise { .. } => Ok(()),
        }
    }

    fn run(&self, s: &CarScenario, out: &mut Output) -> Result<(), StudyError> {
        run::run(s, out)
    }

    fn baseline(&self, s: &CarScenario) -> Result<&'static str, String> {
        match s {
            CarScenario::Cornering { steering: Steering::TurningRadius, .. } => Ok("LQR at the steady turn of 0.9 × the highest speed the actuators hold, on one cost with FLOP (`car::comparison`)"),
            CarScenario::Cornering { steering: Steering::Track, .. } => Err("compares the turning-radius strategy (`--scenario cornering`); the track potential is compared with it by `cargo run --release -p models --bin car`".into()),
            CarScenario::Cruise { .. } => Ok("the same cruise control with its torques clipped at the limits instead of eq 109's penalty"),
            CarScenario::Obstacle { .. } => Err("takes the cornering and cruise scenarios: LQR, the car's baseline, has no way to take the obstacle's penalty, so it would drive into the obstacle by construction".into()),
            CarScenario::Laps { .. } => Err("takes the cornering and cruise scenarios: the lap study of §3.7 compares plans (`cargo run --release -p models --example laps`), not controllers".into()),
        }
    }

    fn compare(&self, s: &CarScenario, out: &mut Output) -> Result<(), StudyError> {
        run::compare(s, out)
    }

    fn campaign(&self, s: &CarScenario) -> Result<CampaignPlan, String> {
        match s {
            CarScenario::Cornering {
                steering: Steering::TurningRadius,
                ..
            } => Ok(CampaignPlan {
                draws: format!(
                    "the corner's radius {}-{} m and the start speed {}-{} m/s, uniformly",
                    CAMPAIGN_RADII.0, CAMPAIGN_RADII.1, CAMPAIGN_START_SPEEDS.0, CAMPAIGN_START_SPEEDS.1
                ),
                success: "the car settles onto its corner: the mean radius of the last 10 s within 5 % of the corner's, steady to 1 %".into(),
                metrics: &CORNER_METRICS,
                rank_by: 1,
                tuning_seeds: None,
                default_runs: 100,
            }),
            CarScenario::Obstacle { obstacle, sight, .. } => {
                let through = match sight {
                    Sight::Sensors => "; the sensors' noise seeded per run",
                    Sight::Perfect => "",
                };
                let draws = match obstacle {
                    Obstacle::Corner => "where the car is parked, 50-130 m along the bend, and its offset in the lane, ±0.5 m",
                    Obstacle::Frontal => "the oncoming car's speed, 10-20 m/s, its distance, 80-160 m, and its offset, ±0.5 m",
                    Obstacle::RearEnd => "the car from behind's speed, 20-30 m/s, and its distance, 30-80 m",
                    Obstacle::Crossing => "the runner's speed, 10-20 m/s, when it reaches our lane's centre, ±1 s of us at 15 m/s, its side and its angle, up to 30° off square",
                };
                Ok(CampaignPlan {
                    draws: format!("{draws}, uniformly{through}"),
                    success: "clear by the safety margin: the footprints never come within 0.5 m (models::car::obstacles::SAFETY_MARGIN)".into(),
                    metrics: &OBSTACLE_METRICS,
                    rank_by: 0,
                    // The obstacle terms' weights, widths, look-ahead and the yield's
                    // settings were chosen by scans on seed 0's first 200 runs
                    // (`docs/models/car.md`).
                    tuning_seeds: Some(TuningSeeds { base: 0, runs: 200 }),
                    default_runs: 200,
                })
            }
            CarScenario::Cornering { steering: Steering::Track, .. } => Err("has no campaign: the track potential is laid on the one 70 m turn (`--scenario cornering` has one over radii and start speeds)".into()),
            CarScenario::Cruise { .. } => Err("has no campaign: the cruise run of §3.3 draws nothing (its two speed steps are the study)".into()),
            CarScenario::Laps { .. } => Err("has no campaign: a lap under its plan draws nothing, and ten laps of Monza already show the spread (`docs/models/car.md`)".into()),
        }
    }

    fn draw(&self, s: &CarScenario, run: RunSeed) -> CarScenario {
        match s {
            CarScenario::Cornering {
                steering,
                horizon,
                speed_weight,
                ..
            } => {
                let mut rng = run.rng();
                CarScenario::Cornering {
                    steering: *steering,
                    radius: rng.gen_range(CAMPAIGN_RADII.0..=CAMPAIGN_RADII.1),
                    start_speed: rng.gen_range(CAMPAIGN_START_SPEEDS.0..=CAMPAIGN_START_SPEEDS.1),
                    horizon: *horizon,
                    speed_weight: *speed_weight,
                }
            }
            CarScenario::Obstacle {
                obstacle,
                sight,
                start_speed,
                horizon,
                other,
                saturation,
                ..
            } => CarScenario::Obstacle {
                obstacle: *obstacle,
                sight: *sight,
                saturation: *saturation,
                // The seed the study's own campaigns give each run's sensors.
                seed: run.base.wrapping_add(run.index) & (i64::MAX as u64),
                start_speed: *start_speed,
                horizon: *horizon,
                other: drawn_placement(obstacle.name(), run.base, run.index).unwrap_or(*other),
            },
            other => other.clone(),
        }
    }

    fn outcome(&self, s: &CarScenario) -> Result<Outcome, StudyError> {
        run::outcome(s)
    }

    fn tuning(&self, s: &CarScenario) -> Result<flop_studies::TunePlan, String> {
        Err(match s {
            CarScenario::Cornering { .. } => "has nothing to tune here: the corner's weights are eq 112-113's, and the speed weight that decides FLOP against LQR is studied in `docs/models/car.md` (`car::comparison`)",
            CarScenario::Cruise { .. } => "has nothing to tune: the cruise weights are the thesis's (eq 107-110)",
            CarScenario::Obstacle { .. } => "has nothing to tune here: the obstacle terms' weights were chosen by the scans of `docs/models/car.md` on the campaign's tuning seeds, which a search on one run would overfit",
            CarScenario::Laps { .. } => "is tuned by its own search: the plan's switching points by argmin (`cargo run --release -p models --example laps`)",
        }
        .into())
    }
}
