//! The landing burn's guidance ([`super::landing`]): the horizontal acceleration its law
//! asks for, and the attitude that flies it. The entry burn's prediction
//! (`predictor.rs`) flies the same law.

use flop_runtime::SVector;

use super::ignition::drag_area;
use super::landing::{base_altitude, hamilton, GuidanceLaw, LandingTuning};
use super::{pitched, N};
use super::{world_velocity, S};
use crate::rigid_bodies::{rigid_body, Rocket, RocketParams};

/// What the landing guidance's law reads of the stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BurnState {
    /// The engines' base over the pad (m).
    pub base: f64,
    /// The offset from the point aimed at (north, east; m).
    pub offset: (f64, f64),
    /// The drift (north, east; m/s).
    pub drift: (f64, f64),
    /// The fall (m/s, down).
    pub fall: f64,
    /// The engine's largest thrust per unit mass (m/s²; [`thrust_acceleration`],
    /// `f64::INFINITY` for no bound).
    pub thrust: f64,
    /// The air's upward force per unit mass (m/s²).
    pub air_up: f64,
}

/// The horizontal acceleration (north, east; m/s²) the landing guidance asks for of the
/// stage in `state` (its base `base` m over the pad, `offset` from the point aimed at,
/// drifting at `drift` and falling at `fall`), as `tuning.law` says, bounded by what
/// the tilt it allows gives: (g + a_ref) tan θ, θ at most `max_tilt`, less in the last
/// metres (`upright_below`), and no more than leaves the engine's largest thrust per
/// unit mass `thrust`, with the air's upward force per unit mass `air_up`, the vertical
/// g + a_ref: cos θ ≥ (g + a_ref − air_up) / thrust. The attitude ([`guided_attitude`])
/// and the predictions (`predictor.rs`) both fly it.
pub fn landing_acceleration(tuning: &LandingTuning, g: f64, state: &BurnState) -> (f64, f64) {
    let BurnState {
        base,
        offset,
        drift,
        fall,
        thrust,
        air_up,
    } = *state;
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
            // the offset's pull 1.5 p_h / t_go at most the approach speed, and at most
            // (g + a_ref) tan θ_max (t_go − τ): with the approach speed at 60 m/s (the
            // whole descent's) and no such bound, 76 of 200 descents whose entry burn
            // was not aimed chased a pad 0.5-3 km off, stopped above the ground on the
            // throttle's floor, climbed away and ran dry; with it all 200 come down
            // softly (measured before the tilt's thrust bound below: with half the
            // bound one did not, with 1.5 times 34 did not). In the last
            // τ the offset is given up and only the drift is taken off (the pull fading
            // out over the τ before): a stage that lunges at the pad in the last seconds
            // touches down fast across.
            let t_go = (fall - tuning.touchdown_speed) / tuning.deceleration;
            // The pull fades out over the τ before the last τ.
            let pull = 1.5 * ((t_go - tau) / tau).clamp(0.0, 1.0) / t_go.max(tau);
            let (mut cn, mut ce) = (pull * pn, pull * pe);
            let asked = cn.hypot(ce);
            // ... and at most the drift the largest lean can take off in the time before
            // the last τ, so that a stage lit far from the pad does not lunge at it.
            let reach =
                (g + tuning.deceleration) * tuning.max_tilt.min(1.5).tan() * (t_go - tau).max(0.0);
            let most = tuning.approach_speed.min(reach);
            if asked > most {
                let cap = most / asked;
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
    // A tilt that leaves the thrust's vertical part (with the air's) short of g + a_ref
    // falls behind the schedule: re-entering at 1,200 m/s, a stage still carrying 8 t
    // leaned 25° at full throttle to take off its drift and touched down at 6.5 m/s; with
    // the bound, at 2.3 m/s. Without the air's part the bound took all the tilt from a
    // heavy stage at the ignition (the campaign: 159 of 200 within the limits, not 184).
    let affordable = ((g + tuning.deceleration - air_up.max(0.0)) / thrust)
        .clamp(0.0, 1.0)
        .acos();
    let most = (g + tuning.deceleration) * (tuning.max_tilt * fade).min(affordable).min(1.5).tan();
    if wanted > most {
        let cap = most / wanted;
        (an * cap, ae * cap)
    } else {
        (an, ae)
    }
}

/// The largest thrust per unit mass (m/s²) of `engines` engines of the stage `p` at
/// `altitude` with `fuel` kg aboard: the thrust between its vacuum and sea-level values
/// with the back pressure, at full throttle.
pub fn thrust_acceleration(p: &RocketParams, engines: f64, altitude: f64, fuel: f64) -> f64 {
    let (_, p_ratio) = rigid_body::atmosphere(altitude);
    let per_engine = p.thrust_vac - (p.thrust_vac - p.thrust_sl) * p_ratio;
    engines * per_engine / (p.m_dry + fuel.max(0.0))
}

/// The attitude the guidance asks for at `x`: upright, tilted so that the thrust's
/// horizontal part gives [`landing_acceleration`] towards the aim point `aim` (north,
/// east; m from the pad at the origin: `(0.0, 0.0)` aims at the pad, and the whole
/// descent moves it by prediction, `burn_aim.rs`) while its vertical part carries
/// g + a_ref. The tilt is a rotation of the upright attitude about
/// the horizontal axis across the wanted acceleration.
pub fn guided_attitude(
    plant: &Rocket,
    tuning: &LandingTuning,
    x: &SVector<f64, N>,
    aim: (f64, f64),
) -> [f64; 4] {
    let (vn, ve, vd) = world_velocity(x);
    let g = plant.params.g0;
    let p = &plant.params;
    let thrust = thrust_acceleration(p, p.engines, -x[S.down], x[S.fuel]);
    // The air's upward force per unit mass on the stage falling in line with it.
    let (rho, _) = rigid_body::atmosphere(-x[S.down]);
    let air = ((vn - p.wind_n).powi(2) + (ve - p.wind_e).powi(2) + vd * vd).sqrt();
    let air_up = 0.5 * rho * drag_area(p) * air * vd / (p.m_dry + x[S.fuel].max(0.0));
    let state = BurnState {
        base: base_altitude(plant, x),
        offset: (x[S.north] - aim.0, x[S.east] - aim.1),
        drift: (vn, ve),
        fall: vd,
        thrust,
        air_up,
    };
    let (an, ae) = landing_acceleration(tuning, g, &state);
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
