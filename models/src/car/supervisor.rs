//! The obstacle scenarios' supervisor (thesis §3.6): what it sees of the other vehicle
//! (perfectly, through the sensors' field of view and range, or through the object
//! track of [`super::tracking`]), and where it puts that vehicle's bump in the
//! penalty, every control period, as run-time parameters.

use flop_runtime::{FlopController, FlopError};

use super::bike::Bike;
use super::bike::{M, N};
use super::road::Road;
use super::traffic::{Motion, Pose, RangeSensor, UP};

/// Which way the car is to go round the other vehicle: the supervisor shifts the
/// vehicle's bump by [`super::obstacles::Tuning::pass_by`] the other way, so that the penalty's gradient
/// on the line of approach says which way to go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// On the road's left (into the oncoming lane): the bump moves to the road's right.
    Left,
    /// Behind it (a vehicle crossing the road): the bump moves ahead of the vehicle.
    Behind,
}

/// What the supervisor sees of the other vehicle: where it is and how fast it goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Seen {
    /// Its pose.
    pub(crate) pose: Pose,
    /// Its speed along its heading (m/s).
    pub(crate) speed: f64,
}

/// Where the supervisor puts the obstacle's bump: on the seen vehicle, shifted away from
/// the side to pass on.
#[derive(Clone, Debug)]
pub(crate) struct Bump {
    road: Road,
    pass: Pass,
    height: f64,
    pass_by: f64,
    length: f64,
}

impl Bump {
    /// The bump of height `height` for a vehicle on `road` to be passed on `pass`:
    /// shifted `pass_by` metres off it for [`Pass::Left`], one bump's `length` ahead of it
    /// for [`Pass::Behind`].
    pub(crate) fn new(road: Road, pass: Pass, height: f64, pass_by: f64, length: f64) -> Self {
        Bump {
            road,
            pass,
            height,
            pass_by,
            length,
        }
    }

    /// The bump's weight (0 while no vehicle is seen), its centre, and the vehicle's
    /// heading and speed.
    fn place(&self, seen: Option<Seen>) -> (f64, (f64, f64), f64, f64) {
        let Some(Seen { pose: them, speed }) = seen else {
            return (0.0, (0.0, 0.0), 0.0, 0.0);
        };
        let centre = match self.pass {
            Pass::Left => {
                let (lx, ly) = self.road.left(them.x, them.y);
                (them.x - self.pass_by * lx, them.y - self.pass_by * ly)
            }
            Pass::Behind => {
                // A bump's length ahead of the vehicle: the car, coming from the side,
                // sees its centre past the vehicle's path and goes round its rear.
                let (s, c) = them.heading.sin_cos();
                (them.x + self.length * c, them.y + self.length * s)
            }
        };
        (self.height, centre, them.heading, speed)
    }
}

/// The speed the car yields at for a vehicle crossing its road ahead
/// ([`Pass::Behind`], `docs/theory.md` §20): slow enough that its front reaches the
/// crossing vehicle's path, less a margin, only once that vehicle has left our lane.
///
/// The speed goes to the cruise term with a weak weight. The cruise's own weight (1e5)
/// saturates the torques just as well, but it also reaches the steering through
/// [Φᵀ + G]⁻¹: once the brakes saturate, the law spends the steering on the speed
/// (a turning car slows down) and steered to full lock on every yield below about
/// 11 m/s. The laps brake with a weak term for the same reason (§21).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Yield {
    road: Road,
    /// Kept between the footprints, along and across the road (m).
    margin: f64,
    /// The speed term's weight while yielding, and after until the cruise speed is back.
    weight: f64,
    /// The lowest speed (m/s) the car approaches its stop line at.
    floor: f64,
    /// The cruise's own weight and speed.
    cruise: (f64, f64),
}

/// Within this distance (m) of its stop line the yielding car is to stand: at the
/// floor's 2 m/s, braking at 0.5 g stops it in 0.4 m.
const STOP_DISTANCE: f64 = 1.0;

/// Below this speed across our road (m/s) a vehicle is not crossing it.
const CROSSING_SPEED: f64 = 0.5;

/// Within this much of the cruise speed (m/s) after a yield, the cruise's own weight is
/// back.
const RECOVERED: f64 = 0.5;

