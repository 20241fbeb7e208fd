//! The rocket's vertical landing of thesis chapter 5: a Falcon-9-class first stage in
//! 6 DOF with a unit quaternion and its burning propellant (eq 128-133).
//!
//! Table 6 is empty and every coefficient curve is lost, so every number is ours,
//! sourced from public figures of the Falcon 9 first stage and the Merlin 1D, slender-body
//! aerodynamics and the 1976 standard atmosphere, or marked assumed: the table is in
//! `docs/models/rocket.md`. Where the thesis's equations slip (gravity on the propellant's
//! mass alone, α = tan(w/u), no kinematic rows, a quaternion error that tells q from −q),
//! `docs/theory.md` §24 derives what we write.
//!
//! The plant is in [`crate::rigid_bodies`], one `plant!` invocation with the micro-robot's,
//! so that both share the rigid-body helpers.

mod air_data;
mod attitude;
pub mod baseline;
mod burn_aim;
pub mod campaign;
pub mod flight;
pub mod guidance;
mod ignition;
pub mod landing;
mod lean;
mod measured;
pub mod mission;
mod phases;
mod predictor;
mod steering;
mod targets;

pub use crate::rigid_bodies::{rigid_body, Rocket, RocketInputs, RocketParams, RocketStates};

use flop_runtime::SVector;

/// The stage's states by name, for `x[S.down]` rather than `x[2]`.
pub(crate) const S: RocketStates = Rocket::STATE;

/// States (14 declared and 3 actuator states).
pub const N: usize = 17;
/// Inputs: the throttle and the gimbal's two angles (commands), the cold-gas torques,
/// the grid fins' pitch and yaw deflections.
pub const M: usize = 8;

/// The velocity of a state in the world frame (north, east, down; m/s): its body-frame
/// velocity turned by its attitude.
pub(crate) fn world_velocity(x: &SVector<f64, N>) -> (f64, f64, f64) {
    rigid_body::to_world(x[S.q0], x[S.q1], x[S.q2], x[S.q3], x[S.u], x[S.v], x[S.w])
}

/// The unit quaternion (q0 the scalar part) of the attitude pitched `pitch` (rad) up from
/// north, level in roll: at π/2 the nose points up, the attitude of a vertical landing.
pub fn pitched(pitch: f64) -> [f64; 4] {
    let (s, c) = (0.5 * pitch).sin_cos();
    [c, 0.0, s, 0.0]
}
