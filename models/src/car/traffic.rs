//! The other vehicles of the obstacle scenarios (thesis §3.6) and what the car's
//! obstacle sensors see of them: footprints and the distance between two of them,
//! simple motions (parked, straight at a constant speed as an oncoming car, a faster
//! car from behind or a red-light runner drive, lane keeping round a ring), and range
//! sensors (radar, ultrasound) that detect a vehicle by range and field of view.
//!
//! The values and their sources are in `docs/models/car.md`.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::checks::{finite, non_negative, positive, BadSetting};

pub use crate::geometry::{footprint_distance, Footprint, Pose};

/// The Volkswagen up!: 3.54 m × 1.64 m (de.motor1.com and spiegel.de, "3,54 Meter Länge
/// und 1,64 Meter Breite"). Its centre stands for the car's centre of gravity, 0.26 m
/// behind the mid-point of the wheelbase: a simplification worth at most that.
pub const UP: Footprint = Footprint {
    length: 3.54,
    width: 1.64,
};

/// How another vehicle moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// Standing still.
    Parked(Pose),
    /// At a constant speed along its heading from `start` at t = 0 (an oncoming car, a
    /// faster car from behind, a car running a red light across the junction).
    Straight {
        /// Where it is at t = 0.
        start: Pose,
        /// Its speed (m/s); negative drives backwards.
        speed: f64,
    },
    /// Keeping its lane round a circle at a constant speed.
    Ring {
        /// The circle's centre (m).
        centre: (f64, f64),
        /// Its radius (m).
        radius: f64,
        /// The angle of its position on the circle at t = 0, from the X axis (rad).
        angle: f64,
        /// Its speed along the circle (m/s); positive is counter-clockwise.
        speed: f64,
    },
}

impl Motion {
    /// The vehicle's pose, velocity and yaw rate at time `t` (s).
    pub fn moving_at(&self, t: f64) -> Moving {
        let pose = self.pose_at(t);
        let (speed, yaw_rate) = match *self {
            Motion::Parked(_) => (0.0, 0.0),
            Motion::Straight { speed, .. } => (speed, 0.0),
            Motion::Ring { radius, speed, .. } => (speed.abs(), speed / radius),
        };
        let (s, c) = pose.heading.sin_cos();
        Moving {
            pose,
            velocity: (speed * c, speed * s),
            yaw_rate,
        }
    }

    /// The vehicle's pose at time `t` (s).
    pub fn pose_at(&self, t: f64) -> Pose {
        match *self {
            Motion::Parked(pose) => pose,
            Motion::Straight { start, speed } => {
                let (s, c) = start.heading.sin_cos();
                Pose {
                    x: start.x + c * speed * t,
                    y: start.y + s * speed * t,
                    heading: start.heading,
                }
            }
            Motion::Ring {
                centre,
                radius,
                angle,
                speed,
            } => {
                let a = angle + speed * t / radius;
                let (s, c) = a.sin_cos();
                // The heading is the circle's tangent in the direction of travel.
                let tangent = a + speed.signum() * std::f64::consts::FRAC_PI_2;
                Pose {
                    x: centre.0 + radius * c,
                    y: centre.1 + radius * s,
                    heading: tangent,
                }
            }
        }
    }
}

/// A vehicle's pose with its velocity: what a range sensor's Doppler reading depends on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moving {
    /// Where it is.
    pub pose: Pose,
    /// Its velocity in the road frame, (Ẋ, Ẏ) (m/s).
    pub velocity: (f64, f64),
    /// Its yaw rate (rad/s).
    pub yaw_rate: f64,
}

/// A sensor that detects vehicles by range and bearing within a field of view (a radar,
/// an ultrasonic sensor), mounted on the car.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RangeSensor {
    /// Its name, for the reports.
    pub name: &'static str,
    /// Where it is mounted, ahead of the car's centre (m).
    pub mount_ahead: f64,
    /// Which way it looks, from the car's heading (rad).
    pub mount_heading: f64,
    /// The nearest and furthest range it reports (m).
    pub range: (f64, f64),
    /// Half its horizontal field of view (rad, below π).
    pub half_fov: f64,
    /// How many measurement cycles it completes per second (Hz).
    pub rate: f64,
    /// The standard deviation of the range it reports (m).
    pub sigma_range: f64,
    /// The standard deviation of the bearing it reports (rad).
    pub sigma_bearing: f64,
    /// The standard deviation of the range rate it reports (m/s), for a sensor that
    /// measures the Doppler shift (a radar); `None` for one that does not.
    pub sigma_range_rate: Option<f64>,
}

