//! The MRI micro-robot of chapter 6 as a study: a robot through the nine waypoints or
//! along a Bézier path under FLOP or the PD baseline, the two compared, both robot
//! designs side by side (`designs`), a campaign of moved starts behind the cameras, and
//! FLOP's direction weight and Δτ tuned.
//!
//! ```toml
//! scenario = "3-d"
//! pilot = "flop"         # or "pd"
//! [mission]
//! design = "ssnd"
//! camera = true
//! [mission.tuning]
//! direction = 10.0
//! ```

use flop_runtime::SVector;
use flop_studies::output::fixed;
use flop_studies::{
    About, CampaignPlan, Knob, Limit, Metric, Outcome, Output, RunSeed, ScenarioInfo, Series,
    Setting, Study, StudyError, TunePlan, Worse,
};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::microrobot::baseline::PdGains;
use crate::microrobot::flight::{attitude, MicroRobotError, Steering};
use crate::microrobot::mission::{
    fly_mission_steered, position, Mission, RobotOutcome as Run, Route,
};
use crate::microrobot::{Design, MicroRobot, M, N};
use crate::say;

/// The micro-robot's study.
#[derive(Clone, Copy, Debug, Default)]
pub struct MicroRobotStudy;

/// Who steers the robot in `run` and `sweep` (`compare` flies both).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RobotPilot {
    /// FLOP re-linearised every step.
    Flop,
    /// The PD baseline ([`crate::microrobot::baseline`]).
    Pd,
}

/// A micro-robot scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MicroRobotScenario {
    /// Who steers `run` and `sweep`.
    pub pilot: RobotPilot,
    /// `run` flies both designs on the route, side by side, under the pilot: the
    /// robot-design comparison of §6.6 (the `designs` scenario).
    pub both_designs: bool,
    /// The run.
    pub mission: Mission,
    /// The PD baseline's gains.
    pub baseline: PdGains,
}

impl MicroRobotScenario {
    fn steering(&self, pilot: RobotPilot) -> Steering {
        match pilot {
            RobotPilot::Flop => Steering::Flop,
            RobotPilot::Pd => Steering::Pd(self.baseline),
        }
    }
}

/// The requirement on a Bézier run of the campaign (ours: the thesis states none): an
/// RMS error within 2 mm, a quarter of the robot's length, over the traversal...
pub const PATH_RMS_LIMIT: f64 = 2.0;
/// ... and the end within 1 mm of the path's.
pub const PATH_END_LIMIT: f64 = 1.0;
/// How far a campaign moves the start (mm), each coordinate, uniformly.
pub const START_SHIFT: f64 = 1.0;

const PLANTS: [flop_studies::PlantInfo; 1] = [flop_studies::plant_info!(
    MicroRobot,
    include_str!("../rigid_bodies.rs")
)];

const SCENARIOS: [ScenarioInfo; 7] = [
    ScenarioInfo {
        name: "waypoints",
        about: "SFNU through nine waypoints to Table 9's pose from Table 10's first start",
    },
    ScenarioInfo {
        name: "waypoints-2",
        about: "the same from the second start",
    },
    ScenarioInfo {
        name: "linear",
        about: "SSND along a straight 20 mm Bézier path",
    },
    ScenarioInfo {
        name: "horizontal",
        about: "SSND along a quarter turn in the horizontal plane",
    },
    ScenarioInfo {
        name: "vertical",
        about: "SSND along a climb in the vertical plane",
    },
    ScenarioInfo {
        name: "3-d",
        about: "SSND along a climbing turn",
    },
    ScenarioInfo {
        name: "designs",
        about: "SFNU and SSND along the climbing turn, side by side (the designs compared)",
    },
];

const ABOUT: About = About {
    name: "microrobot",
    title: "the MRI-driven micro-robot",
    section: "§6",
    plants: &PLANTS,
    scenarios: &SCENARIOS,
};

const LIMITS: [Limit; 11] = [
    Limit::above("mission.duration", 0.0, 3600.0, "s, the path's duration"),
    Limit::above("mission.radius", 0.0, 50.0, "mm: the pool is 50 mm wide"),
    Limit::above("mission.horizon", 0.0, 3600.0, "s"),
    Limit::within(
        "mission.noise.position",
        0.0,
        10.0,
        "mm, a standard deviation",
    ),
    Limit::within("mission.noise.angle", 0.0, 3.2, "rad, a standard deviation"),
    Limit::above(
        "mission.noise.smoothing",
        0.0,
        1.0,
        "the new difference's weight",
    ),
    Limit::within("mission.tuning", 0.0, 1e9, "FLOP's weights and Δτ"),
    Limit::above("mission.tuning.force", 0.0, 1e9, "R, positive definite"),
    Limit::above("mission.tuning.dtau", 0.0, 1e3, "s"),
    Limit::within("mission.start_shift", -20.0, 20.0, "mm, x y z"),
    Limit::within("baseline", 0.0, 1e6, "the PD gains"),
];

