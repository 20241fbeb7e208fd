//! Choosing G (thesis §2.4 and §2.6).
//!
//! The closure λ̇ = Gλ is the law's tuning. Linearising the closed loop at the target,
//! ẋ ≈ [Φ + B R⁻¹ Bᵀ (G + Φᵀ)⁻¹ Q] (x − x_T), the thesis asks that this matrix equal G
//! itself (eq 63-64, with the B that eq 64 drops restored, see `docs/theory.md`):
//!
//! ε(G) = G − Φ − B R⁻¹ Bᵀ (G + Φᵀ)⁻¹ Q = 0.
//!
//! In one dimension this gives g0 = −sqrt(φ_x² + b² q / r) (eq 45) exactly. In n
//! dimensions: G = g0·I with g0 minimising ‖ε‖_F (eq 65-66), or the eigenvalue iteration
//! G ← diag(eig(Φ + B R⁻¹ Bᵀ (G + Φᵀ)⁻¹ Q)) (eq 71), which need not converge. The
//! LQR-matched G of [`crate::lqr::lqr_matched_g`] is a fourth choice the thesis does
//! not have.

use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
use nalgebra::{SMatrix, SVector};

use crate::error::FlopError;
use crate::linalg;

/// g0 = −sqrt(a² + b² q / r) of eq 45: with it the scalar FLOP law is LQR near the
/// target. `a` = ∂f/∂x and `b` = ∂f/∂u at the target.
pub fn scalar_g0(a: f64, b: f64, q: f64, r: f64) -> f64 {
    -(a * a + b * b * q / r).sqrt()
}

/// ε(G) = G − Φ − B R⁻¹ Bᵀ (G + Φᵀ)⁻¹ Q, or `None` where G + Φᵀ is singular.
pub fn closure_mismatch<const N: usize, const M: usize>(
    g: &SMatrix<f64, N, N>,
    phi: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Option<SMatrix<f64, N, N>> {
    let r_inv = linalg::spd_inverse(r)?;
    let system = g + phi.transpose();
    let scale = system.amax().max(f64::MIN_POSITIVE);
    let mut solved = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let (col, pivot) = linalg::solve(system, q.column(j).into_owned());
        if !(pivot > 1e-12 * scale) {
            return None;
        }
        solved.set_column(j, &col);
    }
    Some(g - phi - b * r_inv * b.transpose() * solved)
}

/// The g0·I of eq 65-66.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinNormG0 {
    /// g0 < 0.
    pub g0: f64,
    /// Δτ = −1/g0.
    pub dtau: f64,
    /// ‖ε(g0·I)‖_F at the minimum.
    pub mismatch: f64,
}

struct MismatchNorm<'a, const N: usize, const M: usize> {
    phi: &'a SMatrix<f64, N, N>,
    b: &'a SMatrix<f64, N, M>,
    q: &'a SMatrix<f64, N, N>,
    r: &'a SMatrix<f64, M, M>,
}

impl<const N: usize, const M: usize> MismatchNorm<'_, N, M> {
    fn at(&self, g0: f64) -> f64 {
        closure_mismatch(
            &(SMatrix::identity() * g0),
            self.phi,
            self.b,
            self.q,
            self.r,
        )
        .map_or(f64::MAX, |e| e.norm())
    }
}

impl<const N: usize, const M: usize> CostFunction for MismatchNorm<'_, N, M> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, g0: &f64) -> Result<f64, argmin::core::Error> {
        Ok(self.at(*g0))
    }
}

/// g0 minimising ‖ε(g0·I)‖_F (eq 65-66) over g0 < 0: a log-spaced scan over four decades
/// either side of the plant's own rate locates the basin, Brent's method (argmin)
/// refines it.
pub fn min_norm_g0<const N: usize, const M: usize>(
    phi: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<MinNormG0, FlopError> {
    let r_inv = linalg::spd_inverse(r).ok_or(FlopError::NotPositiveDefinite)?;
    let rate = phi.norm() + (b * r_inv * b.transpose() * q).norm().sqrt();
    crate::validate::check_scalar(
        rate,
        "the linearisation's scale ‖Φ‖ + ‖B R⁻¹ Bᵀ Q‖^½",
        "it must be > 0 (Φ and B R⁻¹ Bᵀ Q both zero leave nothing to match)",
        |r| r > 0.0,
    )?;
    let f = MismatchNorm { phi, b, q, r };
    let points = 801;
    let grid: Vec<f64> = (0..points)
        .map(|k| -rate * 10f64.powf(-4.0 + 8.0 * k as f64 / (points - 1) as f64))
        .collect();
    let values: Vec<f64> = grid.iter().map(|&g| f.at(g)).collect();
    let best = (0..points)
        .min_by(|&i, &j| values[i].total_cmp(&values[j]))
        .unwrap_or(0);
    let (lo, hi) = (
        grid[(best + 1).min(points - 1)],
        grid[best.saturating_sub(1)],
    );
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let solver = BrentOpt::new(lo, hi).set_tolerance(1e-12, 1e-14 * rate);
    let result = Executor::new(f, solver)
        .configure(|state| state.param(grid[best]).max_iters(200))
        .run()
        .map_err(|_| FlopError::NotConverged {
            what: "the g0 minimisation (eq 66)",
            iterations: 200,
        })?;
    let g0 = result.state().best_param.unwrap_or(grid[best]);
    let mismatch = MismatchNorm { phi, b, q, r }.at(g0);
    if !(g0 < 0.0 && mismatch < f64::MAX) {
        return Err(FlopError::NotConverged {
            what: "the g0 minimisation (eq 66)",
            iterations: 0,
        });
    }
    Ok(MinNormG0 {
        g0,
        dtau: -1.0 / g0,
        mismatch,
    })
}

/// The diagonal G of the eigenvalue iteration (eq 71).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EigenIteration<const N: usize> {
    /// The diagonal of G.
    pub g: SVector<f64, N>,
    /// Iterations taken.
    pub iterations: usize,
}

