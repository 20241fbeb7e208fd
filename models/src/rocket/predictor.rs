//! Where the stage will come to rest: a point-mass prediction of the rest of the descent,
//! the predictor of the entry burn's predictor-corrector cut-off ([`super::mission`]'s
//! `Aiming::Predicted`).
//!
//! The stage is a point mass falling engines first, its engines off, through the
//! controller's model of the air (its wind, the standard atmosphere, the drag area of
//! the base and the deployed grid fins, `ignition::drag_area`), under gravity falling
//! as (R/(R+h))². The fall ends where the landing burn must light (the mission's
//! ignition switch, the stage taken upright; the crossing found to 1/64 of a step);
//! the landing burn then brakes the fall at a_ref along its schedule while the drift
//! and the offset follow the landing guidance's own law
//! ([`landing_acceleration`], the tilt taken as asked). Taking the burn as braking the
//! drift evenly, a carry of v_h T_b / 2, left the calm flight 260 m short: the law
//! brakes the drift sooner. The attitude's dynamics, the lift of a lean and the
//! cross-flow are left out: the prediction is repeated every control period from the
//! state reached.
//!
//! Written here rather than taken from a crate: it is a few lines of explicit midpoint
//! integration of a point mass, and it must not allocate.

use super::guidance::landing_acceleration;
use super::ignition;
use super::landing::{base_height, LandingTuning};
use super::N;
use crate::rigid_bodies::{rigid_body, RocketParams};
use flop_runtime::SVector;

/// The fall's integration step (s).
const FALL_STEP: f64 = 0.5;
/// The landing burn's integration step (s).
const LANDING_STEP: f64 = 0.1;
/// The longest prediction (s): past it the stage is taken never to reach the ignition.
const LONGEST: f64 = 900.0;

/// The stage as a point mass: position and velocity (north, east, down) and propellant
/// (constant: the engines are off).
#[derive(Clone, Copy, Debug)]
struct Mass {
    r: [f64; 3],
    v: [f64; 3],
    fuel: f64,
}

/// The acceleration (north, east, down) of `s` with the model `p`, its base's drag area
/// `drag_area`.
fn rates(p: &RocketParams, drag_area: f64, s: &Mass) -> [f64; 3] {
    let altitude = -s.r[2];
    let (rho, _) = rigid_body::atmosphere(altitude);
    let mass = p.m_dry + s.fuel.max(0.0);
    let g = p.g0 * (p.r_earth / (p.r_earth + altitude)).powi(2);
    let air = [s.v[0] - p.wind_n, s.v[1] - p.wind_e, s.v[2]];
    let speed = (air[0] * air[0] + air[1] * air[1] + air[2] * air[2]).sqrt();
    let k = 0.5 * rho * drag_area * speed / mass;
    [-k * air[0], -k * air[1], -k * air[2] + g]
}

/// One explicit midpoint step of `dt`.
fn step(p: &RocketParams, drag_area: f64, s: &Mass, dt: f64) -> Mass {
    let a0 = rates(p, drag_area, s);
    let half = Mass {
        r: [0, 1, 2].map(|i| s.r[i] + 0.5 * dt * s.v[i]),
        v: [0, 1, 2].map(|i| s.v[i] + 0.5 * dt * a0[i]),
        fuel: s.fuel,
    };
    let a1 = rates(p, drag_area, &half);
    Mass {
        r: [0, 1, 2].map(|i| s.r[i] + dt * half.v[i]),
        v: [0, 1, 2].map(|i| s.v[i] + dt * a1[i]),
        fuel: s.fuel,
    }
}

/// The height of the engines' base over the pad with the stage upright at `s`.
fn upright_base(p: &RocketParams, s: &Mass) -> f64 {
    let mut x = SVector::<f64, N>::zeros();
    (x[2], x[3], x[5], x[13]) = (
        s.r[2],
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
        s.fuel,
    );
    base_height(p, &x)
}

/// Whether the landing burn must light at `s` (the mission's ignition switch,
/// [`ignition::must_light`], the stage upright).
fn must_light(p: &RocketParams, s: &Mass) -> bool {
    let speed2 = s.v[0] * s.v[0] + s.v[1] * s.v[1] + s.v[2] * s.v[2];
    ignition::must_light(p, upright_base(p, s), speed2, s.fuel)
}

