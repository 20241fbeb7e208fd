//! The MRI micro-robot (thesis chapter 6): every derivative against num-dual and finite
//! differences, the controllability ranks of eq 151, the resting pitch, and FLOP
//! following the waypoints and the Bézier paths at 10 Hz within the force's norm.

use crate::common;

use common::microrobot::exercised;
use common::oracle::check_model;
use flop_runtime::{FlopController, InputLinearisation, SVector};
use models::microrobot::controllability::{euler_pair, quaternion_pair, quaternion_state, rank};
use models::microrobot::flight::{fly, path_result, resting_pitch, waypoint_result, Setup};
use models::microrobot::paths::{waypoint_starts, waypoint_states, waypoints, PathShape};
use models::microrobot::pilot::Tuning;
use models::microrobot::{Design, MicroRobot, FORCE_LIMIT};

#[test]
fn every_derivative_of_the_micro_robot_matches_num_dual() {
    // Relative errors with a floor of 1, on entries of up to a few hundred (1/s²).
    let worst = check_model(&exercised(), 200, 19, 1e-11, 1e-6);
    println!("micro-robot worst: {worst:?}");
    // The thesis's quadratic law alone (no creeping-flow term), SFNU.
    let mut quadratic = Design::Sfnu.plant();
    quadratic.params.stokes = 0.0;
    quadratic.params.w_dir = 2.0;
    let worst = check_model(&quadratic, 100, 20, 1e-11, 1e-6);
    println!("quadratic law worst: {worst:?}");
}

/// The robot built ideally: both centres at the centre of mass.
fn ideal(design: Design, stokes: f64) -> MicroRobot {
    let mut plant = design.plant();
    plant.params.x_cov = 0.0;
    plant.params.z_cov = 0.0;
    plant.params.stokes = stokes;
    plant
}

/// At rest (or moving forward at `speed` mm/s), level, with the force that holds the
/// net weight: the Euler-angle rank, the quaternion rank, and the gap each was read
/// from (the smallest singular value counted over the largest not counted).
fn ranks(plant: &MicroRobot, speed: f64) -> (usize, usize, f64, f64) {
    let p = &plant.params;
    let net = (p.mass - p.rho * p.volume) * p.gravity;
    let u = SVector::from([0.0, 0.0, -net]);
    let mut e = SVector::<f64, 12>::zeros();
    e[6] = speed;
    let euler = rank(&euler_pair(plant, &e, &u).unwrap(), 1e-10).unwrap();
    let quat = rank(&quaternion_pair(plant, &quaternion_state(&e), &u), 1e-10).unwrap();
    let gap = |c: &flop_runtime::controllability::Controllability| match c.gap() {
        (Some(counted), Some(next)) if next > 0.0 => counted / next,
        _ => f64::INFINITY,
    };
    println!(
        "speed {speed}: Euler {} {:?}, quaternion {} {:?}",
        euler.rank, euler.singular_values, quat.rank, quat.singular_values
    );
    (euler.rank, quat.rank, gap(&euler), gap(&quat))
}

#[test]
fn the_ideal_robot_has_the_theses_ranks_8_at_rest_and_10_moving() {
    // Eq 151 in the Euler-angle formulation, tolerance 1e-10 of σ_max: 8 of 12 at rest
    // (roll and its rate, and one direction in each of pitch-heave and yaw-sway: the
    // position and the attitude integrate the same force, two integrators one input),
    // 10 moving forward (the flow couples them); the quaternion formulation the same
    // of 13 (its norm is not controllable). For both fluid laws; the quadratic one
    // needs a few mm/s before its linearisation shows (at 1 mm/s the coupling's
    // singular value is 7e-11 of σ_max), the creeping-flow one does not.
    for design in Design::ALL {
        for stokes in [0.0, 1.0] {
            let plant = ideal(design, stokes);
            let (euler, quat, g1, g2) = ranks(&plant, 0.0);
            assert_eq!((euler, quat), (8, 8), "{design:?} stokes {stokes} at rest");
            assert!(g1 > 1e10 && g2 > 1e10, "a clear gap: {g1:e} {g2:e}");
            let (euler, quat, g1, g2) = ranks(&plant, 3.0);
            assert_eq!((euler, quat), (10, 10), "{design:?} stokes {stokes} moving");
            assert!(g1 > 1e3 && g2 > 1e3, "a clear gap: {g1:e} {g2:e}");
        }
    }
}