/// What a range sensor reports of a vehicle, in its own frame: where the car thinks it
/// is places the reading on the road.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// The range to the vehicle's nearest point in view, as measured (m).
    pub range: f64,
    /// The bearing of the middle of the vehicle's extent in view, from the sensor's
    /// axis, as measured (rad).
    pub bearing: f64,
    /// The rate at which the range grows (m/s), as measured, for a Doppler sensor.
    pub range_rate: Option<f64>,
}

/// A range sensor's noise-free reading of a vehicle: the range of the nearest point of
/// its outline in view, the bearing of the middle of what it sees of it, and the
/// range's rate of change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The range of the outline's nearest point in view (m).
    pub range: f64,
    /// The bearing of the middle of the outline's extent in view, from the sensor's
    /// axis (rad).
    pub bearing: f64,
    /// The range's rate (m/s): the vehicle's velocity less the sensor's, along the line
    /// of sight (the vehicle taken as not turning).
    pub range_rate: f64,
}

impl RangeSensor {
    /// Checks the settings: a finite mount, 0 ≤ least range < largest range, a half
    /// field of view in (0, π), a positive finite rate and finite non-negative noise.
    pub fn check(&self) -> Result<(), BadSetting> {
        finite("mount_ahead", self.mount_ahead)?;
        finite("mount_heading", self.mount_heading)?;
        if !(self.range.0 >= 0.0 && self.range.0 < self.range.1) {
            return Err(BadSetting::new(
                "range",
                format!(
                    "must run from at least 0 m to further, found {:?}",
                    self.range
                ),
            ));
        }
        if !(self.half_fov > 0.0 && self.half_fov < std::f64::consts::PI) {
            return Err(BadSetting::new(
                "half_fov",
                format!(
                    "half the field of view must be in (0, π) rad, found {}",
                    self.half_fov
                ),
            ));
        }
        positive("rate", self.rate)?;
        non_negative("sigma_range", self.sigma_range)?;
        non_negative("sigma_bearing", self.sigma_bearing)?;
        if let Some(s) = self.sigma_range_rate {
            non_negative("sigma_range_rate", s)?;
        }
        Ok(())
    }

    /// The sensor's position and axis on the car at pose `car`.
    pub fn mount(&self, car: &Pose) -> Pose {
        let (s, c) = car.heading.sin_cos();
        Pose {
            x: car.x + c * self.mount_ahead,
            y: car.y + s * self.mount_ahead,
            heading: car.heading + self.mount_heading,
        }
    }

    /// The sensor's velocity in the road frame on the car `car`: the car's, plus its
    /// yaw rate times the lever arm to the mount.
    pub fn mount_velocity(&self, car: &Moving) -> (f64, f64) {
        let (s, c) = car.pose.heading.sin_cos();
        let arm = car.yaw_rate * self.mount_ahead;
        (car.velocity.0 - arm * s, car.velocity.1 + arm * c)
    }

    /// The true range and bearing at which the sensor on the car at `car` sees
    /// `target` (see [`RangeSensor::reading`]); `None` when no part of it is in view, or
    /// its nearest point is nearer than the sensor's least range or beyond its largest.
    pub fn sees(&self, car: &Pose, target: &Pose, footprint: &Footprint) -> Option<(f64, f64)> {
        self.view_of(&self.mount(car), target, footprint)
    }

    /// The noise-free reading of a vehicle moving as `target` (outline `footprint`) by
    /// this sensor at pose `mount` moving at `mount_velocity`: the range of the
    /// outline's nearest point in view, the bearing of the middle of the angular extent
    /// it covers in view, and the range rate along that bearing; `None` when it is not
    /// in view. The tracker's measurement model calls this at its hypothesis, as the
    /// emulated sensor does at the truth.
    pub fn reading(
        &self,
        mount: &Pose,
        mount_velocity: (f64, f64),
        target: &Pose,
        target_velocity: (f64, f64),
        footprint: &Footprint,
    ) -> Option<Reading> {
        let (range, bearing) = self.view_of(mount, target, footprint)?;
        let (s, c) = (mount.heading + bearing).sin_cos();
        let range_rate =
            (target_velocity.0 - mount_velocity.0) * c + (target_velocity.1 - mount_velocity.1) * s;
        Some(Reading {
            range,
            bearing,
            range_rate,
        })
    }

