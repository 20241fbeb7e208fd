//! The continuous algebraic Riccati equation (CARE), with faer:
//!
//! Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0,  P = Pᵀ ⪰ 0,  A − B K Hurwitz, K = R⁻¹ Bᵀ P.
//!
//! Method: the stable invariant subspace of the Hamiltonian
//! H = [[A, −B R⁻¹ Bᵀ], [−Q, −Aᵀ]] from faer's eigendecomposition gives a first
//! P = U₂ U₁⁻¹ (the eigenvector method of MacFarlane and Potter); Newton–Kleinman steps
//! then refine it to working precision, each solving one Lyapunov equation
//! (A − B K)ᵀ P + P (A − B K) + Q + Kᵀ R K = 0 exactly by a Kronecker-product system.
//! Why not the Schur method (Laub 1979): it needs an ordered real Schur form, which
//! faer does not expose; the eigenvector start is less robust for nearly defective
//! Hamiltonians, which the Newton refinement and the residual check catch. The sizes
//! here (n ≤ 20 or so, set-up time only) make the n² × n² Kronecker solve cheap.

use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{c64, Mat};
use nalgebra::SMatrix;

/// Moved to [`crate::controllability`], which also reports the singular values.
pub use crate::controllability::controllability_rank;

use crate::error::FlopError;

/// A solved CARE.
#[derive(Clone, Debug, PartialEq)]
pub struct CareSolution {
    /// The stabilising solution P.
    pub p: Mat<f64>,
    /// The gain K = R⁻¹ Bᵀ P.
    pub k: Mat<f64>,
    /// The relative residual ‖AᵀP + PA − PBR⁻¹BᵀP + Q‖_F / (‖Q‖_F + 2‖AᵀP‖_F + ‖PBR⁻¹BᵀP‖_F).
    pub relative_residual: f64,
}

/// Real part of the eigenvalues below which (in magnitude, relative to ‖H‖) the
/// Hamiltonian counts as having imaginary-axis eigenvalues: no stabilising solution.
const IMAGINARY_AXIS_TOLERANCE: f64 = 1e-10;

fn all_finite(m: &Mat<f64>) -> bool {
    (0..m.nrows()).all(|i| (0..m.ncols()).all(|j| m[(i, j)].is_finite()))
}

fn frob(m: &Mat<f64>) -> f64 {
    m.norm_l2()
}

fn residual(a: &Mat<f64>, q: &Mat<f64>, s: &Mat<f64>, p: &Mat<f64>) -> (Mat<f64>, f64) {
    let atp = a.transpose() * p;
    let psp = p * s * p;
    let res = &atp + atp.transpose() - &psp + q;
    let scale = frob(q) + 2.0 * frob(&atp) + frob(&psp);
    let rel = frob(&res) / scale.max(f64::MIN_POSITIVE);
    (res, rel)
}

/// Solves the Lyapunov equation Acᵀ P + P Ac + W = 0 by its Kronecker form.
fn lyapunov(ac: &Mat<f64>, w: &Mat<f64>) -> Option<Mat<f64>> {
    let n = ac.nrows();
    // vec(Acᵀ P + P Ac) = (I ⊗ Acᵀ + Acᵀ ⊗ I) vec(P), column-major vec.
    let kron = Mat::<f64>::from_fn(n * n, n * n, |row, col| {
        let (i, j) = (row % n, row / n);
        let (k, l) = (col % n, col / n);
        let mut v = 0.0;
        if j == l {
            v += ac[(k, i)];
        }
        if i == k {
            v += ac[(l, j)];
        }
        v
    });
    let mut rhs = Mat::<f64>::from_fn(n * n, 1, |row, _| -w[(row % n, row / n)]);
    let lu = kron.partial_piv_lu();
    lu.solve_in_place(&mut rhs);
    let p = Mat::<f64>::from_fn(n, n, |i, j| rhs[(i + j * n, 0)]);
    all_finite(&p).then(|| symmetrise(&p))
}

fn symmetrise(p: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(p.nrows(), p.ncols(), |i, j| 0.5 * (p[(i, j)] + p[(j, i)]))
}

fn hurwitz(m: &Mat<f64>) -> bool {
    m.eigenvalues()
        .is_ok_and(|ev| ev.iter().all(|l| l.re < 0.0))
}

