//! The attitude targets of the descent's upper phases (`super::mission`): the shortest
//! rotation to a direction, the nose against the air and leaned to steer, the entry
//! burn's target velocity, and the descent's guidance towards the pad.

use flop_runtime::{Plant, SVector};

use super::ignition::ignition_speed;
use super::landing::{hamilton, LandingTuning};
use super::predictor::rest_point;
use super::N;
use crate::rigid_bodies::{rigid_body, Rocket, RocketParams};

/// The descent's guidance: the horizontal acceleration (north, east) the lean must add
/// to steer the point where the landing burn would bring the stage to rest onto the
/// pad. The burn takes T_b = v_ignition / a_ref and, braking the drift v_h evenly,
/// carries the stage v_h T_b / 2 further; so the stop point is s = p_h + v_h T_b / 2,
/// and a total acceleration a = −(2 / T_b)(v_h + s / τ) makes ṡ = v_h + a T_b / 2 =
/// −s / τ. What the air does already (the model's own acceleration with the fins
/// centred) is taken off it.
pub(super) fn descent_guidance(x: &SVector<f64, N>, model: &Rocket, tau: f64) -> (f64, f64) {
    let p = &model.params;
    let (vn, ve, _) = rigid_body::to_world(x[3], x[4], x[5], x[6], x[7], x[8], x[9]);
    let burn = ignition_speed(p, x[13]) / p.a_ref.max(1e-9);
    let (sn, se) = (x[0] + 0.5 * vn * burn, x[1] + 0.5 * ve * burn);
    // What the air does already, with the fins centred: the world frame's horizontal
    // acceleration R (v̇ + ω × v).
    let f = model.dynamics(x, &SVector::zeros());
    let (ax, ay, az) = (
        f[7] + x[11] * x[9] - x[12] * x[8],
        f[8] + x[12] * x[7] - x[10] * x[9],
        f[9] + x[10] * x[8] - x[11] * x[7],
    );
    let (an, ae, _) = rigid_body::to_world(x[3], x[4], x[5], x[6], ax, ay, az);
    (
        -(2.0 / burn) * (vn + sn / tau) - an,
        -(2.0 / burn) * (ve + se / tau) - ae,
    )
}

/// The unit quaternion of the shortest rotation taking the unit vector `a` to `b`.
pub(super) fn shortest_arc(a: [f64; 3], b: [f64; 3]) -> [f64; 4] {
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let axis = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let q = [1.0 + dot, axis[0], axis[1], axis[2]];
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm < 1e-9 {
        // Opposite: half a turn about any axis across `a`.
        let across = if a[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let c = [
            a[1] * across[2] - a[2] * across[1],
            a[2] * across[0] - a[0] * across[2],
            a[0] * across[1] - a[1] * across[0],
        ];
        let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        return [0.0, c[0] / n, c[1] / n, c[2] / n];
    }
    q.map(|v| v / norm)
}

/// The attitude with the nose along the unit vector `nose` (north, east, down), reached
/// from the present attitude by the shortest rotation, so that the roll is kept.
pub(super) fn pointing(x: &SVector<f64, N>, nose: [f64; 3]) -> [f64; 4] {
    let q = [x[3], x[4], x[5], x[6]];
    let (bx, by, bz) = rigid_body::to_world(q[0], q[1], q[2], q[3], 1.0, 0.0, 0.0);
    hamilton(shortest_arc([bx, by, bz], nose), q)
}

/// The unit vector along `v`, or `None` below 1e-9 of length.
pub(super) fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n > 1e-9).then(|| v.map(|c| c / n))
}

/// The attitude with the engines along the velocity through the air, leaned by up to
/// `max_lean` so that the air's force on the stage gives the horizontal acceleration
/// `wanted` (north, east). Falling engines first, the air pushes the stage away from
/// where its nose leans, so the nose leans away from `wanted`; the lean asked for is
/// |wanted| / `lift` (m/s² per rad), bounded.
pub(super) fn against_the_air(
    x: &SVector<f64, N>,
    p: &RocketParams,
    wanted: (f64, f64),
    lift: f64,
    max_lean: f64,
) -> [f64; 4] {
    let (vn, ve, vd) = rigid_body::to_world(x[3], x[4], x[5], x[6], x[7], x[8], x[9]);
    let air = [vn - p.wind_n, ve - p.wind_e, vd];
    if (air[0] * air[0] + air[1] * air[1] + air[2] * air[2]).sqrt() < 1.0 {
        return [x[3], x[4], x[5], x[6]];
    }
    let against = air.map(|v| -v);
    let Some(mut nose) = unit(against) else {
        return [x[3], x[4], x[5], x[6]];
    };
    let size = wanted.0.hypot(wanted.1);
    if size > 1e-9 && lift > 0.0 {
        let lean = (size / lift).min(max_lean).tan();
        nose[0] -= lean * wanted.0 / size;
        nose[1] -= lean * wanted.1 / size;
        nose = unit(nose).unwrap_or(nose);
    }
    pointing(x, nose)
}