/// Where the landing burn lit at `s` brings the stage to rest (north, east): the fall
/// braked at a_ref along the schedule to v_touch, the drift and the offset under the
/// landing guidance's own law ([`landing_acceleration`], the tilt taken as asked).
fn landing_burn(p: &RocketParams, landing: &LandingTuning, s: &Mass) -> [f64; 2] {
    let (mut r, mut v) = ((s.r[0], s.r[1]), (s.v[0], s.v[1]));
    let mut fall = s.v[2];
    let mut base = upright_base(p, s).max(0.0);
    let a_ref = landing.deceleration.max(1e-9);
    let mut t = 0.0;
    while fall > landing.touchdown_speed && base > 0.0 && t < LONGEST {
        let a = landing_acceleration(landing, p.g0, base, r, v, fall);
        v = (v.0 + LANDING_STEP * a.0, v.1 + LANDING_STEP * a.1);
        r = (r.0 + LANDING_STEP * v.0, r.1 + LANDING_STEP * v.1);
        fall -= LANDING_STEP * a_ref;
        base -= LANDING_STEP * fall;
        t += LANDING_STEP;
    }
    [r.0, r.1]
}

/// Predicts where (north, east; m from the pad) the landing burn brings the stage in
/// state `x` to rest, its engines off until then, on the model `p` (its wind, its fins
/// deployed or not, the landing burn's schedule in `a_ref` and `vt_d`). `None` if the
/// fall does not reach the ignition within 900 s or leaves the finite numbers.
pub(super) fn rest_point(
    p: &RocketParams,
    landing: &LandingTuning,
    x: &SVector<f64, N>,
) -> Option<[f64; 2]> {
    let (vn, ve, vd) = rigid_body::to_world(x[3], x[4], x[5], x[6], x[7], x[8], x[9]);
    let mut s = Mass {
        r: [x[0], x[1], x[2]],
        v: [vn, ve, vd],
        fuel: x[13],
    };
    let drag_area = ignition::drag_area(p);
    let mut t = 0.0;
    let bad = |s: &Mass| !s.r.iter().chain(&s.v).all(|c| c.is_finite()) || -s.r[2] < 0.0;
    while !must_light(p, &s) {
        let next = step(p, drag_area, &s, FALL_STEP);
        t += FALL_STEP;
        if t > LONGEST || bad(&next) {
            return None;
        }
        if must_light(p, &next) {
            // The crossing within the step, by bisection: a step of 0.5 s at 300 m/s is
            // 150 m of fall, which the rest point would otherwise jump by.
            let mut dt = FALL_STEP;
            for _ in 0..6 {
                dt *= 0.5;
                let half = step(p, drag_area, &s, dt);
                if !must_light(p, &half) {
                    s = half;
                }
            }
            s = step(p, drag_area, &s, dt);
            if bad(&s) {
                return None;
            }
            break;
        }
        s = next;
    }
    let point = landing_burn(p, landing, &s);
    point.iter().all(|c| c.is_finite()).then_some(point)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rocket::landing::{self, Landing};
    use crate::rocket::pitched;

    /// The descent's model: the fins deployed, the landing's schedule, `wind`.
    fn model(wind: (f64, f64)) -> (RocketParams, LandingTuning) {
        let mut burn = Landing::nominal();
        burn.wind = wind;
        let mut p = landing::plant(&burn).params;
        p.fins = 1.0;
        (p, burn.tuning)
    }

    /// Upright at `altitude`, 5 t aboard, moving (north, east, down) at `v`, at `at`.
    fn falling(at: (f64, f64), altitude: f64, v: [f64; 3]) -> SVector<f64, N> {
        let q = pitched(std::f64::consts::FRAC_PI_2);
        let mut x = SVector::<f64, N>::zeros();
        (x[0], x[1], x[2]) = (at.0, at.1, -altitude);
        (x[3], x[4], x[5], x[6]) = (q[0], q[1], q[2], q[3]);
        let (u, w, z) = rigid_body::to_body(q[0], q[1], q[2], q[3], v[0], v[1], v[2]);
        (x[7], x[8], x[9]) = (u, w, z);
        x[13] = 5000.0;
        x
    }

    #[test]
    fn a_stage_falling_straight_down_in_calm_comes_to_rest_below_itself() {
        let (p, landing) = model((0.0, 0.0));
        let rest = rest_point(
            &p,
            &landing,
            &falling((120.0, -40.0), 15e3, [0.0, 0.0, 300.0]),
        );
        let rest = rest.expect("reaches the ignition");
        // The landing law pulls the offset towards the pad, never past it.
        assert!(rest[0] < 120.0 && rest[0] > 0.0, "{rest:?}");
        assert!(rest[1] > -40.0 && rest[1] < 0.0, "{rest:?}");
        // Over the pad it stays there.
        let over = rest_point(&p, &landing, &falling((0.0, 0.0), 15e3, [0.0, 0.0, 300.0]));
        assert_eq!(over, Some([0.0, 0.0]));
    }

    #[test]
    fn a_drift_carries_the_rest_point_on_and_a_wind_carries_it_downwind() {
        let (p, landing) = model((0.0, 0.0));
        let still = rest_point(&p, &landing, &falling((-5e3, 0.0), 15e3, [0.0, 0.0, 300.0]))
            .expect("reaches the ignition");
        let drifting = rest_point(
            &p,
            &landing,
            &falling((-5e3, 0.0), 15e3, [100.0, 0.0, 300.0]),
        )
        .expect("reaches the ignition");
        assert!(drifting[0] > still[0] + 500.0, "{still:?} {drifting:?}");
        assert!(drifting[1].abs() < 1e-9, "{drifting:?}");
        // A wind to the east carries a stage at rest in the air east, by less than the
        // wind's speed times the fall.
        let (windy, landing) = model((0.0, 10.0));
        let carried = rest_point(
            &windy,
            &landing,
            &falling((0.0, 0.0), 15e3, [0.0, 0.0, 300.0]),
        )
        .expect("reaches the ignition");
        assert!(
            carried[1] > 50.0 && carried[1] < 10.0 * 120.0,
            "{carried:?}"
        );
    }

    #[test]
    fn a_prediction_that_cannot_end_is_refused() {
        let (p, landing) = model((0.0, 0.0));
        let mut x = falling((0.0, 0.0), 15e3, [0.0, 0.0, 300.0]);
        x[0] = f64::NAN;
        assert_eq!(rest_point(&p, &landing, &x), None);
        let fast = falling((0.0, 0.0), 15e3, [f64::INFINITY, 0.0, 300.0]);
        assert_eq!(rest_point(&p, &landing, &fast), None);
        // Thrown up at 6 km/s, the stage is not back within 900 s.
        let up = falling((0.0, 0.0), 15e3, [0.0, 0.0, -6000.0]);
        assert_eq!(rest_point(&p, &landing, &up), None);
    }

    #[test]
    fn the_ignition_is_found_within_the_step() {
        // Ten starts a tenth of a step apart along one fall come to rest together: the
        // ignition is found within the step, not at its end (which would move the rest
        // point by up to 0.5 s of drift, 75 m, between two of them).
        let (p, landing) = model((0.0, 0.0));
        let drag_area = ignition::drag_area(&p);
        let x = falling((-3e3, 0.0), 15e3, [150.0, 0.0, 300.0]);
        let mut s = Mass {
            r: [x[0], x[1], x[2]],
            v: [150.0, 0.0, 300.0],
            fuel: x[13],
        };
        let mut rests = Vec::new();
        for _ in 0..10 {
            let start = falling((s.r[0], s.r[1]), -s.r[2], s.v);
            rests.push(rest_point(&p, &landing, &start).expect("reaches the ignition"));
            s = step(&p, drag_area, &s, 0.1 * FALL_STEP);
        }
        let spread = rests
            .iter()
            .map(|r| (r[0] - rests[0][0]).abs())
            .fold(0.0, f64::max);
        assert!(spread < 5.0, "{rests:?}");
    }
}
