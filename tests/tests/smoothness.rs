//! What an actuator would have had to follow, per study: each study's scenario and two
//! runs of its campaign on a held-out seed, through `Study::outcome` (the figures `flop sweep` carries, the last five of each
//! run: `flop_studies::smoothness::METRICS`, each the roughest input's) against a
//! requirement stated from the actuator the study models or assumes.
//!
//! The car (among obstacles, and on a held-out corner) and the rocket (its landing
//! burn's campaign runs and its whole descent) do not meet theirs yet (issue 38, item
//! 2): their tests are ignored with the figures measured, so that
//! `cargo test -p tests --test integration smoothness -- --ignored` shows the gap until
//! the mend lands.

use flop_studies::Study;

/// The held-out campaign runs each requirement is checked on besides its scenario.
const DRAWS: u64 = 2;

/// The smoothness figures of a study's scenario `name`: sign changes per second,
/// reversals per second, % of the time at a limit, jumps over a quarter of the range,
/// the largest jump in % of the range (`None` without a finite range).
#[derive(Debug)]
struct Figures {
    sign_changes_hz: f64,
    reversals_hz: f64,
    at_limit_pct: f64,
    quarter_jumps: Option<f64>,
    largest_jump_pct: Option<f64>,
}

fn figures<S: Study>(study: &S, scenario: &S::Scenario) -> Figures {
    let outcome = study.outcome(scenario).expect("the run flies");
    let v = &outcome.values[outcome.values.len() - 5..];
    let f = Figures {
        sign_changes_hz: v[0].expect("measured"),
        reversals_hz: v[1].expect("measured"),
        at_limit_pct: v[2].expect("measured"),
        quarter_jumps: v[3],
        largest_jump_pct: v[4],
    };
    println!("{}: {f:?}", study.about().name);
    f
}

/// The figures of the built-in scenario `name` and of the first `draws` runs of its
/// campaign on the held-out seed 1 (where it has one): a requirement must hold on the
/// runs a campaign draws (wind, offsets, other masses), not only on the scenario.
fn runs<S: Study>(study: &S, name: &str, draws: u64) -> Vec<Figures> {
    let scenario = study.scenario(name).expect("a built-in scenario");
    let mut all = vec![figures(study, &scenario)];
    for index in 0..draws {
        let run = flop_studies::RunSeed { base: 1, index };
        all.push(figures(study, &study.draw(&scenario, run)));
    }
    all
}

/// ẋ = x tanh x + u driven from −1 to 1: a first-order plant brought to its set point
/// by a law whose input decays as the error does, so it never turns back.
#[test]
fn the_scalar_input_moves_one_way() {
    let s = models::studies::scalar::ScalarStudy;
    for f in runs(&s, "default", DRAWS) {
        assert_eq!((f.sign_changes_hz, f.reversals_hz), (0.0, 0.0), "{f:?}");
    }
}

/// The swing-up pumps at the pendulum's own frequency, √(g/l) = 4.43 rad/s (0.70 Hz),
/// so its force changes sign about 1.4 times a second; a cart's belt drive follows a
/// few reversals a second. No more than 2 a second, and no jump over a tenth of the
/// ±5 N range in a 10 ms period.
#[test]
fn the_cart_poles_force_pumps_at_the_pendulums_pace() {
    let s = models::studies::cartpole::CartPoleStudy;
    for f in runs(&s, "hanging", DRAWS) {
        assert!(f.sign_changes_hz <= 2.0 && f.reversals_hz <= 2.0, "{f:?}");
        assert!(f.largest_jump_pct.is_some_and(|j| j <= 10.0), "{f:?}");
    }
}

/// The 70 m corner: the steering servo (time constant 0.1 s, a bandwidth of 1.6 Hz) and
/// the axle torques turn back no more than 2 times a second, as a driver's would. The
/// scenario does (0.35 sign changes a second, 0.8 reversals); the campaign's first
/// held-out draw does not (4.4 and 5.1; issue 38, item 2).
#[test]
#[ignore = "issue 38 item 2: a held-out cornering draw turns back 5.1 times a second"]
fn the_cornering_cars_commands_turn_back_at_a_drivers_pace() {
    let s = models::studies::car::CarStudy;
    for f in runs(&s, "cornering", DRAWS) {
        assert!(f.sign_changes_hz <= 2.0 && f.reversals_hz <= 2.0, "{f:?}");
    }
}

