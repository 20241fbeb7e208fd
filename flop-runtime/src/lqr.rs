//! LQR baselines: the scalar closed form, the linearisation of a generated plant at its
//! target, LQR from the Riccati solver, a linear state feedback controller, and the G
//! that makes FLOP exactly LQR near the target ([`FlopController::lqr_matched`]).

use nalgebra::{SMatrix, SVector};

use crate::controller::{Controller, FlopController};
use crate::error::FlopError;
use crate::linalg;
#[allow(unused_imports)]
use crate::math::Real as _;
#[cfg(feature = "lqr")]
use crate::plant::CostSpec;
use crate::plant::Plant;
#[cfg(feature = "lqr")]
use crate::riccati;
#[cfg(feature = "lqr")]
use crate::validate::check_cost;

/// A plant linearised at its target: ẋ ≈ A (x − x_T) + B (u − u_T).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearisation<const N: usize, const M: usize> {
    /// A = Φ(x_T) + ∂(h(x)u)/∂x at (x_T, u_T).
    pub a: SMatrix<f64, N, N>,
    /// B = h(x_T).
    pub b: SMatrix<f64, N, M>,
    /// x_T.
    pub x_target: SVector<f64, N>,
    /// u_T = −B⁺ (φ(x_T) + C), the input that holds the target.
    pub u_target: SVector<f64, M>,
}

/// Linearises a generated plant at `x_target` from its generated Jacobians.
pub fn linearise<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x_target: &SVector<f64, N>,
) -> Result<Linearisation<N, M>, FlopError> {
    let held = crate::equilibrium::target_input(plant, x_target)?;
    let (u_target, b) = (held.input, held.b);
    let a = plant.drift_jacobian(x_target) + plant.input_jacobian(x_target, &u_target);
    if !a.iter().all(|v| v.is_finite()) {
        return Err(FlopError::NonFiniteTarget);
    }
    Ok(Linearisation {
        a,
        b,
        x_target: *x_target,
        u_target,
    })
}

/// An LQR gain for ẋ = A x + B u with cost ∫ xᵀQx + uᵀRu dt, and the Riccati solution
/// it comes from.
#[cfg(feature = "lqr")]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lqr<const N: usize, const M: usize> {
    /// K = R⁻¹BᵀP: u = −K x.
    pub k: SMatrix<f64, M, N>,
    /// P, the stabilising solution of AᵀP + PA − PBR⁻¹BᵀP + Q = 0.
    pub p: SMatrix<f64, N, N>,
    /// ‖AᵀP + PA − PBR⁻¹BᵀP + Q‖_F over the size of its terms (at most 1e-9).
    pub relative_residual: f64,
}

/// LQR on nalgebra's fixed-size matrices: the stabilising solution P of the continuous
/// algebraic Riccati equation AᵀP + PA − PBR⁻¹BᵀP + Q = 0 (Q ⪰ 0, R ≻ 0, both
/// symmetric) and the gain K = R⁻¹BᵀP, from faer's eigendecomposition of the
/// Hamiltonian refined by Newton–Kleinman ([`crate::riccati`]). Typed errors for
/// non-finite data, an R that is not positive definite, and a system with no
/// stabilising solution.
///
/// # Example
/// ```
/// use flop_runtime::lqr::lqr;
/// use flop_runtime::SMatrix;
///
/// // The double integrator ẍ = u with Q = I, R = 1: K = [1, √3].
/// let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0);
/// let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
/// let design = lqr(&a, &b, &SMatrix::identity(), &SMatrix::identity()).unwrap();
/// assert!((design.k[(0, 0)] - 1.0).abs() < 1e-12);
/// assert!((design.k[(0, 1)] - 3f64.sqrt()).abs() < 1e-12);
/// ```
#[cfg(feature = "lqr")]
pub fn lqr<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<Lqr<N, M>, FlopError> {
    use riccati::{from_faer, to_faer};
    let sol = riccati::care(&to_faer(a), &to_faer(b), &to_faer(q), &to_faer(r))?;
    Ok(Lqr {
        k: from_faer(&sol.k),
        p: from_faer(&sol.p),
        relative_residual: sol.relative_residual,
    })
}

