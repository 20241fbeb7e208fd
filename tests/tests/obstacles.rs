//! Obstacle avoidance, thesis §3.5-3.6 (`models::car::obstacles`), with perfect state:
//! (a) a car parked in our lane on the 70 m corner, seen first by the radar; (b) an
//! oncoming car in our lane; (c) a faster car from behind; (d) a car crossing a junction
//! on red. The figures asserted were measured with
//! `cargo run --release -p models --example obstacles`.

use flop_runtime::local_loop::{local_loop, SAMPLED_LIMIT};
use models::car::bike::{straight, CONTROL_PERIOD, M};
use models::car::obstacles::{
    controller, corner_obstacle, crossing, frontal, plant, pose, rear_end, run, run_estimated,
    scenarios, ObstacleOutcome, ObstacleScenario, Road, RunError, TUNING,
};
use models::car::traffic::{Motion, Pose, RADAR, UP};

/// The scenario with the parked car at arc length `s` (m) along our lane.
fn parked_at(s: f64) -> ObstacleScenario {
    let mut scenario = corner_obstacle();
    scenario.other = Motion::Parked(scenario.road.pose_at(s, 0.0));
    scenario
}

#[test]
fn the_car_steers_round_a_parked_car_on_the_corner_and_rejoins_its_lane() {
    let outcome = run(&corner_obstacle()).unwrap();
    println!(
        "min distance {:.3} m, detected at {:?} s, out of lane {:.2} s, return {:?} s, \
         peak lateral {:.3} g, min speed {:.2} m/s",
        outcome.min_distance,
        outcome.detected_at,
        outcome.time_out_of_lane,
        outcome.time_to_return,
        outcome.peak_lateral_g,
        outcome.min_speed
    );
    // Measured: 1.84 m, out of lane 3.94 s, back 3.94 s after leaving, 0.70 g, 13.81 m/s
    // (at the cruise weight of 1e5: 1.47 m, 4.72 s, 5.53 s, 0.77 g, 14.46 m/s).
    passes_and_rejoins(&corner_obstacle(), &outcome, 1.3, 6.0);
    assert!(outcome.time_out_of_lane < 5.2);
    assert!(outcome.peak_lateral_g < 0.85);
    // It brakes a little.
    assert!(outcome.min_speed < 14.7 && outcome.min_speed > 13.5);
}

/// No contact with at least `clearance` (m) between the footprints; back in the lane
/// within `back_within` seconds of leaving it, near its centre and at the cruise speed
/// at the end.
fn passes_and_rejoins(
    scenario: &ObstacleScenario,
    outcome: &ObstacleOutcome,
    clearance: f64,
    back_within: f64,
) {
    assert!(outcome.success());
    assert!(
        outcome.min_distance > clearance,
        "{} m",
        outcome.min_distance
    );
    let back = outcome.time_to_return.expect("it leaves the lane to pass");
    assert!(back < back_within, "{back} s");
    let end = outcome.trajectory.x.last().unwrap();
    assert_eq!(scenario.road.out_of_lane(&pose(end), &UP), 0.0);
    assert!(scenario.road.offset(end[0], end[1]).abs() < 0.3);
    assert!((end[3].hypot(end[4]) - 15.0).abs() < 0.2);
}

/// (b): the oncoming car is in view from the start, 120 m away, closing at 30 m/s.
/// Measured: 1.45 m, out of lane 4.18 s, 0.36 g, braking to 12.89 m/s (at the cruise
/// weight of 1e5: 1.39 m, 4.11 s, 0.42 g, no braking).
#[test]
fn the_car_goes_round_an_oncoming_car_in_its_lane_and_returns() {
    let scenario = frontal();
    let outcome = run(&scenario).unwrap();
    assert_eq!(outcome.detected_at, Some(0.0));
    passes_and_rejoins(&scenario, &outcome, 1.2, 4.6);
    assert!(outcome.peak_lateral_g < 0.5);
}

/// (c): the car from behind, at 25 m/s, is seen by the rear radar; ours steps aside.
/// Measured: 2.37 m, out of lane 4.15 s, 0.69 g (at the cruise weight of 1e5: 2.59 m,
/// 3.87 s, 0.74 g).
#[test]
fn the_car_steps_aside_for_a_faster_car_from_behind_and_returns() {
    let scenario = rear_end();
    let outcome = run(&scenario).unwrap();
    passes_and_rejoins(&scenario, &outcome, 2.3, 4.4);
    // Without the rear radar it is not seen until it is alongside, and it hits us.
    let mut blind = rear_end();
    blind.sensors.retain(|s| s.name != "rear radar");
    let blind = run(&blind).unwrap();
    assert!(blind.contact(), "{}", blind.min_distance);
}

