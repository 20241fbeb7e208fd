//! The supervisor's track of another vehicle, built only from what the range sensors
//! report: an extended Kalman filter of the constant-velocity model
//! ([`ConstantVelocity`], a `plant!` like every other model, so the filter is the
//! runtime's own [`Ekf`]) whose measurement is the sensor's reading of the vehicle's
//! **outline**: the range and bearing of its nearest point in view, and a radar's range
//! rate.
//!
//! Why the outline. A sensor sees a car's nearest point, not its centre. A filter that
//! reads that point as the centre (or corrects it by a fixed offset) sees the point
//! slide along the car's side as our car moves past, and takes the slide for the car's
//! velocity: a parked car acquires metres per second. With the outline in the model,
//! a reading of a side constrains the car's position only across that side, as the
//! sensor's physics says (`docs/theory.md` §22).
//!
//! The footprint is known (every car of the scenarios is an up!). The heading is the
//! track's velocity once that is known, and else the road's direction where the track
//! is: a car that is not yet seen to move is taken to stand along the road.

use flop_runtime::estimator::{Ekf, EstimatorError, Measurement, Rates};
use flop_runtime::{plant, SMatrix, SVector};
use rand::SeedableRng;

use super::road::Road;
use super::traffic::{Detection, Footprint, Moving, Pose, RangeSensor};

plant! {
    /// The constant-velocity model of target tracking: another vehicle's position and
    /// velocity in the road frame, driven by an acceleration the tracker does not know
    /// (its process noise). The DSL asks every plant for a cost; the tracker never
    /// controls this model, so its weights are units.
    pub ConstantVelocity {
        state { x, y, vx, vy }
        input { ax, ay }
        dynamics {
            der(x) = vx;
            der(y) = vy;
            der(vx) = ax;
            der(vy) = ay;
        }
        cost {
            Q = diag(1.0, 1.0, 1.0, 1.0);
            R = diag(1.0, 1.0);
            dtau = 1.0;
        }
    }
}

/// The tracked car's states by name, for `x[S.vx]` rather than `x[2]`.
const S: ConstantVelocityStates = ConstantVelocity::STATE;

/// The acceleration the track allows the other vehicle, as the spectral density of a
/// white-noise acceleration per axis (m²/s³): about 1 m/s² over a second, a car
/// braking or accelerating moderately (assumed).
pub const ACCELERATION_NOISE: f64 = 1.0;

/// The speed (m/s) above which a track whose velocity is known to a third of it takes
/// its heading from its velocity rather than from the road.
pub const MOVING: f64 = 2.0;

/// How far (rad) a moving track's velocity may point off the road's direction for the
/// track to take the vehicle as following the road: 20° (assumed; a lane change at
/// 15 m/s moves sideways at 1-2 m/s, 4-8°).
pub const ROAD_MATCH: f64 = 20.0 * std::f64::consts::PI / 180.0;

/// The step (m, or m/s) of the central differences of the outline reading's Jacobian.
const STEP: f64 = 1e-4;

/// A sensor's reading of the tracked vehicle's outline, at the track's hypothesis: the
/// measurement the filter fuses. K = 3 with a range rate (a radar), 2 without.
struct OutlineReading<const K: usize> {
    /// The sensor, with its field of view and without its range limits (a hypothesis
    /// just beyond them is still a hypothesis to correct).
    sensor: RangeSensor,
    /// The sensor's pose and velocity from where our car thinks it is.
    mount: Pose,
    mount_velocity: (f64, f64),
    /// The heading and outline the track takes the vehicle to have.
    heading: f64,
    footprint: Footprint,
    noise: SMatrix<f64, K, K>,
}

