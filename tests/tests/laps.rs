//! Lap-time optimisation, thesis §3.7 (`models::car::laps`): the manoeuvres of the
//! 180° hairpin and ten laps of Monza. The figures asserted were measured with
//! `cargo run --release -p models --example laps`.

use models::car::laps::{
    corner_segments, flat_out_speed, hairpin_run, optimise_hairpin, CornerPlan, LapError,
    LapTuning, Manoeuvre, Plan, BRAKING, HAIRPIN_OPTIMUM, HAIRPIN_START_PLAN, LAP_TUNING,
    MONZA_RULE, MONZA_START_SPEED, TRACK_WIDTH,
};
use models::car::track::{hairpin, monza};

/// The manoeuvres of a run in the order they began, up to its goal.
fn order(outcome: &models::car::laps::LapOutcome) -> Vec<Manoeuvre> {
    let end = outcome.crossings.first().copied().unwrap_or(f64::INFINITY);
    let mut seen: Vec<Manoeuvre> = Vec::new();
    for s in outcome.samples.iter().take_while(|s| s.t <= end) {
        if seen.last() != Some(&s.manoeuvre) {
            seen.push(s.manoeuvre);
        }
    }
    seen
}

#[test]
fn the_hairpin_optimum_stays_on_the_track_and_beats_the_start() {
    let start = hairpin_run(&LAP_TUNING, &HAIRPIN_START_PLAN).unwrap();
    let best = hairpin_run(&LAP_TUNING, &HAIRPIN_OPTIMUM).unwrap();
    println!("start {:?}, optimum {:?}", start.crossings, best.crossings);
    // Measured: 25.733 s and 25.030 s, both on the track.
    assert!(start.stayed_on_track() && best.stayed_on_track());
    assert!((start.crossings[0] - 25.733).abs() < 0.05);
    assert!((best.crossings[0] - 25.030).abs() < 0.05);
    // The thesis's sequence: braking, the steering manoeuvre, steering with
    // acceleration, then straight alignment with acceleration.
    use Manoeuvre::*;
    let sequence = [Accelerate, Brake, Steer, SteerAccelerate, Accelerate];
    assert_eq!(order(&start), sequence);
    assert_eq!(order(&best), sequence);
    // Inside the tyres' grip: the lateral peak D_y is 0.9 (1.02 g and 0.90 g are
    // transients of the turn-in).
    assert!(start.peak_lateral_g < 1.1 && best.peak_lateral_g < 1.0);
}

#[test]
fn a_short_search_finds_time_and_returns_a_plan_on_the_track() {
    let found = optimise_hairpin(&LAP_TUNING, HAIRPIN_START_PLAN, 6).unwrap();
    println!("{found:?}");
    // `best <= start` holds by construction; the search must also find time: at least
    // 0.1 s on the thesis's start plan in 6 rounds (issue 37, item 14; measured 0.47 s,
    // 25.733 → 25.259 s).
    assert!(found.best.1 < found.start.1 - 0.1, "{found:?}");
    assert!(found.evaluations > 6);
    let run = hairpin_run(&LAP_TUNING, &found.best.0).unwrap();
    assert!(run.stayed_on_track());
    assert!((run.crossings[0] - found.best.1).abs() < 1e-9);
}

#[test]
fn the_rule_brakes_between_corners_and_never_plans_a_speed_it_cannot_brake_from() {
    let track = monza(TRACK_WIDTH).unwrap();
    let plan = MONZA_RULE
        .plan(&track, &LAP_TUNING, MONZA_START_SPEED)
        .unwrap();
    let corners = corner_segments(&track, &LAP_TUNING);
    assert_eq!(corners.len(), 11, "the arcs under 250 m");
    assert_eq!(plan.corners.len(), 11);
    for k in 0..corners.len() {
        let next = (k + 1) % corners.len();
        let gap = track.wrap(track.span(corners[next]).0 - track.span(corners[k]).1);
        let (v, v_next) = (plan.corners[k].1.speed, plan.corners[next].1.speed);
        assert!(
            v * v <= v_next * v_next + 2.0 * BRAKING * gap + 1e-9,
            "corner {k}: {v} m/s, then {v_next} m/s after {gap} m"
        );
    }
    // The Rettifilo's two halves are one speed: no braking between them.
    assert_eq!(plan.corners[0].1.speed, plan.corners[1].1.speed);
    assert_eq!(plan.corners[1].1.brake, 0.0);
}

#[test]
fn bad_plans_are_refused_with_the_reason() {
    let track = hairpin(TRACK_WIDTH, 0.0).unwrap();
    let good = HAIRPIN_START_PLAN;
    let refused = |plans: &[CornerPlan]| match Plan::new(&track, &LAP_TUNING, plans) {
        Err(LapError::BadPlan { what, .. }) => what,
        other => panic!("{other:?}"),
    };
    assert!(refused(&[]).contains("1 corners, the plan 0"));
    assert!(refused(&[CornerPlan {
        speed: f64::NAN,
        ..good
    }])
    .contains("speed"));
    assert!(refused(&[CornerPlan {
        speed: 500.0,
        ..good
    }])
    .contains("speed"));
    assert!(refused(&[CornerPlan {
        brake: f64::INFINITY,
        ..good
    }])
    .contains("finite"));
    assert!(refused(&[CornerPlan {
        accelerate: 1.5,
        ..good
    }])
    .contains("fraction"));
    assert!(Plan::new(&track, &LAP_TUNING, &[good]).is_ok());
    // A tuning with a negative weight or a zero Δτ.
    for tuning in [
        LapTuning {
            w_lane: -1.0,
            ..LAP_TUNING
        },
        LapTuning {
            dtau: 0.0,
            ..LAP_TUNING
        },
        LapTuning {
            preview: f64::NAN,
            ..LAP_TUNING
        },
    ] {
        let e = hairpin_run(&tuning, &good).unwrap_err();
        assert!(e.to_string().contains("lap tuning"), "{e}");
    }
}

#[test]
fn flat_out_the_car_tops_out_near_the_up_s_top_speed() {
    let plant = models::car::bike::Bike::default();
    let top = flat_out_speed(&plant, 10.0, 20_000.0);
    // 39.6 kW at the wheels against drag and rolling resistance: about 155 km/h.
    assert!(top > 40.0 && top < 45.0, "{top}");
    assert!(flat_out_speed(&plant, 10.0, 100.0) < flat_out_speed(&plant, 10.0, 200.0));
    assert_eq!(flat_out_speed(&plant, 20.0, 0.0), 20.0);
}