/// (d): the car yields to the red-light runner (`docs/theory.md` §20): it brakes so
/// that its front reaches the runner's path only once the runner has left our lane, and
/// never leaves its lane. Measured: 2.05 m, seen at 2.76 s, down to 12.81 m/s, 0.02 g,
/// back at 15 m/s by the end. Without the yield (its weight 0) the bump alone brakes and
/// lets this runner by (2.77 m).
#[test]
fn the_car_yields_to_a_red_light_runner_and_keeps_its_lane() {
    let scenario = crossing();
    let outcome = run(&scenario).unwrap();
    assert!(outcome.detected_at.is_some_and(|t| t < 3.0));
    assert!(outcome.min_distance > 1.9, "{}", outcome.min_distance);
    assert_eq!(outcome.time_to_return, None);
    assert_eq!(outcome.time_out_of_lane, 0.0);
    assert!(outcome.peak_lateral_g < 0.05, "{}", outcome.peak_lateral_g);
    assert!(outcome.min_speed > 12.6 && outcome.min_speed < 13.0);
    // It lets the runner by first: when our front reaches the runner's path (x = 100 m
    // less half the runner's width), the runner's rear has left our lane.
    let trajectory = &outcome.trajectory;
    let arrives = trajectory
        .x
        .iter()
        .position(|x| x[0] + UP.length / 2.0 >= 100.0 - UP.width / 2.0)
        .expect("it reaches the junction");
    let runner = scenario.other.pose_at(trajectory.t[arrives]);
    assert!(
        runner.y + UP.length / 2.0 < -scenario.road.lane_width / 2.0,
        "{runner:?}"
    );
    let end = trajectory.x.last().unwrap();
    assert!((end[3].hypot(end[4]) - 15.0).abs() < 0.2);
    assert!(scenario.road.offset(end[0], end[1]).abs() < 0.05);

    // The bump alone (the thesis's penalty, no yield): at the cruise weight of 1e2 it
    // brakes (to 9.7 m/s) and lets this runner by at 2.77 m in its lane; at 1e5 it
    // steered round it and off the road. Over the held-out crossing campaign it is not
    // enough (`docs/models/car.md`: 99 of 200 runs leave the lane, 3 touch).
    let mut steered = crossing();
    steered.tuning.w_yield = 0.0;
    let outcome = run(&steered).unwrap();
    assert!(outcome.min_distance > 0.5, "{}", outcome.min_distance);
    assert!(outcome.min_speed < 12.0, "{}", outcome.min_speed);
}

/// The runner at (x, y) at t = 0, heading `heading`, at `speed`.
fn runner(x: f64, y: f64, heading: f64, speed: f64) -> ObstacleScenario {
    let mut scenario = crossing();
    scenario.other = Motion::Straight {
        start: Pose { x, y, heading },
        speed,
    };
    scenario.other_speed = speed;
    scenario
}