/// G ← diag(eig(Φ + B R⁻¹ Bᵀ (G + Φᵀ)⁻¹ Q)), from G = `start`·I, until the diagonal
/// changes by less than `tol` (relative). Eq 71 does not say which eigenvalue goes where
/// on the diagonal; each goes where its eigenvector is largest. Errors when it does not converge within
/// `max_iterations`, meets complex eigenvalues (no real diagonal G), or a singular
/// G + Φᵀ: the thesis warns that the iteration need not converge, and recommends
/// eq 66 then.
pub fn eigen_iteration<const N: usize, const M: usize>(
    phi: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
    start: f64,
    max_iterations: usize,
    tol: f64,
) -> Result<EigenIteration<N>, FlopError> {
    let mut g = SVector::<f64, N>::repeat(start);
    for iteration in 1..=max_iterations {
        let gm = SMatrix::from_diagonal(&g);
        let e = closure_mismatch(&gm, phi, b, q, r).ok_or(FlopError::NotConverged {
            what: "the eigenvalue iteration (eq 71): G + Φᵀ became singular",
            iterations: iteration,
        })?;
        // A(G) = G − ε(G).
        let a = gm - e;
        // Each eigenvalue goes to the diagonal position its eigenvector weighs most
        // (greedily, largest weight first), so that a mode keeps its place.
        let evd = faer::Mat::<f64>::from_fn(N, N, |i, j| a[(i, j)])
            .eigen()
            .map_err(|_| FlopError::NotConverged {
                what: "the eigenvalue iteration (eq 71): eigendecomposition failed",
                iterations: iteration,
            })?;
        let (values, vectors) = (evd.S().column_vector(), evd.U());
        let scale = (0..N).fold(0.0f64, |m, k| m.max(values[k].norm()));
        if (0..N).any(|k| values[k].im.abs() > 1e-9 * scale.max(1.0)) {
            return Err(FlopError::NotConverged {
                what: "the eigenvalue iteration (eq 71): complex eigenvalues",
                iterations: iteration,
            });
        }
        let mut weights: Vec<(f64, usize, usize)> = (0..N)
            .flat_map(|k| (0..N).map(move |i| (k, i)))
            .map(|(k, i)| (vectors[(i, k)].norm(), i, k))
            .collect();
        weights.sort_by(|x, y| y.0.total_cmp(&x.0));
        let mut next = SVector::<f64, N>::repeat(f64::NAN);
        let (mut row_used, mut value_used) = ([false; N], [false; N]);
        for (_, i, k) in weights {
            if !row_used[i] && !value_used[k] {
                next[i] = values[k].re;
                row_used[i] = true;
                value_used[k] = true;
            }
        }
        if !next.iter().all(|v| v.is_finite()) {
            break;
        }
        let change = (next - g).amax();
        g = next;
        if change <= tol * (1.0 + g.amax()) {
            if g.iter().any(|&v| v >= 0.0) {
                // The other root of ε = 0 (g0 = +sqrt(..) in one dimension): a growing
                // λ, no Δτ > 0. It attracts the iteration when the plant is unstable.
                return Err(FlopError::NotConverged {
                    what:
                        "the eigenvalue iteration (eq 71) reached a G with entries ≥ 0 (no Δτ > 0)",
                    iterations: iteration,
                });
            }
            return Ok(EigenIteration {
                g,
                iterations: iteration,
            });
        }
    }
    Err(FlopError::NotConverged {
        what: "the eigenvalue iteration (eq 71)",
        iterations: max_iterations,
    })
}

/// The a-posteriori relative error of eq 52 for G = g0·I: ½ n g0² T / J(T), the share of
/// the auxiliary term ½ gᵀg the law's derivation adds to the cost of a run of length T.
pub fn relative_error(g0: f64, states: usize, horizon: f64, run_cost: f64) -> f64 {
    0.5 * states as f64 * g0 * g0 * horizon / run_cost
}