/// Among obstacles (the parked car, through the sensors and the estimator): the same
/// servo and the axle torques of an electric drive (a torque loop of about 100 Hz,
/// whose torque a passenger feels) should turn back no more than 3 times a second
/// (twice the servo's bandwidth) and sit at a limit less than a tenth of the time.
/// At the cruise weight of 1e5 the torques changed sign about 150 times a second and
/// sat at a limit 97-98 % of the time (a sampled-loop limit cycle,
/// `docs/theory.md` §20); at 1e2, today's, the roughest input changes sign 28-32 times
/// a second and reverses 79-82 times, 12-13 % of the time at a limit: the estimate's
/// noise through the law's gains (0.6-2.8 sign changes a second with perfect state;
/// issue 38, item 2).
#[test]
#[ignore = "issue 38 item 2: the estimate's noise moves the car's commands (about 80 reversals/s, 12 % at a limit)"]
fn the_car_among_obstacles_commands_what_a_servo_and_a_drive_can_follow() {
    let s = models::studies::car::CarStudy;
    for f in runs(&s, "parked", DRAWS) {
        assert!(f.reversals_hz <= 3.0 && f.at_limit_pct <= 10.0, "{f:?}");
    }
}

/// The catamaran's six commands (two propeller speeds, two azimuths, two reversing
/// buckets) turn back at most once a second: a thruster's azimuth slews in seconds.
#[test]
fn the_catamarans_commands_turn_back_at_a_thrusters_pace() {
    let s = models::studies::catamaran::CatamaranStudy;
    for f in runs(&s, "thesis", DRAWS) {
        assert!(f.sign_changes_hz <= 1.0 && f.reversals_hz <= 1.0, "{f:?}");
    }
}

/// The landing burn in calm air: the throttle, the gimbal and the thrusters move
/// smoothly (no jump over a quarter of any range, under one reversal every 2 s). The
/// calm scenario, in the plane, does (0.06 reversals a second); the campaign's runs
/// (a wind from any side, offsets, a drift) change sign every control period, 20 a
/// second, and jump over a quarter of a range about 300 times (issue 38, item 2).
#[test]
#[ignore = "issue 38 item 2: the landing burn's campaign runs chatter (20 sign changes/s)"]
fn the_rockets_landing_burn_commands_are_smooth() {
    let s = models::studies::rocket::RocketStudy;
    for f in runs(&s, "calm", DRAWS) {
        assert!(f.reversals_hz <= 0.5, "{f:?}");
        assert_eq!(f.quarter_jumps, Some(0.0), "{f:?}");
    }
}

/// The whole descent: no command should jump by more than a quarter of its range
/// except at a phase switch (five phases, so a few jumps per input). Today the grid
/// fins jump 270 times, the cold-gas torque 201, the gimbal 114, the throttle 69
/// (issue 38, item 2).
#[test]
#[ignore = "issue 38 item 2: the descent's commands jump by over a quarter of their range 69-270 times"]
fn the_rockets_descent_commands_jump_only_at_phase_switches() {
    let s = models::studies::rocket::RocketStudy;
    for f in runs(&s, "descent", DRAWS) {
        assert!(f.quarter_jumps.is_some_and(|j| j <= 10.0), "{f:?}");
    }
}

/// The micro-robot's coil forces: an MRI gradient coil's current slews in tenths of a
/// millisecond, but its heating follows the total variation; here no jump over a
/// quarter of the force's range and under one reversal every 2 s.
#[test]
fn the_micro_robots_forces_are_smooth() {
    let s = models::studies::microrobot::MicroRobotStudy;
    for f in runs(&s, "waypoints", DRAWS) {
        assert!(f.reversals_hz <= 0.5, "{f:?}");
        assert_eq!(f.quarter_jumps, Some(0.0), "{f:?}");
    }
}