/// The yield holds for other runners (perfect state): from the right, at 45° from
/// ahead and from behind, 2 s later than us (the car slows to about 6 m/s) and 2 s
/// earlier, at 5 and 25 m/s, appearing 30 m ahead, and creeping across at 1 m/s.
/// Measured clearances 2.05 / 3.34 / 10.08 / 1.70 / 17.56 / 2.18 / 1.79 / 1.90 / 2.15 m;
/// none leaves the lane, and each is back at 15 m/s by the end. (Slower runners, which
/// need the car to stand, are not handled: `docs/models/car.md`.) The figures print
/// with `cargo test -p tests --test obstacles the_yield_holds -- --nocapture`.
#[test]
fn the_yield_holds_for_runners_from_either_side_at_other_speeds_and_angles() {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    let meet = 100.0 / 15.0; // when we reach the junction (s)
    let d = 15.0 * meet; // where a runner at 15 m/s starts to meet us there (m)
    let (c, s) = (d * FRAC_PI_4.cos(), d * FRAC_PI_4.sin());
    for (what, scenario, clearance) in [
        ("from the right", runner(100.0, -d, FRAC_PI_2, 15.0), 1.9),
        (
            "at 45° from ahead",
            runner(100.0 + c, s, -3.0 * FRAC_PI_4, 15.0),
            3.2,
        ),
        (
            "at 45° from behind",
            runner(100.0 - c, s, -FRAC_PI_4, 15.0),
            9.5,
        ),
        (
            "2 s late",
            runner(100.0, 15.0 * (meet + 2.0), -FRAC_PI_2, 15.0),
            1.6,
        ),
        (
            "2 s early",
            runner(100.0, 15.0 * (meet - 2.0), -FRAC_PI_2, 15.0),
            17.0,
        ),
        ("at 5 m/s", runner(100.0, 5.0 * meet, -FRAC_PI_2, 5.0), 2.0),
        (
            "at 25 m/s",
            runner(100.0, 25.0 * meet, -FRAC_PI_2, 25.0),
            1.6,
        ),
        ("30 m ahead", runner(30.0, 30.0, -FRAC_PI_2, 15.0), 1.8),
    ] {
        let outcome = run(&scenario).unwrap();
        println!(
            "{what}: clearance {:.2} m, lowest speed {:.2} m/s",
            outcome.min_distance, outcome.min_speed
        );
        assert!(
            outcome.min_distance > clearance,
            "{what}: {}",
            outcome.min_distance
        );
        assert_eq!(outcome.time_out_of_lane, 0.0, "{what}");
        let end = outcome.trajectory.x.last().unwrap();
        assert!((end[3].hypot(end[4]) - 15.0).abs() < 0.2, "{what}");
    }
    // A runner at 1 m/s, 8 m up the side road at 60 m: 12.5 s to clear our lane.
    let mut creeping = runner(60.0, 8.0, -FRAC_PI_2, 1.0);
    creeping.horizon = 30.0;
    let outcome = run(&creeping).unwrap();
    let end = outcome.trajectory.x.last().unwrap();
    println!(
        "creeping: clearance {:.2} m, lowest speed {:.2} m/s, at the end {:.2} m/s",
        outcome.min_distance,
        outcome.min_speed,
        end[3].hypot(end[4])
    );
    assert!(outcome.min_distance > 2.0, "{}", outcome.min_distance);
    assert_eq!(outcome.time_out_of_lane, 0.0);
    assert!((end[3].hypot(end[4]) - 15.0).abs() < 0.2, "{end:?}");
}

/// The radar's ±9° sees along a 70 m bend only about 2 × 70 m × 9° ≈ 22 m ahead (plus
/// the obstacle's width): the avoidance starts less than 2 s before the obstacle.
#[test]
fn on_the_bend_the_radar_sees_the_parked_car_from_about_27_m() {
    let outcome = run(&corner_obstacle()).unwrap();
    let seen = outcome.detected_at.unwrap();
    let k = outcome
        .trajectory
        .t
        .iter()
        .position(|t| *t >= seen)
        .unwrap();
    let x = outcome.trajectory.x[k];
    let scenario = corner_obstacle();
    let them = scenario.other.pose_at(seen);
    let range = (them.x - x[0]).hypot(them.y - x[1]);
    assert!(range > 24.0 && range < 30.0, "{range}");
    assert!(RADAR.sees(&pose(&x), &them, &UP).is_some());
}

/// Without the obstacle's term (the sensors' reports ignored) the car drives into it:
/// the avoidance is the penalty's doing.
#[test]
fn without_the_obstacle_term_the_car_hits_it() {
    let mut scenario = corner_obstacle();
    scenario.tuning.w_obstacle = 0.0;
    let outcome = run(&scenario).unwrap();
    assert_eq!(outcome.min_distance, 0.0);
}

/// The same avoidance wherever on the corner the car is parked (seen 2.2-6.2 s into the
/// run): measured 1.42-1.73 m of clearance (0.93-1.37 m at the cruise weight of 1e5).
#[test]
fn the_avoidance_holds_wherever_the_car_is_parked_on_the_corner() {
    for s in [60.0, 90.0, 120.0] {
        let scenario = parked_at(s);
        let outcome = run(&scenario).unwrap();
        passes_and_rejoins(&scenario, &outcome, 0.8, 6.2);
    }
}

