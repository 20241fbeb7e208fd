//! Where the stage will come to rest: a point-mass prediction of the rest of the descent,
//! which the entry burn's cut-off ([`super::mission`]'s `Aiming::Predicted`), the
//! descent's steering and the landing burn's aim point all fly.
//!
//! The stage is a point mass in the controller's model of the air (its wind, the standard
//! atmosphere, the drag area of the base and the deployed grid fins,
//! `ignition::drag_area`, scaled by what the flight has measured, `air_data.rs`), under
//! gravity falling as (R/(R+h))². Three stretches:
//! 1. **The turn into the flow**: the nose turns from where it points now to against the
//!    air, exponentially over [`TURN_TIME`], the air's force on the leaned body
//!    ([`leaned_body`]) acting meanwhile. The entry burn ends 25° off the flow, and the
//!    turn's cross-flow carried the calm flight 115 m on, which a prediction that took
//!    the stage as aligned at once did not see.
//! 2. **The fall** engines first, aligned with the air, to where the landing burn must
//!    light (the mission's ignition switch, the stage taken upright; the crossing found
//!    to 1/64 of a step).
//! 3. **The landing burn** ([`landing_burn`]): one engine's thrust along the body,
//!    leaned as the landing guidance asks ([`landing_acceleration`]), the throttle giving
//!    the schedule's deceleration with the air's help, within its range.
//!
//! Measured against the flights (the calm descent, 50 km/h winds): the prediction at the
//! ignition is within 8-38 m of where the stage comes to rest; with the burn's thrust as
//! the law's own (g + a_ref) tan θ and without the body's lean it was 30-108 m. The
//! attitude's dynamics, the engine's gimbal and the fins' trim are left out: the
//! prediction is repeated every control period from the state reached.
//!
//! Written here rather than taken from a crate: it is a few lines of explicit midpoint
//! integration of a point mass, and it must not allocate.

use super::attitude::unit;
use super::guidance::{landing_acceleration, thrust_acceleration, BurnState};
use super::ignition::{self, gravity};
use super::landing::{base_height, LandingTuning, MIN_THROTTLE};
use super::phases::PHASE_ENGINES;
use super::N;
use super::{world_velocity, S};
use crate::rigid_bodies::{rigid_body, RocketParams};
use flop_runtime::SVector;

/// The fall's integration step (s).
const FALL_STEP: f64 = 0.5;
/// The turn into the flow's integration step (s).
const TURN_STEP: f64 = 0.05;
/// The turn into the flow's time constant (s): from the entry burn's cut-off the stage
/// turns from 25° off the flow to within a degree of it in about 1.5 s (measured on
/// the calm flight). 0.3 s and 0.5 s put the prediction at the cut within 50 m of the
/// one after the turn; 0.4 s gave the campaign's best (0.5 s: one run fewer, measured
/// earlier). Without the turn, 179 of the 200 descents land within the limits; with it
/// 189.
pub(super) const TURN_TIME: f64 = 0.4;
/// The turn is flown for this many time constants (the nose then within 0.25 % of the
/// flow's direction).
const TURN_LENGTH: f64 = 6.0;
/// The landing burn's integration step (s).
const LANDING_STEP: f64 = 0.1;
/// The engines the landing burn lights.
const LANDING_ENGINES: f64 = PHASE_ENGINES[4];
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
    let g = gravity(p, altitude);
    let air = [s.v[0] - p.wind_n, s.v[1] - p.wind_e, s.v[2]];
    let speed = (air[0] * air[0] + air[1] * air[1] + air[2] * air[2]).sqrt();
    let k = 0.5 * rho * drag_area * speed / mass;
    [-k * air[0], -k * air[1], -k * air[2] + g]
}

