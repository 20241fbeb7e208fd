//! The car study's runs: what each scenario flies, prints and writes, its comparison and
//! one campaign run's outcome.

use flop_runtime::{Plant, Trajectory};
use flop_studies::output::{fixed, shortest};
use flop_studies::{Outcome, Output, Series, StudyError};

use super::plots::{road_lines, stage_lap_plots, stage_trajectory_plots};
use super::{CarScenario, Sight, Steering, TrackName};
use crate::car::bike::Bike;
use crate::car::bike::{run_flop, straight, M, N};
use crate::car::comparison;
use crate::car::cornering::{self, plant_for, settled, Strategy};
use crate::car::cruise::{self, Cruise};
use crate::car::laps::{self, drive, LapOutcome, LAP_TUNING, TRACK_WIDTH};
use crate::car::obstacles::{
    run as run_seen, run_estimated, ObstacleOutcome as Passage, ObstacleScenario,
};
use crate::car::track::{hairpin, monza, Track};
use crate::say;

/// The obstacle scenario a car scenario describes: the built-in one of its kind with
/// the other vehicle, our start speed and the horizon set.
pub(super) fn obstacle_scenario(s: &CarScenario) -> Result<ObstacleScenario, StudyError> {
    let CarScenario::Obstacle {
        obstacle,
        start_speed,
        horizon,
        other,
        saturation,
        ..
    } = s
    else {
        return Err(StudyError::Run("not an obstacle scenario".into()));
    };
    let mut built = crate::car::obstacles::scenarios()
        .into_iter()
        .find(|(n, _)| *n == obstacle.name())
        .map(|(_, s)| s)
        .ok_or_else(|| StudyError::Run(format!("no obstacle scenario `{}`", obstacle.name())))?;
    built.start_speed = *start_speed;
    built.horizon = *horizon;
    (built.tuning.saturation, built.tuning.saturation_groups) = saturation.saturation();
    other.apply(&mut built);
    Ok(built)
}

/// The turning-radius (or track) run of a corner.
fn corner_run(
    steering: Steering,
    radius: f64,
    start_speed: f64,
    horizon: f64,
) -> Result<(Bike, Trajectory<N, M>), StudyError> {
    let plant = match steering {
        Steering::TurningRadius => plant_for(radius),
        Steering::Track => cornering::strategy_plant(Strategy::Track),
    };
    let x0 = straight(&plant, start_speed).map_err(StudyError::run)?;
    let traj = run_flop(plant, Bike::default_cost(), x0, horizon).map_err(StudyError::run)?;
    Ok((plant, traj))
}

/// An obstacle run: the passage, and the estimate's figures when it went through the
/// sensors.
type ObstacleRun = (Passage, Option<((f64, f64), Vec<(f64, f64)>)>);

fn obstacle_run(s: &CarScenario) -> Result<(ObstacleScenario, ObstacleRun), StudyError> {
    let built = obstacle_scenario(s)?;
    let (sight, seed) = match s {
        CarScenario::Obstacle { sight, seed, .. } => (sight, seed),
        _ => return Err(StudyError::Run("not an obstacle scenario".into())),
    };
    let run = match sight {
        Sight::Sensors => {
            let e = run_estimated(&built, *seed).map_err(StudyError::run)?;
            let figures = (e.rms_position_error, e.worst_position_error);
            (e.outcome, Some((figures, e.position_errors)))
        }
        Sight::Perfect => (run_seen(&built).map_err(StudyError::run)?, None),
    };
    Ok((built, run))
}

