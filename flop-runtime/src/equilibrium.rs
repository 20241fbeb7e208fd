//! The input that holds a target: u_T = −B⁺(φ(x_T) + C) for an equilibrium target,
//! and the feed-forward u_ff = B⁺(ẋ_T − φ(x_T) − C) for a reference that moves
//! (`docs/theory.md` §16), with B = h(x_T). The controllers, LQR and the NMPC baseline
//! all take u_T from here.

use nalgebra::{SMatrix, SVector};

use crate::error::FlopError;
use crate::linalg;
use crate::plant::Plant;

/// Singular values of B below this fraction of the largest count as zero in B⁺.
const RANK_TOLERANCE: f64 = 1e-12;

/// A target is an equilibrium when the part of φ(x_T) + C no input cancels is below
/// this fraction of 1 + |φ(x_T) + C|.
const EQUILIBRIUM_TOLERANCE: f64 = 1e-9;

/// The input a target asks for, and what it leaves over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetInput<const N: usize, const M: usize> {
    /// The input: u_T for an equilibrium, u_ff for a moving reference.
    pub input: SVector<f64, M>,
    /// B = h(x_T).
    pub b: SMatrix<f64, N, M>,
    /// |B u + φ(x_T) + C − ẋ_T|: the part of the target's rate no input gives (0 for an
    /// equilibrium or a reference the plant can follow exactly).
    pub residual: f64,
}

/// u = B⁺ (ẋ_T − φ(x_T) − C) at `x_target`, the least-squares input that gives the
/// target its rate `target_rate` (zero for an equilibrium), minimum-norm when B is
/// rank-deficient. Allocation-free. `NonFiniteTarget` when the plant is not finite
/// there.
pub fn reference_input<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x_target: &SVector<f64, N>,
    target_rate: &SVector<f64, N>,
) -> Result<TargetInput<N, M>, FlopError> {
    input_for_rate(plant, x_target, target_rate).map(|(held, _)| held)
}

/// [`reference_input`], and |ẋ_T − φ(x_T) − C|, the size of what the input must give.
fn input_for_rate<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x_target: &SVector<f64, N>,
    target_rate: &SVector<f64, N>,
) -> Result<(TargetInput<N, M>, f64), FlopError> {
    let b = plant.input_matrix(x_target);
    let wanted = target_rate - (plant.drift(x_target) + plant.offset());
    if !(linalg::all_finite(&b) && linalg::all_finite(&wanted)) {
        return Err(FlopError::NonFiniteTarget);
    }
    let input =
        linalg::min_norm_solve(&b, &wanted, RANK_TOLERANCE).ok_or(FlopError::NonFiniteTarget)?;
    let residual = (b * input - wanted).norm();
    Ok((TargetInput { input, b, residual }, wanted.norm()))
}

/// u_T = −B⁺ (φ(x_T) + C) with B = h(x_T), or `TargetNotEquilibrium` if no input holds
/// the target.
pub fn target_input<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x_target: &SVector<f64, N>,
) -> Result<TargetInput<N, M>, FlopError> {
    let (held, size) = input_for_rate(plant, x_target, &SVector::zeros())?;
    if held.residual > EQUILIBRIUM_TOLERANCE * (1.0 + size) {
        return Err(FlopError::TargetNotEquilibrium {
            residual: held.residual,
        });
    }
    Ok(held)
}