impl Yield {
    /// A yield on `road` keeping `margin` metres clear, braking with the speed weight
    /// `weight` to no less than `floor` m/s until the stop line, the cruise's own weight
    /// and speed `cruise`.
    pub(crate) fn new(
        road: Road,
        margin: f64,
        weight: f64,
        floor: f64,
        cruise: (f64, f64),
    ) -> Self {
        Yield {
            road,
            margin,
            weight,
            floor,
            cruise,
        }
    }

    /// The highest speed (m/s) at which the car at `car` lets the vehicle `them` cross
    /// its lane first, no lower than the floor but 0 at the stop line (our front the
    /// margin short of where the vehicle's footprint sweeps our lane) unless the vehicle
    /// is about to clear; above the cruise speed when it need not slow down. `None` when
    /// the vehicle is not crossing our lane, has left it, or our front is already where
    /// its footprint sweeps or past it (where stopping would leave it in the way; the
    /// bump steers it then), and for a vehicle seen with a pose or speed that is not
    /// finite.
    pub(crate) fn speed(&self, car: &Pose, them: &Seen) -> Option<f64> {
        let road = &self.road;
        let (x, y) = (them.pose.x, them.pose.y);
        let (lx, ly) = road.left(x, y);
        let (s, c) = them.pose.heading.sin_cos();
        // Its heading's components across (to the left) and along the road.
        let (across, along) = (c * lx + s * ly, c * ly - s * lx);
        let rate = them.speed * across;
        if !(rate.is_finite() && rate.abs() >= CROSSING_SPEED) {
            return None;
        }
        // Its footprint's half extents across and along the road.
        let half_across = (UP.length * across.abs() + UP.width * along.abs()) / 2.0;
        let half_along = (UP.length * along.abs() + UP.width * across.abs()) / 2.0;
        let offset = road.offset(x, y);
        // Its centre is in our lane, widened by the margin and its half extent, while
        // its offset is within `lane`: from `enter` to `clear` seconds from now.
        let lane = road.lane_width / 2.0 + self.margin + half_across;
        let (enter, clear) = if rate < 0.0 {
            ((offset - lane) / -rate, (offset + lane) / -rate)
        } else {
            ((-lane - offset) / rate, (lane - offset) / rate)
        };
        if !(clear > 0.0) {
            return None;
        }
        // Where along the road its footprint sweeps our lane meanwhile: the nearest
        // point, less the margin, is our stop line.
        let from = road.arc_length(x, y);
        let drift = them.speed * along;
        let sweep = (from + drift * enter.max(0.0), from + drift * clear);
        let stop_line = sweep.0.min(sweep.1) - half_along - self.margin;
        let front = road.arc_length(car.x, car.y) + UP.length / 2.0;
        let gap = stop_line - front;
        // Past the stop line but short of the runner's footprint (within the margin,
        // braked late or moved by a track's noise): still a stop.
        if !(gap >= -self.margin) {
            return None;
        }
        let speed = gap.max(0.0) / clear;
        if !speed.is_finite() {
            return None;
        }
        Some(if gap < STOP_DISTANCE && speed < self.floor {
            0.0
        } else {
            speed.max(self.floor)
        })
    }
}

/// The supervisor of a scenario: where the other vehicle's bump goes and, for a vehicle
/// crossing ahead, the speed to yield at.
#[derive(Clone, Debug)]
pub(crate) struct Supervisor {
    bump: Bump,
    yielding: Option<Yield>,
    /// A yield has started, and the plan or the cruise speed's return is not over.
    yielding_now: bool,
}

impl Supervisor {
    /// Places `bump`, and yields with `yielding` if it is set.
    pub(crate) fn new(bump: Bump, yielding: Option<Yield>) -> Self {
        Supervisor {
            bump,
            yielding,
            yielding_now: false,
        }
    }