/// `flop run car`.
pub(super) fn run(s: &CarScenario, out: &mut Output) -> Result<(), StudyError> {
    match s {
        CarScenario::Cruise { limits } => {
            let traj = cruise::run(limits.limits()).map_err(StudyError::run)?;
            let plant = cruise::plant(limits.limits());
            say!(
                "car (thesis §3.3): cruise control 10 → 30 m/s, back to 10 m/s at {} s, torque limits {:?}",
                cruise::BRAKE_TIME,
                limits
            );
            cruise_summary(&plant, &traj);
            out.trajectory::<Cruise, 3, 2>("run.csv", &traj)?;
            stage_cruise_plots(out, "run", &[("FLOP", &plant, &traj)])
        }
        &CarScenario::Cornering {
            steering,
            radius,
            start_speed,
            horizon,
            ..
        } => {
            let (plant, traj) = corner_run(steering, radius, start_speed, horizon)?;
            let end = settled(&traj, plant.params.g);
            say!(
                "car (thesis §3.4-3.5): {} on a {} m corner from {} m/s, {} s",
                match steering {
                    Steering::TurningRadius => "the turning-radius strategy",
                    Steering::Track => "the track potential",
                },
                shortest(radius),
                shortest(start_speed),
                shortest(horizon)
            );
            say!(
                "settled over the last {} s: speed {} m/s, radius {} m (spread {} %), lateral {} g",
                shortest(cornering::SETTLED_WINDOW),
                fixed(end.speed, 2),
                fixed(end.radius, 2),
                fixed(100.0 * end.radius_spread, 2),
                fixed(end.lateral_g, 3)
            );
            out.trajectory::<Bike, N, M>("run.csv", &traj)?;
            stage_trajectory_plots(out, "run", "cornering", &traj, vec![circle(radius)])
        }
        CarScenario::Obstacle {
            obstacle,
            sight,
            seed,
            start_speed,
            horizon,
            other,
            saturation,
        } => {
            let (built, (passage, estimate)) = obstacle_run(s)?;
            say!(
                "car (thesis §3.5-3.6): obstacle scenario `{}`, {}, start {} m/s, other vehicle {} m/s, {} s, commands {} at the limits",
                obstacle.name(),
                match sight {
                    Sight::Sensors => format!("through the sensors and the EKF (seed {seed})"),
                    Sight::Perfect => "perfect state".into(),
                },
                shortest(*start_speed),
                shortest(other.speed),
                shortest(*horizon),
                match saturation {
                    super::SaturationKey::Clamp => "clamped input by input",
                    super::SaturationKey::Scale => "scaled as a whole",
                    super::SaturationKey::ScaleApart => "scaled, the steering apart from the torques,",
                }
            );
            obstacle_summary(&passage);
            if let Some(((rms, worst), _)) = &estimate {
                say!(
                    "the position estimate after its first second: {} m RMS, {} m worst",
                    fixed(*rms, 3),
                    fixed(*worst, 3)
                );
            }
            out.trajectory::<Bike, N, M>("run.csv", &passage.trajectory)?;
            let others: Vec<(f64, f64)> = passage
                .trajectory
                .t
                .iter()
                .step_by(40)
                .map(|&t| {
                    let p = built.other.pose_at(t);
                    (p.x, p.y)
                })
                .collect();
            let mut extra = vec![Series {
                label: "the other vehicle",
                points: others,
            }];
            extra.extend(road_lines(&built, &passage.trajectory));
            stage_trajectory_plots(out, "run", obstacle.name(), &passage.trajectory, extra)?;
            if let Some((_, errors)) = estimate {
                out.chart(
                    "run_estimate_error.svg",
                    (
                        &format!("{}: the estimate's position error", obstacle.name()),
                        "t (s)",
                        "|estimated − true position| (m)",
                    ),
                    &[Series {
                        label: "EKF",
                        points: errors,
                    }],
                )?;
            }
            Ok(())
        }
        CarScenario::Laps {
            track,
            laps: count,
            start_speed,
        } => {
            let (road, plan, horizon) = lap_setup(*track, *count)?;
            let lapped = drive(&road, &plan, &LAP_TUNING, *start_speed, *count, horizon)
                .map_err(StudyError::run)?;
            let name = track_name(*track);
            say!(
                "car (thesis §3.7): {} lap(s) of {name} ({} m, {} m wide) from {} m/s",
                count,
                fixed(laps::lap_length(&road), 0),
                shortest(TRACK_WIDTH),
                shortest(*start_speed)
            );
            lap_summary(&road, &lapped);
            out.add("laps.csv", lap_csv(&lapped).as_bytes())?;
            stage_lap_plots(out, name, &road, &lapped)
        }
    }
}

