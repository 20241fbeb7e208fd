//! The lean that steers the falling stage (`super::mission`'s descent): how far to lean
//! the nose from against the air for a horizontal acceleration, read off the model
//! itself.
//!
//! Falling base first, the axial force, the largest by far, turns with the body, so a
//! small lean pushes the stage towards where its nose leans, by about half the drag per
//! radian (the grid fins' trim and their and the body's normal forces take the rest; at
//! 10 km and 550 m/s, 12 m/s² per radian, where the earlier steering took 33 m/s² per
//! radian the other way). The body's cross-flow force is quadratic in the lean and pushes
//! the other way, and wins from a few degrees on: in a 70 km/h crosswind a 10° lean
//! pushed the stage away from where its nose leaned at 1.7 m/s². So the lean is chosen
//! from a table of what each lean gives.

use flop_runtime::{Plant, SVector};

use super::attitude::{leaned, pointing, unit};
use super::world_velocity;
use super::{M, N};
use crate::rigid_bodies::{rigid_body, Rocket};

/// The step between the leans tabled (rad): 1°.
const LEAN_STEP: f64 = std::f64::consts::PI / 180.0;
/// The most leans tabled past upright-in-the-flow (45°, the largest `max_lean`).
const MOST_LEANS: usize = 45;

/// The horizontal acceleration along `e` (m/s²) of the stage in state `x` with its nose
/// `nose`, held there by the grid fins: the pitch and yaw pairs set so that the pitch and
/// yaw accelerations are zero (the rates taken as zero; the pitch and yaw accelerations
/// are linear in the deflections). `None` where the fins would have to go past
/// `fin_limit` or cannot turn the stage.
pub(super) fn held_acceleration(
    model: &Rocket,
    x: &SVector<f64, N>,
    nose: [f64; 3],
    e: (f64, f64),
    fin_limit: f64,
) -> Option<f64> {
    let (vn, ve, vd) = world_velocity(x);
    let q = pointing(x, nose);
    let mut y = *x;
    (y[3], y[4], y[5], y[6]) = (q[0], q[1], q[2], q[3]);
    let (u, v, w) = rigid_body::to_body(q[0], q[1], q[2], q[3], vn, ve, vd);
    (y[7], y[8], y[9], y[10], y[11], y[12]) = (u, v, w, 0.0, 0.0, 0.0);
    let rates = |fin_p: f64, fin_y: f64| {
        let mut input = SVector::<f64, M>::zeros();
        (input[6], input[7]) = (fin_p, fin_y);
        model.dynamics(&y, &input)
    };
    const PROBE: f64 = 1e-3;
    let f0 = rates(0.0, 0.0);
    let (fp, fy) = (rates(PROBE, 0.0), rates(0.0, PROBE));
    let j = [
        [(fp[11] - f0[11]) / PROBE, (fy[11] - f0[11]) / PROBE],
        [(fp[12] - f0[12]) / PROBE, (fy[12] - f0[12]) / PROBE],
    ];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    if !(det.abs() > 1e-12) {
        return None;
    }
    let fin_p = (-f0[11] * j[1][1] + f0[12] * j[0][1]) / det;
    let fin_y = (-f0[12] * j[0][0] + f0[11] * j[1][0]) / det;
    if !(fin_p.abs() <= fin_limit && fin_y.abs() <= fin_limit) {
        return None;
    }
    let f = rates(fin_p, fin_y);
    let (an, ae, _) = rigid_body::to_world(q[0], q[1], q[2], q[3], f[7], f[8], f[9]);
    Some(an * e.0 + ae * e.1)
}