#[test]
fn the_built_robots_offsets_raise_the_ranks() {
    // With the centre of volume ahead of (or behind) the centre of mass, the buoyancy
    // gives the pitch a stiffness: 9 at rest and 11 moving under the quadratic law.
    // Creeping flow at the centre of volume, across the axis, couples the roll too:
    // 11 at rest, 12 of 12 moving (SSND; SFNU's roll coupling, 0.036 mm off the axis,
    // sits at the tolerance when moving: not asserted).
    for design in Design::ALL {
        let mut quadratic = design.plant();
        quadratic.params.stokes = 0.0;
        let (euler, quat, _, _) = ranks(&quadratic, 0.0);
        assert_eq!((euler, quat), (9, 9), "{design:?}");
        let (euler, quat, _, _) = ranks(&quadratic, 3.0);
        assert_eq!((euler, quat), (11, 11), "{design:?}");
        let (euler, quat, _, _) = ranks(&design.plant(), 0.0);
        assert_eq!((euler, quat), (11, 11), "{design:?}");
    }
    let (euler, quat, _, _) = ranks(&Design::Ssnd.plant(), 3.0);
    assert_eq!((euler, quat), (12, 12));
}

#[test]
fn the_robots_rest_at_the_theses_pitch_and_upright_when_built_ideally() {
    // §6.6.3: +40° SFNU, −10° SSND in still oil. The centre of volume's offset across
    // the axis was chosen from that pitch by the static balance (`Design::params`); the
    // full plant, released level, settles there: its torques and their signs are right
    // and the balance is stable. Measured: 40.000° after 14.8 s and −10.000° after 2.3 s.
    for design in Design::ALL {
        let (pitch, settled) = resting_pitch(&design.plant(), 40.0).unwrap();
        let want = design.data().resting_pitch;
        println!(
            "{design:?}: {:.3}° after {settled:.1} s",
            pitch.to_degrees()
        );
        assert!((pitch - want).abs() < 0.05f64.to_radians());
        assert!(settled < 20.0);
    }
    // On the axis (Table 8's centres alone), SFNU turns nose up, upright.
    let mut on_axis = Design::Sfnu.plant();
    on_axis.params.z_cov = 0.0;
    let (pitch, _) = resting_pitch(&on_axis, 200.0).unwrap();
    assert!(pitch.to_degrees() > 85.0, "{}", pitch.to_degrees());
}

#[test]
fn flop_passes_the_nine_waypoints_from_both_starts() {
    // Table 9's pose from Table 10's starts, SFNU, perfect state. Every waypoint is
    // passed within 1 mm (the thesis: "around 1 mm") and the robot holds the target
    // within 1 mm. The attitude does not reproduce the thesis's 8-9°: SFNU floats
    // with 26 µN, and the force that holds it down acts at the nose, so while it holds
    // its height it rests nose down (−37°): measured pitch errors of −98° from both
    // starts, yaw errors −96° and −11° (docs/models/microrobot.md).
    let setup = Setup {
        robot: Design::Sfnu.plant(),
        tuning: Tuning::default(),
        camera: None,
        horizon: 120.0,
    };
    for start in waypoint_starts() {
        let points = waypoint_states(&start);
        let trajectory = fly(&setup, waypoints(&start, 1.0).unwrap(), false, &start).unwrap();
        assert!(trajectory.u.iter().all(|u| u.norm() <= FORCE_LIMIT + 1e-9));
        let result = waypoint_result(trajectory, &points, 1.0);
        println!(
            "misses {:?}, arrival {:?}, final {:.2} mm, pitch {:.1}°, yaw {:.1}°",
            result.misses,
            result.arrival,
            result.final_miss,
            result.pitch_error.to_degrees(),
            result.yaw_error.to_degrees()
        );
        assert!(result.misses.iter().all(|m| *m <= 1.0));
        assert!(result.arrival.is_some_and(|t| t < 30.0));
        assert!(result.final_miss < 1.0);
    }
}