/// `flop compare car`.
pub(super) fn compare(s: &CarScenario, out: &mut Output) -> Result<(), StudyError> {
    match s {
        &CarScenario::Cornering {
            radius,
            start_speed,
            horizon,
            speed_weight,
            ..
        } => {
            let (tf, flop) = comparison::fly_flop(radius, speed_weight, start_speed, horizon)
                .map_err(StudyError::run)?;
            let (tl, lqr, operating) =
                comparison::fly_lqr(radius, speed_weight, start_speed, horizon)
                    .map_err(StudyError::run)?;
            say!(
                "car (thesis §3.5): FLOP against LQR on one cost (the radius term and q_V (V − V_T)² with q_V = {}, V_T = {} × the grip speed) on a {} m corner from {} m/s; LQR at the steady turn of {} m/s",
                shortest(speed_weight),
                comparison::TARGET_OVER_GRIP,
                shortest(radius),
                shortest(start_speed),
                fixed(operating, 2)
            );
            say!(
                "{:<6} {:>14} {:>14} {:>12} {:>8} {:>14} {:>12}",
                "",
                "speed [m/s]",
                "radius [m]",
                "spread [%]",
                "holds",
                "to 95 % [s]",
                "J"
            );
            for (name, r) in [("FLOP", &flop), ("LQR", &lqr)] {
                say!(
                    "{name:<6} {:>14} {:>14} {:>12} {:>8} {:>14} {:>12}",
                    fixed(r.settled.speed, 2),
                    fixed(r.settled.radius, 2),
                    fixed(100.0 * r.settled.radius_spread, 2),
                    if r.holds { "yes" } else { "no" },
                    r.time_to_95.map_or("never".into(), |t| fixed(t, 2)),
                    fixed(r.cost, 1)
                );
            }
            out.trajectory::<Bike, N, M>("compare_flop.csv", &tf)?;
            out.trajectory::<Bike, N, M>("compare_lqr.csv", &tl)?;
            stage_trajectory_plots(out, "compare_flop", "FLOP", &tf, vec![circle(radius)])?;
            stage_trajectory_plots(out, "compare_lqr", "LQR", &tl, vec![circle(radius)])
        }
        CarScenario::Cruise { .. } => {
            say!("car (thesis §3.3): cruise control with eq 109's penalty against the same law with its torques clipped");
            let mut runs = Vec::new();
            for (name, limits) in [
                ("penalty", cruise::Limits::Penalty),
                ("clipped", cruise::Limits::Clipped),
            ] {
                let traj = cruise::run(limits).map_err(StudyError::run)?;
                let plant = cruise::plant(limits);
                say!("{name}:");
                cruise_summary(&plant, &traj);
                out.trajectory::<Cruise, 3, 2>(&format!("compare_{name}.csv"), &traj)?;
                runs.push((name, plant, traj));
            }
            let labelled: Vec<(&str, &Cruise, &Trajectory<3, 2>)> =
                runs.iter().map(|(n, p, t)| (*n, p, t)).collect();
            stage_cruise_plots(out, "compare", &labelled)
        }
        _ => Err(StudyError::Refused {
            study: "car".into(),
            verb: "compare",
            reason: "takes the cornering and cruise scenarios".into(),
        }),
    }
}