impl<const K: usize> OutlineReading<K> {
    fn new(sensor: &RangeSensor, car: &Moving, heading: f64, footprint: Footprint) -> Self {
        let sigmas = [
            sensor.sigma_range,
            sensor.sigma_bearing,
            sensor.sigma_range_rate.unwrap_or(0.0),
        ];
        OutlineReading {
            sensor: RangeSensor {
                range: (0.0, f64::INFINITY),
                ..*sensor
            },
            mount: sensor.mount(&car.pose),
            mount_velocity: sensor.mount_velocity(car),
            heading,
            footprint,
            noise: SMatrix::from_fn(|i, j| if i == j { sigmas[i].powi(2) } else { 0.0 }),
        }
    }

    /// The reading of a vehicle at the track state `x`: its nearest point in the field
    /// of view or, if the hypothesis has left the field, its nearest point.
    fn at(&self, x: &SVector<f64, 4>) -> SVector<f64, K> {
        let pose = Pose {
            x: x[S.x],
            y: x[S.y],
            heading: self.heading,
        };
        let v = (x[S.vx], x[S.vy]);
        let wide = RangeSensor {
            half_fov: 0.999 * std::f64::consts::PI,
            ..self.sensor
        };
        let reading = self
            .sensor
            .reading(&self.mount, self.mount_velocity, &pose, v, &self.footprint)
            .or_else(|| wide.reading(&self.mount, self.mount_velocity, &pose, v, &self.footprint));
        let full = match reading {
            Some(r) => [r.range, r.bearing, r.range_rate],
            // Straight behind the sensor, in the wide field's blind sliver: the centre.
            None => {
                let (ahead, left) = self.mount.local((pose.x, pose.y));
                let bearing = left.atan2(ahead);
                let (s, c) = (self.mount.heading + bearing).sin_cos();
                let rate = (v.0 - self.mount_velocity.0) * c + (v.1 - self.mount_velocity.1) * s;
                [ahead.hypot(left), bearing, rate]
            }
        };
        SVector::from_fn(|i, _| full[i])
    }
}

impl<const K: usize> Measurement<4, K> for OutlineReading<K> {
    /// h(x) and its Jacobian by central differences. The reading is piecewise smooth in
    /// the position (the nearest point changes from a side to a corner) and linear in
    /// the velocity, so differences are exact but at the switches; the reading is not
    /// generated code, and no plant derivative stands behind it.
    fn expected(&self, x: &SVector<f64, 4>, _: &Rates<4>) -> (SVector<f64, K>, SMatrix<f64, K, 4>) {
        let mut jacobian = SMatrix::<f64, K, 4>::zeros();
        for j in 0..4 {
            let mut up = *x;
            let mut down = *x;
            up[j] += STEP;
            down[j] -= STEP;
            let mut d = self.at(&up) - self.at(&down);
            // The bearing's difference, wrapped: a hypothesis straight behind a
            // rear-looking sensor has no jump.
            d[1] = flop_runtime::angles::wrap_angle(d[1]);
            jacobian.set_column(j, &(d / (2.0 * STEP)));
        }
        (self.at(x), jacobian)
    }

    fn noise(&self) -> &SMatrix<f64, K, K> {
        &self.noise
    }

    fn angles(&self) -> [bool; K] {
        std::array::from_fn(|i| i == 1)
    }
}

/// A track of another vehicle: its estimated centre and velocity with their covariance.
#[derive(Clone, Debug)]
pub struct Track {
    filter: Ekf<ConstantVelocity, 4, 2>,
    /// When the estimate holds (s).
    time: f64,
    footprint: Footprint,
    road: Road,
}

/// What the track says of the other vehicle at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracked {
    /// Its centre and the heading the track takes it to have.
    pub pose: Pose,
    /// Its velocity in the road frame (m/s).
    pub velocity: (f64, f64),
    /// Its speed (m/s).
    pub speed: f64,
    /// The standard deviation of its position across its worst direction (m).
    pub sigma_position: f64,
    /// The standard deviation of its velocity across its worst direction (m/s).
    pub sigma_velocity: f64,
}