/// The lean (rad, towards `wanted`'s direction) that gives the stage in state `x` the
/// horizontal acceleration `wanted` (north, east; m/s²) beyond what it has unleaned, from
/// the model's acceleration held by the fins ([`held_acceleration`]) at leans of 0°, 1°,
/// … up to `max_lean`: the smallest lean that gives `wanted` (interpolated), or, if none
/// does, the one that gives the most, never past where the fins can hold it
/// (`fin_limit`). 0 where no lean helps or the air is under 1 m/s.
pub(super) fn lean_for(
    model: &Rocket,
    x: &SVector<f64, N>,
    wanted: (f64, f64),
    fin_limit: f64,
    max_lean: f64,
) -> f64 {
    let p = &model.params;
    let size = wanted.0.hypot(wanted.1);
    let (vn, ve, vd) = world_velocity(x);
    let air = [vn - p.wind_n, ve - p.wind_e, vd];
    if !(size > 1e-9) || !((air[0] * air[0] + air[1] * air[1] + air[2] * air[2]).sqrt() >= 1.0) {
        return 0.0;
    }
    let Some(against) = unit(air.map(|v| -v)) else {
        return 0.0;
    };
    let e = (wanted.0 / size, wanted.1 / size);
    let held = |lean: f64| {
        leaned(against, e, lean).and_then(|nose| held_acceleration(model, x, nose, e, fin_limit))
    };
    let Some(base) = held(0.0) else {
        return 0.0;
    };
    let leans = ((max_lean / LEAN_STEP).floor() as usize).min(MOST_LEANS);
    let (mut best, mut best_gain, mut last_gain) = (0.0, 0.0, 0.0);
    for k in 1..=leans {
        let lean = k as f64 * LEAN_STEP;
        let Some(a) = held(lean) else {
            break;
        };
        let gain = a - base;
        if gain >= size {
            // Between the last lean and this one, linearly.
            let share = (size - last_gain) / (gain - last_gain);
            return lean - (1.0 - share) * LEAN_STEP;
        }
        if gain > best_gain {
            (best, best_gain) = (lean, gain);
        }
        last_gain = gain;
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rocket::landing::{self, Landing, FIN_LIMIT};
    use crate::rocket::pitched;
    use crate::rocket::S;

    /// The falling stage at 10 km, 362 m/s north and 418 m/s down, its nose against the
    /// air, 8 t aboard, and its model with the fins deployed and the engines off.
    fn falling() -> (Rocket, SVector<f64, N>) {
        let mut plant = landing::plant(&Landing::nominal());
        (plant.params.engines, plant.params.fins) = (0.0, 1.0);
        let (vn, vd) = (362.0f64, 418.0f64);
        let q = pitched(std::f64::consts::PI - (vd / vn).atan());
        let mut x = SVector::<f64, N>::zeros();
        x[S.down] = -10e3;
        (x[S.q0], x[S.q1], x[S.q2], x[S.q3]) = (q[0], q[1], q[2], q[3]);
        let (u, v, w) = rigid_body::to_body(q[0], q[1], q[2], q[3], vn, 0.0, vd);
        (x[S.u], x[S.v], x[S.w], x[S.fuel]) = (u, v, w, 8000.0);
        (plant, x)
    }

    #[test]
    fn a_small_lean_pushes_the_stage_where_its_nose_leans() {
        let (plant, x) = falling();
        let against = unit([-362.0, 0.0, -418.0]).unwrap();
        for e in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let held = |deg: f64| {
                let nose = leaned(against, e, deg.to_radians()).unwrap();
                held_acceleration(&plant, &x, nose, e, FIN_LIMIT).expect("the fins hold it")
            };
            let gain = held(1.0) - held(0.0);
            // About half the drag (24 m/s²) per radian: 0.2-0.4 m/s² per degree.
            assert!(gain > 0.1 && gain < 0.5, "{e:?}: {gain}");
        }
    }

    #[test]
    fn the_lean_chosen_gives_what_is_asked_or_the_most() {
        let (plant, x) = falling();
        let max_lean = 12f64.to_radians();
        let against = unit([-362.0, 0.0, -418.0]).unwrap();
        let held = |e: (f64, f64), lean: f64| {
            let nose = leaned(against, e, lean).unwrap();
            held_acceleration(&plant, &x, nose, e, FIN_LIMIT).unwrap()
                - held_acceleration(&plant, &x, against, e, FIN_LIMIT).unwrap()
        };
        // A small ask is met, to the table's interpolation.
        let lean = lean_for(&plant, &x, (0.0, -0.5), FIN_LIMIT, max_lean);
        assert!(lean > 0.0 && lean < max_lean, "{lean}");
        let got = held((0.0, -1.0), lean);
        assert!((got - 0.5).abs() < 0.05, "{got}");
        // Asked for more than any lean gives, the lean that gives the most, short of
        // the largest: the body's cross-flow wins past a few degrees.
        let most = lean_for(&plant, &x, (100.0, 0.0), FIN_LIMIT, max_lean);
        assert!(most > 0.0 && most < max_lean, "{}", most.to_degrees());
        let best = held((1.0, 0.0), most);
        for k in 0..=12 {
            let other = held((1.0, 0.0), (k as f64).to_radians());
            assert!(other <= best + 1e-12, "{k}°: {other} over {best}");
        }
        // Nothing asked, nothing leaned; a bad state leans nothing.
        assert_eq!(lean_for(&plant, &x, (0.0, 0.0), FIN_LIMIT, max_lean), 0.0);
        let mut bad = x;
        bad[7] = f64::NAN;
        assert_eq!(lean_for(&plant, &bad, (1.0, 0.0), FIN_LIMIT, max_lean), 0.0);
    }
}
