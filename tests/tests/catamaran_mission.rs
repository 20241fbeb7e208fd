//! The catamaran's mission of thesis §4.4 (issue 17, item 3; `models::catamaran::mission`):
//! from rest to a target 1.5 km north past two ships lying across the route, under FLOP
//! with eq 125's azimuth bumps. The figures asserted are those measured.

use models::catamaran::baseline::LineOfSight;
use models::catamaran::campaign::{drawn, MARGIN};
use models::catamaran::flight::{run, run_with, Pilot};
use models::catamaran::mission::{Mission, MissionError, ShipTerm};

/// The craft reaches the target in 181 s (measured 181.3 s), keeps its outline 32 m from
/// the first hull and 17 m from the second (asserted: > 25 m and > 12 m), cruises at 8.6
/// m/s (its top speed on the motors' continuous power is 9.05 m/s: "very close to the
/// highest speed", §4.4), passes west of the first ship's west end and east of the second's east
/// end (between them, as Fig 53 shows), and its heading swings twice (Fig 56): west,
/// then east.
#[test]
fn the_craft_reaches_the_target_between_the_two_ships() {
    let mission = Mission::thesis();
    let outcome = run(&mission).unwrap();
    let arrival = outcome.arrival.expect("arrived");
    assert!((arrival - 181.3).abs() < 1.0, "{arrival}");
    assert!(outcome.clearance[0] > 25.0, "{:?}", outcome.clearance);
    assert!(outcome.clearance[1] > 12.0, "{:?}", outcome.clearance);
    let traj = &outcome.trajectory;
    let samples = || {
        traj.t
            .iter()
            .zip(&traj.x)
            .take_while(|(t, _)| **t <= arrival)
    };
    // Cruise between 15 s and the arrival.
    let cruise: Vec<f64> = samples()
        .filter(|(t, _)| **t > 15.0)
        .map(|(_, x)| x[3])
        .collect();
    let mean = cruise.iter().sum::<f64>() / cruise.len() as f64;
    assert!(mean > 8.5 && mean < 9.05, "{mean}");
    // Where it crosses each ship's line: west of the first's west end (y = −10), east
    // of the second's east end (y = 10).
    let y_at = |north: f64| {
        samples()
            .find(|(_, x)| x[0] >= north)
            .map(|(_, x)| x[1])
            .unwrap()
    };
    assert!(y_at(500.0) < -10.0, "{}", y_at(500.0));
    assert!(y_at(850.0) > 10.0, "{}", y_at(850.0));
    // The heading's two swings: beyond 0.3 rad west, then beyond 0.3 rad east.
    let west = samples()
        .position(|(_, x)| x[2] < -0.3)
        .expect("swings west");
    let east = samples()
        .position(|(_, x)| x[2] > 0.3)
        .expect("swings east");
    assert!(west < east);
}

/// Without the ships' bumps the craft drives through the first ship.
#[test]
fn without_the_azimuth_bumps_the_craft_hits_the_first_ship() {
    let mut mission = Mission::thesis();
    mission.ship_weight = 0.0;
    let outcome = run(&mission).unwrap();
    assert_eq!(outcome.clearance[0], 0.0);
}

/// The position-based variant (a Gaussian on the position 5 s ahead, in each ship's
/// frame, 30 m wider than the hull each way, of height 3e5) also reaches the target,
/// later and wider: measured 206.4 s, 54.7 m and 60.2 m. Without the look-ahead, or
/// with a height of 3e4 or less, the craft drives through the first ship (the scan in
/// `docs/models/catamaran.md`).
#[test]
fn the_position_based_variant_reaches_the_target_wider_of_the_ships() {
    let mut mission = Mission::thesis();
    mission.term = ShipTerm::Position {
        weight: 3.0e5,
        margin: 30.0,
    };
    let outcome = run(&mission).unwrap();
    let arrival = outcome.arrival.expect("arrived");
    assert!((arrival - 206.4).abs() < 1.0, "{arrival}");
    assert!(
        outcome.clearance.iter().all(|c| *c > 45.0),
        "{:?}",
        outcome.clearance
    );
    mission.term = ShipTerm::Position {
        weight: 3.0e4,
        margin: 30.0,
    };
    assert_eq!(run(&mission).unwrap().clearance[0], 0.0);
}

/// Bad missions are refused before anything runs, with the setting at fault named by
/// its key and what is allowed.
#[test]
fn bad_missions_are_refused_with_what_is_wrong() {
    let refused = |change: &dyn Fn(&mut Mission), key: &str, says: &str| {
        let mut mission = Mission::thesis();
        change(&mut mission);
        match run(&mission).unwrap_err() {
            MissionError::Setting(b) => {
                assert_eq!(b.key, key, "{b}");
                assert!(b.message.contains(says), "{b}");
            }
            other => panic!("{key}: {other}"),
        }
    };
    refused(&|m| m.target.0 = f64::NAN, "target[0]", "finite");
    refused(
        &|m| m.start_heading = f64::INFINITY,
        "start_heading",
        "finite",
    );
    refused(&|m| m.ships[0].length = 0.0, "ships[0].length", "above 0");
    refused(
        &|m| m.ships[0].speed = 1e300,
        "ships[0].speed",
        "-20-20 m/s",
    );
    refused(&|m| m.ships[1].beam = 1e9, "ships[1].beam", "at most 100 m");
    refused(&|m| m.start.1 = f64::NAN, "start[1]", "finite");
    refused(&|m| m.current = (6.0, 0.0), "current", "at most 5 m/s");
    refused(&|m| m.wind = (f64::NAN, 0.0), "wind", "at most 30 m/s");
    refused(&|m| m.ships[1].x = f64::NAN, "ships[1].x", "finite");
    refused(&|m| m.arrival_radius = -1.0, "arrival_radius", "above 0");
    refused(&|m| m.ship_weight = f64::NAN, "ship_weight", "≥ 0");
    refused(&|m| m.width_factor = 0.0, "width_factor", "> 0");
    refused(&|m| m.horizon = 1e9, "horizon", "at most 3600 s");
    let mut three = Mission::thesis();
    let ship = three.ships[0];
    three.ships.push(ship);
    assert!(matches!(
        run(&three).unwrap_err(),
        MissionError::TooManyShips(3)
    ));
}