#[test]
fn the_road_offsets_of_a_bend_and_of_a_straight_road() {
    let bend = Road {
        curvature: 1.0 / 70.0,
        lane_width: 3.5,
    };
    for s in [0.0, 30.0, 200.0] {
        for off in [-2.0, 0.0, 1.5, 5.0] {
            let p = bend.pose_at(s, off);
            assert!((bend.offset(p.x, p.y) - off).abs() < 1e-12);
            assert!((bend.arc_length(p.x, p.y) - s).abs() < 1e-9);
            let right = Road {
                curvature: -1.0 / 70.0,
                ..bend
            };
            let q = right.pose_at(s, off);
            assert!((right.offset(q.x, q.y) - off).abs() < 1e-12);
            assert!((right.arc_length(q.x, q.y) - s).abs() < 1e-9);
        }
    }
    let straight = Road {
        curvature: 0.0,
        lane_width: 3.5,
    };
    assert_eq!(straight.offset(100.0, -1.25), -1.25);
    // Half the car's width past the lane's edge.
    let p = straight.pose_at(10.0, 1.75);
    assert!((straight.out_of_lane(&p, &UP) - UP.width / 2.0).abs() < 1e-12);
}

/// With the estimator and the object tracker in the loop (seed 0), the four scenarios
/// keep clear by more than 1 m, twice the safety margin issue 38 proposes (measured
/// 1.62 / 1.40 / 2.36 / 2.07 m; 1.14 / 1.27 / 2.21 / 2.05 m at the cruise weight of 1e5).
/// The position estimate stays within 0.15 m of the truth, and the track of the other
/// car within 1 m RMS from 1 s after it starts, less than its half-length (measured
/// 0.69 / 0.96 / 0.28 / 0.13 m; 0.34 / 0.48 / 0.62 / 0.65 m before: the track is held,
/// extrapolated, for 3 s after the other car leaves the radars' view, and how far it
/// drifts then depends on when and where we passed it), the rear-end's car overtaking
/// through the radars' blind spot beside us.
#[test]
fn through_the_sensors_and_the_estimator_the_scenarios_hold() {
    for scenario in [corner_obstacle(), frontal(), rear_end(), crossing()] {
        let estimated = run_estimated(&scenario, 0).unwrap();
        let distance = estimated.outcome.min_distance;
        let ((rms, _), _) = estimated.track_error_summary(1.0);
        println!(
            "clearance {distance:.3} m, position error {:.3} m worst, {:.3} m RMS, track {rms:.3} m RMS",
            estimated.worst_position_error, estimated.rms_position_error
        );
        assert!(distance > 1.0, "{distance}");
        assert!(estimated.worst_position_error < 0.15);
        assert!(estimated.rms_position_error < 0.06);
        assert!(rms < 1.0, "{rms}");
        assert_eq!(estimated.rejected_readings, 0);
    }
}

/// Settings the plant's parameters do not check are refused with the setting named by
/// its key: a start speed of NaN or 0, a lane of no width, a bend too tight for two
/// lanes, an infinite speed of the other car, a cruise or a yield tuned out of range; a
/// parameter the plant refuses (a NaN curvature) is the controller's refusal at the
/// first step, naming itself, and a run too long to record the simulator's.
#[test]
fn bad_scenarios_are_refused_with_what_is_wrong() {
    let error = |change: &dyn Fn(&mut ObstacleScenario)| {
        let mut scenario = corner_obstacle();
        change(&mut scenario);
        run(&scenario).unwrap_err()
    };
    let refused = |change: &dyn Fn(&mut ObstacleScenario), key: &str| match error(change) {
        RunError::Setting(b) => assert_eq!(b.key, key, "{b}"),
        other => panic!("{key}: {other}"),
    };
    refused(&|s| s.start_speed = f64::NAN, "start_speed");
    refused(&|s| s.start_speed = 0.0, "start_speed");
    refused(&|s| s.road.lane_width = 0.0, "road.lane_width");
    refused(&|s| s.road.curvature = 0.2, "road.curvature");
    refused(&|s| s.other_speed = f64::INFINITY, "other_speed");
    refused(&|s| s.tuning.cruise_speed = f64::NAN, "tuning.cruise_speed");
    refused(&|s| s.tuning.w_cruise = -1.0, "tuning.w_cruise");
    refused(&|s| s.tuning.r_steer = 0.0, "tuning.r_steer");
    refused(&|s| s.tuning.r_torque = f64::NAN, "tuning.r_torque");
    refused(&|s| s.tuning.yield_margin = -1.0, "tuning.yield_margin");
    refused(&|s| s.tuning.w_yield = f64::NAN, "tuning.w_yield");
    refused(&|s| s.tuning.yield_floor = 0.0, "tuning.yield_floor");
    refused(
        &|s| s.tuning.yield_floor = s.tuning.cruise_speed,
        "tuning.yield_floor",
    );
    let e = error(&|s| s.road.curvature = f64::NAN);
    assert!(
        matches!(e, RunError::Sim(_)) && e.to_string().contains("road_kappa"),
        "{e}"
    );
    let e = error(&|s| s.horizon = 1e9);
    assert!(
        matches!(e, RunError::Sim(_)) && e.to_string().contains("samples"),
        "{e}"
    );
}