    /// A detection of `target` by the sensor on the car `car`, with the sensor's noise,
    /// or `None` when it is not in view.
    pub fn detect(
        &self,
        car: &Moving,
        target: &Moving,
        footprint: &Footprint,
        rng: &mut impl Rng,
    ) -> Option<Detection> {
        let mount = self.mount(&car.pose);
        let truth = self.reading(
            &mount,
            self.mount_velocity(car),
            &target.pose,
            target.velocity,
            footprint,
        )?;
        let mut normal = || -> f64 { StandardNormal.sample(&mut *rng) };
        let range = truth.range + self.sigma_range * normal();
        let bearing = truth.bearing + self.sigma_bearing * normal();
        let range_rate = self
            .sigma_range_rate
            .map(|sigma| truth.range_rate + sigma * normal());
        Some(Detection {
            range,
            bearing,
            range_rate,
        })
    }

    /// What the sensor at `mount` sees of `target`'s outline: the range of its nearest
    /// point in the field of view and the bearing of the middle of the angular extent it
    /// covers there; `None` when no part is in view, or that point is nearer than the
    /// least range or beyond the largest.
    ///
    /// The bearing is the extent's middle rather than the nearest point's: at range the
    /// nearest point of a car seen nearly head-on jumps from its face to a corner at a
    /// heading change of a degree, and a radar's angle estimate is the centroid of what
    /// it sees across the vehicle. Both are continuous in the vehicle's pose, which the
    /// tracker's model needs.
    ///
    /// The field of view is split at the axis into two wedges, each convex (each is at
    /// most a half-plane, as `half_fov` < π); the footprint, a convex polygon, is
    /// clipped to each (Sutherland-Hodgman). The nearest point of a clipped polygon is on
    /// one of its edges, and its bearings span those of its vertices.
    fn view_of(&self, mount: &Pose, target: &Pose, footprint: &Footprint) -> Option<(f64, f64)> {
        let corners = target.corners(footprint).map(|p| mount.local(p));
        let (s, c) = self.half_fov.sin_cos();
        // Each wedge is the points p with n·p ≤ 0 for both its normals n. A point is
        // right of the ray at angle a when (−sin a, cos a)·p ≤ 0.
        let wedges = [
            // [0, half_fov]: left of the axis, right of the ray at +half_fov.
            [(0.0, -1.0), (-s, c)],
            // [−half_fov, 0]: right of the axis, left of the ray at −half_fov.
            [(0.0, 1.0), (-s, -c)],
        ];
        let mut nearest = f64::INFINITY;
        let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
        for [n1, n2] in wedges {
            let mut first = [(0.0, 0.0); 8];
            let mut clipped = [(0.0, 0.0); 8];
            let k = clip(&corners, n1, &mut first);
            let k = clip(&first[..k], n2, &mut clipped);
            if let Some(p) = nearest_to_origin(&clipped[..k]) {
                nearest = nearest.min(p.0.hypot(p.1));
            }
            for p in &clipped[..k] {
                let bearing = p.1.atan2(p.0);
                lowest = lowest.min(bearing);
                highest = highest.max(bearing);
            }
        }
        (nearest.is_finite() && nearest >= self.range.0 && nearest <= self.range.1)
            .then_some((nearest, 0.5 * (lowest + highest)))
    }
}

/// Clips the convex polygon `polygon` to the half-plane n·p ≤ 0 into `out`; returns the
/// number of vertices written (at most one more than the polygon's).
fn clip(polygon: &[(f64, f64)], n: (f64, f64), out: &mut [(f64, f64); 8]) -> usize {
    let mut k = 0;
    let side = |p: (f64, f64)| n.0 * p.0 + n.1 * p.1;
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
        let (da, db) = (side(a), side(b));
        if da <= 0.0 && k < out.len() {
            out[k] = a;
            k += 1;
        }
        if (da <= 0.0) != (db <= 0.0) && k < out.len() {
            let t = da / (da - db);
            out[k] = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            k += 1;
        }
    }
    k
}