const WAYPOINT_METRICS: [Metric; 10] = flop_studies::with_smoothness![
    Metric {
        key: "worst_pass_mm",
        label: "worst closest approach",
        unit: "mm",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "final_miss_mm",
        label: "final miss",
        unit: "mm",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "arrival_s",
        label: "last waypoint reached",
        unit: "s",
        decimals: 1,
        worse: Worse::Higher,
    },
    Metric {
        key: "pitch_error_deg",
        label: "final pitch error",
        unit: "°",
        decimals: 1,
        worse: Worse::Higher,
    },
    Metric {
        key: "yaw_error_deg",
        label: "final yaw error",
        unit: "°",
        decimals: 1,
        worse: Worse::Higher,
    },
];

const PATH_METRICS: [Metric; 10] = flop_studies::with_smoothness![
    Metric {
        key: "rms_error_mm",
        label: "RMS error",
        unit: "mm",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "max_error_mm",
        label: "largest error",
        unit: "mm",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "final_error_mm",
        label: "final error",
        unit: "mm",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "pitch_error_deg",
        label: "final pitch error",
        unit: "°",
        decimals: 1,
        worse: Worse::Higher,
    },
    Metric {
        key: "yaw_error_deg",
        label: "final yaw error",
        unit: "°",
        decimals: 1,
        worse: Worse::Higher,
    },
];

/// The scenario a name stands for.
pub fn defaults(name: &str) -> Option<MicroRobotScenario> {
    let (design, route) = match name {
        "waypoints" => (Design::Sfnu, Route::Waypoints1),
        "waypoints-2" => (Design::Sfnu, Route::Waypoints2),
        "linear" => (Design::Ssnd, Route::Linear),
        "horizontal" => (Design::Ssnd, Route::Horizontal),
        "vertical" => (Design::Ssnd, Route::Vertical),
        "3-d" | "designs" => (Design::Ssnd, Route::Spatial),
        _ => return None,
    };
    Some(MicroRobotScenario {
        pilot: RobotPilot::Flop,
        both_designs: name == "designs",
        mission: Mission::new(design, route),
        baseline: PdGains::default(),
    })
}

fn fly(mission: &Mission, steering: Steering) -> Result<Run, StudyError> {
    fly_mission_steered(mission, steering).map_err(StudyError::run)
}

/// The run's figures, printed.
fn report(label: &str, run: &Run) {
    let (pitch, yaw) = run.attitude_errors();
    match run {
        Run::Waypoints(w) => say!(
            "{label:<10} waypoints passed within {} mm (worst), the last reached {}; final position {} mm from the target; pitch error {}°, yaw error {}°",
            fixed(w.misses.iter().copied().fold(0.0, f64::max), 2),
            w.arrival
                .map_or("never".to_string(), |t| format!("after {} s", fixed(t, 1))),
            fixed(w.final_miss, 2),
            fixed(pitch.to_degrees(), 1),
            fixed(yaw.to_degrees(), 1)
        ),
        Run::Path(p) => say!(
            "{label:<10} {} path: RMS error {} mm, max {} mm, final {} mm ({} mm {}); pitch error {}°, yaw error {}°",
            p.shape.name(),
            fixed(p.rms_error, 2),
            fixed(p.max_error, 2),
            fixed(p.final_error, 2),
            fixed(p.final_below.abs(), 2),
            if p.final_below > 0.0 { "below" } else { "above" },
            fixed(pitch.to_degrees(), 1),
            fixed(yaw.to_degrees(), 1)
        ),
    }
}

