//! Eq 84: u = u_T + R⁻¹Bᵀλ, (Φ̃ᵀ + G) λ = Q (x − x_T) + γ(x).
//!
//! Two forms: the hot path, for a fixed B with 𝒜 = 0 (so Φ̃ = Φ), inlined into the
//! caller's loop; and the general form, for 𝒜 ≠ 0 or a law re-linearised every step.

use nalgebra::{SMatrix, SVector};

use super::costate::guarded;
use super::linearisation::{InputLinearisation, Linearised};
use super::{non_finite_state, FlopController};
use crate::angles;
use crate::error::FlopError;
use crate::linalg;
use crate::plant::Plant;

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// Eq 84 with a fixed B and 𝒜 = 0: the fused evaluation, the plant's planned
    /// elimination, u formed from the λ entries that reach it, nothing else. Kept apart
    /// from the other laws so that it inlines into the caller's loop. A state whose
    /// angles are within half a turn of their target (the common case: two compares
    /// per angle) is evaluated where it is; another is moved there first, out of line.
    #[inline]
    pub(super) fn plain_fixed_step(
        &mut self,
        x: &SVector<f64, N>,
    ) -> Result<SVector<f64, M>, FlopError> {
        if !linalg::all_finite(x) {
            return Err(non_finite_state(x));
        }
        if !angles::within_half_turn(x, &self.cost.target, &P::ANGLE_STATES) {
            return self.plain_fixed_step_turned(x);
        }
        self.plain_fixed_step_at(x)
    }

    /// [`Self::plain_fixed_step`] for a state with an angle more than half a turn from
    /// its target.
    #[cold]
    #[inline(never)]
    fn plain_fixed_step_turned(
        &mut self,
        x: &SVector<f64, N>,
    ) -> Result<SVector<f64, M>, FlopError> {
        let near = angles::near_target(x, &self.cost.target, &P::ANGLE_STATES);
        self.plain_fixed_step_at(&near)
    }

    /// The hot path at a finite `x` whose angles are near the target.
    #[inline(always)]
    fn plain_fixed_step_at(&mut self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        let planned = match (self.tuning.g_shift, P::STRUCTURED_SOLVE) {
            (Some(_), true) => {
                let eval = self.plant.fused(x);
                let rhs = self.rhs(x, &eval.penalty_gradient);
                self.planned_shifted(&eval.phi_jacobian, &rhs)
            }
            _ => None,
        };
        // One finiteness test covers λ and u: u is formed from the entries of λ that
        // reach it, and a non-finite term (±inf, or NaN, times any finite gain, 0
        // included) leaves every sum it enters non-finite. The entries that cannot
        // reach u are dead code here.
        let u = guarded(
            planned,
            |lambda| self.input_from_costate(lambda),
            linalg::all_finite,
            || self.pivoted_fixed_step(x),
        )?;
        Ok(self.keep(u))
    }

    /// The hot path's fallback, by the pivoted solve from a fresh evaluation at the
    /// measured `x` (its angle states moved near the target again here). Out of line on
    /// purpose: the planned path then keeps nothing alive for it (the fused evaluation
    /// is recomputed here, on the rare step whose planned elimination was refused),
    /// which spared that path its spills to the stack.
    #[inline(never)]
    fn pivoted_fixed_step(&self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        let x = &angles::near_target(x, &self.cost.target, &P::ANGLE_STATES);
        let lin = self.linearised(x);
        let rhs = self.rhs(x, &lin.eval.penalty_gradient);
        let lambda = self.pivoted(lin.phi.transpose() + self.tuning.g, rhs, &lin)?;
        let u = self.input_from_costate(&lambda);
        if linalg::all_finite(&u) {
            Ok(u)
        } else {
            Err(FlopError::NonFiniteOutput)
        }
    }

    /// u_T + R⁻¹Bᵀλ over the costate entries that can reach the input
    /// ([`Plant::INPUT_ROWS`]): the others multiply zero columns of R⁻¹Bᵀ.
    #[inline]
    fn input_from_costate(&self, lambda: &SVector<f64, N>) -> SVector<f64, M> {
        let mut u = self.point.u_target;
        for i in 0..N {
            if P::INPUT_ROWS[i] {
                u += self.point.gain.column(i) * lambda[i];
            }
        }
        u
    }

    /// Eq 84 in general: 𝒜 ≠ 0, or B and Ā re-made at `x` from the last input. `x` is
    /// finite and within half a turn of the target in its angle states.
    pub(super) fn plain_step(&self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        let (b, lambda) = self.eq84_costate(x)?;
        Ok(match self.linearisation {
            InputLinearisation::EveryStep => {
                self.point.u_target + self.tuning.r_inv * (b.transpose() * lambda)
            }
            _ => self.point.u_target + self.point.gain * lambda,
        })
    }

    /// λ of eq 84 at `x` (eq 108-110's too), with the B it used. (Only B leaves: the
    /// whole evaluation would be moved by `memcpy`, which a freestanding build must not
    /// import.)
    pub(super) fn eq84_costate(
        &self,
        x: &SVector<f64, N>,
    ) -> Result<(SMatrix<f64, N, M>, SVector<f64, N>), FlopError> {
        let lin: Linearised<N, M> = self.linearised(x);
        let rhs = self.rhs(x, &lin.eval.penalty_gradient);
        let lambda = self.shifted_costate(&lin, rhs)?;
        Ok((lin.b, lambda))
    }
}
