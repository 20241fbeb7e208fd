//! Angle states: states compared with their target modulo a turn.
//!
//! A state declared `theta: angle` ([`Plant::ANGLE_STATES`]) is one the plant's
//! equations are 2π-periodic in, measured as an encoder measures it. Everything that
//! compares such a state with its target goes through this module, so that they agree:
//! the laws' x − x_T, the simulator's running cost J, the NMPC baseline's prediction
//! cost and the campaigns' success tests.
//!
//! The convention: an angle state is moved to within half a turn of its target,
//! x̃_i = x_T,i + wrap(x_i − x_T,i), wrap into [−π, π), before anything is evaluated at
//! it. The dynamics do not see the difference (they are periodic in x_i); the error
//! x̃ − x_T is the shortest way round; and a penalty g(x) is evaluated on the turn
//! centred on the target, which is where a swing-up potential (thesis eq 95) is
//! defined.

use core::f64::consts::{PI, TAU};

use nalgebra::SVector;

#[allow(unused_imports)]
use crate::math::Real as _;
use crate::plant::Plant;

/// `angle` wrapped into [−π, π): the same angle modulo a turn. Non-finite input is
/// returned as it is (a NaN state is reported by whoever reads it).
#[inline]
pub fn wrap_angle(angle: f64) -> f64 {
    // The common case, an angle already within half a turn, costs two compares.
    if (-PI..PI).contains(&angle) {
        angle
    } else {
        wrap_far(angle)
    }
}

/// [`wrap_angle`] for an angle outside [−π, π).
#[cold]
#[inline(never)]
fn wrap_far(angle: f64) -> f64 {
    if !angle.is_finite() {
        return angle;
    }
    let wrapped = angle - TAU * ((angle + PI) / TAU).floor();
    // Rounding can land the result on the closed end (or a hair outside): fold it in.
    if wrapped >= PI {
        wrapped - TAU
    } else if wrapped < -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

/// `x` with each angle state (`angles[i]`) moved to within half a turn of `target`:
/// x̃_i = x_T,i + wrap(x_i − x_T,i). An angle already within half a turn, and every
/// other state, is returned bit for bit. With no angle states (a constant all-false
/// `angles`) this is the identity and compiles away; each angle costs two compares.
#[inline]
pub fn near_target<const N: usize>(
    x: &SVector<f64, N>,
    target: &SVector<f64, N>,
    angles: &[bool; N],
) -> SVector<f64, N> {
    let mut out = *x;
    for i in 0..N {
        if angles[i] {
            let error = x[i] - target[i];
            if !(-PI..PI).contains(&error) {
                out[i] = target[i] + wrap_far(error);
            }
        }
    }
    out
}

/// Whether every angle state of `x` is within half a turn of its target
/// (x_i − x_T,i ∈ [−π, π)), so that [`near_target`] would return `x` itself. Branch-free:
/// the compares are and-ed without early exits.
#[inline]
// `&` on the two compares, not `contains`' `&&`: no branch per angle.
#[allow(clippy::manual_range_contains)]
pub fn within_half_turn<const N: usize>(
    x: &SVector<f64, N>,
    target: &SVector<f64, N>,
    angles: &[bool; N],
) -> bool {
    (0..N).fold(true, |ok, i| {
        let error = x[i] - target[i];
        ok & (!angles[i] | ((error >= -PI) & (error < PI)))
    })
}

/// x − x_T with each angle state's difference wrapped into [−π, π).
#[inline]
pub fn state_error<const N: usize>(
    x: &SVector<f64, N>,
    target: &SVector<f64, N>,
    angles: &[bool; N],
) -> SVector<f64, N> {
    let mut e = x - target;
    for i in 0..N {
        if angles[i] {
            e[i] = wrap_angle(e[i]);
        }
    }
    e
}

/// [`near_target`] with the plant's own angle states.
#[inline]
pub fn plant_near_target<P: Plant<N, M>, const N: usize, const M: usize>(
    x: &SVector<f64, N>,
    target: &SVector<f64, N>,
) -> SVector<f64, N> {
    near_target(x, target, &P::ANGLE_STATES)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_keeps_the_angle_modulo_a_turn_and_lands_in_the_half_open_turn() {
        for k in -1000..=1000 {
            let a = f64::from(k) * 0.0137 * 97.0;
            let w = wrap_angle(a);
            assert!((-PI..PI).contains(&w), "{a} -> {w}");
            let turns = (a - w) / TAU;
            assert!((turns - turns.round()).abs() < 1e-9, "{a} -> {w}");
        }
        assert_eq!(wrap_angle(PI), -PI);
        assert_eq!(wrap_angle(-PI), -PI);
        assert_eq!(wrap_angle(0.5), 0.5);
        assert!((wrap_angle(2.0 * TAU + 0.25) - 0.25).abs() < 1e-15);
        assert!((wrap_angle(-3.0 * TAU - 0.25) + 0.25).abs() < 1e-14);
        assert!(wrap_angle(f64::NAN).is_nan());
        assert_eq!(wrap_angle(f64::INFINITY), f64::INFINITY);
        // Huge angles stay finite and in range (their fraction of a turn is lost to
        // rounding, as it is in the measurement).
        let w = wrap_angle(1e300);
        assert!((-PI..PI).contains(&w));
    }

    #[test]
    fn the_error_of_an_angle_is_the_short_way_round_and_other_states_are_untouched() {
        let angles = [false, true, false];
        let target = SVector::from([1.0, 0.5, 2.0]);
        let x = SVector::from([10.0, 0.5 + TAU + 0.1, -3.0]);
        let e = state_error(&x, &target, &angles);
        assert_eq!(e[0], 9.0);
        assert!((e[1] - 0.1).abs() < 1e-12);
        assert_eq!(e[2], -5.0);
        let near = near_target(&x, &target, &angles);
        assert!((near[1] - 0.6).abs() < 1e-12);
        assert_eq!((near[0], near[2]), (10.0, -3.0));
        assert_eq!(near_target(&x, &target, &[false; 3]), x);
        assert!(!within_half_turn(&x, &target, &angles));
        assert!(within_half_turn(&near, &target, &angles));
        assert!(within_half_turn(&x, &target, &[false; 3]));
    }
}