/// Stages the plots of a run under names starting `prefix`: the path seen from above
/// and from the side against the reference, the attitude and the force.
pub fn stage_plots(
    out: &mut Output,
    prefix: &str,
    mission: &Mission,
    run: &Run,
) -> Result<(), StudyError> {
    let traj = run.trajectory();
    let every = |f: &dyn Fn(usize) -> (f64, f64)| (0..traj.t.len()).step_by(20).map(f).collect();
    let reference = mission.reference_points();
    let plane = |a: usize, b: usize, sign: f64| {
        let robot: Vec<(f64, f64)> = every(&|k| {
            let p = position(&traj.x[k]);
            (p[a], sign * p[b])
        });
        let wanted: Vec<(f64, f64)> = reference.iter().map(|p| (p[a], sign * p[b])).collect();
        (robot, wanted)
    };
    let label = match mission.route.path() {
        Some(_) => "the Bézier path",
        None => "the waypoints",
    };
    let name = mission.design.name();
    for (view, title, y, (robot, wanted)) in [
        ("top", "seen from above", "Y [mm]", plane(0, 1, 1.0)),
        (
            "side",
            "seen from the side",
            "height, −Z [mm]",
            plane(0, 2, -1.0),
        ),
    ] {
        out.chart(
            &format!("{prefix}_{view}.svg"),
            (&format!("micro-robot {name}: {title}"), "X [mm]", y),
            &[
                Series {
                    label: name,
                    points: robot,
                },
                Series {
                    label,
                    points: wanted,
                },
            ],
        )?;
    }
    let deg = |f: fn(&SVector<f64, N>) -> f64| -> Vec<(f64, f64)> {
        every(&|k| (traj.t[k], f(&traj.x[k]).to_degrees()))
    };
    out.chart(
        &format!("{prefix}_attitude.svg"),
        (
            &format!("micro-robot {name}: attitude"),
            "t [s]",
            "angle [deg]",
        ),
        &[
            Series {
                label: "pitch",
                points: deg(|x| attitude(x).0),
            },
            Series {
                label: "yaw",
                points: deg(|x| attitude(x).1),
            },
        ],
    )?;
    let force = |i: usize| -> Vec<(f64, f64)> { every(&|k| (traj.t[k], traj.u[k][i])) };
    out.chart(
        &format!("{prefix}_force.svg"),
        (
            &format!("micro-robot {name}: the coils' force (at most 36 µN in norm)"),
            "t [s]",
            "force [µN]",
        ),
        &[
            Series {
                label: "X",
                points: force(0),
            },
            Series {
                label: "Y",
                points: force(1),
            },
            Series {
                label: "Z (down)",
                points: force(2),
            },
            Series {
                label: "norm",
                points: every(&|k| (traj.t[k], traj.u[k].norm())),
            },
        ],
    )
}

/// Stages a run's CSV and plots.
fn stage(out: &mut Output, prefix: &str, mission: &Mission, run: &Run) -> Result<(), StudyError> {
    out.trajectory::<MicroRobot, N, M>(&format!("{prefix}.csv"), run.trajectory())?;
    stage_plots(out, prefix, mission, run)
}

fn pilot_label(pilot: RobotPilot) -> &'static str {
    match pilot {
        RobotPilot::Flop => "FLOP",
        RobotPilot::Pd => "PD",
    }
}

impl Study for MicroRobotStudy {
    type Scenario = MicroRobotScenario;

    fn about(&self) -> &About {
        &ABOUT
    }

    fn scenario(&self, name: &str) -> Option<MicroRobotScenario> {
        defaults(name)
    }