/// One campaign run's outcome.
pub(super) fn outcome(s: &CarScenario) -> Result<Outcome, StudyError> {
    match s {
        &CarScenario::Cornering {
            steering,
            radius,
            start_speed,
            horizon,
            ..
        } => {
            let (plant, traj) = corner_run(steering, radius, start_speed, horizon)?;
            let end = settled(&traj, plant.params.g);
            let holds = cornering::holds(&end, radius, None);
            Ok(Outcome {
                success: holds,
                verdict: if holds { "holds" } else { "loses the turn" },
                values: flop_studies::smoothness::appended(
                    vec![
                        Some(end.speed),
                        Some(100.0 * (end.radius / radius - 1.0).abs()).filter(|v| v.is_finite()),
                        Some(end.lateral_g),
                        Some(radius),
                    ],
                    &traj,
                ),
            })
        }
        CarScenario::Obstacle { .. } => {
            let (_, (passage, _)) = obstacle_run(s)?;
            let verdict = match (passage.contact(), passage.success(), passage.time_to_return) {
                (true, _, _) => "contact",
                (false, false, _) => "within the safety margin",
                (false, true, None) => "in lane",
                (false, true, Some(t)) if t.is_finite() => "back in lane",
                (false, true, Some(_)) => "out of lane at the end",
            };
            Ok(Outcome {
                success: passage.success(),
                verdict,
                values: flop_studies::smoothness::appended(
                    vec![
                        Some(passage.min_distance),
                        Some(passage.time_out_of_lane),
                        Some(passage.peak_lateral_g),
                        Some(passage.min_speed),
                    ],
                    &passage.trajectory,
                ),
            })
        }
        _ => Err(StudyError::Refused {
            study: "car".into(),
            verb: "sweep",
            reason: "has no campaign for this scenario".into(),
        }),
    }
}

/// The corner's circle from the start, for the path plot.
fn circle(radius: f64) -> Series<'static> {
    let points = (0..=360)
        .map(|k| {
            let a = (k as f64).to_radians();
            (radius * a.sin(), radius * (1.0 - a.cos()))
        })
        .collect();
    Series {
        label: "the corner's circle",
        points,
    }
}

fn cruise_summary(plant: &Cruise, traj: &Trajectory<3, 2>) {
    let f = cruise::figures(plant, traj);
    let p = cruise::plant(cruise::Limits::Penalty).params;
    let show = |t: Option<f64>| t.map_or("never".into(), |t| format!("{} s", fixed(t, 2)));
    say!(
        "reach 29.5 m/s {}; back to 10.5 m/s {}; torques {} to {} N m (limits {} to {} per axle); peak acceleration {} m/s²",
        show(f.up_time),
        show(f.down_time),
        fixed(f.min_torque, 1),
        fixed(f.max_torque, 1),
        shortest(p.c_brake),
        shortest(p.c_drive),
        fixed(f.max_acceleration, 2)
    );
}

fn stage_cruise_plots(
    out: &mut Output,
    prefix: &str,
    runs: &[(&str, &Cruise, &Trajectory<3, 2>)],
) -> Result<(), StudyError> {
    let over = |traj: &Trajectory<3, 2>, pick: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..traj.t.len())
            .step_by(40)
            .map(|k| (traj.t[k], pick(k)))
            .collect()
    };
    let speeds: Vec<Series> = runs
        .iter()
        .map(|(name, _, t)| Series {
            label: name,
            points: over(t, &|k| t.x[k][0]),
        })
        .collect();
    out.chart(
        &format!("{prefix}_speed.svg"),
        ("cruise control: forward speed", "t [s]", "u [m/s]"),
        &speeds,
    )?;
    let torques: Vec<Series> = runs
        .iter()
        .map(|(name, _, t)| Series {
            label: name,
            points: over(t, &|k| t.u[k][1]),
        })
        .collect();
    out.chart(
        &format!("{prefix}_torque.svg"),
        ("cruise control: the rear axle's torque", "t [s]", "N m"),
        &torques,
    )
}