/// The ships under way across the route at 2 m/s ([`Mission::moving`]), their positions
/// given to the controller every control period: the craft reaches the target in 181.2
/// s and keeps 23.9 m and 21.7 m from the hulls (asserted: > 15 m). The azimuth bump is
/// put where the craft would meet each ship; at the ships' present positions it drove
/// into one in three of four such timings (`docs/models/catamaran.md`).
#[test]
fn the_craft_passes_ships_under_way() {
    let outcome = run(&Mission::moving()).unwrap();
    let arrival = outcome.arrival.expect("arrived");
    assert!((arrival - 181.2).abs() < 1.0, "{arrival}");
    assert!(
        outcome.clearance.iter().all(|c| *c > 15.0),
        "{:?}",
        outcome.clearance
    );
}

/// In a 0.5 m/s current setting east and a 10 m/s wind towards the west
/// ([`Mission::weather`]), which the controller's model does not know, the craft still
/// reaches the target (180.9 s) and keeps 34.8 m and 6.2 m from the hulls; the weather
/// changes the path (the second clearance drops from 17.0 m).
#[test]
fn the_craft_reaches_the_target_in_a_current_and_a_wind_it_does_not_know() {
    let outcome = run(&Mission::weather()).unwrap();
    let arrival = outcome.arrival.expect("arrived");
    assert!((arrival - 180.9).abs() < 1.0, "{arrival}");
    assert!(outcome.clearance[0] > 30.0, "{:?}", outcome.clearance);
    assert!(
        outcome.clearance[1] > MARGIN && outcome.clearance[1] < 10.0,
        "{:?}",
        outcome.clearance
    );
}

/// The line-of-sight baseline's route goes round the ships' near ends, a margin (30 m)
/// and half the craft beyond them, and it flies the thesis mission in 169.1 s with 26.9
/// m and 26.7 m of clearance: faster than FLOP (181.3 s), which cruises at 8.6 m/s
/// where the baseline holds 9.0 m/s, and which swings wider round the first ship.
#[test]
fn the_line_of_sight_baseline_flies_the_route_round_the_ships() {
    let mission = Mission::thesis();
    let settings = LineOfSight::default();
    let route = settings.route(&mission);
    assert_eq!(route.len(), 4, "{route:?}");
    let beyond = 50.0 + 30.0 + 1.35;
    assert!((route[1].0 - 500.0).abs() < 1e-9 && (route[1].1 - (40.0 - beyond)).abs() < 1e-9);
    assert!((route[2].0 - 850.0).abs() < 1e-9 && (route[2].1 - (-40.0 + beyond)).abs() < 1e-9);
    let outcome = run_with(&mission, &Pilot::LineOfSight(settings.clone())).unwrap();
    let arrival = outcome.arrival.expect("arrived");
    assert!((arrival - 169.1).abs() < 1.0, "{arrival}");
    assert!(
        outcome.clearance.iter().all(|c| *c > 20.0),
        "{:?}",
        outcome.clearance
    );
    // Without ships the route is the straight line.
    let open = Mission {
        ships: vec![],
        ..Mission::thesis()
    };
    assert_eq!(settings.route(&open), vec![(0.0, 0.0), (1500.0, 0.0)]);
    // Bad settings are refused by name.
    let bad = LineOfSight {
        lookahead: 0.0,
        ..LineOfSight::default()
    };
    let e = run_with(&mission, &Pilot::LineOfSight(bad))
        .unwrap_err()
        .to_string();
    assert!(e.contains("lookahead"), "{e}");
}

/// A campaign's draws are seeded and vary what they say: the same seed and run give
/// the same mission, and over 50 runs the start, the ships' speeds and the weather
/// cover their ranges.
#[test]
fn the_campaign_draws_are_seeded_and_cover_their_ranges() {
    let base = Mission::thesis();
    assert_eq!(drawn(&base, 3, 7), drawn(&base, 3, 7));
    assert_ne!(drawn(&base, 3, 7), drawn(&base, 3, 8));
    let draws: Vec<Mission> = (0..50).map(|k| drawn(&base, 0, k)).collect();
    let top = |f: &dyn Fn(&Mission) -> f64| draws.iter().map(f).fold(0.0, f64::max);
    assert!(top(&|m| m.start.1.abs()) > 20.0 && top(&|m| m.start.1.abs()) <= 30.0);
    assert!(top(&|m| m.ships[0].speed) > 2.0 && top(&|m| m.ships[0].speed) <= 2.5);
    assert!(top(&|m| m.current.0.hypot(m.current.1)) > 0.4);
    assert!(top(&|m| m.wind.0.hypot(m.wind.1)) > 8.0);
    assert!(draws.iter().all(|m| m.check().is_ok()));
}
