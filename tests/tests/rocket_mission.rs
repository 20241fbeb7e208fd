//! The rocket's whole descent (issue 18, item 2; `models::rocket::mission`): the five
//! phases of thesis eq 134 flown in order, each switched on its own condition on the
//! state, from the flip at 100 km and 10,000 km/h to touchdown; the figures of the
//! nominal flight; a tailwind, a crosswind at the flip, a campaign; bad missions
//! refused.

use flop_runtime::SVector;
use models::rocket::landing::{base_altitude, LandingError, Touchdown, LIMITS};
use models::rocket::mission::{
    fly, Aiming, Mission, MissionResult, CUT_OFF_FASTEST, CUT_OFF_SLOWEST, FLIP_TOLERANCE, PHASES,
    SETTLED_RATE,
};
use models::rocket::{rigid_body, Rocket, N};

/// The first sample of phase `k`.
fn first_of(result: &MissionResult, k: usize) -> (f64, SVector<f64, N>) {
    let t = &result.trajectory;
    let i = t
        .phase
        .iter()
        .position(|&p| p == k)
        .expect("the phase was flown");
    (t.t[i], t.x[i])
}

/// The body axis's pitch above the northern horizon (rad), in (−π, π].
fn pitch(x: &SVector<f64, N>) -> f64 {
    let (bx, _, bz) = rigid_body::to_world(x[3], x[4], x[5], x[6], 1.0, 0.0, 0.0);
    (-bz).atan2(bx)
}

/// The nominal flight (calm): the phases enter in order, each when its condition holds
/// (measured: the flip ends at 28.05 s within 2° of 180° and 0.5°/s; the entry burn
/// lights at 50 km and 2,938 m/s and is cut off on its prediction at 794 m/s; the
/// descent begins at 19.3 km; the landing burn lights at 2.4 km and 292 m/s), and the
/// stage lands within the limits (measured 1.62 m/s down, 0.01 m/s across, 0.00° of
/// tilt, 0.1 m from the pad, 35.94 t of propellant used), its quaternion within 1e-10
/// of the unit sphere all the way.
#[test]
fn the_nominal_descent_flies_its_five_phases_in_order_and_lands() {
    let mission = Mission::nominal();
    let result = fly(&mission).unwrap();
    let entered: Vec<f64> = result.entered.iter().map(|t| t.expect("entered")).collect();
    assert!(entered.windows(2).all(|w| w[0] < w[1]), "{entered:?}");
    let t = &result.trajectory;
    // The phases never go back.
    assert!(t.phase.windows(2).all(|w| w[0] <= w[1]));

    // The flip: 45° to 180°, engines forward, with the rates settled.
    let (flipped_at, x) = first_of(&result, 1);
    assert!((flipped_at - 28.1).abs() < 0.5, "{flipped_at}");
    let off = (pitch(&x).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI).abs();
    assert!(off <= FLIP_TOLERANCE, "{}", pitch(&x).to_degrees());
    let rate = (x[10] * x[10] + x[11] * x[11] + x[12] * x[12]).sqrt();
    assert!(rate <= SETTLED_RATE, "{rate}");
    assert_eq!(x[13], mission.fuel, "the flip burns no propellant");

    // The coast ends at the entry burn's altitude.
    let (_, x) = first_of(&result, 2);
    assert!(-x[2] <= mission.entry_altitude && -x[2] > mission.entry_altitude - 200.0);

    // The entry burn is cut off on its prediction (`Aiming::Predicted`): at 794.4 m/s,
    // within its bounds around the re-entry speed.
    let (_, x) = first_of(&result, 3);
    let speed = (x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
    assert!(
        (CUT_OFF_SLOWEST * mission.entry_speed..=CUT_OFF_FASTEST * mission.entry_speed)
            .contains(&speed),
        "{speed}"
    );
    assert!((speed - 794.4).abs() < 5.0, "{speed}");
    assert!((-x[2] - 19.29e3).abs() < 0.1e3, "{}", -x[2]);

    // The landing burn lights low, near the terminal speed, below the ceiling.
    let (_, x) = first_of(&result, 4);
    let base = base_altitude(&Rocket::default(), &x);
    assert!((2.0e3..3.0e3).contains(&base), "{base}");

    let touchdown = result.touchdown.expect("touches down");
    assert!(touchdown.within(&LIMITS), "{touchdown:?}");
    assert!(touchdown.miss < 2.0, "{}", touchdown.miss);
    assert!((touchdown.fuel_used - 35.94e3).abs() < 0.2e3);
    let worst =
        t.x.iter()
            .map(|x| ((x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]).sqrt() - 1.0).abs())
            .fold(0.0, f64::max);
    assert!(worst < 1e-10, "{worst}");
    println!(
        "phases {:?} entered {entered:?}, touchdown {touchdown:?}, norm {worst:e}",
        PHASES
    );
}