impl Track {
    /// A track started at time `t` by `detection` of `sensor` on our car, which thinks it
    /// moves as `car`: the centre half a car's width beyond the point seen, the velocity
    /// unknown (15 m/s, 1σ, each way) but for what the range rate says.
    pub fn start(
        t: f64,
        sensor: &RangeSensor,
        detection: &Detection,
        car: &Moving,
        footprint: Footprint,
        road: Road,
    ) -> Result<Track, EstimatorError> {
        let mount = sensor.mount(&car.pose);
        let (s, c) = (mount.heading + detection.bearing).sin_cos();
        let reach = detection.range + footprint.width / 2.0;
        let estimate = SVector::from([mount.x + c * reach, mount.y + s * reach, 0.0, 0.0]);
        let half = footprint.length / 2.0;
        let covariance =
            SMatrix::from_diagonal(&SVector::from([half * half, half * half, 225.0, 225.0]));
        let noise = SMatrix::from_diagonal(&SVector::from([
            0.0,
            0.0,
            ACCELERATION_NOISE,
            ACCELERATION_NOISE,
        ]));
        let filter = Ekf::new(ConstantVelocity::default(), estimate, covariance, noise)?;
        let mut track = Track {
            filter,
            time: t,
            footprint,
            road,
        };
        track.update(t, sensor, detection, car)?;
        Ok(track)
    }

    /// Carries the track to time `t` and fuses `detection` of `sensor` on our car, which
    /// thinks it moves as `car`. On error the track is unchanged but for the
    /// prediction.
    pub fn update(
        &mut self,
        t: f64,
        sensor: &RangeSensor,
        detection: &Detection,
        car: &Moving,
    ) -> Result<(), EstimatorError> {
        if t > self.time {
            self.filter.predict(&SVector::zeros(), t - self.time)?;
            self.time = t;
        }
        let heading = self.heading();
        match detection.range_rate {
            Some(rate) => {
                let model = OutlineReading::<3>::new(sensor, car, heading, self.footprint);
                let z = SVector::from([detection.range, detection.bearing, rate]);
                self.filter.update(&model, &z)?;
            }
            None => {
                let model = OutlineReading::<2>::new(sensor, car, heading, self.footprint);
                let z = SVector::from([detection.range, detection.bearing]);
                self.filter.update(&model, &z)?;
            }
        }
        Ok(())
    }

    /// The heading the track takes the vehicle to have. A vehicle that moves along the
    /// road (its velocity within [`ROAD_MATCH`] of the road's direction, either way) or
    /// is not yet seen to move (its speed under [`MOVING`], or not known to a third of
    /// itself) has the road's direction, turned to its velocity's side: vehicles keep
    /// their lanes, and the road's direction is exact where a noisy velocity's is off
    /// by degrees. Any other (a car crossing) has its velocity's.
    fn heading(&self) -> f64 {
        let x = self.filter.estimate();
        let p = self.filter.covariance();
        let along = self
            .road
            .pose_at(self.road.arc_length(x[S.x], x[S.y]), 0.0)
            .heading;
        let (s, c) = along.sin_cos();
        let road = if c * x[S.vx] + s * x[S.vy] < 0.0 {
            along + std::f64::consts::PI
        } else {
            along
        };
        let speed = x[S.vx].hypot(x[S.vy]);
        let sigma = (p[(2, 2)] + p[(3, 3)]).sqrt();
        if !(speed > MOVING && speed > 3.0 * sigma) {
            return road;
        }
        let moving = x[S.vy].atan2(x[S.vx]);
        if flop_runtime::angles::wrap_angle(moving - road).abs() < ROAD_MATCH {
            road
        } else {
            moving
        }
    }

