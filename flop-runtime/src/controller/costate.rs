//! The costate solve, once: the plant's planned elimination (no pivoting, planned at
//! compile time for its sparsity) when its pivots are sound and what is formed from it
//! is finite, else the pivoted solve, which also gives the verdict: a non-finite model
//! (naming the entry), a singular system, or an overflow.

use nalgebra::{SMatrix, SVector};

use super::linearisation::Linearised;
use super::FlopController;
use crate::error::FlopError;
use crate::linalg;
use crate::plant::{Pivots, Plant};

/// Φ̃ᵀ + G counts as singular when its smallest |pivot| is below this fraction of its
/// terms' size, max(max|Φ̃_ij|, max|G_ij|): the sum has then cancelled to rounding noise.
pub const SINGULAR_PIVOT_RATIO: f64 = 1e-12;

/// The structured solve (no pivoting) is trusted when its smallest |pivot| is at least
/// this fraction of the terms' size; below, the pivoted solve redoes the step. Without
/// pivoting the error grows with max|M| / min|pivot|: 1e-6 keeps it near 1e-10 where
/// the pivoted solve reaches 1e-16 (`tests/tests/structured_solve.rs` measures both).
pub const STRUCTURED_PIVOT_RATIO: f64 = 1e-6;

/// The one trust rule of the planned eliminations: `planned` (λ and its pivots, `None`
/// where no plan applies) is used when its pivots are not small against the terms and
/// `reach(λ)`, what the caller forms from λ, is `finite`; otherwise `pivoted()` redoes
/// the step. A non-finite λ entry leaves every sum it enters non-finite, so testing
/// what is formed from λ covers the entries of λ that matter.
#[inline(always)]
pub(super) fn guarded<T, const N: usize>(
    planned: Option<(SVector<f64, N>, Pivots)>,
    reach: impl FnOnce(&SVector<f64, N>) -> T,
    finite: impl FnOnce(&T) -> bool,
    pivoted: impl FnOnce() -> Result<T, FlopError>,
) -> Result<T, FlopError> {
    if let Some((lambda, pivots)) = planned {
        let out = reach(&lambda);
        if pivots.exceed(STRUCTURED_PIVOT_RATIO) && finite(&out) {
            return Ok(out);
        }
    }
    pivoted()
}

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// λ of (Φ̃ᵀ + G) λ = rhs (eq 84 and eq 108-110).
    #[inline]
    pub(super) fn shifted_costate(
        &self,
        lin: &Linearised<N, M>,
        rhs: SVector<f64, N>,
    ) -> Result<SVector<f64, N>, FlopError> {
        let planned = self.planned_shifted(&lin.phi, &rhs);
        guarded(
            planned,
            |l| *l,
            linalg::all_finite,
            || self.pivoted(lin.phi.transpose() + self.tuning.g, rhs, lin),
        )
    }

    /// The plant's planned elimination of (Φ̃ᵀ + g I) λ = rhs, when G = g I and the
    /// plant has one.
    #[inline]
    pub(super) fn planned_shifted(
        &self,
        phi: &SMatrix<f64, N, N>,
        rhs: &SVector<f64, N>,
    ) -> Option<(SVector<f64, N>, Pivots)> {
        match self.tuning.g_shift {
            Some(shift) if P::STRUCTURED_SOLVE => {
                Some(self.plant.solve_shifted_transpose(phi, shift, rhs))
            }
            _ => None,
        }
    }

    /// λ of the S-weighted law's system M λ = rhs (eq 97), M assembled by the caller;
    /// the plant's plan applies when G is a scalar shift (the pattern it was planned
    /// for).
    #[inline]
    pub(super) fn weighted_costate(
        &self,
        system: SMatrix<f64, N, N>,
        rhs: SVector<f64, N>,
        lin: &Linearised<N, M>,
    ) -> Result<SVector<f64, N>, FlopError> {
        let planned = (P::STRUCTURED_SOLVE && self.tuning.g_shift.is_some())
            .then(|| self.plant.solve_weighted_system(&system, &rhs));
        guarded(
            planned,
            |l| *l,
            linalg::all_finite,
            || self.pivoted(system, rhs, lin),
        )
    }

    /// The pivoted solve of `system` λ = `rhs`, and the verdict when it fails: a
    /// non-finite entry of the plant's model at this state (named), a singular system
    /// (its pivot ratio against the size of Φ̃ and G), or an overflow.
    #[cold]
    #[inline(never)]
    pub(super) fn pivoted(
        &self,
        system: SMatrix<f64, N, N>,
        rhs: SVector<f64, N>,
        lin: &Linearised<N, M>,
    ) -> Result<SVector<f64, N>, FlopError> {
        let (lambda, min_pivot) = linalg::solve(system, rhs);
        let scale = lin.phi.amax().max(self.tuning.g.amax());
        let pivot_ratio = if scale > 0.0 { min_pivot / scale } else { 0.0 };
        if pivot_ratio > SINGULAR_PIVOT_RATIO && linalg::all_finite(&lambda) {
            return Ok(lambda);
        }
        self.check_model(lin)?;
        if !(pivot_ratio > SINGULAR_PIVOT_RATIO) {
            return Err(FlopError::SingularSystem { pivot_ratio });
        }
        Err(FlopError::NonFiniteOutput)
    }

    /// `NonFiniteModel` for the first non-finite entry the law reads: of Φ̃ = ∂f/∂x,
    /// of B, of γ = ∂g/∂x, and, for the S-weighted law, of φ.
    #[cold]
    pub(super) fn check_model(&self, lin: &Linearised<N, M>) -> Result<(), FlopError> {
        let states = &P::STATE_NAMES;
        let inputs = &P::INPUT_NAMES;
        let bad = |quantity, row, column, value: f64| {
            Err(FlopError::NonFiniteModel {
                quantity,
                row,
                column,
                value,
            })
        };
        for i in 0..N {
            for k in 0..N {
                if !lin.phi[(i, k)].is_finite() {
                    return bad("the Jacobian ∂f/∂x", states[i], states[k], lin.phi[(i, k)]);
                }
            }
            for (j, input) in inputs.iter().enumerate() {
                if !lin.b[(i, j)].is_finite() {
                    return bad("the input matrix h(x)", states[i], input, lin.b[(i, j)]);
                }
            }
            if !lin.eval.penalty_gradient[i].is_finite() {
                return bad(
                    "the penalty gradient ∂g/∂x",
                    "g",
                    states[i],
                    lin.eval.penalty_gradient[i],
                );
            }
            if matches!(self.point.law, super::Law::Weighted(_)) && !lin.eval.drift[i].is_finite() {
                return bad("the drift φ(x)", states[i], "", lin.eval.drift[i]);
            }
        }
        Ok(())
    }

    /// Q (x − x_T) + γ(x), with `x` already within half a turn of the target in its
    /// angle states.
    #[inline]
    pub(super) fn rhs(
        &self,
        x: &SVector<f64, N>,
        penalty_gradient: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let error = x - self.cost.target;
        let weighted = match &self.tuning.q_diagonal {
            Some(q) => q.component_mul(&error),
            None => self.cost.q * error,
        };
        weighted + penalty_gradient
    }
}