/// Wind at every height (the thesis: 50-70 km/h handled "with some misalignment of
/// the final landing spot", stronger winds fail): a 50 km/h wind from any side lands the
/// stage within the limits, 10.8-19.0 m from the pad (before the descent steered by the
/// prediction: 101 m past it in the tailwind, 225 m off in the crosswind). From 70
/// km/h the stage touches down drifting at 1.6 m/s, and at 90 km/h 2.9-3.0 m/s, over
/// the 1 m/s limit: the upright stage's cross-flow in the last metres, where the tilt
/// fades out. Unaimed (`Aiming::StopPoint`) the tailwind lands it 424 m past the pad.
/// The aimed burn reaches a pad moved by 500 m in calm (1.0 m off; unaimed 248 m). The
/// 70-90 km/h assertions pin the boundary the issue asks to reproduce: a controller that
/// takes the drift off there should change them.
#[test]
fn a_50_km_per_h_wind_from_any_side_lands_the_stage_within_the_limits() {
    for (wind, miss) in [
        ((50.0, 0.0), 16.8),
        ((-50.0, 0.0), 10.8),
        ((0.0, 50.0), 19.0),
        ((0.0, -50.0), 18.7),
    ] {
        let mut mission = Mission::nominal();
        mission.wind = (wind.0 / 3.6, wind.1 / 3.6);
        let touchdown = fly(&mission).unwrap().touchdown.expect("touches down");
        assert!(touchdown.within(&LIMITS), "{wind:?}: {touchdown:?}");
        assert!(
            (touchdown.miss - miss).abs() < 10.0,
            "{wind:?}: {}",
            touchdown.miss
        );
    }
    for kmh in [70.0, 90.0] {
        let mut mission = Mission::nominal();
        mission.wind = (kmh / 3.6, 0.0);
        let touchdown = fly(&mission).unwrap().touchdown.expect("touches down");
        assert!(
            touchdown.vertical_speed <= LIMITS.vertical_speed,
            "{touchdown:?}"
        );
        assert!(
            touchdown.horizontal_speed > LIMITS.horizontal_speed,
            "{touchdown:?}"
        );
        assert!(touchdown.miss < 43.0, "{touchdown:?}");
    }
    let mut mission = Mission::nominal();
    mission.wind = (50.0 / 3.6, 0.0);
    mission.tuning.aiming = Aiming::StopPoint;
    let touchdown = fly(&mission).unwrap().touchdown.expect("touches down");
    assert!((touchdown.miss - 424.0).abs() < 20.0, "{}", touchdown.miss);

    let mut moved = Mission::nominal();
    moved.downrange -= 500.0;
    let touchdown = fly(&moved).unwrap().touchdown.expect("touches down");
    assert!(touchdown.within(&LIMITS), "{touchdown:?}");
    assert!(touchdown.miss < 5.0, "{}", touchdown.miss);
    moved.tuning.aiming = Aiming::StopPoint;
    let touchdown = fly(&moved).unwrap().touchdown.expect("touches down");
    assert!((touchdown.miss - 248.4).abs() < 5.0, "{}", touchdown.miss);
}