/// The point of the convex polygon `polygon`'s boundary nearest the origin; `None` for
/// an empty polygon.
fn nearest_to_origin(polygon: &[(f64, f64)]) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64)> = None;
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (-(a.0 * dx + a.1 * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let p = (a.0 + t * dx, a.1 + t * dy);
        if best.is_none_or(|q| p.0.hypot(p.1) < q.0.hypot(q.1)) {
            best = Some(p);
        }
    }
    best
}

/// The radars' measurement cycle (Hz): 20 Hz, the top of the 5-20 frames a second that
/// 3GPP TR 22.837 (table 5.28.6-1) gives as typical of long-range automotive radars.
pub const RADAR_RATE: f64 = 20.0;

/// The radars' range-rate noise (m/s): the 0.12 m/s at the top of the ±0.03-0.12 m/s
/// velocity accuracy of the same table, taken as 1σ.
pub const RADAR_SIGMA_RANGE_RATE: f64 = 0.12;

/// A forward long-range radar: 0.5-160 m, ±9° (assumed from Bosch's fourth-generation
/// long-range radar class; `docs/models/car.md`), range noise 0.1 m, bearing 0.3°.
pub const RADAR: RangeSensor = RangeSensor {
    name: "radar",
    mount_ahead: 1.5,
    mount_heading: 0.0,
    range: (0.5, 160.0),
    half_fov: 9.0 * std::f64::consts::PI / 180.0,
    rate: RADAR_RATE,
    sigma_range: 0.1,
    sigma_bearing: 0.3 * std::f64::consts::PI / 180.0,
    sigma_range_rate: Some(RADAR_SIGMA_RANGE_RATE),
};

/// The ultrasonic sensor's cycle (Hz; assumed: an echo from 4.5 m returns in 26 ms, and
/// parking sensors fire in turn).
pub const ULTRASOUND_RATE: f64 = 20.0;

/// A front ultrasonic sensor: 0.3-4.5 m, ±60° (assumed: parking sensors are quoted
/// from 0.3 m and up to 2.5-4.5 m; `docs/models/car.md`), range noise 2 cm, bearing 5°.
pub const ULTRASOUND: RangeSensor = RangeSensor {
    name: "ultrasound",
    mount_ahead: 1.7,
    mount_heading: 0.0,
    range: (0.3, 4.5),
    half_fov: 60.0 * std::f64::consts::PI / 180.0,
    rate: ULTRASOUND_RATE,
    sigma_range: 0.02,
    sigma_bearing: 5.0 * std::f64::consts::PI / 180.0,
    sigma_range_rate: None,
};

/// A rear radar: 0.5-80 m, ±75°, looking backwards from the rear bumper (assumed, in the
/// class of Bosch's rear radars, quoted at 50-100 m over up to 150°; `docs/models/car.md`),
/// range noise 0.2 m, bearing 1°.
pub const REAR_RADAR: RangeSensor = RangeSensor {
    name: "rear radar",
    mount_ahead: -1.77,
    mount_heading: std::f64::consts::PI,
    range: (0.5, 80.0),
    half_fov: 75.0 * std::f64::consts::PI / 180.0,
    rate: RADAR_RATE,
    sigma_range: 0.2,
    sigma_bearing: 1.0 * std::f64::consts::PI / 180.0,
    sigma_range_rate: Some(RADAR_SIGMA_RANGE_RATE),
};

/// A front corner radar, looking 45° to the left: 0.3-80 m, ±70° (the field Bosch's
/// CR5 corner radar evaluates; its range here is assumed; `docs/models/car.md`), range
/// noise 0.2 m, bearing 1°.
pub const CORNER_RADAR_LEFT: RangeSensor = RangeSensor {
    name: "corner radar, left",
    mount_ahead: 1.6,
    mount_heading: std::f64::consts::FRAC_PI_4,
    range: (0.3, 80.0),
    half_fov: 70.0 * std::f64::consts::PI / 180.0,
    rate: RADAR_RATE,
    sigma_range: 0.2,
    sigma_bearing: 1.0 * std::f64::consts::PI / 180.0,
    sigma_range_rate: Some(RADAR_SIGMA_RANGE_RATE),
};

/// The front corner radar looking 45° to the right; otherwise as [`CORNER_RADAR_LEFT`].
pub const CORNER_RADAR_RIGHT: RangeSensor = RangeSensor {
    name: "corner radar, right",
    mount_heading: -std::f64::consts::FRAC_PI_4,
    ..CORNER_RADAR_LEFT
};