#[test]
fn flop_follows_each_bezier_path_with_both_robots() {
    // Perfect state and behind the cameras (0.05 mm, 1°, 10 Hz). Measured RMS errors
    // along the path with perfect state: SFNU 0.73-0.88 mm (it floats above the path,
    // 0.7-1.0 mm at the end), SSND 0.34-1.04 mm (below it on the level paths); the
    // largest error of any run 1.49 mm (SSND's climb behind the cameras). The thesis:
    // 2-3.7 mm.
    for design in Design::ALL {
        for shape in PathShape::ALL {
            for camera in [None, Some(Default::default())] {
                let setup = Setup {
                    robot: design.plant(),
                    tuning: Tuning::default(),
                    camera,
                    horizon: 50.0,
                };
                let reference = shape.reference(5.0, 35.0).unwrap();
                let trajectory = fly(&setup, reference, true, &shape.start()).unwrap();
                assert!(trajectory.u.iter().all(|u| u.norm() <= FORCE_LIMIT + 1e-9));
                let r = path_result(trajectory, shape, 5.0, 35.0);
                println!(
                    "{} {} camera {}: rms {:.2} max {:.2} final {:.2} below {:.2} pitch {:.1} yaw {:.1}",
                    design.name(),
                    shape.name(),
                    camera.is_some(),
                    r.rms_error,
                    r.max_error,
                    r.final_error,
                    r.final_below,
                    r.pitch_error.to_degrees(),
                    r.yaw_error.to_degrees()
                );
                assert!(r.rms_error < 1.5, "{design:?} {shape:?}");
                assert!(r.max_error < 2.0, "{design:?} {shape:?}");
                assert!(r.final_error < 2.0, "{design:?} {shape:?}");
            }
        }
    }
}

#[test]
fn the_force_is_bounded_in_norm_keeping_its_direction() {
    // The coils pull up to 36 µN in any direction: a ball, not a box. Far from its
    // target the law asks for more; the bound scales the force down along it.
    let plant = Design::Sfnu.plant();
    let tuning = Tuning::default();
    let make = || {
        FlopController::with_input_reference(
            plant,
            tuning.cost(),
            InputLinearisation::EveryStep,
            SVector::zeros(),
        )
        .unwrap()
    };
    let mut free = make();
    let mut bounded = make();
    bounded
        .set_input_norm_limit([true; 3], FORCE_LIMIT)
        .unwrap();
    let mut x = SVector::<f64, 13>::zeros();
    x[3] = 1.0;
    x[0] = -40.0;
    x[1] = 25.0;
    let wanted = free.control(&x).unwrap();
    let got = bounded.control(&x).unwrap();
    assert!(wanted.norm() > 2.0 * FORCE_LIMIT, "{wanted}");
    assert!((got.norm() - FORCE_LIMIT).abs() < 1e-12);
    assert!((got.normalize() - wanted.normalize()).norm() < 1e-12);
    assert_eq!(
        *bounded.last_input(),
        got,
        "the bounded force is the one kept"
    );
    // A radius that is not a number, or negative, is refused.
    assert!(bounded.set_input_norm_limit([true; 3], f64::NAN).is_err());
    assert!(bounded.set_input_norm_limit([true; 3], -1.0).is_err());
    // Marking no input leaves them all alone (the step re-linearises about the last
    // force, the bounded one, hence the rounding).
    bounded.set_input_norm_limit([false; 3], 0.0).unwrap();
    let again = bounded.control(&x).unwrap();
    assert!(
        (again - wanted).norm() < 1e-9 * wanted.norm(),
        "{again} {wanted}"
    );
}

