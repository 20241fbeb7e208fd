//! The baseline a marine engineer would fly the mission with: a route planned round the
//! ships at the start, line-of-sight guidance along it (Fossen 2011, §10.3.2: the
//! lookahead-based steering law), and PID loops on the heading (both nozzles together)
//! and PI on the surge speed (both motors' currents together), under the same actuator
//! limits as FLOP.
//!
//! The route: from the start, for each ship in the order the direct line meets it, where
//! the ship will be when the craft gets there at the cruise speed; if the craft's path
//! along the current leg would pass closer than [`LineOfSight::margin`] to that hull, a
//! waypoint is put beyond one of its ends (the one with the shorter route), far enough
//! that the craft passes the end with the margin. The route then goes on to the target.
//! The craft's course over ground is steered, not its heading: the crab angle the current
//! and the wind cause is measured from the velocity and taken off the heading command.

use flop_runtime::angles::wrap_angle;
use flop_runtime::{Controller, SVector};

use super::mission::{Mission, MissionError, CRAFT, CURRENT_LIMIT, M, N, NOZZLE_LIMIT};
use crate::catamaran::S;
use crate::geometry::{footprint_distance, Footprint, Pose};

/// The baseline's settings: the route's margin, the guidance and the loops' gains.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct LineOfSight {
    /// The distance (m) the route keeps from the hulls' ends.
    pub margin: f64,
    /// The lookahead distance Δ (m) of the steering law χ_d = α − atan(e/Δ).
    pub lookahead: f64,
    /// The craft turns onto the next leg within this distance (m) of a waypoint.
    pub acceptance: f64,
    /// The surge speed it holds (m/s): FLOP's cruise speed.
    pub cruise: f64,
    /// The heading loop's gains: nozzle angle (rad) per rad of heading error, per rad s
    /// of its integral, per rad/s of yaw rate.
    pub heading_gains: (f64, f64, f64),
    /// The speed loop's current at the cruise (A, a feedforward) and its gains: A per m/s
    /// of speed error and per m of its integral.
    pub speed_gains: (f64, f64, f64),
}

impl Default for LineOfSight {
    /// The settings of `docs/models/catamaran.md`: a 30 m margin, Δ = 25 m (six craft
    /// lengths), 15 m acceptance, 9 m/s, and gains tuned by hand on the mission in calm
    /// water.
    fn default() -> Self {
        LineOfSight {
            margin: 30.0,
            lookahead: 25.0,
            acceptance: 15.0,
            cruise: 9.0,
            heading_gains: (0.8, 0.05, 0.5),
            speed_gains: (150.0, 100.0, 20.0),
        }
    }
}

impl LineOfSight {
    /// Checks the settings: finite, the margin ≥ 0, the distances and the cruise > 0, the
    /// gains ≥ 0.
    pub fn check(&self) -> Result<(), MissionError> {
        use crate::checks::{non_negative, positive};
        let (kp, ki, kd) = self.heading_gains;
        let (feed, sp, si) = self.speed_gains;
        positive("lookahead", self.lookahead)?;
        positive("acceptance", self.acceptance)?;
        positive("cruise", self.cruise)?;
        for (key, v) in [
            ("margin", self.margin),
            ("heading_gains[0]", kp),
            ("heading_gains[1]", ki),
            ("heading_gains[2]", kd),
            ("speed_gains[0]", feed),
            ("speed_gains[1]", sp),
            ("speed_gains[2]", si),
        ] {
            non_negative(key, v)?;
        }
        Ok(())
    }

    /// The route round `mission`'s ships, from its start to its target.
    pub fn route(&self, mission: &Mission) -> Vec<(f64, f64)> {
        let (start, target) = (mission.start, mission.target);
        let (dn, de) = (target.0 - start.0, target.1 - start.1);
        let length = dn.hypot(de).max(1e-9);
        let along = |p: (f64, f64)| ((p.0 - start.0) * dn + (p.1 - start.1) * de) / length;
        let mut ships = mission.ships.clone();
        ships.sort_by(|a, b| along((a.x, a.y)).total_cmp(&along((b.x, b.y))));
        let mut route = vec![start];
        for ship in &ships {
            let from = *route.last().expect("the route starts at the start");
            let when = along((ship.x, ship.y)).max(0.0) / self.cruise;
            let hull = ship.pose(when);
            if footprint_distance(
                &leg(from, target),
                &leg_width(from, target),
                &hull,
                &ship.footprint(),
            ) >= self.margin
            {
                continue;
            }
            // Beyond each end: half the hull, the margin and half the craft.
            let reach = ship.length / 2.0 + self.margin + CRAFT.width / 2.0;
            let (s, c) = hull.heading.sin_cos();
            let ends = [
                (hull.x + c * reach, hull.y + s * reach),
                (hull.x - c * reach, hull.y - s * reach),
            ];
            let detour = |p: &(f64, f64)| {
                (p.0 - from.0).hypot(p.1 - from.1) + (target.0 - p.0).hypot(target.1 - p.1)
            };
            let best = if detour(&ends[0]) <= detour(&ends[1]) {
                ends[0]
            } else {
                ends[1]
            };
            route.push(best);
        }
        route.push(target);
        route
    }