    fn quick(&self, _: &MicroRobotScenario) -> &'static str {
        "[mission]\nhorizon = 2.0\n"
    }

    fn limits(&self) -> &[Limit] {
        &LIMITS
    }

    fn check(&self, s: &MicroRobotScenario) -> Result<(), Setting> {
        if !s.baseline.is_sound() {
            return Err(Setting::new(
                "baseline.position",
                "the PD gains must be finite, the position's > 0 and the velocity's ≥ 0",
            ));
        }
        // The model's own checks, each fault at its key in the scenario file.
        s.mission.check().map_err(|e| match e {
            MicroRobotError::Setting(b) => Setting::new(&format!("mission.{}", b.key), b.message),
            other => Setting::whole(other.to_string()),
        })
    }

    fn run(&self, s: &MicroRobotScenario, out: &mut Output) -> Result<(), StudyError> {
        let steering = s.steering(s.pilot);
        say!(
            "micro-robot (thesis §6.6) at 10 Hz under {} with {}",
            pilot_label(s.pilot),
            if s.mission.camera {
                "the cameras' rebuilt state"
            } else {
                "perfect state"
            }
        );
        if s.both_designs {
            for design in Design::ALL {
                let m = Mission {
                    design,
                    ..s.mission
                };
                let run = fly(&m, steering)?;
                report(design.name(), &run);
                stage(out, &design.name().to_lowercase(), &m, &run)?;
            }
            return Ok(());
        }
        let run = fly(&s.mission, steering)?;
        report(s.mission.design.name(), &run);
        stage(out, "run", &s.mission, &run)
    }

    fn baseline(&self, _: &MicroRobotScenario) -> Result<&'static str, String> {
        Ok("a PD law on the position with the holding force fed forward, |F| ≤ 36 µN")
    }

    fn compare(&self, s: &MicroRobotScenario, out: &mut Output) -> Result<(), StudyError> {
        say!(
            "micro-robot (thesis §6.6), {}: FLOP against a PD law on the position, both at 10 Hz, |F| ≤ 36 µN",
            s.mission.design.name()
        );
        for (pilot, prefix) in [(RobotPilot::Flop, "flop"), (RobotPilot::Pd, "pd")] {
            let run = fly(&s.mission, s.steering(pilot))?;
            report(pilot_label(pilot), &run);
            stage(out, prefix, &s.mission, &run)?;
        }
        Ok(())
    }

    fn campaign(&self, s: &MicroRobotScenario) -> Result<CampaignPlan, String> {
        if s.both_designs {
            return Err("flies both designs side by side: sweep one design's scenario (`3-d`, with `[mission] design = \"sfnu\"` for the other)".into());
        }
        let camera = if s.mission.camera {
            "; the cameras' noise seeded per run"
        } else {
            ""
        };
        let (metrics, success) = match s.mission.route.path() {
            None => (
                &WAYPOINT_METRICS,
                format!(
                    "every waypoint passed within {} mm and the target reached within the horizon",
                    s.mission.radius
                ),
            ),
            Some(_) => (
                &PATH_METRICS,
                format!(
                    "an RMS error within {PATH_RMS_LIMIT} mm over the path and its end within {PATH_END_LIMIT} mm (our requirement: the thesis states none)"
                ),
            ),
        };
        Ok(CampaignPlan {
            draws: format!("the start moved up to {START_SHIFT} mm along each axis{camera}"),
            success,
            metrics,
            rank_by: 0,
            tuning_seeds: None,
            default_runs: 100,
        })
    }

    fn draw(&self, s: &MicroRobotScenario, run: RunSeed) -> MicroRobotScenario {
        let mut rng = run.rng();
        let mut scenario = s.clone();
        for d in scenario.mission.start_shift.iter_mut() {
            *d += rng.gen_range(-START_SHIFT..=START_SHIFT);
        }
        scenario.mission.noise.seed = run.noise_seed();
        scenario
    }

    fn outcome(&self, s: &MicroRobotScenario) -> Result<Outcome, StudyError> {
        let run = fly(&s.mission, s.steering(s.pilot))?;
        let (pitch, yaw) = run.attitude_errors();
        let angles = [Some(pitch.to_degrees().abs()), Some(yaw.to_degrees().abs())];
        let smoothness = flop_studies::smoothness::values(run.trajectory());
        Ok(match &run {
            Run::Waypoints(w) => {
                let worst = w.misses.iter().copied().fold(0.0, f64::max);
                let success = worst <= s.mission.radius && w.arrival.is_some();
                Outcome {
                    success,
                    verdict: match (success, w.arrival) {
                        (true, _) => "reached",
                        (false, Some(_)) => "missed one",
                        (false, None) => "not reached",
                    },
                    values: [
                        [Some(worst), Some(w.final_miss), w.arrival].as_slice(),
                        &angles,
                        &smoothness,
                    ]
                    .concat(),
                }
            }
            Run::Path(p) => {
                let success = p.rms_error <= PATH_RMS_LIMIT && p.final_error <= PATH_END_LIMIT;
                Outcome {
                    success,
                    verdict: if success { "followed" } else { "off the path" },
                    values: [
                        [Some(p.rms_error), Some(p.max_error), Some(p.final_error)].as_slice(),
                        &angles,
                        &smoothness,
                    ]
                    .concat(),
                }
            }
        })
    }

    fn tuning(&self, s: &MicroRobotScenario) -> Result<TunePlan, String> {
        if s.pilot != RobotPilot::Flop {
            return Err("tunes FLOP's weights; this scenario's pilot is the PD baseline (write `pilot = \"flop\"`)".into());
        }
        Ok(TunePlan {
            knobs: vec![
                Knob {
                    key: "mission.tuning.direction",
                    min: 0.1,
                    max: 100.0,
                    log: true,
                },
                Knob {
                    key: "mission.tuning.dtau",
                    min: 0.05,
                    max: 10.0,
                    log: true,
                },
            ],
            score: match s.mission.route.path() {
                None => "the time to the last waypoint, among runs that pass every waypoint",
                Some(_) => "the RMS error over the path (mm)",
            }
            .into(),
        })
    }

    fn score(&self, s: &MicroRobotScenario) -> Result<Option<f64>, StudyError> {
        let o = self.outcome(s)?;
        Ok(match s.mission.route.path() {
            None => o.values[2].filter(|_| o.success),
            Some(_) => o.values[0],
        })
    }
}
