//! Controllability of a linear(ised) pair (A, B), thesis eq 151: the rank of the
//! Kalman matrix [B, AB, …, A^(n−1)B] by its singular values.

use faer::Mat;
use nalgebra::{SMatrix, SVector};

use crate::error::FlopError;

/// The rank of the Kalman matrix and what decided it.
#[derive(Clone, Debug, PartialEq)]
pub struct Controllability {
    /// The number of singular values above `tolerance · σ_max`.
    pub rank: usize,
    /// The Kalman matrix's n singular values, largest first, after each of its columns
    /// was scaled to unit norm (so that the powers of A do not swamp B; the rank does not
    /// change under column scaling).
    pub singular_values: Vec<f64>,
    /// The relative tolerance used.
    pub tolerance: f64,
}

impl Controllability {
    /// The smallest singular value counted and the largest not counted, over σ_max: the
    /// gap the rank was read from (`None` on a side with no value).
    pub fn gap(&self) -> (Option<f64>, Option<f64>) {
        let max = self.singular_values.first().copied().unwrap_or(0.0);
        let relative = |k: usize| self.singular_values.get(k).map(|s| s / max);
        let counted = self.rank.checked_sub(1).and_then(relative);
        (counted, relative(self.rank))
    }
}

/// The controllability of (A, B) (thesis eq 151): the Kalman matrix's singular values,
/// those above `rel_tol · σ_max` counted (1e-10 suits data known to about 1e-12).
/// `NonFiniteSetting` when the data or the tolerance are not finite (or the tolerance is
/// negative), `NotConverged` when the SVD fails.
pub fn controllability<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    rel_tol: f64,
) -> Result<Controllability, FlopError> {
    if !a.iter().chain(b.iter()).all(|v| v.is_finite()) {
        return Err(FlopError::NonFiniteSetting {
            what: "the controllability data (A, B)",
        });
    }
    crate::validate::check_scalar(rel_tol, "the rank tolerance", "it must be ≥ 0", |t| {
        t >= 0.0
    })?;
    if N == 0 || M == 0 {
        return Ok(Controllability {
            rank: 0,
            singular_values: Vec::new(),
            tolerance: rel_tol,
        });
    }
    let mut columns = Vec::with_capacity(N * M);
    let mut power = *b;
    for _ in 0..N {
        for j in 0..M {
            let col: SVector<f64, N> = power.column(j).into_owned();
            let norm = col.norm();
            columns.push(if norm > 0.0 { col / norm } else { col });
        }
        // Each power from the one before with its columns scaled to unit norm: scaling
        // a column does not change the direction of the next block's, and keeps the
        // products from overflowing.
        power = a * SMatrix::<f64, N, M>::from_fn(|i, j| {
            let norm = power.column(j).norm();
            if norm > 0.0 {
                power[(i, j)] / norm
            } else {
                0.0
            }
        });
    }
    let kalman = Mat::<f64>::from_fn(N, N * M, |i, j| columns[j][i]);
    let singular_values = kalman
        .singular_values()
        .map_err(|_| FlopError::NotConverged {
            what: "the SVD of the controllability matrix",
            iterations: 0,
        })?;
    let max = singular_values.first().copied().unwrap_or(0.0);
    let rank = singular_values
        .iter()
        .filter(|&&s| max > 0.0 && s > rel_tol * max)
        .count();
    Ok(Controllability {
        rank,
        singular_values,
        tolerance: rel_tol,
    })
}

/// The rank of [`controllability`].
pub fn controllability_rank<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    rel_tol: f64,
) -> Result<usize, FlopError> {
    controllability(a, b, rel_tol).map(|c| c.rank)
}