    /// The pilot for `mission`, its route planned.
    pub fn pilot(&self, mission: &Mission) -> Result<LineOfSightPilot, MissionError> {
        self.check()?;
        Ok(LineOfSightPilot {
            settings: self.clone(),
            route: self.route(mission),
            leg: 0,
            heading_integral: 0.0,
            speed_integral: 0.0,
            last: None,
        })
    }
}

/// The craft's path along a leg as a rectangle: the leg's length plus the craft's, the
/// craft's beam wide, at the leg's middle.
fn leg(from: (f64, f64), to: (f64, f64)) -> Pose {
    Pose {
        x: 0.5 * (from.0 + to.0),
        y: 0.5 * (from.1 + to.1),
        heading: (to.1 - from.1).atan2(to.0 - from.0),
    }
}

/// The outline of [`leg`]'s rectangle.
fn leg_width(from: (f64, f64), to: (f64, f64)) -> Footprint {
    Footprint {
        length: (to.0 - from.0).hypot(to.1 - from.1) + CRAFT.length,
        width: CRAFT.width,
    }
}

/// The baseline flying a route: a [`Controller`] of the catamaran.
#[derive(Clone, Debug)]
pub struct LineOfSightPilot {
    settings: LineOfSight,
    route: Vec<(f64, f64)>,
    /// The leg flown: from `route[leg]` to `route[leg + 1]`.
    leg: usize,
    heading_integral: f64,
    speed_integral: f64,
    /// The time of the last call, for the integrals' step.
    last: Option<f64>,
}

impl LineOfSightPilot {
    /// The route it flies: the start, the waypoints round the ships, the target.
    pub fn route(&self) -> &[(f64, f64)] {
        &self.route
    }

    /// The course (rad from north) the steering law asks for at (`n`, `e`), the leg
    /// advanced past any waypoint within the acceptance distance or behind the craft.
    fn course(&mut self, n: f64, e: f64) -> f64 {
        while self.leg + 2 < self.route.len() {
            let (to, next) = (self.route[self.leg + 1], self.route[self.leg + 2]);
            let near = (n - to.0).hypot(e - to.1) <= self.settings.acceptance;
            let (from, _) = (self.route[self.leg], next);
            let passed = (n - to.0) * (to.0 - from.0) + (e - to.1) * (to.1 - from.1) > 0.0;
            if !(near || passed) {
                break;
            }
            self.leg += 1;
        }
        let (from, to) = (self.route[self.leg], self.route[self.leg + 1]);
        let alpha = (to.1 - from.1).atan2(to.0 - from.0);
        // The cross-track error: positive to starboard of the leg (east of a leg north).
        let cross = -(n - from.0) * alpha.sin() + (e - from.1) * alpha.cos();
        alpha - (cross / self.settings.lookahead).atan()
    }
}

impl Controller<N, M> for LineOfSightPilot {
    type Error = MissionError;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, MissionError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(flop_runtime::FlopError::NonFiniteState { index, value }.into());
        }
        let dt = self.last.map_or(0.0, |last| (t - last).max(0.0));
        self.last = Some(t);
        let (psi, u, v, r) = (x[S.psi], x[S.u], x[S.v], x[S.r]);
        let course = self.course(x[S.x_pos], x[S.y_pos]);
        // The crab angle, from the velocity through the water; with a current the
        // course over ground differs again, which the cross-track term takes up.
        let crab = if u.hypot(v) > 1.0 { v.atan2(u) } else { 0.0 };
        let error = wrap_angle(course - crab - psi);
        let (kp, ki, kd) = self.settings.heading_gains;
        // A nozzle to starboard (> 0) turns the craft to port, hence the sign.
        let unclamped = -(kp * error + ki * self.heading_integral - kd * r);
        let nozzle = unclamped.clamp(-NOZZLE_LIMIT, NOZZLE_LIMIT);
        if nozzle == unclamped {
            self.heading_integral += error * dt;
        }
        let (feed, sp, si) = self.settings.speed_gains;
        let speed_error = self.settings.cruise - u;
        let unclamped = feed + sp * speed_error + si * self.speed_integral;
        let current = unclamped.clamp(0.0, CURRENT_LIMIT);
        if current == unclamped {
            self.speed_integral += speed_error * dt;
        }
        Ok(SVector::from([current, current, nozzle, nozzle, 1.0, 1.0]))
    }
}
