//! The FLOP feedback law of thesis eq 84, in tracking form.
//!
//! u = u_T + R⁻¹ Bᵀ (Φ̃(x)ᵀ + G)⁻¹ (Q (x − x_T) + γ(x)),  G = −I/Δτ,
//!
//! with B = h(x_T), 𝒜 = ∂(h(x)u)/∂x at (x_T, u_T), Φ̃ = Φ + 𝒜 (eq 93) and
//! u_T = −B⁺ (φ(x_T) + C). The derivation, and the signs the thesis gets wrong, are in
//! `docs/theory.md`.

use nalgebra::{SMatrix, SVector};

use crate::error::FlopError;
use crate::linalg;
use crate::plant::{CostSpec, Plant};
use crate::validate::check_cost;

/// A feedback controller: the simulator's view of FLOP, LQR and the others.
pub trait Controller<const N: usize, const M: usize> {
    /// The input to apply at time `t` in state `x`.
    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError>;
}

/// How the input term h(x)·u enters the law's Jacobian (thesis eq 93).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InputLinearisation {
    /// h(x)·u ≈ B u + 𝒜 (x − x_T) about (x_T, u_T): Φ̃ = Φ + 𝒜 (the thesis's choice).
    #[default]
    AtTarget,
    /// h(x)·u ≈ B u: Φ̃ = Φ. Exact when h is constant.
    Constant,
}

/// Φ̃ᵀ + G counts as singular when its smallest |pivot| is below this fraction of its
/// terms' size, max(max|Φ̃_ij|, max|G_ij|): the sum has then cancelled to rounding noise.
pub const SINGULAR_PIVOT_RATIO: f64 = 1e-12;

