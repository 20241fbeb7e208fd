//! Eq 108-110, the input-penalty law (`docs/theory.md` §10): λ as in eq 84, then u
//! minimises Ψ(u) = ½(u − u_T)ᵀR(u − u_T) + g(u) − (Bᵀλ)ᵀu by the safeguarded Newton
//! descent of [`crate::input_solve`], warm-started from the last input.

use nalgebra::SVector;

use super::FlopController;
use crate::error::FlopError;
use crate::input_solve::minimise_input;
use crate::linalg;
use crate::plant::Plant;

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// The input-penalty law's input at `x` (finite, angle states near the target).
    pub(super) fn input_penalty_step(
        &mut self,
        x: &SVector<f64, N>,
    ) -> Result<SVector<f64, M>, FlopError> {
        let (b, lambda) = self.eq84_costate(x)?;
        let pull = b.transpose() * lambda;
        let start = if linalg::all_finite(&self.last_input) {
            self.last_input
        } else {
            self.point.u_target
        };
        let (u, report) = minimise_input(
            &self.plant,
            &self.cost.r,
            &self.point.u_target,
            &pull,
            start,
            &self.newton,
        );
        self.last_report = Some(report);
        u
    }
}
