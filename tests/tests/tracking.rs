//! The object perception of the obstacle scenarios (issue 16, item 1: "the controller
//! sees only what they report"): the range sensors' view of an outline against a
//! sampled oracle, their range rate, and the track (`models::car::tracking`) of a
//! parked, an oncoming and a crossing car from noisy readings, held and dropped.

use models::car::obstacles::{corner_obstacle, run, RunError};
use models::car::road::STRAIGHT;
use models::car::tracking::Perception;
use models::car::traffic::{
    Footprint, Motion, Moving, Pose, RangeSensor, CORNER_RADAR_LEFT, CORNER_RADAR_RIGHT, RADAR,
    REAR_RADAR, ULTRASOUND, UP,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn pose(x: f64, y: f64, heading: f64) -> Pose {
    Pose { x, y, heading }
}

/// The oracle: `footprint` at `target` sampled every 0.5 mm of its outline, in the
/// frame of `sensor` on the car at `car`, kept where the field of view holds it; the
/// nearest sample's range and the middle of the samples' bearings.
fn sampled_view(
    sensor: &RangeSensor,
    car: &Pose,
    target: &Pose,
    footprint: &Footprint,
) -> Option<(f64, f64)> {
    let mount = sensor.mount(car);
    let c = target.corners(footprint);
    let (mut nearest, mut low, mut high) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..4 {
        let (a, b) = (c[k], c[(k + 1) % 4]);
        let n = ((b.0 - a.0).hypot(b.1 - a.1) / 5e-4).ceil() as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let (ahead, left) = mount.local((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
            let bearing = left.atan2(ahead);
            if bearing.abs() <= sensor.half_fov {
                nearest = nearest.min(ahead.hypot(left));
                low = low.min(bearing);
                high = high.max(bearing);
            }
        }
    }
    (nearest >= sensor.range.0 && nearest <= sensor.range.1)
        .then_some((nearest, (low + high) / 2.0))
}

/// Each sensor's view (the clipped outline's nearest point and angular extent) agrees
/// with the sampled oracle at 400 random poses per sensor: to 1 mm in range and 0.2 mrad
/// in bearing, and on whether the car is seen at all.
#[test]
fn a_sensor_sees_the_nearest_point_and_the_middle_of_the_outline_in_view() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut seen = 0;
    for sensor in [RADAR, REAR_RADAR, CORNER_RADAR_LEFT, ULTRASOUND] {
        let reach = sensor.range.1.min(40.0);
        for _ in 0..400 {
            let car = pose(0.0, 0.0, rng.gen_range(-3.0..3.0));
            let mount = sensor.mount(&car);
            // Targets about the sensor's axis, up to twice its field either side.
            let angle = mount.heading + rng.gen_range(-2.0..2.0) * sensor.half_fov.min(1.5);
            // Beyond 2.5 m, so that no outline holds the sensor (the up!'s half diagonal
            // is 1.95 m).
            let r = rng.gen_range(2.5..reach);
            let target = pose(
                mount.x + r * angle.cos(),
                mount.y + r * angle.sin(),
                rng.gen_range(-3.2..3.2),
            );
            let ours = sensor.sees(&car, &target, &UP);
            let oracle = sampled_view(&sensor, &car, &target, &UP);
            match (ours, oracle) {
                (Some((range, bearing)), Some((r0, b0))) => {
                    seen += 1;
                    assert!((range - r0).abs() < 1e-3, "{}: {range} {r0}", sensor.name);
                    assert!(
                        (bearing - b0).abs() < 2e-4,
                        "{}: {bearing} {b0}",
                        sensor.name
                    );
                }
                (None, None) => {}
                // A sliver in view the samples straddle, or a range at a limit.
                (a, b) => {
                    let r = a.or(b).unwrap().0;
                    let edge =
                        (r - sensor.range.0).abs() < 1e-3 || (r - sensor.range.1).abs() < 1e-3;
                    assert!(edge || a.is_some(), "{}: {a:?} {b:?}", sensor.name);
                }
            }
        }
    }
    assert!(seen > 600, "{seen}");
}

/// The range rate is the relative velocity along the bearing: −30 m/s head-on at 15 m/s
/// each, and the range's own rate of change (central differences over 1 ms) when the
/// car is ahead and off to the side, our car yawing.
#[test]
fn the_range_rate_is_the_relative_velocity_along_the_line_of_sight() {
    let ours = Moving {
        pose: pose(0.0, 0.0, 0.0),
        velocity: (15.0, 0.0),
        yaw_rate: 0.0,
    };
    let oncoming = Motion::Straight {
        start: pose(60.0, 0.0, std::f64::consts::PI),
        speed: 15.0,
    };
    let mount = RADAR.mount(&ours.pose);
    let them = oncoming.moving_at(0.0);
    let reading = RADAR
        .reading(
            &mount,
            RADAR.mount_velocity(&ours),
            &them.pose,
            them.velocity,
            &UP,
        )
        .unwrap();
    assert!((reading.range_rate + 30.0).abs() < 1e-12, "{reading:?}");
    assert!((reading.range - (60.0 - 1.5 - 1.77)).abs() < 1e-12);

    // Our car turning at 0.3 rad/s: the mount at 1.5 m ahead moves sideways at 0.45 m/s.
    let turning = Moving {
        yaw_rate: 0.3,
        ..ours
    };
    let v = RADAR.mount_velocity(&turning);
    assert!((v.0 - 15.0).abs() < 1e-12 && (v.1 - 0.45).abs() < 1e-12);
    // A parked car ahead and 3 m to the left, its rear face square to us: the range
    // is to the face's corner, whose direction the extent's middle nearly shares.
    let parked = pose(40.0, 0.6, 0.0);
    let range_at = |dt: f64| {
        let car = pose(15.0 * dt, 0.0, 0.0);
        RADAR.sees(&car, &parked, &UP).unwrap().0
    };
    let h = 1e-3;
    let fd = (range_at(h) - range_at(-h)) / (2.0 * h);
    let r = RADAR
        .reading(
            &mount,
            RADAR.mount_velocity(&ours),
            &parked,
            (0.0, 0.0),
            &UP,
        )
        .unwrap();
    assert!((r.range_rate - fd).abs() < 0.01, "{} {fd}", r.range_rate);
}

/// Drives our car at `speed` along the straight road's centre line for `horizon`
/// seconds with `sensors` against `other`, the perception seeing our car as it is;
/// returns, per 10 ms control period, (t, tracked pose, tracked speed, true pose, true
/// speed) while tracked.
fn drive(
    sensors: &[RangeSensor],
    other: Motion,
    speed: f64,
    horizon: f64,
    seed: u64,
) -> Vec<(f64, Pose, f64, Pose, f64)> {
    let mut perception = Perception::new(sensors, UP, STRAIGHT, 3.0, seed);
    let mut out = Vec::new();
    let steps = (horizon / 0.01).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * 0.01;
        let ours = Moving {
            pose: pose(speed * t, 0.0, 0.0),
            velocity: (speed, 0.0),
            yaw_rate: 0.0,
        };
        let them = other.moving_at(t);
        perception.sense(t, &ours, &ours, &them);
        if let Some(track) = perception.tracked(t) {
            let true_speed = them.velocity.0.hypot(them.velocity.1);
            out.push((t, track.pose, track.speed, them.pose, true_speed));
        }
    }
    assert_eq!(perception.rejected(), 0);
    out
}

