//! The landing burn's guidance ([`super::landing`]): the horizontal acceleration its law
//! asks for, and the attitude that flies it. The entry burn's prediction
//! (`predictor.rs`) flies the same law.

use flop_runtime::SVector;

use super::landing::{base_altitude, hamilton, GuidanceLaw, LandingTuning};
use super::{pitched, N};
use crate::rigid_bodies::{rigid_body, Rocket};

/// The horizontal acceleration (north, east; m/s²) the landing guidance asks for with
/// the base `base` m over the pad, offset `offset` (north, east; m) from it, drifting
/// at `drift` (m/s) and falling at `fall` (m/s), as `tuning.law` says, bounded by what
/// the tilt it allows gives: (g + a_ref) tan θ, θ at most `max_tilt`, less in the last
/// metres (`upright_below`). The attitude ([`guided_attitude`]) and the entry burn's
/// predictor (`predictor.rs`) both fly it.
pub fn landing_acceleration(
    tuning: &LandingTuning,
    g: f64,
    base: f64,
    offset: (f64, f64),
    drift: (f64, f64),
    fall: f64,
) -> (f64, f64) {
    let ((pn, pe), (vn, ve)) = (offset, drift);
    let tau = tuning.guidance_time;
    let (an, ae) = match tuning.law {
        GuidanceLaw::Damped => {
            // The velocity the offset asks for, −p_h / τ, at most the approach speed.
            let (mut cn, mut ce) = (pn / tau, pe / tau);
            let asked = cn.hypot(ce);
            if asked > tuning.approach_speed {
                let cap = tuning.approach_speed / asked;
                (cn, ce) = (cn * cap, ce * cap);
            }
            (-(vn + cn) * 2.0 / tau, -(ve + ce) * 2.0 / tau)
        }
        GuidanceLaw::TimeToGo => {
            // The time the schedule takes to bring the fall to v_touch at a_ref; the
            // acceleration that brings the offset and the drift to zero together in
            // that time (zero-effort miss and velocity), −(4/t_go)(v_h + 1.5 p_h / t_go),
            // the offset's pull 1.5 p_h / t_go at most the approach speed. In the last
            // τ the offset is given up and only the drift is taken off (the pull fading
            // out over the τ before): a stage that lunges at the pad in the last seconds
            // touches down fast across.
            let t_go = (fall - tuning.touchdown_speed) / tuning.deceleration;
            // The pull fades out over the τ before the last τ.
            let pull = 1.5 * ((t_go - tau) / tau).clamp(0.0, 1.0) / t_go.max(tau);
            let (mut cn, mut ce) = (pull * pn, pull * pe);
            let asked = cn.hypot(ce);
            if asked > tuning.approach_speed {
                let cap = tuning.approach_speed / asked;
                (cn, ce) = (cn * cap, ce * cap);
            }
            let t_go = t_go.max(tau);
            (-(4.0 / t_go) * (vn + cn), -(4.0 / t_go) * (ve + ce))
        }
    };
    let wanted = an.hypot(ae);
    let fade = (base / tuning.upright_below).clamp(0.0, 1.0);
    // The thrust's vertical part carries the weight and the schedule's deceleration,
    // g + a_ref; a lean of θ gives (g + a_ref) tan θ across.
    // Below a right angle whatever the tuning (`Landing::check` refuses 60° or more).
    let most = (g + tuning.deceleration) * (tuning.max_tilt * fade).min(1.5).tan();
    if wanted > most {
        let cap = most / wanted;
        (an * cap, ae * cap)
    } else {
        (an, ae)
    }
}

/// The attitude the guidance asks for at `x`: upright, tilted so that the thrust's
/// horizontal part gives [`landing_acceleration`] (the pad at the origin) while its
/// vertical part carries g + a_ref. The tilt is a rotation of the upright attitude about
/// the horizontal axis across the wanted acceleration.
pub fn guided_attitude(plant: &Rocket, tuning: &LandingTuning, x: &SVector<f64, N>) -> [f64; 4] {
    let (vn, ve, vd) = rigid_body::to_world(x[3], x[4], x[5], x[6], x[7], x[8], x[9]);
    let g = plant.params.g0;
    let (an, ae) = landing_acceleration(
        tuning,
        g,
        base_altitude(plant, x),
        (x[0], x[1]),
        (vn, ve),
        vd,
    );
    let wanted = an.hypot(ae);
    let up = pitched(std::f64::consts::FRAC_PI_2);
    if wanted < 1e-12 {
        return up;
    }
    let tilt = (wanted / (g + tuning.deceleration)).atan();
    // The nose leans towards the acceleration: about the axis up × a = (ae, −an, 0)/|a|
    // in north-east-down, whose rotation takes up (0, 0, −1) towards (an, ae, 0).
    let (s, c) = (0.5 * tilt).sin_cos();
    let axis = (ae / wanted, -an / wanted);
    let lean = [c, axis.0 * s, axis.1 * s, 0.0];
    hamilton(lean, up)
}