fn track_name(track: TrackName) -> &'static str {
    match track {
        TrackName::Hairpin => "hairpin",
        TrackName::Monza => "monza",
    }
}

/// The track, its plan and a horizon long enough for `count` laps.
fn lap_setup(track: TrackName, count: usize) -> Result<(Track, laps::Plan, f64), StudyError> {
    match track {
        TrackName::Hairpin => {
            let road = hairpin(TRACK_WIDTH, laps::RUN_OUT).map_err(StudyError::run)?;
            let plan = laps::Plan::new(&road, &LAP_TUNING, &[laps::HAIRPIN_OPTIMUM])
                .map_err(StudyError::run)?;
            Ok((road, plan, laps::HAIRPIN_HORIZON))
        }
        TrackName::Monza => {
            let road = monza(TRACK_WIDTH).map_err(StudyError::run)?;
            let plan = laps::MONZA_RULE
                .plan(&road, &LAP_TUNING, laps::MONZA_START_SPEED)
                .map_err(StudyError::run)?;
            // 230 s a lap is slower than any lap driven (205 s from 20 m/s).
            Ok((road, plan, 230.0 * count as f64))
        }
    }
}

fn obstacle_summary(o: &Passage) {
    say!(
        "{:<8} {:>13} {:>11} {:>12} {:>13} {:>13} {:>13}",
        "contact",
        "min distance",
        "first seen",
        "out of lane",
        "back in lane",
        "peak lateral",
        "lowest speed"
    );
    let seconds = |t: f64| format!("{} s", fixed(t, 2));
    say!(
        "{:<8} {:>13} {:>11} {:>12} {:>13} {:>13} {:>13}",
        if o.contact() { "yes" } else { "no" },
        format!("{} m", fixed(o.min_distance, 3)),
        o.detected_at.map_or("never".into(), seconds),
        seconds(o.time_out_of_lane),
        o.time_to_return.map_or("never left".into(), |t| {
            if t.is_finite() {
                seconds(t)
            } else {
                "not by the end".into()
            }
        }),
        format!("{} g", fixed(o.peak_lateral_g, 3)),
        format!("{} m/s", fixed(o.min_speed, 2))
    );
}

fn lap_summary(track: &Track, o: &LapOutcome) {
    let times = o.lap_times();
    say!(
        "{:<6} {:>10} {:>18}",
        "lap",
        "time (s)",
        "mean speed (km/h)"
    );
    let length = laps::lap_length(track);
    for (k, t) in times.iter().enumerate() {
        say!(
            "{:<6} {:>10} {:>18}",
            k + 1,
            fixed(*t, 3),
            fixed(3.6 * length / t, 1)
        );
    }
    if times.is_empty() {
        say!("no lap finished");
    }
    say!(
        "on the track throughout: {} (worst {} m out); peak lateral {} g; speeds {}-{} m/s",
        if o.stayed_on_track() { "yes" } else { "no" },
        fixed(o.worst_outside, 3),
        fixed(o.peak_lateral_g, 2),
        fixed(o.speed_range.1, 1),
        fixed(o.speed_range.0, 1)
    );
}

/// The lap samples as CSV: time, the state, the inputs, the manoeuvre, the distance
/// along the centre line and the offset from it.
fn lap_csv(o: &LapOutcome) -> String {
    let mut text = String::from("t");
    for name in Bike::STATE_NAMES.iter().chain(Bike::INPUT_NAMES.iter()) {
        text.push(',');
        text.push_str(name);
    }
    text.push_str(",manoeuvre,distance,offset\n");
    for s in &o.samples {
        text.push_str(&s.t.to_string());
        for v in s.x.iter().chain(s.u.iter()) {
            text.push(',');
            text.push_str(&v.to_string());
        }
        text.push_str(&format!(
            ",{},{},{}\n",
            s.manoeuvre.name(),
            s.distance,
            s.offset
        ));
    }
    text
}