/// The acceleration (north, east, down) of `s` under gravity and the air, the body's
/// axis along the unit vector `nose`: the axial drag on `drag_area` and the cross-flow
/// normal force of the body and the grid fins (the model's own terms, the fins centred
/// and the body's rotation left out). In the landing burn the body leans where the
/// guidance asks, not against the air: leaned further back than the air's flow, its
/// normal force pushes it on, against the thrust's braking (in a 50 km/h tailwind the
/// prediction without it was 108 m short of where the stage came down).
fn leaned_body(p: &RocketParams, drag_area: f64, s: &Mass, nose: [f64; 3]) -> [f64; 3] {
    let altitude = -s.r[2];
    let (rho, _) = rigid_body::atmosphere(altitude);
    let mass = p.m_dry + s.fuel.max(0.0);
    let g = gravity(p, altitude);
    let air = [s.v[0] - p.wind_n, s.v[1] - p.wind_e, s.v[2]];
    let axial = air[0] * nose[0] + air[1] * nose[1] + air[2] * nose[2];
    let cross = [0, 1, 2].map(|i| air[i] - axial * nose[i]);
    let cross_speed = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    let k_axial = 0.5 * rho * drag_area * axial.abs();
    let k_cross = 0.5 * rho * p.eta_cross * p.c_cross * p.length * p.diameter * cross_speed
        + p.fins * rho * p.fin_area * p.fin_slope * axial.abs();
    let mut a = [0, 1, 2].map(|i| -(k_axial * axial * nose[i] + k_cross * cross[i]) / mass);
    a[2] += g;
    a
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
    (x[S.down], x[S.q0], x[S.q2], x[S.fuel]) = (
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

/// The vertical loop's rate (1/s) with which the predicted fall is pulled back onto the
/// landing schedule: the burn's fall is the schedule's, −a_ref v / v_s, less this rate
/// times the speed over the schedule.
const SCHEDULE_PULL: f64 = 0.5;

/// Where the landing burn lit at `s` brings the stage to rest (north, east): a point mass
/// under gravity, the drag of the air through which it moves (its wind, the drag area of
/// the base and the deployed fins) and one engine's thrust along the body axis. The axis
/// leans as the landing guidance asks ([`landing_acceleration`]: the tilt
/// atan(|a_h| / (g + a_ref)) that `guided_attitude` flies, taken as reached at once); the
/// throttle gives the fall the schedule's deceleration less what the drag brakes, within
/// the throttle's range. The lean's horizontal force is thus the thrust's: where the air
/// brakes the fall, the throttle is down and the same lean gives less across than the law
/// asked (with the law's own (g + a_ref) tan θ, the stage lit in a 50 km/h tailwind
/// overshot by 101 m). Ends where the base reaches the pad or the fall stops.
fn landing_burn(
    p: &RocketParams,
    landing: &LandingTuning,
    drag_area: f64,
    s: &Mass,
    aim: (f64, f64),
) -> [f64; 2] {
    let mut s = *s;
    let a_ref = landing.deceleration.max(1e-9);
    let v_touch = landing.touchdown_speed;
    let mut t = 0.0;
    loop {
        let base = upright_base(p, &s);
        let fall = s.v[2];
        if base <= 0.0 || fall <= 0.0 || t >= LONGEST || s.fuel <= 0.0 {
            return [s.r[0], s.r[1]];
        }
        let state = BurnState {
            base,
            offset: (s.r[0] - aim.0, s.r[1] - aim.1),
            drift: (s.v[0], s.v[1]),
            fall,
            thrust: thrust_acceleration(p, LANDING_ENGINES, -s.r[2], s.fuel),
            // The air's upward force on the stage in line with the flow.
            air_up: gravity(p, -s.r[2]) - rates(p, drag_area, &s)[2],
        };
        let a_h = landing_acceleration(landing, p.g0, &state);
        let asked = a_h.0.hypot(a_h.1);
        let tilt = (asked / (p.g0 + landing.deceleration)).atan();
        let (un, ue) = if asked > 1e-12 {
            (a_h.0 / asked, a_h.1 / asked)
        } else {
            (0.0, 0.0)
        };
        let (sin, cos) = tilt.sin_cos();
        let nose = [sin * un, sin * ue, -cos];
        // Gravity and the air's force on the body along `nose`.
        let air = leaned_body(p, drag_area, &s, nose);
        // The schedule's speed at this height, and the fall's wanted rate of change.
        let scheduled = (v_touch * v_touch + 2.0 * a_ref * base).sqrt();
        let wanted = -a_ref * fall / scheduled - SCHEDULE_PULL * (fall - scheduled);
        // The thrust (per unit mass) whose vertical part gives it with the air's, within
        // the throttle's range.
        let most = state.thrust;
        if !most.is_finite() {
            return [f64::NAN; 2];
        }
        let thrust = ((air[2] - wanted) / cos).clamp(MIN_THROTTLE * most, most);
        let a = [0, 1, 2].map(|i| air[i] + thrust * nose[i]);
        s.r = [0, 1, 2].map(|i| s.r[i] + LANDING_STEP * (s.v[i] + 0.5 * LANDING_STEP * a[i]));
        s.v = [0, 1, 2].map(|i| s.v[i] + LANDING_STEP * a[i]);
        s.fuel -=
            LANDING_STEP * LANDING_ENGINES * thrust / most * p.thrust_vac / (p.g0 * p.isp_vac);
        t += LANDING_STEP;
    }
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
    let (vn, ve, vd) = world_velocity(x);
    let mut s = Mass {
        r: [x[S.north], x[S.east], x[S.down]],
        v: [vn, ve, vd],
        fuel: x[S.fuel],
    };
    let drag_area = ignition::drag_area(p);
    let mut t = 0.0;
    let bad = |s: &Mass| !s.r.iter().chain(&s.v).all(|c| c.is_finite()) || -s.r[2] < 0.0;
    // The turn into the flow: the nose from where it points now to against the air.
    let (bx, by, bz) = rigid_body::to_world(x[S.q0], x[S.q1], x[S.q2], x[S.q3], 1.0, 0.0, 0.0);
    let mut nose = [bx, by, bz];
    let pull = TURN_STEP / TURN_TIME;
    while t < TURN_LENGTH * TURN_TIME && !must_light(p, &s) {
        let air = [s.v[0] - p.wind_n, s.v[1] - p.wind_e, s.v[2]];
        let a = leaned_body(p, drag_area, &s, nose);
        s.r = [0, 1, 2].map(|i| s.r[i] + TURN_STEP * (s.v[i] + 0.5 * TURN_STEP * a[i]));
        s.v = [0, 1, 2].map(|i| s.v[i] + TURN_STEP * a[i]);
        t += TURN_STEP;
        if bad(&s) {
            return None;
        }
        if let Some(against) = unit(air.map(|c| -c)) {
            let turned = [0, 1, 2].map(|i| nose[i] + pull * (against[i] - nose[i]));
            nose = unit(turned).unwrap_or(against);
        }
    }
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
    let point = landing_burn(p, landing, drag_area, &s, (0.0, 0.0));
    point.iter().all(|c| c.is_finite()).then_some(point)
}

/// Where the landing burn, lit now in state `x` and aiming at `aim` (north, east; m from
/// the pad), brings the stage to rest on the model `p` (see [`rest_point`]'s burn).
/// `None` if the state is not finite.
pub(super) fn burn_rest_point(
    p: &RocketParams,
    landing: &LandingTuning,
    x: &SVector<f64, N>,
    aim: (f64, f64),
) -> Option<[f64; 2]> {
    let (vn, ve, vd) = world_velocity(x);
    let s = Mass {
        r: [x[S.north], x[S.east], x[S.down]],
        v: [vn, ve, vd],
        fuel: x[S.fuel],
    };
    if !s
        .r
        .iter()
        .chain(&s.v)
        .chain([&s.fuel])
        .all(|c| c.is_finite())
    {
        return None;
    }
    let point = landing_burn(p, landing, ignition::drag_area(p), &s, aim);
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
        (x[S.north], x[S.east], x[S.down]) = (at.0, at.1, -altitude);
        (x[S.q0], x[S.q1], x[S.q2], x[S.q3]) = (q[0], q[1], q[2], q[3]);
        let (u, w, z) = rigid_body::to_body(q[0], q[1], q[2], q[3], v[0], v[1], v[2]);
        (x[S.u], x[S.v], x[S.w]) = (u, w, z);
        x[S.fuel] = 5000.0;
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
        let over = rest_point(&p, &landing, &falling((0.0, 0.0), 15e3, [0.0, 0.0, 300.0]))
            .expect("reaches the ignition");
        assert!(over[0].hypot(over[1]) < 1e-9, "{over:?}");
    }

    /// A landing burn lit as the whole descent lights it (700 m short of the pad, drifting
    /// on at 120 m/s, in line with the flow, the mission's guidance), in calm, a 50 km/h
    /// tailwind and crosswind, flown on the full model by the baseline's attitude loop
    /// and throttle law (FLOP's attitude swings past the tilt asked for at the ignition
    /// without the whole descent's slew, and its flight then lands 113 m short of the
    /// calm prediction): the burn's prediction from the ignition against where it came
    /// down, measured 21.6, 5.3 and 20.1 m apart.
    #[test]
    fn the_burn_prediction_comes_within_metres_of_a_flown_burn() {
        use crate::rocket::baseline::Hoverslam;
        use crate::rocket::flight::{run_with, Pilot};
        use crate::rocket::mission::Mission;
        for (wind, within) in [((0.0, 0.0), 25.0), ((13.9, 0.0), 10.0), ((0.0, 13.9), 25.0)] {
            let mut burn = Landing::nominal();
            (burn.wind, burn.offset, burn.drift) = (wind, (-700.0, 0.0), (120.0, 0.0));
            // Lit in line with the flow, as the descent brings it (the nose south of
            // upright: against the velocity through the air).
            let air = burn.descent_speed.atan2(120.0 - wind.0);
            burn.tilt = air - std::f64::consts::FRAC_PI_2;
            burn.tuning = Mission::nominal().landing;
            let x = landing::start(&burn);
            let p = landing::plant(&burn).params;
            let predicted = burn_rest_point(&p, &burn.tuning, &x, (0.0, 0.0)).expect("predicts");
            let pilot = Pilot::Hoverslam(Hoverslam::default());
            let flown = run_with(&burn, &pilot).expect("flies").expect("lands");
            let last = flown.trajectory.x.last().expect("a run");
            let off = (predicted[0] - last[S.north]).hypot(predicted[1] - last[S.east]);
            assert!(
                off < within,
                "{wind:?}: {predicted:?} against {:?}",
                (last[S.north], last[S.east])
            );
        }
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
        x[S.north] = f64::NAN;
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
            r: [x[S.north], x[S.east], x[S.down]],
            v: [150.0, 0.0, 300.0],
            fuel: x[S.fuel],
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