    /// Sets the obstacle's bump and the cruise term from what the supervisor sees of the
    /// other vehicle, our car at `car` moving at `speed` (m/s). While the car has a yield
    /// planned (slower than the cruise or not) the bump is off: the speed plan keeps the
    /// car out of the crossing vehicle's way, and the bump, read 1.5 s ahead, would
    /// steer it off its lane.
    pub(crate) fn apply(
        &mut self,
        car: &Pose,
        speed: f64,
        seen: Option<Seen>,
        c: &mut FlopController<Bike, N, M>,
    ) -> Result<(), FlopError> {
        let (mut weight, centre, heading, obstacle_speed) = self.bump.place(seen);
        let mut cruise = None;
        if let Some(y) = &self.yielding {
            let planned = seen.and_then(|them| y.speed(car, &them));
            if planned.is_some() {
                weight = 0.0;
            }
            // A yield starts once the plan is clearly slower than the cruise, and then
            // keeps the weak weight while it is planned and until the cruise speed is
            // back: the weight does not flip with a plan near the cruise speed.
            let slower = planned.is_some_and(|v| v < y.cruise.1 - RECOVERED);
            if slower || (self.yielding_now && planned.is_some()) {
                self.yielding_now = true;
                let target = planned.map_or(y.cruise.1, |v| v.min(y.cruise.1));
                cruise = Some((y.weight, target));
            } else if self.yielding_now && (speed - y.cruise.1).abs() > RECOVERED {
                cruise = Some((y.weight, y.cruise.1));
            } else {
                self.yielding_now = false;
                cruise = Some(y.cruise);
            }
        }
        c.update_params(|p| {
            p.w_obs1 = weight;
            p.obs1_x = centre.0;
            p.obs1_y = centre.1;
            p.obs1_psi = heading;
            p.obs1_speed = obstacle_speed;
            if let Some((w, v)) = cruise {
                p.w_cruise = w;
                p.v_cruise = v;
            }
        })
    }
}

/// Perfect sight of the other vehicle: seen when a sensor's field of view and range
/// hold it (no noise), held for a time after, at its true pose and speed.
#[derive(Clone, Debug)]
pub(crate) struct ExactView {
    other: Motion,
    speed: f64,
    sensors: Vec<RangeSensor>,
    hold: f64,
    /// When a sensor first held the vehicle (s).
    pub(crate) first_seen: Option<f64>,
    last_seen: Option<f64>,
}

impl ExactView {
    /// Sight of the vehicle moving as `other` at `speed` through `sensors`, held `hold`
    /// seconds after it was last in view.
    pub(crate) fn new(other: Motion, speed: f64, sensors: &[RangeSensor], hold: f64) -> Self {
        ExactView {
            other,
            speed,
            sensors: sensors.to_vec(),
            hold,
            first_seen: None,
            last_seen: None,
        }
    }

