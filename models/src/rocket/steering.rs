//! The attitude targets of the descent's upper phases (`super::mission`): the nose
//! against the air and leaned to steer (the lean in `lean.rs`, the geometry in
//! `attitude.rs`), the entry burn's target velocity and cut-off, and the descent's
//! guidance towards the pad.

use flop_runtime::SVector;

use super::attitude::{leaned, pointing, unit};
use super::landing::LandingTuning;
use super::predictor::rest_point;
use super::N;
use super::{world_velocity, S};
use crate::rigid_bodies::{rigid_body, RocketParams};

/// The descent's guidance: the horizontal acceleration (north, east; m/s²) that steers
/// the predicted rest point R (`predictor.rs`, on the model `p`) onto the pad with the
/// time constant `tau`, Ṙ = −R/τ. A push a moves R at S a, S the rest point's shift per
/// m/s of drift (a second prediction with 1 m/s added along R), so a = −R / (S τ); the
/// predictions take the stage as turned into the flow, so that a is what a lean must add
/// to what the air does already. `None` when a prediction fails or the drift does not
/// move the rest point. (The earlier guidance steered the stop point p_h + v_h T_b / 2,
/// the landing burn's carry taken as even braking, with the lean's force taken as
/// pushing the stage away from where its nose leans: the force pushes the other way at
/// small leans (`lean.rs`), and the stop point leaves out the wind's drift in the burn:
/// 225 m off in a 50 km/h crosswind.)
pub(super) fn descent_guidance(
    p: &RocketParams,
    landing: &LandingTuning,
    x: &SVector<f64, N>,
    tau: f64,
) -> Option<(f64, f64)> {
    let rest = rest_point(p, landing, x)?;
    let miss = rest[0].hypot(rest[1]);
    if miss < 1e-6 {
        return Some((0.0, 0.0));
    }
    let along = [rest[0] / miss, rest[1] / miss];
    let shift = shift_per_drift(p, landing, x, rest, along)?;
    let k = -1.0 / (shift * tau);
    Some((k * rest[0], k * rest[1]))
}

/// How far (m) the rest point `rest` of the stage in state `x` moves along the horizontal
/// unit vector `e` per m/s of drift added along it (a second prediction, on the model
/// `p` and the landing burn's `landing`). `None` if that prediction fails or the rest
/// point moves less than a millimetre (the drift cannot steer it).
fn shift_per_drift(
    p: &RocketParams,
    landing: &LandingTuning,
    x: &SVector<f64, N>,
    rest: [f64; 2],
    e: [f64; 2],
) -> Option<f64> {
    let (vn, ve, vd) = world_velocity(x);
    let mut shifted = *x;
    let (u, v, w) =
        rigid_body::to_body(x[S.q0], x[S.q1], x[S.q2], x[S.q3], vn + e[0], ve + e[1], vd);
    (shifted[S.u], shifted[S.v], shifted[S.w]) = (u, v, w);
    let moved = rest_point(p, landing, &shifted)?;
    let shift = (moved[0] - rest[0]) * e[0] + (moved[1] - rest[1]) * e[1];
    (shift > 1e-3).then_some(shift)
}

/// The attitude with the engines along the velocity through the air, the nose leaned by
/// `lean` (rad) towards the horizontal unit vector `towards` ([`lean_for`](super::lean::lean_for) chooses it).
/// The present attitude below 1 m/s through the air.
pub(super) fn against_the_air(
    x: &SVector<f64, N>,
    p: &RocketParams,
    towards: (f64, f64),
    lean: f64,
) -> [f64; 4] {
    let (vn, ve, vd) = world_velocity(x);
    let air = [vn - p.wind_n, ve - p.wind_e, vd];
    if (air[0] * air[0] + air[1] * air[1] + air[2] * air[2]).sqrt() < 1.0 {
        return [x[S.q0], x[S.q1], x[S.q2], x[S.q3]];
    }
    match unit(air.map(|v| -v)).and_then(|against| leaned(against, towards, lean)) {
        Some(nose) => pointing(x, nose),
        None => [x[S.q0], x[S.q1], x[S.q2], x[S.q3]],
    }
}

