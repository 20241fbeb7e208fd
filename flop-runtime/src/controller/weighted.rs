//! Eq 97, the S-weighted law (`docs/theory.md` §8): with R₁ = R + BᵀSB,
//! T = I − S B R₁⁻¹ Bᵀ, W = S (I − B R₁⁻¹ Bᵀ S) and z = d + B u_T − ẋ_T (the rate
//! error at u = u_T; ẋ_T = 0 for a fixed target),
//! [Φ̃ᵀ T + G] λ = Q (x − x_T) + γ(x) + Φ̃ᵀ W z,  u = u_T + R₁⁻¹Bᵀ (λ − S z).

use nalgebra::{SMatrix, SVector};

use super::linearisation::{InputLinearisation, Linearised};
use super::FlopController;
use crate::error::FlopError;
use crate::linalg;
use crate::plant::Plant;

/// The matrices of the S-weighted law for one B, with R₁ = R + BᵀSB.
#[derive(Clone, Copy, Debug)]
pub(super) struct STerms<const N: usize, const M: usize> {
    /// T = I − S B R₁⁻¹ Bᵀ.
    t: SMatrix<f64, N, N>,
    /// W = S (I − B R₁⁻¹ Bᵀ S).
    w: SMatrix<f64, N, N>,
    /// R₁⁻¹ Bᵀ.
    r1_inv_bt: SMatrix<f64, M, N>,
}

impl<const N: usize, const M: usize> STerms<N, M> {
    /// On the stack, so that re-linearising every step allocates nothing. R₁ is
    /// positive definite (R ≻ 0, S ⪰ 0).
    pub(super) fn new(
        b: &SMatrix<f64, N, M>,
        s: &SMatrix<f64, N, N>,
        r: &SMatrix<f64, M, M>,
    ) -> Result<Self, FlopError> {
        let r1 = r + b.transpose() * s * b;
        let bt = b.transpose();
        let mut r1_inv_bt = SMatrix::<f64, M, N>::zeros();
        for j in 0..N {
            let col = linalg::cholesky_solve(&r1, &bt.column(j).into_owned())
                .ok_or(FlopError::NotPositiveDefinite)?;
            r1_inv_bt.set_column(j, &col);
        }
        Ok(Self {
            t: SMatrix::identity() - s * b * r1_inv_bt,
            w: s * (SMatrix::identity() - b * r1_inv_bt * s),
            r1_inv_bt,
        })
    }
}

/// One step of the S-weighted law at a state: its costate, and what u is formed from.
pub(super) struct WeightedCostate<const N: usize, const M: usize> {
    /// λ.
    pub lambda: SVector<f64, N>,
    /// R₁⁻¹ Bᵀ for the B in use.
    r1_inv_bt: SMatrix<f64, M, N>,
    /// S z.
    s_z: SVector<f64, N>,
}

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// The S-weighted law's costate at `x` (finite, angle states near the target).
    pub(super) fn weighted_costate_at(
        &self,
        x: &SVector<f64, N>,
        fixed: &STerms<N, M>,
    ) -> Result<WeightedCostate<N, M>, FlopError> {
        let lin: Linearised<N, M> = self.linearised(x);
        let per_step;
        let terms = match self.linearisation {
            InputLinearisation::EveryStep => {
                per_step = STerms::new(&lin.b, &self.cost.s, &self.cost.r)?;
                &per_step
            }
            _ => fixed,
        };
        let z = self.input_free_rate(x, &lin.eval.drift) + lin.b * self.point.u_target
            - self.point.target_rate;
        let system = lin.phi.transpose() * terms.t + self.tuning.g;
        let rhs = self.rhs(x, &lin.eval.penalty_gradient) + lin.phi.transpose() * (terms.w * z);
        let lambda = self.weighted_costate(system, rhs, &lin)?;
        Ok(WeightedCostate {
            lambda,
            r1_inv_bt: terms.r1_inv_bt,
            s_z: self.cost.s * z,
        })
    }

    /// Eq 97's input at `x`: u = u_T + R₁⁻¹Bᵀ (λ − S z), `fixed` the law's matrices
    /// for the B at the target.
    pub(super) fn weighted_step(
        &self,
        x: &SVector<f64, N>,
        fixed: &STerms<N, M>,
    ) -> Result<SVector<f64, M>, FlopError> {
        let step = self.weighted_costate_at(x, fixed)?;
        Ok(self.point.u_target + step.r1_inv_bt * (step.lambda - step.s_z))
    }
}
