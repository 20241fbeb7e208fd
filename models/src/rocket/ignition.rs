//! When the landing burn lights: the one condition that the mission's switch
//! ([`super::mission`]) and the entry burn's prediction (`predictor.rs`) both read.

use crate::rigid_bodies::{rigid_body, RocketParams};

/// The landing burn lights no higher than where the schedule's speed is this many
/// times the terminal speed at sea level (the mission's ignition switch): 1.26, with
/// the fins' drag in the terminal speed (2.4 km); 1.5 lit at 3.9 km and ran the tanks
/// dry.
pub const IGNITION_CEILING: f64 = 1.26;

/// The stage's drag area C_A S falling engines first (m²): the base's, with the grid
/// fins' lattices if they are deployed.
pub(super) fn drag_area(p: &RocketParams) -> f64 {
    let area = 0.25 * std::f64::consts::PI * p.diameter * p.diameter;
    p.c_axial_base * area + 4.0 * p.fins * p.fin_area * p.fin_axial
}

/// Gravity (m/s²) at `altitude` over the model `p`'s surface, falling as (R/(R+h))²: the
/// point mass's of the predictions and the drag ratio's.
pub(super) fn gravity(p: &RocketParams, altitude: f64) -> f64 {
    p.g0 * (p.r_earth / (p.r_earth + altitude)).powi(2)
}

/// The speed at which the landing burn lights at its highest, with propellant `fuel`:
/// [`IGNITION_CEILING`] times the terminal speed at sea level, engines first, with the
/// grid fins' drag if they are deployed.
pub(super) fn ignition_speed(p: &RocketParams, fuel: f64) -> f64 {
    let (rho0, _) = rigid_body::atmosphere(0.0);
    IGNITION_CEILING * (2.0 * (p.m_dry + fuel) * p.g0 / (rho0 * drag_area(p))).sqrt()
}

/// Whether the landing burn must light, the engines' base `height` m over the pad, the
/// speed's square `speed2`, `fuel` kg aboard: the stage falls at least at the landing
/// schedule's speed √(v_touch² + 2 a_ref h), below the height where that speed is
/// [`IGNITION_CEILING`] times the stage's terminal speed at sea level (engines first,
/// drag equal to weight). Above it the air still brakes a fast stage towards its
/// terminal speed, which the schedule, a constant deceleration from the engine alone,
/// does not count on: a stage falling at 800 m/s at 22 km met the schedule there and
/// lit with more speed than one engine and its propellant could take off.
pub(super) fn must_light(p: &RocketParams, height: f64, speed2: f64, fuel: f64) -> bool {
    let floor = p.vt_d * p.vt_d;
    let a_ref = p.a_ref.max(1e-9);
    let ceiling = (ignition_speed(p, fuel).powi(2) - floor) / (2.0 * a_ref);
    let height = height.max(0.0);
    height <= ceiling && speed2 >= floor + 2.0 * a_ref * height
}