#[test]
fn holding_its_height_pins_the_pitch_where_the_statics_say() {
    // The force that holds a floating or sinking robot's height acts at the nose, so
    // the moment balance leaves one pitch at which the robot can be still
    // (`still_pitch`): FLOP holding a point with no attitude weight settles there.
    // SFNU −36.95° (nose down under 25.9 µN down), SSND +4.97° (nose up under 17.3 µN
    // up); measured in the run: −36.95° SFNU, 0.62 mm from the point (its position
    // error pays for the feed-forward's least-squares torque). The thesis's attitude
    // errors hinge on it (docs/models/microrobot.md).
    use flop_runtime::Waypoints;
    use models::microrobot::paths::Pose;
    use models::microrobot::{holding_force, still_pitch};
    for (design, want) in [(Design::Sfnu, -36.95), (Design::Ssnd, 4.97)] {
        let params = design.params();
        let statics = still_pitch(&params, holding_force(&params));
        println!("{design:?}: statics {:.3}°", statics.to_degrees());
        assert!(
            (statics.to_degrees() - want).abs() < 0.05,
            "{}",
            statics.to_degrees()
        );
        let rest = still_pitch(&params, 0.0);
        assert!((rest - design.data().resting_pitch).abs() < 1e-12);
        let here = Pose {
            position: [0.0; 3],
            pitch: rest,
            yaw: 0.0,
        };
        let hold = Waypoints::new([here.state()], 0.0, SVector::zeros(), [false; 13]).unwrap();
        let setup = Setup {
            robot: design.plant(),
            tuning: Tuning {
                direction: 0.0,
                ..Tuning::default()
            },
            camera: None,
            horizon: 60.0,
        };
        let trajectory = fly(&setup, hold, false, &here).unwrap();
        let end = trajectory.x.last().unwrap();
        let (pitch, _) = models::microrobot::flight::attitude(end);
        println!(
            "{design:?}: still at {:.2}° (statics {:.2}°), {:.3} mm from the point",
            pitch.to_degrees(),
            statics.to_degrees(),
            end.fixed_rows::<3>(0).norm()
        );
        assert!((pitch - statics).abs() < 0.5f64.to_radians());
    }
}

#[test]
fn with_table_8s_centre_of_mass_the_robot_holds_near_its_rest_but_misses_the_waypoints() {
    // Table 8's CAD centre of mass (SFNU 4.76 mm from the nose, not the measured 4.58)
    // puts the centre of volume 0.21 mm ahead of it: a righting lever seven times as
    // long, which the magnet's 3.4 mm × 26 µN no longer overturns. The robot then holds
    // its height at +30.9°, near its 40° rest, but the lever also resists the turns
    // that steer it: measured, the waypoints are missed by 9.7 and 10.8 mm and the
    // final pitch is off by −30°. With the measured centre of mass the waypoints are
    // passed within 1 mm and the pitch is off by −98°: no data the thesis gives
    // reproduce both its 1 mm and its 9° (docs/models/microrobot.md).
    use models::microrobot::{holding_force, still_pitch, DesignData};
    let data = DesignData {
        centre_of_mass: 4.76,
        ..Design::Sfnu.data()
    };
    let params = data.params();
    let hold = still_pitch(&params, holding_force(&params)).to_degrees();
    assert!((hold - 30.9).abs() < 0.1, "{hold}");
    let setup = Setup {
        robot: MicroRobot { params },
        tuning: Tuning::default(),
        camera: None,
        horizon: 120.0,
    };
    for start in waypoint_starts() {
        let trajectory = fly(&setup, waypoints(&start, 1.0).unwrap(), false, &start).unwrap();
        let result = waypoint_result(trajectory, &waypoint_states(&start), 1.0);
        let worst = result.misses.iter().copied().fold(0.0, f64::max);
        println!(
            "Table 8's centre of mass: holds its height at {hold:.1}°; waypoints within {worst:.2} mm, final {:.2} mm, pitch {:.1}°, yaw {:.1}°",
            result.final_miss,
            result.pitch_error.to_degrees(),
            result.yaw_error.to_degrees()
        );
        assert!(worst > 5.0 && result.pitch_error.to_degrees() < -20.0);
    }
}
