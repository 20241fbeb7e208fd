//! A track's plan: where each corner's manoeuvres switch, and the rule that plans
//! every corner of a circuit from four numbers.

use super::manoeuvres::{LapTuning, Manoeuvre};
use super::{LapError, BRAKING, FLAT_OUT, WHEEL_POWER};
use crate::car::bike::Bike;
use crate::car::cornering::steady_speed_limit;
use crate::car::track::{Segment, Track};

/// Where a corner's manoeuvres switch, relative to the corner (an arc of the centre
/// line).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerPlan {
    /// Braking starts this far (m) before the corner's entry.
    pub brake: f64,
    /// The corner's speed (m/s).
    pub speed: f64,
    /// Steering starts this far (m) before the entry.
    pub steer: f64,
    /// The acceleration starts at this fraction of the corner's length.
    pub accelerate: f64,
}

/// A switch of manoeuvre at arc length `s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Event {
    pub(super) s: f64,
    pub(super) manoeuvre: Manoeuvre,
    /// The corner's signed radius (m) and speed (m/s).
    pub(super) radius: f64,
    pub(super) speed: f64,
    /// The speed (m/s) not worth passing while accelerating out of the corner: the
    /// next corner's speed plus what full braking takes off over the gap to it.
    pub(super) cap: f64,
}

/// A track's plan: each corner's [`CornerPlan`], as switches along the track.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    events: Vec<Event>,
    /// The corners: (segment index, plan).
    pub corners: Vec<(usize, CornerPlan)>,
}

impl Plan {
    /// The plan with `plans` for the corners of `track` (its arcs tighter than
    /// [`LapTuning::corner_radius`]), in order. A corner's switches that would fall
    /// after the next corner's first one are dropped: the next corner's braking takes
    /// over.
    pub fn new(track: &Track, tuning: &LapTuning, plans: &[CornerPlan]) -> Result<Plan, LapError> {
        let corners = corner_segments(track, tuning);
        if corners.len() != plans.len() {
            return Err(LapError::BadPlan {
                segment: 0,
                what: format!(
                    "the track has {} corners, the plan {}",
                    corners.len(),
                    plans.len()
                ),
            });
        }
        let mut events = Vec::new();
        let mut previous_exit = f64::NEG_INFINITY;
        for (k, (&segment, plan)) in corners.iter().zip(plans).enumerate() {
            let bad = |what: &str| {
                Err(LapError::BadPlan {
                    segment,
                    what: what.into(),
                })
            };
            if !(plan.brake.is_finite() && plan.steer.is_finite()) {
                return bad("the braking and steering points must be finite");
            }
            if !(plan.speed > 1.0 && plan.speed < FLAT_OUT) {
                return bad("the corner's speed must be between 1 m/s and the flat-out speed");
            }
            if !(0.0..=1.0).contains(&plan.accelerate) {
                return bad("the acceleration must start within the corner (a fraction 0-1)");
            }
            let (entry, exit) = track.span(segment);
            let Segment::Arc { radius, angle } = track.segments()[segment] else {
                return bad("not an arc");
            };
            let radius = radius * angle.signum();
            let next = k + 1 < corners.len() || track.is_closed();
            let cap = if next {
                let after = (k + 1) % corners.len();
                let gap = track.wrap(track.span(corners[after]).0 - exit);
                (plans[after].speed.powi(2) + 2.0 * BRAKING * gap)
                    .sqrt()
                    .min(FLAT_OUT)
            } else {
                FLAT_OUT
            };
            let event = |s: f64, manoeuvre| Event {
                s,
                manoeuvre,
                radius,
                speed: plan.speed,
                cap,
            };
            // Braking starts on the straight: not before the corner before has ended
            // (braking's strong speed term would straighten the car in a corner).
            let brake_at =
                (entry - plan.brake.max(plan.steer)).max(previous_exit.min(entry - plan.steer));
            previous_exit = exit;
            let mut own = [
                event(brake_at, Manoeuvre::Brake),
                event(entry - plan.steer, Manoeuvre::Steer),
                event(
                    entry + plan.accelerate * (exit - entry),
                    Manoeuvre::SteerAccelerate,
                ),
                event(exit, Manoeuvre::Accelerate),
            ];
            own.sort_by(|a, b| a.s.total_cmp(&b.s));
            events.extend(own);
        }
        // Drop a corner's switches that fall after the next corner's first (its
        // braking): going round the lap, each event must precede the next corner's.
        let mut kept: Vec<Event> = Vec::with_capacity(events.len());
        for chunk in events.chunks(4) {
            let first = chunk[0].s;
            while kept.last().is_some_and(|e| e.s >= first) {
                kept.pop();
            }
            kept.extend_from_slice(chunk);
        }
        if track.is_closed() {
            for e in &mut kept {
                e.s = track.wrap(e.s);
            }
            kept.sort_by(|a, b| a.s.total_cmp(&b.s));
        }
        Ok(Plan {
            events: kept,
            corners: corners.into_iter().zip(plans.iter().copied()).collect(),
        })
    }

    /// The manoeuvre at arc length `s`, with its corner's signed radius and speed.
    pub(super) fn at(&self, track: &Track, s: f64) -> Option<&Event> {
        let i = self.events.partition_point(|e| e.s <= s);
        if i > 0 {
            self.events.get(i - 1)
        } else if track.is_closed() {
            self.events.last()
        } else {
            None
        }
    }
}