/// The fastest pole of each scenario's loop linearised while cruising straight at
/// 15 m/s, times the control period: what `local_loop` warns about above
/// [`SAMPLED_LIMIT`].
fn fastest_pole_times_period(scenario: &ObstacleScenario) -> f64 {
    let mut c = controller(scenario).unwrap();
    c.set_target(straight(&plant(scenario), 15.0).unwrap())
        .unwrap();
    let local = local_loop(&c).unwrap();
    let fastest = local
        .poles
        .iter()
        .map(|p| p.frequency())
        .fold(0.0, f64::max);
    fastest * CONTROL_PERIOD
}

/// The 1 kHz loop can follow the law's gains while the car cruises (issue 38): no pole of
/// the local loop beyond |λ| T = 0.5 ([`SAMPLED_LIMIT`]) in any scenario (measured 0.41
/// on the straight roads, a wheel's spin; 0.49 on the corner, linearised at its entry,
/// straight on the bend). The cruise
/// weight of 1e5 the scenarios had before put a pair at 2,900 rad/s (|λ| T = 2.9,
/// checked below), and the torques changed sign 180 times a second with perfect state.
#[test]
fn the_obstacle_controllers_loop_is_slow_enough_for_its_period() {
    for (name, scenario) in scenarios() {
        let at = fastest_pole_times_period(&scenario);
        println!("{name}: fastest pole |λ| T = {at:.3}");
        assert!(at <= SAMPLED_LIMIT, "{name}: |λ| T = {at:.3}");
    }
    let mut stiff = frontal();
    stiff.tuning.w_cruise = 1.0e5;
    let at = fastest_pole_times_period(&stiff);
    assert!(at > 2.0, "the old cruise weight: |λ| T = {at:.3}");
}

/// Cruising on the corner with perfect state and nothing in sight yet (from 1 s, past
/// the start's settling, to the first sighting of the parked car), the commands hold
/// still: no input turns back more than once a second or sits at a limit, and none
/// moves by more than 1 % of its range in one period. At the old cruise weight they
/// chattered (180 sign changes a second, 95-98 % of the time at a limit).
#[test]
fn cruising_with_nothing_in_sight_the_commands_hold_still() {
    assert_eq!(TUNING.w_cruise, corner_obstacle().tuning.w_cruise);
    let outcome = run(&corner_obstacle()).unwrap();
    let seen = outcome.detected_at.expect("the parked car is seen");
    let traj = &outcome.trajectory;
    let window: Vec<usize> = (0..traj.t.len())
        .filter(|&k| traj.t[k] >= 1.0 && traj.t[k] < seen)
        .collect();
    assert!(window.len() > 1000, "{} samples", window.len());
    let times: Vec<f64> = window.iter().map(|&k| traj.t[k]).collect();
    let (lo, hi) = traj.limits.expect("the commands are bounded");
    for j in 0..M {
        let commands: Vec<f64> = window.iter().map(|&k| traj.command[k][j]).collect();
        let at_limit: Vec<bool> = window.iter().map(|&k| traj.at_limit[k][j]).collect();
        let range = hi[j] - lo[j];
        let s = flop_runtime::sim::smoothness::input_smoothness(
            &times,
            &commands,
            &at_limit,
            Some(range),
        );
        println!("input {j}: {s}");
        assert!(
            s.reversals_per_s <= 1.0 && s.share_at_limit == 0.0,
            "input {j}: {s}"
        );
        assert!(s.largest_jump <= 0.01 * range, "input {j}: {s}");
    }
}