/// Solves the CARE for A (n × n), B (n × m), Q (n × n, symmetric ⪰ 0) and R (m × m,
/// symmetric ≻ 0). Errors: `NotPositiveDefinite` for R, `NotStabilisable` when no
/// stabilising solution exists (imaginary-axis Hamiltonian eigenvalues, an
/// uncontrollable unstable mode), `RiccatiInaccurate` if the refined residual stays
/// above 1e-9.
pub fn care(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
) -> Result<CareSolution, FlopError> {
    let n = a.nrows();
    let m = b.ncols();
    let shapes_fit = a.ncols() == n
        && b.nrows() == n
        && (q.nrows(), q.ncols()) == (n, n)
        && (r.nrows(), r.ncols()) == (m, m);
    if !shapes_fit {
        return Err(FlopError::InvalidShape {
            what: "the Riccati data must be A n × n, B n × m, Q n × n and R m × m",
        });
    }
    if m == 0 {
        return Err(FlopError::InvalidShape {
            what: "the Riccati data need at least one input (B with m ≥ 1 columns)",
        });
    }
    if !(all_finite(a) && all_finite(b) && all_finite(q) && all_finite(r)) {
        return Err(FlopError::NonFiniteSetting {
            what: "the Riccati data (A, B, Q, R)",
        });
    }
    let r_inv = r
        .llt(faer::Side::Lower)
        .map_err(|_| FlopError::NotPositiveDefinite)?
        .inverse();
    if n == 0 {
        // No state: P and K are empty, and the equation holds trivially.
        return Ok(CareSolution {
            p: Mat::zeros(0, 0),
            k: Mat::zeros(m, 0),
            relative_residual: 0.0,
        });
    }
    let s = b * &r_inv * b.transpose();

    // The Hamiltonian and its stable eigenvectors.
    let h = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => -s[(i, j - n)],
        (false, true) => -q[(i - n, j)],
        (false, false) => -a[(j - n, i - n)],
    });
    let scale = h.norm_max().max(f64::MIN_POSITIVE);
    let evd = h.eigen().map_err(|_| FlopError::NotStabilisable {
        reason: "the Hamiltonian's eigendecomposition failed",
    })?;
    let lambdas = evd.S().column_vector();
    let stable: Vec<usize> = (0..2 * n).filter(|&i| lambdas[i].re < 0.0).collect();
    let on_axis = (0..2 * n).any(|i| lambdas[i].re.abs() <= IMAGINARY_AXIS_TOLERANCE * scale);
    if on_axis || stable.len() != n {
        return Err(FlopError::NotStabilisable {
            reason: "the Hamiltonian has eigenvalues on the imaginary axis",
        });
    }
    let u = evd.U();
    let u1t = Mat::<c64>::from_fn(n, n, |i, j| u[(i, stable[j])])
        .transpose()
        .to_owned();
    let mut xt = Mat::<c64>::from_fn(n, n, |i, j| u[(n + i, stable[j])])
        .transpose()
        .to_owned();
    let sv = u1t
        .singular_values()
        .map_err(|_| FlopError::NotStabilisable {
            reason: "SVD failed",
        })?;
    let (smax, smin) = (
        sv.first().copied().unwrap_or(0.0),
        sv.last().copied().unwrap_or(0.0),
    );
    if !(smin > 1e-12 * smax) {
        return Err(FlopError::NotStabilisable {
            reason:
                "the stable subspace is not a graph over x (an unstable mode is not controllable)",
        });
    }
    // P = U₂ U₁⁻¹, i.e. Pᵀ = U₁⁻ᵀ U₂ᵀ.
    u1t.partial_piv_lu().solve_in_place(&mut xt);
    let mut p = symmetrise(&Mat::<f64>::from_fn(n, n, |i, j| xt[(j, i)].re));

    // Newton–Kleinman refinement from the (stabilising) eigenvector solution.
    let (_, mut rel) = residual(a, q, &s, &p);
    for _ in 0..8 {
        let k = &r_inv * b.transpose() * &p;
        let ac = a - b * &k;
        if !hurwitz(&ac) {
            break;
        }
        let w = q + k.transpose() * r * &k;
        let Some(next) = lyapunov(&ac, &w) else { break };
        let (_, next_rel) = residual(a, q, &s, &next);
        if !(next_rel < rel) {
            break;
        }
        let converged = next_rel > 0.5 * rel;
        p = next;
        rel = next_rel;
        if converged {
            break;
        }
    }
    let k = &r_inv * b.transpose() * &p;
    if !hurwitz(&(a - b * &k)) {
        return Err(FlopError::NotStabilisable {
            reason: "the closed loop A − BK is not stable",
        });
    }
    if !(rel <= 1e-9) {
        return Err(FlopError::RiccatiInaccurate {
            relative_residual: rel,
        });
    }
    let _ = m;
    Ok(CareSolution {
        p,
        k,
        relative_residual: rel,
    })
}

/// A fixed-size matrix as a faer matrix.
pub fn to_faer<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat<f64> {
    Mat::from_fn(R, C, |i, j| m[(i, j)])
}

/// A faer matrix (of the right shape) as a fixed-size matrix.
pub fn from_faer<const R: usize, const C: usize>(m: &Mat<f64>) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| m[(i, j)])
}

/// LQR for fixed sizes: P and K = R⁻¹BᵀP of the CARE, with its relative residual.
///
/// The old form of [`crate::lqr::lqr`] (which returns them by name, in an
/// [`crate::lqr::Lqr`]), kept for the crates that called it.
#[deprecated(
    since = "0.1.0",
    note = "use `flop_runtime::lqr::lqr`, which returns `Lqr { k, p, relative_residual }`"
)]
pub fn lqr<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<(SMatrix<f64, N, N>, SMatrix<f64, M, N>, f64), FlopError> {
    let design = crate::lqr::lqr(a, b, q, r)?;
    Ok((design.p, design.k, design.relative_residual))
}