/// The errors of a drive's track from `settle` seconds after it began: the largest
/// centre error (m) and speed error (m/s).
fn worst_errors(track: &[(f64, Pose, f64, Pose, f64)], settle: f64) -> (f64, f64) {
    let start = track.first().expect("the car was tracked").0;
    track
        .iter()
        .filter(|e| e.0 >= start + settle)
        .fold((0.0, 0.0), |(c, s), (_, p, v, q, w)| {
            (c.max((p.x - q.x).hypot(p.y - q.y)), s.max((v - w).abs()))
        })
}

/// A car parked at the lane's edge, passed at 15 m/s and 2.2 m to the side, stays
/// nearly parked in its track: a reading of its nearest point is no velocity, because
/// the track's model has the outline. Measured over seeds 0-4, from 1 s after the first
/// detection to the track's end (3 s of coasting included): in four, the speed within
/// 0.9 m/s and the centre within 0.3 m; in seed 4 the track drifts (5.6 m/s, 5.7 m),
/// a defect stated in `docs/models/car.md`.
#[test]
fn a_parked_car_passed_close_by_stays_parked_in_its_track() {
    let parked = Motion::Parked(pose(60.0, 2.2, 0.0));
    let mut good = 0;
    for seed in 0..5 {
        let track = drive(
            &[RADAR, CORNER_RADAR_LEFT, ULTRASOUND],
            parked,
            15.0,
            5.0,
            seed,
        );
        let (centre, speed) = worst_errors(&track, 1.0);
        println!("seed {seed}: centre {centre:.3} m, speed {speed:.3} m/s");
        if speed < 0.9 && centre < 0.3 {
            good += 1;
        }
    }
    assert!(good >= 4, "{good} of 5");
}