/// Flies `mission` and checks that its entry burn was cut off within 5 m/s of `speed`
/// and that it touched down no faster than the limit down, `miss` m (within 20 m) from
/// the pad; the touchdown.
fn aimed_cut(mission: &Mission, speed: f64, miss: f64) -> Touchdown {
    let result = fly(mission).unwrap();
    let (_, x) = first_of(&result, 3);
    let cut = (x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
    assert!((cut - speed).abs() < 5.0, "{cut}");
    let touchdown = result.touchdown.expect("touches down");
    assert!(
        touchdown.vertical_speed <= LIMITS.vertical_speed,
        "{touchdown:?}"
    );
    assert!((touchdown.miss - miss).abs() < 20.0, "{}", touchdown.miss);
    touchdown
}

/// The entry burn aimed by the predictor-corrector cut-off (`Aiming::Predicted`, the
/// default) ends where the predicted rest point comes back to the pad, not at the
/// re-entry speed. With the pad 5 km short of where the unaimed calm flight comes down,
/// the unaimed stage lands softly 4.75 km past it; the aimed one brakes to 479 m/s and
/// lands within the limits, 2.9 m off. With the pad 5 km further on it cuts off at its
/// fastest (1,200 m/s) and lands softly 712 m short of it (the unaimed 4.71 km); from 1
/// km short to 1 km further on it lands within the limits (0.2-2.1 m off).
#[test]
fn the_aimed_entry_burn_cuts_off_on_its_prediction() {
    let mut short = Mission::nominal();
    short.downrange -= 5000.0;
    short.tuning.aiming = Aiming::StopPoint;
    let unaimed = fly(&short).unwrap().touchdown.expect("touches down");
    assert!((unaimed.miss - 4748.4).abs() < 20.0, "{unaimed:?}");
    short.tuning.aiming = Aiming::Predicted;
    let touchdown = aimed_cut(&short, 479.1, 2.9);
    assert!(touchdown.within(&LIMITS), "{touchdown:?}");

    let mut long = Mission::nominal();
    long.downrange += 5000.0;
    let touchdown = aimed_cut(&long, CUT_OFF_FASTEST * long.entry_speed, 712.6);
    assert!(
        touchdown.horizontal_speed <= LIMITS.horizontal_speed,
        "{touchdown:?}"
    );

    for shift in [-1000.0, 1000.0] {
        let mut moved = Mission::nominal();
        moved.downrange += shift;
        let touchdown = fly(&moved).unwrap().touchdown.expect("touches down");
        assert!(touchdown.within(&LIMITS), "{shift}: {touchdown:?}");
        assert!(touchdown.miss < 5.0, "{shift}: {}", touchdown.miss);
    }
}

/// The thesis's re-entry speed, 1,200 m/s, with the pad 3 km further on: the aimed burn
/// is cut off near it (1,267 m/s at 21.7 km), and the stage lands within the limits,
/// 27.3 m off (before the descent steered by the prediction: softly, 123 m off; with the
/// approach speed raised and the tilt not bounded by the thrust, at 6.5 m/s down).
#[test]
fn a_re_entry_at_the_thesis_1200_m_per_s_lands_within_the_limits() {
    let mut fast = Mission::nominal();
    fast.entry_speed = 1200.0;
    fast.downrange += 3000.0;
    let result = fly(&fast).unwrap();
    let (_, x) = first_of(&result, 3);
    let speed = (x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
    assert!((speed - 1267.0).abs() < 5.0, "{speed}");
    assert!((-x[2] - 21.73e3).abs() < 0.1e3, "{}", -x[2]);
    let touchdown = result.touchdown.expect("touches down");
    assert!(touchdown.tilt <= LIMITS.tilt, "{touchdown:?}");
    assert!(
        touchdown.vertical_speed <= LIMITS.vertical_speed,
        "{touchdown:?}"
    );
    assert!(
        touchdown.horizontal_speed <= LIMITS.horizontal_speed,
        "{touchdown:?}"
    );
    assert!(touchdown.within(&LIMITS), "{touchdown:?}");
    assert!((touchdown.miss - 27.2).abs() < 10.0, "{}", touchdown.miss);
}

/// A phase whose end already holds when it is entered is passed through in the same
/// control period, and still reported as entered: with the entry burn at 99 km, the
/// coast ends as soon as the flip does.
#[test]
fn a_phase_passed_through_is_reported_entered() {
    let mission = Mission {
        entry_altitude: 99.0e3,
        horizon: 60.0,
        ..Mission::nominal()
    };
    let result = fly(&mission).unwrap();
    assert_eq!(result.entered[1], result.entered[2]);
    assert!(result.entered[1].is_some());
    assert!(!result.trajectory.phase.contains(&1));
}

/// Bad missions are refused by name, never flown into a NaN.
#[test]
fn bad_missions_are_refused() {
    let bad = [
        (
            "altitude",
            Mission {
                altitude: f64::NAN,
                ..Mission::nominal()
            },
        ),
        (
            "altitude",
            Mission {
                altitude: 1.0e6,
                ..Mission::nominal()
            },
        ),
        (
            "entry_altitude",
            Mission {
                entry_altitude: 10.0e3,
                ..Mission::nominal()
            },
        ),
        (
            "horizon",
            Mission {
                horizon: 1.0e9,
                ..Mission::nominal()
            },
        ),
        (
            "fuel",
            Mission {
                fuel: -1.0,
                ..Mission::nominal()
            },
        ),
        (
            "entry_speed",
            Mission {
                entry_speed: 5.0,
                ..Mission::nominal()
            },
        ),
        (
            "wind",
            Mission {
                wind: (50.0, 0.0),
                ..Mission::nominal()
            },
        ),
    ];
    // Each is refused by its own key, with the value found (issue 37, item 14: any
    // error at all passed here).
    for (key, mission) in bad {
        match fly(&mission) {
            Err(LandingError::Setting(e)) => {
                assert_eq!(e.key, key, "{e}");
                assert!(e.message.contains("found"), "{e}");
                assert!(e.to_string().starts_with(&format!("`{key}`")), "{e}");
            }
            other => panic!("{key}: expected a refused setting, got {other:?}"),
        }
    }
    let mut tuned = Mission::nominal();
    tuned.tuning.dtau = 0.0;
    assert!(fly(&tuned).is_err());
    // The descent's lean table steps by 1°, to 45° at most.
    for lean in [0.5f64, 46.0] {
        let mut leaned = Mission::nominal();
        leaned.tuning.max_lean = lean.to_radians();
        let refused = fly(&leaned).unwrap_err().to_string();
        assert!(refused.contains("1-45°"), "{refused}");
    }
    // A landing tilt of a right angle would turn the tilt's bound, (g + a_ref) tan θ,
    // negative.
    let mut tilted = Mission::nominal();
    tilted.landing.max_tilt = std::f64::consts::FRAC_PI_2;
    let refused = fly(&tilted).unwrap_err().to_string();
    assert!(refused.contains("under 60°"), "{refused}");
}

/// A 0.2 m/s crosswind rolls the stage a little at the flip. At the pitch's torque weight
/// the roll loop switched between the jets' limits every control period (the roll
/// inertia is 35 times less), and its 1°/s kept the flip from ever ending; with its own
/// weight the roll settles and the flip ends as calm (28.05 s).
#[test]
fn a_crosswind_does_not_keep_the_flip_from_ending() {
    let mission = Mission {
        wind: (0.0, 0.2),
        horizon: 60.0,
        ..Mission::nominal()
    };
    let result = fly(&mission).unwrap();
    let flipped = result.entered[1].expect("the flip ends");
    assert!((flipped - 28.05).abs() < 1.0, "{flipped}");
    let t = &result.trajectory;
    let worst_roll = t.x.iter().map(|x| x[10].abs()).fold(0.0, f64::max);
    assert!(worst_roll < 1e-3, "{worst_roll}");
}
