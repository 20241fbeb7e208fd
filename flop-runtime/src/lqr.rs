//! LQR baselines: the scalar closed form and a linear state feedback controller.
//!
//! The general continuous algebraic Riccati solver (with faer) comes with the laws of
//! thesis chapter 2.3; the scalar case is enough for §2.5 and is exact.

use nalgebra::{SMatrix, SVector};

use crate::controller::Controller;
use crate::error::FlopError;

/// The LQR gain of the scalar plant ẋ = a x + b u with cost ½∫ q x² + r u²:
/// k = (a + sqrt(a² + b² q / r)) / b, the stabilising root of the Riccati equation
/// 2 a p − p² b² / r + q = 0 with k = b p / r (thesis eq 53-57).
pub fn scalar_lqr_gain(a: f64, b: f64, q: f64, r: f64) -> Result<f64, FlopError> {
    if !(r.is_finite() && r > 0.0) {
        return Err(FlopError::NotPositiveDefinite);
    }
    if !(q.is_finite() && q >= 0.0) {
        return Err(FlopError::NotPositiveSemiDefinite {
            matrix: "Q",
            min_eigenvalue: q,
        });
    }
    if !(a.is_finite() && b.is_finite()) || b == 0.0 {
        return Err(FlopError::NonFiniteSetting {
            what: "the linearisation (a, b ≠ 0)",
        });
    }
    let s = (a * a + b * b * q / r).sqrt();
    Ok((a + s) / b)
}

/// u = u_T − K (x − x_T): LQR (or any linear law) about a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearFeedback<const N: usize, const M: usize> {
    /// The gain K.
    pub gain: SMatrix<f64, M, N>,
    /// x_T.
    pub x_target: SVector<f64, N>,
    /// u_T.
    pub u_target: SVector<f64, M>,
}

impl<const N: usize, const M: usize> Controller<N, M> for LinearFeedback<N, M> {
    fn control(&mut self, _t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FlopError::NonFiniteState { index, value });
        }
        Ok(self.u_target - self.gain * (x - self.x_target))
    }
}