/// One rule that plans every corner of a track (the thesis optimised each corner of
/// Monza; we search the four numbers of one rule on the whole lap instead):
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rule {
    /// Each corner's speed as a fraction of its [`steady_speed_limit`].
    pub speed_fraction: f64,
    /// Braking starts this much earlier (m; later if < 0) than the point from which
    /// [`BRAKING`] takes the speed the car reaches flat out from the corner before
    /// ([`flat_out_speed`]) down to the corner's.
    pub brake_margin: f64,
    /// Steering starts this many metres before the entry per metre of radius.
    pub steer_lead: f64,
    /// The acceleration starts at this fraction of each corner.
    pub accelerate: f64,
}

impl Rule {
    /// The rule that gives `plan` on a corner of `radius` (m) approached at
    /// `approach` m/s: the hairpin's optimum carried to a circuit.
    pub fn from_corner(plan: &CornerPlan, radius: f64, approach: f64) -> Rule {
        Rule {
            speed_fraction: plan.speed / steady_speed_limit(&Bike::default(), radius),
            brake_margin: plan.brake - braking_distance(approach, plan.speed),
            steer_lead: plan.steer / radius,
            accelerate: plan.accelerate,
        }
    }

    /// The plan of every corner of `track` (arcs tighter than
    /// [`LapTuning::corner_radius`]):
    /// - each corner's speed the rule's fraction of its limit, lowered where the corner
    ///   before is too close to brake between them (braking happens on the straights,
    ///   not in corners; backwards, twice round a circuit);
    /// - braking from the speed reached flat out from the corner before (an open
    ///   track's first corner from `approach` m/s);
    /// - steering and acceleration as the rule says.
    pub fn plan(&self, track: &Track, tuning: &LapTuning, approach: f64) -> Result<Plan, LapError> {
        let plant = Bike::default();
        let corners = corner_segments(track, tuning);
        let radius = |segment: usize| match track.segments()[segment] {
            Segment::Arc { radius, .. } => radius,
            Segment::Straight(_) => f64::INFINITY,
        };
        let mut speeds: Vec<f64> = corners
            .iter()
            .map(|&c| self.speed_fraction * steady_speed_limit(&plant, radius(c)))
            .collect();
        let gap = |k: usize| {
            let before = (k + corners.len() - 1) % corners.len();
            track.wrap(track.span(corners[k]).0 - track.span(corners[before]).1)
        };
        let rounds = if track.is_closed() { 2 } else { 1 };
        for i in (0..rounds * corners.len()).rev() {
            let k = i % corners.len();
            if k == 0 && !track.is_closed() {
                continue;
            }
            let before = (k + corners.len() - 1) % corners.len();
            let reachable = (speeds[k].powi(2) + 2.0 * BRAKING * gap(k)).sqrt();
            speeds[before] = speeds[before].min(reachable);
        }
        let plans: Vec<CornerPlan> = (0..corners.len())
            .map(|k| {
                let arriving = if k > 0 || track.is_closed() {
                    let before = (k + corners.len() - 1) % corners.len();
                    flat_out_speed(&plant, speeds[before], gap(k))
                } else {
                    approach
                };
                CornerPlan {
                    brake: (braking_distance(arriving, speeds[k]) + self.brake_margin).max(0.0),
                    speed: speeds[k],
                    steer: self.steer_lead * radius(corners[k]),
                    accelerate: self.accelerate,
                }
            })
            .collect();
        Plan::new(track, tuning, &plans)
    }
}

/// The distance (m) in which [`BRAKING`] takes the speed `from` down to `to` (0 if it
/// is not above it).
pub fn braking_distance(from: f64, to: f64) -> f64 {
    (from.powi(2) - to.powi(2)).max(0.0) / (2.0 * BRAKING)
}

/// The speed (m/s) the car reaches from `speed` over `distance` m flat out on a
/// straight: the drive at its torque limit or [`WHEEL_POWER`], less drag and rolling
/// resistance, integrated over metre steps (a planning estimate, not a simulation).
pub fn flat_out_speed(plant: &Bike, speed: f64, distance: f64) -> f64 {
    let p = &plant.params;
    let mut v = speed.max(1.0);
    let steps = distance.max(0.0).ceil().min(1.0e5) as usize;
    let ds = if steps > 0 {
        distance / steps as f64
    } else {
        0.0
    };
    for _ in 0..steps {
        let drive = (2.0 * crate::car::bike::DRIVE_LIMIT / p.r_w).min(WHEEL_POWER / v);
        let resist = 0.5 * p.rho * p.area * p.cd * v * v + (p.mu0 + p.mu1 * v * v) * p.m * p.g;
        let a = (drive - resist) / p.m;
        // v dv/ds = a.
        v = (v * v + 2.0 * a * ds).max(1.0).sqrt();
    }
    v
}

/// The arcs of `track` tighter than the tuning's corner radius.
pub fn corner_segments(track: &Track, tuning: &LapTuning) -> Vec<usize> {
    track
        .segments()
        .iter()
        .enumerate()
        .filter(|(_, s)| matches!(s, Segment::Arc { radius, .. } if *radius < tuning.corner_radius))
        .map(|(i, _)| i)
        .collect()
}