/// The entry burn's target velocity: `speed` at `angle` below the horizon, along the
/// present velocity's heading (north if it has none).
pub(super) fn entry_velocity(x: &SVector<f64, N>, speed: f64, angle: f64) -> [f64; 3] {
    let (vn, ve, _) = rigid_body::to_world(x[3], x[4], x[5], x[6], x[7], x[8], x[9]);
    let h = vn.hypot(ve);
    let (hn, he) = if h > 1e-6 {
        (vn / h, ve / h)
    } else {
        (1.0, 0.0)
    };
    let (s, c) = angle.sin_cos();
    [speed * c * hn, speed * c * he, speed * s]
}

/// The entry burn cuts off once the stage would come to rest at or short of the pad
/// no faster than this many times the re-entry speed ...
pub const CUT_OFF_FASTEST: f64 = 1.25;
/// ... and at this many times it whatever the prediction says.
pub const CUT_OFF_SLOWEST: f64 = 0.75;

/// How many times over the entry burn asks for the velocity across the track that the
/// predicted miss across needs: FLOP holds the thrust within a few mrad of its target,
/// and the correction is a few mrad of it. Measured on a 50 km/h crosswind (miss 504 m
/// asked once, 362 m three times, 221 m ten times, 313 m thirty times, overshooting) and
/// on 100 descents of the campaign (median miss 266, 230, 192, 192 m); measured with the
/// tilt limit round-tripped through degrees, a round-off that moves these by a few
/// metres (the release's crosswind miss is 225 m).
pub const CROSS_GAIN: f64 = 10.0;

/// The entry burn's aim, predictor-corrector: where the stage would come to rest were
/// the burn cut off now, and what the burn does about it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct EntryAim {
    /// The target velocity v_T to steer the thrust along v_T − v by: the re-entry
    /// velocity along the heading of flight plus the velocity across it that brings
    /// the rest point across the track onto the pad.
    pub target: [f64; 3],
    /// Cut off now: the rest point has come back to the pad along the track (the burn
    /// brakes the range), the speed no more than [`CUT_OFF_FASTEST`] times the re-entry
    /// speed, or the speed is down to [`CUT_OFF_SLOWEST`] times it.
    pub cut: bool,
}

/// The entry burn's aim at `x` on the descent's model `p` and the landing burn's
/// `landing` guidance, the burn steered towards `speed` at `angle` below the horizon
/// (see [`EntryAim`]). The velocity across the track still to be gained is the miss
/// across over the rest point's shift per m/s across (a second prediction with 1 m/s
/// added across), asked [`CROSS_GAIN`] times over and at most a quarter of `speed`.
/// `None` when a prediction fails, the
/// stage does not fly horizontally or the velocity cannot move the rest point.
pub(super) fn aim_entry_burn(
    p: &RocketParams,
    landing: &LandingTuning,
    x: &SVector<f64, N>,
    speed: f64,
    angle: f64,
) -> Option<EntryAim> {
    let (vn, ve, vd) = rigid_body::to_world(x[3], x[4], x[5], x[6], x[7], x[8], x[9]);
    let h = vn.hypot(ve);
    if h < 1.0 {
        return None;
    }
    let along = [vn / h, ve / h];
    let across = [-along[1], along[0]];
    let rest = rest_point(p, landing, x)?;
    let mut shifted = *x;
    let (u, v, w) = rigid_body::to_body(x[3], x[4], x[5], x[6], vn + across[0], ve + across[1], vd);
    (shifted[7], shifted[8], shifted[9]) = (u, v, w);
    let moved = rest_point(p, landing, &shifted)?;
    let shift = (moved[0] - rest[0]) * across[0] + (moved[1] - rest[1]) * across[1];
    if !(shift > 1e-3) {
        return None;
    }
    let miss_across = rest[0] * across[0] + rest[1] * across[1];
    let miss_along = rest[0] * along[0] + rest[1] * along[1];
    // At most a quarter of the re-entry speed across (14° off the nominal v_T): a
    // prediction whose rest point hardly moves across asks for no more.
    let most = 0.25 * speed;
    let gain = (-CROSS_GAIN * miss_across / shift).clamp(-most, most);
    let nominal = entry_velocity(x, speed, angle);
    let now = (h * h + vd * vd).sqrt();
    Some(EntryAim {
        target: [
            nominal[0] + gain * across[0],
            nominal[1] + gain * across[1],
            nominal[2],
        ],
        cut: (miss_along <= 0.0 && now <= CUT_OFF_FASTEST * speed)
            || now <= CUT_OFF_SLOWEST * speed,
    })
}