    /// The other vehicle at time `t` if it is held, our car at `car`.
    pub(crate) fn see(&mut self, t: f64, car: &Pose) -> Option<Seen> {
        let them = self.other.pose_at(t);
        if self
            .sensors
            .iter()
            .any(|s| s.sees(car, &them, &UP).is_some())
        {
            self.last_seen = Some(t);
            self.first_seen.get_or_insert(t);
        }
        self.last_seen
            .is_some_and(|seen| t - seen <= self.hold)
            .then_some(Seen {
                pose: them,
                speed: self.speed,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::car::road::STRAIGHT;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

    /// The yield of the scenarios: 1 m of margin, to no less than 2 m/s, cruising at
    /// 15 m/s.
    fn yielding() -> Yield {
        Yield::new(STRAIGHT, 1.0, 10.0, 2.0, (1e5, 15.0))
    }

    fn at(x: f64, y: f64, heading: f64, speed: f64) -> Seen {
        Seen {
            pose: Pose { x, y, heading },
            speed,
        }
    }

    const ORIGIN: Pose = Pose {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
    };

    /// A car crossing square to the road from the left, its centre 100 m up the side
    /// road at 15 m/s, leaves our lane (half a lane, the margin and half its length past
    /// our centre line: 4.52 m) in 104.52 / 15 = 6.968 s. Our front is to stay its half
    /// width and the margin short of its path at 100 m: our centre may go 96.41 m, at
    /// 13.836 m/s. From 50 m up, the speed is 26.5 m/s: no need to slow down.
    #[test]
    fn the_yield_speed_lets_a_crossing_car_clear_our_lane_first() {
        let y = yielding();
        let half = (UP.length / 2.0, UP.width / 2.0);
        let clear = (100.0 + 1.75 + 1.0 + half.0) / 15.0;
        let gap = 100.0 - half.1 - 1.0 - half.0;
        let speed = y.speed(&ORIGIN, &at(100.0, 100.0, -FRAC_PI_2, 15.0));
        assert!((speed.unwrap() - gap / clear).abs() < 1e-12, "{speed:?}");
        assert!((gap / clear - 13.836).abs() < 1e-3);
        // From 50 m up it clears our lane before we arrive at 26.5 m/s.
        let early = y
            .speed(&ORIGIN, &at(100.0, 50.0, -FRAC_PI_2, 15.0))
            .unwrap();
        assert!((early - gap / ((50.0 + 1.75 + 1.0 + half.0) / 15.0)).abs() < 1e-12);
        // The same from the right.
        let right = y.speed(&ORIGIN, &at(100.0, -100.0, FRAC_PI_2, 15.0));
        assert!((right.unwrap() - gap / clear).abs() < 1e-12);
        // Slow and far: no slower than the floor.
        assert_eq!(
            y.speed(&ORIGIN, &at(100.0, 100.0, -FRAC_PI_2, 1.0)),
            Some(2.0)
        );
    }

    /// At 45°, coming towards us from ahead on the left at 5 m/s, its path crossing our
    /// centre line at 100 m: its footprint's half extent is (3.54 + 1.64)/2 · cos 45° =
    /// 1.8314 m both ways, it leaves our lane widened to 4.5814 m in 34.5814 / 3.5355 =
    /// 9.7811 s, and sweeps our lane from 104.58 m back to 95.42 m along the road. The stop
    /// line is 92.587 m, our front 90.817 m short of it: 9.2850 m/s.
    #[test]
    fn an_angled_runner_sweeps_our_lane_towards_us() {
        let y = yielding();
        let angled = at(130.0, 30.0, -3.0 * FRAC_PI_4, 5.0);
        let speed = y.speed(&ORIGIN, &angled).unwrap();
        assert!((speed - 9.2850).abs() < 1e-4, "{speed}");
    }

    /// No yield for a car that is not crossing (parked, or driving along the road),
    /// that has left our lane, or whose path our front is already in or past, nor for a
    /// track that is not finite; a stop at the stop line.
    #[test]
    fn no_yield_when_the_way_is_clear_or_stopping_would_block_it() {
        let y = yielding();
        let crossing = at(100.0, 50.0, -FRAC_PI_2, 5.0);
        assert!(y.speed(&ORIGIN, &crossing).is_some());
        // Parked across the road, or driving along it.
        assert_eq!(y.speed(&ORIGIN, &at(100.0, 0.0, -FRAC_PI_2, 0.0)), None);
        assert_eq!(y.speed(&ORIGIN, &at(100.0, 0.0, 0.0, 15.0)), None);
        // Past our lane, going away from it.
        assert_eq!(y.speed(&ORIGIN, &at(100.0, -4.6, -FRAC_PI_2, 5.0)), None);
        // The stop line is 100 − 0.82 − 1 = 98.18 m: our front 0.41 m short of it
        // stands, and so does our front 0.59 m past it (short of the runner's side at
        // 99.18 m); 1.09 m past it, where the runner's footprint sweeps, it goes on.
        let short = Pose { x: 96.0, ..ORIGIN };
        assert_eq!(y.speed(&short, &crossing), Some(0.0));
        let past_the_line = Pose { x: 97.0, ..ORIGIN };
        assert_eq!(y.speed(&past_the_line, &crossing), Some(0.0));
        let in_the_way = Pose { x: 97.5, ..ORIGIN };
        assert_eq!(y.speed(&in_the_way, &crossing), None);
        // At the line with the runner about to clear (its rear 0.1 m from leaving our
        // widened lane, at 5 m/s: 0.02 s): the floor, not a stop.
        let leaving = at(100.0, -4.42, -FRAC_PI_2, 5.0);
        let speed = y.speed(&short, &leaving).unwrap();
        assert!((speed - 0.41 / 0.02).abs() < 1e-6, "{speed}");
        // A track that is not finite.
        for bad in [
            at(f64::NAN, 50.0, -FRAC_PI_2, 5.0),
            at(100.0, 50.0, f64::NAN, 5.0),
            at(100.0, 50.0, -FRAC_PI_2, f64::NAN),
            at(100.0, 50.0, -FRAC_PI_2, f64::INFINITY),
            at(100.0, 50.0, 0.0, f64::INFINITY),
        ] {
            assert_eq!(y.speed(&ORIGIN, &bad), None, "{bad:?}");
        }
    }
}