/// The stabilising solution P of the CARE AᵀP + PA − PBR⁻¹BᵀP + Q = 0 on nalgebra's
/// fixed-size matrices: [`lqr`]'s P.
#[cfg(feature = "lqr")]
pub fn care<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<SMatrix<f64, N, N>, FlopError> {
    lqr(a, b, q, r).map(|design| design.p)
}

/// An LQR design at the target of a plant: the controller, and the Riccati solution P.
#[cfg(feature = "lqr")]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqrDesign<const N: usize, const M: usize> {
    /// u = u_T − K (x − x_T).
    pub controller: LinearFeedback<N, M>,
    /// The stabilising Riccati solution.
    pub p: SMatrix<f64, N, N>,
    /// The linearisation it was designed on.
    pub linearisation: Linearisation<N, M>,
    /// The Riccati solver's relative residual.
    pub relative_residual: f64,
}

/// LQR for a generated plant: linearised at `cost.target`, weighted by Q and R.
#[cfg(feature = "lqr")]
pub fn lqr_design<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    cost: &CostSpec<N, M>,
) -> Result<LqrDesign<N, M>, FlopError> {
    check_cost(cost)?;
    let lin = linearise(plant, &cost.target)?;
    let Lqr {
        k,
        p,
        relative_residual,
    } = lqr(&lin.a, &lin.b, &cost.q, &cost.r)?;
    Ok(LqrDesign {
        controller: LinearFeedback {
            gain: k,
            x_target: lin.x_target,
            u_target: lin.u_target,
        },
        p,
        linearisation: lin,
        relative_residual,
    })
}

/// G = −(Q P⁻¹ + Aᵀ): with it, FLOP's (Aᵀ + G)⁻¹ Q = −P and the law is LQR's
/// u = u_T − R⁻¹BᵀP (x − x_T) on the linearisation (thesis eq 78 prints this G without
/// its minus sign; `docs/theory.md` §5). Needs P invertible; the law then also needs Q
/// invertible, else Aᵀ + G = −Q P⁻¹ is singular.
pub fn lqr_matched_g<const N: usize>(
    a: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
) -> Result<SMatrix<f64, N, N>, FlopError> {
    let p_inv = linalg::spd_inverse(p).ok_or(FlopError::NotStabilisable {
        reason: "P is singular, so G = −(Q P⁻¹ + Aᵀ) does not exist",
    })?;
    Ok(-(q * p_inv + a.transpose()))
}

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
    if !(a.is_finite() && b.is_finite()) {
        return Err(FlopError::NonFiniteSetting {
            what: "the linearisation (a, b)",
        });
    }
    if b == 0.0 {
        return Err(FlopError::SettingOutOfRange {
            what: "the input gain b",
            value: b,
            allowed: "it must be ≠ 0 (an input that does not act cannot stabilise)",
        });
    }
    // s = √(a² + b²q/r) by hypot, which does not overflow where a² would; for a ≤ 0
    // the root's numerator a + s cancels, so it is formed as b q / (r (s − a)) instead
    // (the same value: (a + s)(s − a) = b²q/r).
    let s = a.hypot(b.abs() * (q / r).sqrt());
    let k = if a > 0.0 {
        (a + s) / b
    } else {
        b * q / (r * (s - a))
    };
    if !k.is_finite() {
        return Err(FlopError::NotStabilisable {
            reason: "the scalar LQR gain overflows an f64 (b is too small against a, q and r)",
        });
    }
    Ok(k)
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
    type Error = FlopError;

    fn control(&mut self, _t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FlopError::NonFiniteState { index, value });
        }
        Ok(self.u_target - self.gain * (x - self.x_target))
    }
}

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// A controller whose G = −(Q P⁻¹ + Aᵀ) makes it exactly LQR on the linearisation at
    /// the target (P the Riccati solution), while g(x) still acts away from it.
    #[cfg(feature = "lqr")]
    pub fn lqr_matched(plant: P, cost: CostSpec<N, M>) -> Result<Self, FlopError> {
        let design = lqr_design(&plant, &cost)?;
        let g = lqr_matched_g(&design.linearisation.a, &cost.q, &design.p)?;
        let mut flop = Self::new(plant, cost)?;
        flop.set_g(g)?;
        Ok(flop)
    }
}
