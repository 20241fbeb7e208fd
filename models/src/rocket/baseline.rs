//! The baseline a rocket engineer would fly the landing burn with: a throttle law that
//! tracks the same velocity-altitude profile as FLOP's schedule, the same guidance lean
//! for the drift, and a quaternion-feedback PD attitude loop on the gimbal and the roll
//! thrusters (Wie, Space Vehicle Dynamics and Control, §7.3.1). Same limits, same
//! state, same 20 Hz.
//!
//! The throttle law: the profile v_ref(h_b) = √(v_touch² + 2 a_ref h_b) decelerates at
//! a_ref; the law asks for a = a_ref + k (v − v_ref) and gives m (g + a) along the axis,
//! divided by the sea-level thrust and the cosine of the tilt. It knows neither the drag
//! nor the back pressure: the feedback takes them up.
//!
//! A first law, the "hoverslam" a = (v² − v_touch²)/(2 h_b) recomputed every period,
//! braked hard at first (throttle 0.92), asked less and less, sat on the 57 % floor from
//! 70 m and stopped the stage 3 m above the pad, which then climbed away: a floor the
//! law cannot go under makes braking early unrecoverable.

use flop_runtime::{Controller, FlopError, SVector};

use super::guidance::guided_attitude;
use super::landing::{
    base_altitude, LandingError, LandingTuning, COLD_GAS_TORQUE, GIMBAL_LIMIT, MIN_THROTTLE,
};
use super::S;
use super::{M, N};
use crate::rigid_bodies::{rigid_body, Rocket};

/// The baseline's settings.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct Hoverslam {
    /// The attitude loop's natural frequency (rad/s).
    pub attitude_frequency: f64,
    /// Its damping ratio.
    pub attitude_damping: f64,
    /// The profile's speed at the pad (m/s).
    pub touchdown_speed: f64,
    /// The profile's deceleration a_ref (m/s²).
    pub deceleration: f64,
    /// The throttle law's gain k on the speed's error (1/s).
    pub speed_gain: f64,
}

impl Default for Hoverslam {
    /// 1.5 rad/s, ζ = 0.8; FLOP's schedule (1.5 m/s at the pad, 14 m/s²); k = 3 /s
    /// (k = 0.5 and 1 /s lagged the profile, stopped the stage above the pad on the
    /// throttle's floor and climbed away; 2-5 /s land).
    fn default() -> Self {
        Hoverslam {
            attitude_frequency: 1.5,
            attitude_damping: 0.8,
            touchdown_speed: 1.5,
            deceleration: 14.0,
            speed_gain: 3.0,
        }
    }
}

impl Hoverslam {
    /// Checks the settings: finite and > 0.
    pub fn check(&self) -> Result<(), LandingError> {
        for (key, v) in [
            ("attitude_frequency", self.attitude_frequency),
            ("attitude_damping", self.attitude_damping),
            ("touchdown_speed", self.touchdown_speed),
            ("deceleration", self.deceleration),
            ("speed_gain", self.speed_gain),
        ] {
            crate::checks::positive(key, v)?;
        }
        Ok(())
    }
}

/// The baseline flying a landing: a [`Controller`] of the rocket.
#[derive(Clone, Debug)]
pub struct HoverslamPilot {
    settings: Hoverslam,
    /// The controller's model of the stage (its nominal data).
    model: Rocket,
    /// The guidance's settings (FLOP's).
    guidance: LandingTuning,
}

impl HoverslamPilot {
    /// The baseline with `settings`, the stage's nominal `model` and FLOP's `guidance`.
    pub fn new(settings: Hoverslam, model: Rocket, guidance: LandingTuning) -> Self {
        HoverslamPilot {
            settings,
            model,
            guidance,
        }
    }
}