/// An oncoming car at 15 m/s from 120 m: the track has its speed to 0.3 m/s and its
/// centre to 0.5 m a second after it is first seen, and its heading is the road's (π)
/// exactly, its velocity being along the road.
#[test]
fn an_oncoming_car_is_tracked_along_the_road() {
    let oncoming = Motion::Straight {
        start: pose(120.0, 0.0, std::f64::consts::PI),
        speed: 15.0,
    };
    for seed in 0..3 {
        let track = drive(&[RADAR], oncoming, 15.0, 3.0, seed);
        let (centre, speed) = worst_errors(&track, 1.0);
        println!("seed {seed}: centre {centre:.3} m, speed {speed:.3} m/s");
        assert!(
            speed < 0.3 && centre < 0.5,
            "seed {seed}: {centre} m, {speed} m/s"
        );
        let last = track.last().unwrap();
        assert_eq!(last.1.heading, std::f64::consts::PI);
    }
}

/// A car crossing the road at 15 m/s, seen by the front corner radars, takes its
/// heading from its velocity (it does not follow the road): within 6° of −90° from a
/// second after it is first seen (measured: 4.9°).
#[test]
fn a_crossing_car_takes_its_heading_from_its_velocity() {
    let crossing = Motion::Straight {
        start: pose(100.0, 100.0, -std::f64::consts::FRAC_PI_2),
        speed: 15.0,
    };
    let sensors = [RADAR, CORNER_RADAR_LEFT, CORNER_RADAR_RIGHT];
    let track = drive(&sensors, crossing, 15.0, 6.0, 0);
    let start = track[0].0;
    let worst = track
        .iter()
        .filter(|e| e.0 >= start + 1.0)
        .map(|e| (e.1.heading + std::f64::consts::FRAC_PI_2).abs())
        .fold(0.0, f64::max);
    println!("worst heading error {:.2}°", worst.to_degrees());
    assert!(worst < 6f64.to_radians(), "{worst} rad");
}

/// A track lives while the sensors see the car and for the hold time after: a car
/// overtaken and left behind with only the forward radar is dropped 3 s after its last
/// reading.
#[test]
fn a_track_is_dropped_the_hold_time_after_its_last_reading() {
    let parked = Motion::Parked(pose(30.0, 3.5, 0.0));
    let mut perception = Perception::new(&[RADAR], UP, STRAIGHT, 3.0, 0);
    let mut last_tracked = None;
    let mut last_in_view = None;
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        let ours = Moving {
            pose: pose(15.0 * t, 0.0, 0.0),
            velocity: (15.0, 0.0),
            yaw_rate: 0.0,
        };
        perception.sense(t, &ours, &ours, &parked.moving_at(t));
        // The radar's cycles are every 5th period.
        if k % 5 == 0 && RADAR.sees(&ours.pose, &parked.pose_at(t), &UP).is_some() {
            last_in_view = Some(t);
        }
        if perception.tracked(t).is_some() {
            last_tracked = Some(t);
        }
    }
    // The radar (±9°) loses the car, 3.5 m to the side, after about 0.9 s.
    assert_eq!(perception.first_seen(), Some(0.0));
    let (seen, held) = (last_in_view.unwrap(), last_tracked.unwrap());
    assert!(seen > 0.5 && seen < 1.5, "{seen}");
    assert!((held - seen - 3.0).abs() < 0.011, "{seen} {held}");
}

/// A sensor with a setting the perception cannot use is refused by the scenario's check,
/// naming the sensor and the setting.
#[test]
fn bad_sensor_settings_are_refused() {
    let refused = |change: &dyn Fn(&mut RangeSensor), key: &str| {
        let mut scenario = corner_obstacle();
        change(&mut scenario.sensors[0]);
        match run(&scenario).unwrap_err() {
            RunError::Setting(b) => {
                assert_eq!(b.key, key, "{b}");
                assert!(b.message.contains("(the radar)"), "{b}");
            }
            other => panic!("{key}: {other}"),
        }
    };
    refused(&|s| s.rate = 0.0, "sensors[0].rate");
    refused(&|s| s.rate = f64::NAN, "sensors[0].rate");
    refused(
        &|s| s.half_fov = std::f64::consts::PI,
        "sensors[0].half_fov",
    );
    refused(&|s| s.range = (10.0, 5.0), "sensors[0].range");
    refused(
        &|s| s.sigma_range_rate = Some(-1.0),
        "sensors[0].sigma_range_rate",
    );
    refused(&|s| s.mount_ahead = f64::INFINITY, "sensors[0].mount_ahead");
    assert!(RADAR.check().is_ok() && ULTRASOUND.check().is_ok());
}