    /// The vehicle at time `t`, predicted from the last reading at constant velocity.
    pub fn at(&self, t: f64) -> Tracked {
        let x = self.filter.estimate();
        let dt = (t - self.time).max(0.0);
        let p = self.filter.covariance();
        let position = p.fixed_view::<2, 2>(0, 0).into_owned()
            + p.fixed_view::<2, 2>(2, 2).into_owned() * (dt * dt);
        let worst = position.symmetric_eigenvalues().max().max(0.0);
        let velocity = p.fixed_view::<2, 2>(2, 2).into_owned();
        let worst_velocity = velocity.symmetric_eigenvalues().max().max(0.0);
        Tracked {
            pose: Pose {
                x: x[S.x] + x[S.vx] * dt,
                y: x[S.y] + x[S.vy] * dt,
                heading: self.heading(),
            },
            velocity: (x[S.vx], x[S.vy]),
            speed: x[S.vx].hypot(x[S.vy]),
            sigma_position: worst.sqrt(),
            sigma_velocity: worst_velocity.sqrt(),
        }
    }
}

/// The car's object perception: its range sensors, each polled at its own cycle on the
/// true scene with its own noise, and one track of the other vehicle, kept while a
/// sensor has seen it within the hold time.
#[derive(Clone, Debug)]
pub struct Perception {
    sensors: Vec<RangeSensor>,
    next_cycle: Vec<f64>,
    rng: rand_chacha::ChaCha8Rng,
    track: Option<Track>,
    footprint: Footprint,
    road: Road,
    hold: f64,
    first_seen: Option<f64>,
    last_seen: Option<f64>,
    rejected: usize,
}

impl Perception {
    /// Perception through `sensors` of vehicles of outline `footprint` on `road`, each
    /// track held `hold` seconds after its last detection, the noise seeded from `seed`.
    pub fn new(
        sensors: &[RangeSensor],
        footprint: Footprint,
        road: Road,
        hold: f64,
        seed: u64,
    ) -> Self {
        Perception {
            sensors: sensors.to_vec(),
            next_cycle: vec![0.0; sensors.len()],
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(seed),
            track: None,
            footprint,
            road,
            hold,
            first_seen: None,
            last_seen: None,
            rejected: 0,
        }
    }

    /// At time `t`, runs the sensors whose cycle is due on the true scene (our car
    /// `car`, the other vehicle `other`) and fuses their detections into the track from
    /// where our car thinks it is (`believed`). A reading the track cannot fuse (its
    /// innovation not positive definite, a non-finite value) is counted and dropped.
    pub fn sense(&mut self, t: f64, car: &Moving, believed: &Moving, other: &Moving) {
        if self.last_seen.is_some_and(|seen| t - seen > self.hold) {
            self.track = None;
        }
        for i in 0..self.sensors.len() {
            if t + 1e-9 < self.next_cycle[i] {
                continue;
            }
            let sensor = self.sensors[i];
            // The next cycle, on the sensor's own clock unless a control period
            // outlasted a cycle. (`ObstacleScenario::check` has made the rate positive.)
            let due = self.next_cycle[i] + 1.0 / sensor.rate;
            self.next_cycle[i] = if due > t { due } else { t + 1.0 / sensor.rate };
            let Some(detection) = sensor.detect(car, other, &self.footprint, &mut self.rng) else {
                continue;
            };
            self.first_seen.get_or_insert(t);
            self.last_seen = Some(t);
            match &mut self.track {
                Some(track) => {
                    if track.update(t, &sensor, &detection, believed).is_err() {
                        self.rejected += 1;
                    }
                }
                None => {
                    let track =
                        Track::start(t, &sensor, &detection, believed, self.footprint, self.road);
                    match track {
                        Ok(track) => self.track = Some(track),
                        Err(_) => self.rejected += 1,
                    }
                }
            }
        }
    }

    /// The tracked vehicle at time `t`, or `None` while none is tracked.
    pub fn tracked(&self, t: f64) -> Option<Tracked> {
        self.track.as_ref().map(|track| track.at(t))
    }

    /// When a sensor first detected the vehicle (s), if ever.
    pub fn first_seen(&self) -> Option<f64> {
        self.first_seen
    }

    /// How many readings the track could not fuse (dropped).
    pub fn rejected(&self) -> usize {
        self.rejected
    }
}
