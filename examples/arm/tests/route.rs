//! The arm's tip through goals given in the plane (issue 36, items 2 and 7): goals and
//! paths in the plant's output, reached through its Jacobian with no inverse
//! kinematics written by hand, past a disc, with the torque limits scaled.
//!
//! The disc, the penalty's weight and the arrival radius were chosen on seed 7; the
//! tests fly seeds 1-4.

use arm::{route, tip, Arm, Compensation, Flight, Obstacle, Route};
use flop_runtime::{BezierChain, MinimumJerk, Path, SVector, Saturation};

const START: [f64; 2] = [0.2, 0.8];
/// Up, across above the disc, and down on its far side.
const GOALS: [[f64; 2]; 3] = [[0.62, 0.60], [0.40, 0.58], [0.35, 0.35]];
/// A disc on the straight line between the first two goals.
fn disc(weight: f64) -> Obstacle {
    Obstacle {
        centre: [0.51, 0.60],
        radius: 0.03,
        weight,
    }
}

fn heavier() -> Arm {
    let mut truth = Arm::default();
    truth.params.m2 += 0.3;
    truth
}

fn flight(seconds: f64, seed: u64, obstacle: Option<Obstacle>) -> Flight {
    Flight {
        start: START,
        seconds,
        compensation: Compensation::Disturbance,
        seed,
        obstacle,
        saturation: Saturation::Scale,
    }
}

#[test]
fn the_tip_passes_three_goals_and_keeps_off_the_disc_with_its_penalty() {
    let radius = 1.5e-3;
    for seed in 1..=4 {
        let with = route(
            &heavier(),
            &flight(5.0, seed, Some(disc(100.0))),
            GOALS,
            Route::Waypoints { radius },
        )
        .unwrap();
        println!(
            "seed {seed}: clearance {:.4} m, closest {:?} m, end {:.4} mm",
            with.clearance,
            with.closest,
            with.tip_error * 1e3
        );
        for (k, closest) in with.closest.iter().enumerate() {
            assert!(
                *closest <= radius,
                "seed {seed}: goal {k} passed {closest} m off"
            );
        }
        assert!(with.tip_error < 0.1e-3, "seed {seed}: {}", with.tip_error);
        assert!(with.clearance > 0.01, "seed {seed}: {}", with.clearance);
        // Without its penalty the tip cuts through the disc on its way across.
        let without = route(
            &heavier(),
            &flight(5.0, seed, Some(disc(0.0))),
            GOALS,
            Route::Waypoints { radius },
        )
        .unwrap();
        println!("seed {seed}: without: clearance {:.4} m", without.clearance);
        assert!(
            without.clearance < 0.0,
            "seed {seed}: {}",
            without.clearance
        );
    }
}

/// The largest distance of the tip from where `path` is at each sample.
fn path_error<Pa: Path<2>>(run: &arm::Reach, truth: &Arm, path: &Pa) -> f64 {
    run.trajectory
        .t
        .iter()
        .zip(&run.trajectory.x)
        .map(|(t, x)| {
            let p = path.at(*t)[0];
            let [a, b] = tip(truth, x[0], x[1]);
            ((a - p[0]).hypot(b - p[1]), *t)
        })
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
        .0
}

/// `flight` with the disturbance states held at zero: the reference and its
/// feed-forward alone, no estimate moving the target.
fn held(mut flight: Flight) -> Flight {
    flight.compensation = Compensation::None;
    flight
}

#[test]
fn the_tip_follows_a_bezier_chain_through_the_goals() {
    let model = Arm::default();
    let from = SVector::from(tip(&model, START[0], START[1]));
    let chain = BezierChain::through(from, GOALS.map(SVector::from), 0.0, [1.0; 3]).unwrap();
    let how = Route::Bezier { leg: 1.0 };
    for seed in 1..=4 {
        let fly = |truth: &Arm, flight: Flight| {
            let run = route(truth, &flight, GOALS, how).unwrap();
            assert!(run.tip_error < 0.1e-3, "seed {seed}: {}", run.tip_error);
            path_error(&run, truth, &chain)
        };
        // The reference's own error: the feed-forward of a path the arm can follow.
        let alone = fly(&model, held(flight(4.0, seed, None)));
        // With the disturbance states followed, the filter's first 0.3 s (it starts
        // knowing nothing of them, σ = 5 N m) move the target by a few millimetres;
        // with +0.3 kg, the payload's inertia while the arm accelerates is a torque the
        // constant-disturbance model follows late.
        let followed = fly(&model, flight(4.0, seed, None));
        let heavy = fly(&heavier(), flight(4.0, seed, None));
        println!("seed {seed}: off the path at worst: {:.2} mm alone, {:.2} mm followed, {:.2} mm with +0.3 kg", alone * 1e3, followed * 1e3, heavy * 1e3);
        assert!(alone < 0.5e-3, "seed {seed}: {alone}");
        assert!(followed < 5e-3, "seed {seed}: {followed}");
        assert!(heavy < 25e-3, "seed {seed}: {heavy}");
    }
}

#[test]
fn the_tip_follows_a_minimum_jerk_line_to_a_goal() {
    let model = Arm::default();
    let from = SVector::from(tip(&model, START[0], START[1]));
    let goal = GOALS[2];
    let line = MinimumJerk::new(from, SVector::from(goal), 0.0, 1.5).unwrap();
    let how = Route::MinimumJerk { seconds: 1.5 };
    for seed in 1..=4 {
        let alone = route(&model, &held(flight(2.5, seed, None)), [goal], how).unwrap();
        let followed = route(&heavier(), &flight(2.5, seed, None), [goal], how).unwrap();
        let (a, f) = (
            path_error(&alone, &model, &line),
            path_error(&followed, &heavier(), &line),
        );
        println!("seed {seed}: off the line at worst: {:.2} mm alone, {:.2} mm with +0.3 kg followed; ends {:.4} mm", a * 1e3, f * 1e3, followed.tip_error * 1e3);
        assert!(a < 0.5e-3, "seed {seed}: {a}");
        assert!(f < 25e-3, "seed {seed}: {f}");
        assert!(
            followed.tip_error < 0.1e-3,
            "seed {seed}: {}",
            followed.tip_error
        );
    }
}

#[test]
fn a_route_refuses_what_it_cannot_fly_before_it_flies() {
    let model = Arm::default();
    let far = route(
        &model,
        &flight(1.0, 1, None),
        [[0.5, 0.5], [1.5, 0.0]],
        Route::Waypoints { radius: 0.01 },
    );
    assert!(far.unwrap_err().to_string().contains("reach"));
    let mut integral = flight(1.0, 1, None);
    integral.compensation = Compensation::Integral(0.5);
    assert!(route(&model, &integral, GOALS, Route::Bezier { leg: 1.0 }).is_err());
    assert!(route(
        &model,
        &flight(1.0, 1, None),
        GOALS,
        Route::MinimumJerk { seconds: 1.0 }
    )
    .is_err());
    let nan = route(
        &model,
        &flight(1.0, 1, None),
        [[f64::NAN, 0.5]],
        Route::Bezier { leg: 1.0 },
    );
    assert!(nan.is_err());
}