/// The FLOP controller of thesis eq 84 for a generated plant `P`; monomorphised per
/// plant, and allocation-free in [`FlopController::control`].
///
/// # Example
/// ```
/// use flop_runtime::{plant, FlopController, Plant, SVector};
///
/// plant! {
///     /// ẋ = a x + u.
///     Scalar {
///         params { a: 1.0 }
///         state { x }
///         input { u }
///         dynamics { der(x) = a * x + u; }
///         cost { target { x: 0.0 } Q = diag(1.0); R = diag(1.0); dtau = 0.5; }
///     }
/// }
///
/// let mut flop = FlopController::new(Scalar::default(), Scalar::default_cost()).unwrap();
/// let u = flop.control(&SVector::<f64, 1>::new(1.0)).unwrap();
/// // (Φᵀ + G)⁻¹ Q x = (1 − 2)⁻¹ · 1 = −1, u = R⁻¹ B λ = −1.
/// assert!((u[0] + 1.0).abs() < 1e-15);
/// ```
#[derive(Clone, Debug)]
pub struct FlopController<P, const N: usize, const M: usize> {
    plant: P,
    cost: CostSpec<N, M>,
    g: SMatrix<f64, N, N>,
    linearisation: InputLinearisation,
    u_target: SVector<f64, M>,
    b: SMatrix<f64, N, M>,
    input_jacobian: SMatrix<f64, N, N>,
    /// R⁻¹Bᵀ, precomputed.
    gain: SMatrix<f64, M, N>,
}

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// A controller with G = −I/Δτ and h(x)·u linearised at the target.
    pub fn new(plant: P, cost: CostSpec<N, M>) -> Result<Self, FlopError> {
        Self::with_linearisation(plant, cost, InputLinearisation::AtTarget)
    }

    /// A controller with G = −I/Δτ and the chosen linearisation of h(x)·u.
    pub fn with_linearisation(
        plant: P,
        cost: CostSpec<N, M>,
        linearisation: InputLinearisation,
    ) -> Result<Self, FlopError> {
        check_cost(&cost)?;
        if cost.s.iter().any(|&v| v != 0.0) {
            return Err(FlopError::UnsupportedCost {
                law: "eq 84 law",
                term: "a non-zero S",
                hint: "set S to zero; the S-weighted law (eq 94-97) is a separate controller",
            });
        }
        if P::HAS_INPUT_PENALTY {
            return Err(FlopError::UnsupportedCost {
                law: "eq 84 law",
                term: "an input penalty g(u)",
                hint: "the input-penalty law (eq 108-110) is a separate controller",
            });
        }
        let x_t = cost.target;
        let (u_target, b) = crate::lqr::target_input(&plant, &x_t)?;
        let input_jacobian = match linearisation {
            InputLinearisation::AtTarget => plant.input_jacobian(&x_t, &u_target),
            InputLinearisation::Constant => SMatrix::zeros(),
        };
        let r_inv = linalg::spd_inverse(&cost.r).ok_or(FlopError::NotPositiveDefinite)?;
        let gain = r_inv * b.transpose();
        Ok(Self {
            g: -SMatrix::identity() / cost.dtau,
            plant,
            cost,
            linearisation,
            u_target,
            b,
            input_jacobian,
            gain,
        })
    }

    /// The input that holds the target, u_T = −B⁺ (φ(x_T) + C).
    pub fn target_input(&self) -> &SVector<f64, M> {
        &self.u_target
    }

    /// B = h(x_T).
    pub fn input_matrix(&self) -> &SMatrix<f64, N, M> {
        &self.b
    }

    /// G of the closure λ̇ = Gλ.
    pub fn g(&self) -> &SMatrix<f64, N, N> {
        &self.g
    }

    /// The cost the controller was built with.
    pub fn cost(&self) -> &CostSpec<N, M> {
        &self.cost
    }

    /// The plant the controller evaluates.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The linearisation of h(x)·u in use.
    pub fn linearisation(&self) -> InputLinearisation {
        self.linearisation
    }

    /// A controller whose G = −(Q P⁻¹ + Aᵀ) makes it exactly LQR on the linearisation at
    /// the target (P the Riccati solution), while g(x) still acts away from it.
    pub fn lqr_matched(plant: P, cost: CostSpec<N, M>) -> Result<Self, FlopError> {
        let design = crate::lqr::lqr_design(&plant, &cost)?;
        let g = crate::lqr::lqr_matched_g(&design.linearisation.a, &cost.q, &design.p)?;
        let mut flop = Self::new(plant, cost)?;
        flop.set_g(g)?;
        Ok(flop)
    }

    /// Replaces G = −I/Δτ by another matrix (for example the LQR-matched G). It must
    /// be finite.
    pub fn set_g(&mut self, g: SMatrix<f64, N, N>) -> Result<(), FlopError> {
        if !g.iter().all(|v| v.is_finite()) {
            return Err(FlopError::NonFiniteSetting { what: "G" });
        }
        self.g = g;
        Ok(())
    }

    /// The costate λ = (Φ̃(x)ᵀ + G)⁻¹ (Q (x − x_T) + γ(x)) of the law.
    pub fn costate(&self, x: &SVector<f64, N>) -> Result<SVector<f64, N>, FlopError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FlopError::NonFiniteState { index, value });
        }
        let eval = self.plant.fused(x);
        let rhs = self.cost.q * (x - self.cost.target) + eval.penalty_gradient;
        let phi = eval.phi_jacobian + self.input_jacobian;
        let system = phi.transpose() + self.g;
        let scale = phi.amax().max(self.g.amax());
        let (lambda, min_pivot) = linalg::solve(system, rhs);
        let pivot_ratio = if scale > 0.0 { min_pivot / scale } else { 0.0 };
        if !(pivot_ratio > SINGULAR_PIVOT_RATIO) {
            return Err(FlopError::SingularSystem { pivot_ratio });
        }
        if lambda.iter().all(|v| v.is_finite()) {
            Ok(lambda)
        } else {
            Err(FlopError::NonFiniteOutput)
        }
    }

    /// The FLOP input at state `x` (thesis eq 84).
    pub fn control(&self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        let lambda = self.costate(x)?;
        let u = self.u_target + self.gain * lambda;
        if u.iter().all(|v| v.is_finite()) {
            Ok(u)
        } else {
            Err(FlopError::NonFiniteOutput)
        }
    }
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Controller<N, M> for FlopController<P, N, M> {
    fn control(&mut self, _t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        FlopController::control(self, x)
    }
}
