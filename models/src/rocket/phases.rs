//! The whole descent's five phases ([`super::mission`]): their names, the engines lit
//! and the fins deployed in each, and the conditions on the state that end the flip,
//! the entry burn and the descent.

use flop_runtime::SVector;

use super::ignition::must_light;
use super::landing;
use super::N;
use super::S;
use crate::rigid_bodies::RocketParams;

/// The phases' names, in order: [`FLIP`], [`COAST`], [`ENTRY_BURN`], [`DESCENT`],
/// [`LANDING`] are their indices.
pub const PHASES: [&str; 5] = ["flip", "coast", "entry burn", "descent", "landing"];
/// The flip to the attitude of the entry (pitched 180°, the engines forward).
pub const FLIP: usize = 0;
/// The coast to the entry altitude, the engines off.
pub const COAST: usize = 1;
/// The entry burn, three engines braking to the re-entry speed.
pub const ENTRY_BURN: usize = 2;
/// The descent through the lower air, the grid fins steering.
pub const DESCENT: usize = 3;
/// The landing burn.
pub const LANDING: usize = 4;
/// The engines lit in each phase.
pub const PHASE_ENGINES: [f64; 5] = [0.0, 0.0, 3.0, 0.0, 1.0];
/// Whether the grid fins are deployed in each phase (1) or stowed (0).
pub const PHASE_FINS: [f64; 5] = [0.0, 1.0, 1.0, 1.0, 1.0];
/// The flip ends within this angle of its attitude (rad): 2°.
pub const FLIP_TOLERANCE: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// ... with every body rate below this (rad/s): 0.5°/s.
pub const SETTLED_RATE: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// The flip is over: within [`FLIP_TOLERANCE`] of its attitude, the rates settled.
pub(super) fn flipped(_t: f64, x: &SVector<f64, N>, p: &RocketParams) -> bool {
    let aligned = x[S.q0] * p.qt0 + x[S.q1] * p.qt1 + x[S.q2] * p.qt2 + x[S.q3] * p.qt3;
    let rate = (x[S.p] * x[S.p] + x[S.q] * x[S.q] + x[S.r] * x[S.r]).sqrt();
    1.0 - aligned * aligned <= (0.5 * FLIP_TOLERANCE).sin().powi(2) && rate <= SETTLED_RATE
}

/// The entry burn is over: the speed is down to |v_T|. (The burn steers along v_T − v,
/// but cannot reach v_T itself: the thrust brakes the fall's speed along with the
/// horizontal one, and only gravity adds to it.)
pub(super) fn braked(_t: f64, x: &SVector<f64, N>, p: &RocketParams) -> bool {
    let speed = (x[S.u] * x[S.u] + x[S.v] * x[S.v] + x[S.w] * x[S.w]).sqrt();
    speed <= p.vt_n.hypot(p.vt_e).hypot(p.vt_d)
}

/// The engine must light ([`super::ignition`]'s condition, at the base's height).
pub(super) fn ignition(_t: f64, x: &SVector<f64, N>, p: &RocketParams) -> bool {
    let speed2 = x[S.u] * x[S.u] + x[S.v] * x[S.v] + x[S.w] * x[S.w];
    must_light(p, landing::base_height(p, x), speed2, x[S.fuel])
}
