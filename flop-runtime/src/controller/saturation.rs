//! Bringing an input that leaves its limits back into the box: per input (the clamp) or
//! as a whole (direction-preserving), and what was lost.
//!
//! The clamp cuts each input at its own limit, which changes the direction of the
//! feedback's push: when a stiff term (an obstacle's) asks for more than one actuator
//! can give, the share the others were to give stays and the clipped actuator's is
//! lost, so the push no longer points away from the obstacle. [`Saturation::Scale`]
//! shrinks the push u − u_T as a whole, u = u_T + s (u − u_T) with the largest s ≤ 1 that
//! keeps every input in its box: the direction the law chose is kept, its size is what
//! the weakest actuator allows (`docs/tuning.md`, "Limits").

use nalgebra::SVector;

/// How an input outside the limits is brought back ([`FlopController::set_saturation`]).
///
/// [`FlopController::set_saturation`]: super::FlopController::set_saturation
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Saturation {
    /// Each input clamped to its own limits (the default; what an actuator does).
    #[default]
    Clamp,
    /// The push u − u_T scaled as a whole until every input is within its limits,
    /// keeping its direction; the clamp where u_T itself is outside the box (no
    /// scaling can reach it).
    Scale,
}

/// Brings `u` into [`lower`, `upper`] as `mode` says, `target` the input the push is
/// measured from (u_T); with [`Saturation::Scale`], each group of inputs (`groups[i]`
/// names input i's) is scaled on its own. `u` is finite; the limits hold a finite
/// input each.
#[inline]
pub(super) fn saturate<const M: usize>(
    mode: Saturation,
    groups: &[u8; M],
    u: SVector<f64, M>,
    target: &SVector<f64, M>,
    lower: &SVector<f64, M>,
    upper: &SVector<f64, M>,
) -> SVector<f64, M> {
    // max then min, not `clamp`: the limits were checked when set, and this keeps the
    // step free of `clamp`'s panic path.
    let clamp = |u: SVector<f64, M>| u.zip_zip_map(lower, upper, |v, lo, hi| v.max(lo).min(hi));
    if mode == Saturation::Clamp || (0..M).all(|i| lower[i] <= u[i] && u[i] <= upper[i]) {
        return clamp(u);
    }
    // Per group, the largest s ≤ 1 that keeps its inputs in their boxes; a group whose
    // u_T is outside its box (no scaling reaches the box) is clamped (s = NaN marks it).
    let mut scales = [1.0f64; M];
    for i in 0..M {
        let g = groups[i] as usize % M;
        let (from, push) = (target[i], u[i] - target[i]);
        if !(lower[i] <= from && from <= upper[i]) {
            scales[g] = f64::NAN;
        } else if u[i] > upper[i] {
            scales[g] = scales[g].min((upper[i] - from) / push);
        } else if u[i] < lower[i] {
            scales[g] = scales[g].min((lower[i] - from) / push);
        }
    }
    let scaled = SVector::<f64, M>::from_fn(|i, _| {
        let s = scales[groups[i] as usize % M];
        if s.is_nan() {
            u[i]
        } else {
            target[i] + (u[i] - target[i]) * s
        }
    });
    // The clamp after the scaling clamps the groups marked, and takes off rounding's
    // last bit elsewhere.
    clamp(scaled)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scaled_push_keeps_its_direction_and_touches_the_box() {
        let (lo, hi) = (SVector::from([-1.0, -2.0]), SVector::from([1.0, 2.0]));
        let target = SVector::from([0.5, 0.0]);
        let u = SVector::from([3.5, 1.0]);
        let one = [0u8; 2];
        let scaled = saturate(Saturation::Scale, &one, u, &target, &lo, &hi);
        // Push (3, 1), scaled by 1/6 to reach the first input's limit.
        assert!((scaled - SVector::from([1.0, 1.0 / 6.0])).norm() < 1e-15);
        let clamped = saturate(Saturation::Clamp, &one, u, &target, &lo, &hi);
        assert_eq!(clamped, SVector::from([1.0, 1.0]));
        // Inside the box nothing moves; u_T outside it falls back to the clamp.
        let inside = SVector::from([0.2, -1.0]);
        assert_eq!(
            saturate(Saturation::Scale, &one, inside, &target, &lo, &hi),
            inside
        );
        let outside = SVector::from([5.0, 0.0]);
        assert_eq!(
            saturate(Saturation::Scale, &one, u, &outside, &lo, &hi),
            clamped
        );
        // Two groups: each scaled on its own, the second untouched inside its box.
        let apart = saturate(Saturation::Scale, &[0, 1], u, &target, &lo, &hi);
        assert_eq!(apart, SVector::from([1.0, 1.0]));
        let three = SVector::from([3.5, 1.0, 9.0]);
        let (lo3, hi3) = (
            SVector::from([-1.0, -2.0, -3.0]),
            SVector::from([1.0, 2.0, 3.0]),
        );
        let grouped = saturate(
            Saturation::Scale,
            &[0, 1, 0],
            three,
            &SVector::zeros(),
            &lo3,
            &hi3,
        );
        // Inputs 0 and 2 share a group: scaled by min(1/3.5, 3/9) = 1/3.5.
        let s = 1.0 / 3.5;
        assert!((grouped - SVector::from([3.5 * s, 1.0, 9.0 * s])).norm() < 1e-15);
    }
}