/// q⁻¹ ⊗ p for unit quaternions (scalar first).
fn relative(q: [f64; 4], p: [f64; 4]) -> [f64; 4] {
    let c = [q[0], -q[1], -q[2], -q[3]];
    [
        c[0] * p[0] - c[1] * p[1] - c[2] * p[2] - c[3] * p[3],
        c[0] * p[1] + c[1] * p[0] + c[2] * p[3] - c[3] * p[2],
        c[0] * p[2] - c[1] * p[3] + c[2] * p[0] + c[3] * p[1],
        c[0] * p[3] + c[1] * p[2] - c[2] * p[1] + c[3] * p[0],
    ]
}

impl Controller<N, M> for HoverslamPilot {
    type Error = LandingError;

    fn control(&mut self, _t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, LandingError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FlopError::NonFiniteState { index, value }.into());
        }
        let p = &self.model.params;
        let q = [x[S.q0], x[S.q1], x[S.q2], x[S.q3]];
        let (_, _, down_speed) =
            rigid_body::to_world(q[0], q[1], q[2], q[3], x[S.u], x[S.v], x[S.w]);
        let height = base_altitude(&self.model, x).max(0.0);
        let mass = p.m_dry + x[S.fuel];
        // The profile's speed here, and the deceleration that brings the stage onto it.
        let set = &self.settings;
        let profile = (set.touchdown_speed.powi(2) + 2.0 * set.deceleration * height).sqrt();
        let brake = set.deceleration + set.speed_gain * (down_speed - profile);
        let (_, _, up) = rigid_body::to_world(q[0], q[1], q[2], q[3], 1.0, 0.0, 0.0);
        let cos_tilt = (-up).max(0.5);
        let throttle = (mass * (p.g0 + brake) / (p.thrust_sl * cos_tilt)).clamp(MIN_THROTTLE, 1.0);
        // Quaternion feedback: the error's vector part (twice it is the rotation's axis
        // times its angle, for small angles), the short way round.
        let target = guided_attitude(&self.model, &self.guidance, x, (0.0, 0.0));
        let e = relative(target, q);
        let sign = if e[0] < 0.0 { -1.0 } else { 1.0 };
        let angle = [2.0 * sign * e[1], 2.0 * sign * e[2], 2.0 * sign * e[3]];
        let (w, z) = (
            self.settings.attitude_frequency,
            self.settings.attitude_damping,
        );
        let x_cg = rigid_body::centre_of_gravity(p.m_dry, p.x_dry, x[S.fuel], p.x_fuel);
        let i_t =
            p.i_dry_t + p.m_dry * (p.x_dry - x_cg).powi(2) + x[S.fuel] * (p.x_fuel - x_cg).powi(2);
        let i_x = p.i_dry_x + 0.5 * x[S.fuel] * (0.5 * p.diameter).powi(2);
        let rates = [x[S.p], x[S.q], x[S.r]];
        let wanted =
            |k: usize, inertia: f64| -inertia * (w * w * angle[k] + 2.0 * z * w * rates[k]);
        // The gimbal turns the thrust T at the arm a = x_e − x_cg: M_y = −a T sin δ_p,
        // M_z = a T sin δ_y (T the thrust at the throttle; sea level).
        let arm = p.x_engine - x_cg;
        let thrust = p.engines * x[S.throttle].max(MIN_THROTTLE) * p.thrust_sl;
        let lever = arm * thrust;
        let gimbal_p = (-wanted(1, i_t) / lever).clamp(-1.0, 1.0).asin();
        let gimbal_y = (wanted(2, i_t) / lever).clamp(-1.0, 1.0).asin();
        let roll = wanted(0, i_x);
        Ok(SVector::from([
            throttle,
            gimbal_p.clamp(-GIMBAL_LIMIT, GIMBAL_LIMIT),
            gimbal_y.clamp(-GIMBAL_LIMIT, GIMBAL_LIMIT),
            roll.clamp(-COLD_GAS_TORQUE, COLD_GAS_TORQUE),
            0.0,
            0.0,
            0.0,
            0.0,
        ]))
    }
}