/// The entry burn's target velocity: `speed` at `angle` below the horizon, along the
/// present velocity's heading (north if it has none).
pub(super) fn entry_velocity(x: &SVector<f64, N>, speed: f64, angle: f64) -> [f64; 3] {
    let (vn, ve, _) = world_velocity(x);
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
/// no faster than this many times the re-entry speed (1,200 m/s at the nominal 800 m/s:
/// the thesis's own re-entry speed) ...
///
/// At 1.25 a stage with 18 % more drag than the model was cut at the bound, 1,000 m/s,
/// and came down 855 m short; at 0.75 one with 12 % less drag was cut at 600 m/s and
/// came down 370 m long.
pub const CUT_OFF_FASTEST: f64 = 1.5;
/// ... and at this many times it whatever the prediction says.
pub const CUT_OFF_SLOWEST: f64 = 0.5;

/// How many times over the entry burn asks for the velocity across the track that the
/// predicted miss across needs: FLOP holds the thrust within a few mrad of its target,
/// and the correction is a few mrad of it. Measured before the descent steered by the
/// prediction, on a 50 km/h crosswind (miss 504 m asked once, 362 m three times, 221 m
/// ten times, 313 m thirty times, overshooting) and on 100 descents of the campaign
/// (median miss 266, 230, 192, 192 m). The integral ([`CROSS_INTEGRAL_TIME`]) now takes
/// off what the gain leaves; 20 and 40 times over, without it, left the rest point
/// further off across when the descent began (530 m and 515 m against 374 m).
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
    /// The velocity across the track (m/s, to the right of the heading) that would bring
    /// the rest point onto the pad asked once: the miss across over the shift per m/s.
    pub asked_across: f64,
}

/// The time (s) over which the entry burn's velocity across the track grows by what the
/// prediction asks for once (the integral of the corrector): asked [`CROSS_GAIN`] times
/// over alone, the velocity across held the rest point 110-250 m off in a 50 km/h
/// crosswind (FLOP holds the thrust a few mrad off its target), which the descent then
/// took off at the cost of the range (46 m off at touchdown). With 0.5 s both 50 km/h
/// crosswinds land 18-19 m off. Without the integral, 186 of the 200 descents land
/// within the limits (worst miss 320 m); with it 189. With 1 s, measured
/// before the landing burn's reach bound, the count was the same, and a 70 km/h
/// crosswind came down 165 m off instead of 71 m.
pub const CROSS_INTEGRAL_TIME: f64 = 0.5;

/// The entry burn's corrector across the track: the integral of the velocity across that
/// the predictions ask for.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct EntryCorrector {
    /// The velocity across the track added so far (m/s, to the right of the heading).
    integral: f64,
    /// The last period's time.
    last: Option<f64>,
}

impl EntryCorrector {
    /// The entry burn's aim at time `t` ([`aim_entry_burn`] with the integral so far),
    /// the integral then moved by what this period's prediction asks for.
    pub fn aim(
        &mut self,
        t: f64,
        p: &RocketParams,
        landing: &LandingTuning,
        x: &SVector<f64, N>,
        speed: f64,
        angle: f64,
    ) -> Option<EntryAim> {
        let aim = aim_entry_burn(p, landing, x, speed, angle, self.integral);
        if let (Some(aim), Some(last)) = (aim, self.last) {
            // Not while the velocity across is at its bound and the ask pushes it further
            // (the integral would wind up to the bound and be slow to come back).
            let most = 0.25 * speed;
            let asked = CROSS_GAIN * aim.asked_across + self.integral;
            let wound = asked.abs() >= most && asked.signum() == aim.asked_across.signum();
            if !wound {
                self.integral = (self.integral
                    + aim.asked_across * (t - last).max(0.0) / CROSS_INTEGRAL_TIME)
                    .clamp(-most, most);
            }
        }
        self.last = Some(t);
        aim
    }
}

