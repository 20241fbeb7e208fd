//! The linearisation of h(x)·u a law uses at one state (thesis eq 93, eq 149-150):
//! fixed at the target, constant, or re-made every step about the current state and
//! the last input.

use nalgebra::{SMatrix, SVector};

use super::FlopController;
use crate::linalg;
use crate::plant::{FusedEval, Plant};

/// How the input term h(x)·u enters the law's Jacobian (thesis eq 93).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InputLinearisation {
    /// h(x)·u ≈ B u + 𝒜 (x − x_T) about (x_T, u_T): Φ̃ = Φ + 𝒜 (the thesis's choice).
    #[default]
    AtTarget,
    /// h(x)·u ≈ B u: Φ̃ = Φ. Exact when h is constant.
    Constant,
    /// Re-linearised at every step about the current state x̄ and the last input ū
    /// (thesis eq 149-150): B̄ = h(x̄), Ā = ∂(h(x)ū)/∂x at (x̄, ū), Φ̃ = Φ + Ā.
    EveryStep,
}

/// The linearisation of h(x)·u the law uses at one state: ẋ ≈ d + B u, Φ̃ = Φ + A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalModel<const N: usize, const M: usize> {
    /// The input matrix B.
    pub b: SMatrix<f64, N, M>,
    /// The input Jacobian A = ∂(h(x)u)/∂x at the linearisation point.
    pub a: SMatrix<f64, N, N>,
    /// The input-free rate d = φ(x) + A (x − x̄) + C, x̄ the linearisation point.
    pub d: SVector<f64, N>,
}

/// One step's evaluation of the plant with its linearisation: what every law reads.
#[derive(Clone, Copy, Debug)]
pub(super) struct Linearised<const N: usize, const M: usize> {
    /// φ, Φ, h and γ at the state (Φ̃ in `phi_jacobian` when re-linearised).
    pub eval: FusedEval<N, M>,
    /// Φ̃ = Φ + A.
    pub phi: SMatrix<f64, N, N>,
    /// The B in use.
    pub b: SMatrix<f64, N, M>,
}

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// The plant at `x` with the linearisation the law uses: Φ̃ and B from one
    /// generated body when re-linearising (with ∂(h ū)/∂x), else the fused evaluation
    /// with the 𝒜 and B of the target.
    pub(super) fn linearised(&self, x: &SVector<f64, N>) -> Linearised<N, M> {
        match self.linearisation {
            InputLinearisation::EveryStep => {
                let eval = self
                    .plant
                    .fused_relinearised(x, &self.relinearisation_input());
                Linearised {
                    eval,
                    phi: eval.phi_jacobian,
                    b: eval.input_matrix,
                }
            }
            _ => {
                let eval = self.plant.fused(x);
                Linearised {
                    eval,
                    phi: eval.phi_jacobian + self.point.input_jacobian,
                    b: self.point.b,
                }
            }
        }
    }

    /// ū of [`InputLinearisation::EveryStep`]: the last input, or u_T before the first
    /// (or after a non-finite one).
    pub(super) fn relinearisation_input(&self) -> SVector<f64, M> {
        if linalg::all_finite(&self.last_input) {
            self.last_input
        } else {
            self.point.u_target
        }
    }

    /// d = φ(x) + A (x − x̄) + C, the input-free rate of the linearised model (x̄ = x when
    /// re-linearising, so the A term vanishes). Only the S-weighted law needs it.
    pub(super) fn input_free_rate(
        &self,
        x: &SVector<f64, N>,
        drift: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        match self.linearisation {
            InputLinearisation::EveryStep => drift + self.plant.offset(),
            _ => drift + self.point.input_jacobian * x + self.point.offset,
        }
    }

    /// The linearisation the law uses at `x` (B, A and d of [`LocalModel`]): fixed at
    /// the target, or re-made from the current state and the last input; at `x` with its
    /// angle states within half a turn of the target, as the law evaluates it.
    pub fn local_model(&self, x: &SVector<f64, N>) -> LocalModel<N, M> {
        let x = &crate::angles::near_target(x, &self.cost.target, &P::ANGLE_STATES);
        let drift = self.plant.drift(x);
        let (b, a) = match self.linearisation {
            InputLinearisation::EveryStep => (
                self.plant.input_matrix(x),
                self.plant.input_jacobian(x, &self.relinearisation_input()),
            ),
            _ => (self.point.b, self.point.input_jacobian),
        };
        LocalModel {
            b,
            a,
            d: self.input_free_rate(x, &drift),
        }
    }
}