/// The entry burn's aim at `x` on the descent's model `p` and the landing burn's
/// `landing` guidance, the burn steered towards `speed` at `angle` below the horizon
/// (see [`EntryAim`]). The velocity across the track still to be gained is the miss
/// across over the rest point's shift per m/s across (a second prediction with 1 m/s
/// added across), asked [`CROSS_GAIN`] times over, plus `integral` (m/s, the
/// corrector's, [`EntryCorrector`]), at most a quarter of `speed`. `None` when a
/// prediction fails, the stage does not fly horizontally or the velocity cannot move
/// the rest point.
pub(super) fn aim_entry_burn(
    p: &RocketParams,
    landing: &LandingTuning,
    x: &SVector<f64, N>,
    speed: f64,
    angle: f64,
    integral: f64,
) -> Option<EntryAim> {
    let (vn, ve, vd) = world_velocity(x);
    let h = vn.hypot(ve);
    if h < 1.0 {
        return None;
    }
    let along = [vn / h, ve / h];
    let across = [-along[1], along[0]];
    let rest = rest_point(p, landing, x)?;
    let shift = shift_per_drift(p, landing, x, rest, across)?;
    let miss_across = rest[0] * across[0] + rest[1] * across[1];
    let miss_along = rest[0] * along[0] + rest[1] * along[1];
    // At most a quarter of the re-entry speed across (14° off the nominal v_T): a
    // prediction whose rest point hardly moves across asks for no more.
    let most = 0.25 * speed;
    let asked_across = -miss_across / shift;
    let gain = (CROSS_GAIN * asked_across + integral).clamp(-most, most);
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
        asked_across,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rocket::landing::{self, Landing};
    use crate::rocket::pitched;

    /// The descent's model in a 50 km/h wind from the west, and the stage 100 km short
    /// of the pad at 40 km, flying north at 1,500 m/s and falling at 600 m/s, its
    /// engines forward.
    fn braking() -> (RocketParams, LandingTuning, SVector<f64, N>) {
        let mut burn = Landing::nominal();
        burn.wind = (0.0, 13.9);
        let mut p = landing::plant(&burn).params;
        (p.engines, p.fins) = (0.0, 1.0);
        let q = pitched(std::f64::consts::PI);
        let mut x = SVector::<f64, N>::zeros();
        (x[S.north], x[S.down]) = (-100e3, -40e3);
        (x[S.q0], x[S.q1], x[S.q2], x[S.q3]) = (q[0], q[1], q[2], q[3]);
        let (u, v, w) = rigid_body::to_body(q[0], q[1], q[2], q[3], 1500.0, 0.0, 600.0);
        (x[S.u], x[S.v], x[S.w], x[S.fuel]) = (u, v, w, 20e3);
        (p, burn.tuning, x)
    }

    #[test]
    fn the_corrector_integrates_what_is_asked_across_and_stops_at_its_bound() {
        let (p, landing, x) = braking();
        let (speed, angle) = (800.0, 60f64.to_radians());
        let mut corrector = EntryCorrector::default();
        // The first period has no time step: nothing is integrated.
        let first = corrector
            .aim(0.0, &p, &landing, &x, speed, angle)
            .expect("aims");
        assert_eq!(corrector.integral, 0.0);
        // The wind carries the rest point east: the burn asks to go west of the heading.
        assert!(first.asked_across < 0.0, "{first:?}");
        let second = corrector
            .aim(0.05, &p, &landing, &x, speed, angle)
            .expect("aims");
        let step = first.asked_across * 0.05 / CROSS_INTEGRAL_TIME;
        assert!(
            (corrector.integral - step).abs() < 1e-12,
            "{}",
            corrector.integral
        );
        // Held on the same state, the integral grows until the velocity across reaches
        // a quarter of the re-entry speed, and no further.
        for k in 2..2000 {
            corrector.aim(k as f64 * 0.05, &p, &landing, &x, speed, angle);
        }
        let most = 0.25 * speed;
        let total = CROSS_GAIN * second.asked_across + corrector.integral;
        assert!(
            total.abs() >= most && total.abs() <= most + step.abs() + 1e-9,
            "{total} against {most}"
        );
        let target = corrector
            .aim(100.0, &p, &landing, &x, speed, angle)
            .expect("aims")
            .target;
        assert!(target.iter().all(|c| c.is_finite()), "{target:?}");
    }
}
