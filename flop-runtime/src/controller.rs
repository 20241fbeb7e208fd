//! The FLOP feedback laws, in tracking form, with h(x)·u linearised as in eq 93:
//! B = h(x_T), 𝒜 = ∂(h(x)u)/∂x at (x_T, u_T), Φ̃ = Φ + 𝒜, u_T = −B⁺ (φ(x_T) + C).
//!
//! - eq 84: u = u_T + R⁻¹ Bᵀ λ,  (Φ̃(x)ᵀ + G) λ = Q (x − x_T) + γ(x),  G = −I/Δτ;
//! - eq 97, when S ≠ 0: ½ẋᵀSẋ with ẋ = d(x) + B u, d = φ(x) + 𝒜 (x − x_T) + C, adds
//!   BᵀS ẋ to the stationarity in u and Φ̃ᵀ S ẋ to the costate equation;
//! - eq 108-110, when the plant has g(u): λ as in eq 84, then u from
//!   R (u − u_T) + ∇g(u) − Bᵀλ = 0 by a safeguarded Newton iteration.
//!
//! The derivations, and the signs the thesis gets wrong, are in `docs/theory.md`.

use nalgebra::{SMatrix, SVector};

use crate::error::FlopError;
use crate::input_solve::{minimise_input, NewtonSettings, SolveReport};
use crate::linalg;
#[allow(unused_imports)]
use crate::math::Real as _;
use crate::plant::{CostSpec, FusedEval, Pivots, Plant, Shift};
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

/// The matrices of the S-weighted law for one B, with R₁ = R + BᵀSB.
#[derive(Clone, Copy, Debug)]
struct STerms<const N: usize, const M: usize> {
    /// I − S B R₁⁻¹ Bᵀ.
    t: SMatrix<f64, N, N>,
    /// S (I − B R₁⁻¹ Bᵀ S).
    w: SMatrix<f64, N, N>,
    /// R₁⁻¹ Bᵀ.
    r1_inv_bt: SMatrix<f64, M, N>,
}

impl<const N: usize, const M: usize> STerms<N, M> {
    /// On the stack, so that re-linearising every step allocates nothing. R₁ is
    /// positive definite (R ≻ 0, S ⪰ 0).
    fn new(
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

/// Φ̃ᵀ + G counts as singular when its smallest |pivot| is below this fraction of its
/// terms' size, max(max|Φ̃_ij|, max|G_ij|): the sum has then cancelled to rounding noise.
pub const SINGULAR_PIVOT_RATIO: f64 = 1e-12;

/// The structured solve (no pivoting) is trusted when its smallest |pivot| is at least
/// this fraction of the terms' size; below, the pivoted solve redoes the step. Without
/// pivoting the error grows with max|M| / min|pivot|: 1e-6 keeps it near 1e-10 where
/// the pivoted solve reaches 1e-16 (`tests/tests/structured_solve.rs` measures both).
pub const STRUCTURED_PIVOT_RATIO: f64 = 1e-6;

/// One step's costate and what the input is computed from.
struct CostateStep<const N: usize, const M: usize> {
    lambda: SVector<f64, N>,
    /// The B in use.
    b: SMatrix<f64, N, M>,
    /// The S-weighted law's matrices and z = d + B u_T.
    weighted: Option<(STerms<N, M>, SVector<f64, N>)>,
}

/// Which law the cost calls for.
#[derive(Clone, Copy, Debug)]
enum Law<const N: usize, const M: usize> {
    /// Eq 84.
    Plain,
    /// Eq 97, with its matrices for the fixed B (unused when re-linearising).
    StateDerivative(STerms<N, M>),
    /// Eq 108-110.
    InputPenalty(NewtonSettings),
}

/// The FLOP controller for a generated plant `P` (thesis eq 84, eq 97, eq 108-110, as
/// the cost requires); monomorphised per plant, and allocation-free in
/// [`FlopController::control`].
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
    /// g when G = g I (as −I/Δτ is): the costate system is then Φ̃ᵀ + g I, which the
    /// plant's structured solve handles.
    g_shift: Option<Shift>,
    /// Whether 𝒜 is exactly zero (a fixed linearisation where ∂(h u)/∂x vanishes), so
    /// Φ̃ = Φ needs no addition.
    input_jacobian_is_zero: bool,
    /// Q's diagonal when Q is diagonal (as the DSL's `diag(..)` makes it).
    q_diagonal: Option<SVector<f64, N>>,
    linearisation: InputLinearisation,
    u_target: SVector<f64, M>,
    b: SMatrix<f64, N, M>,
    input_jacobian: SMatrix<f64, N, N>,
    /// C − 𝒜 x_T: d(x) = φ(x) + 𝒜 x + this, for the fixed linearisations.
    offset: SVector<f64, N>,
    /// R⁻¹.
    r_inv: SMatrix<f64, M, M>,
    /// R⁻¹Bᵀ for the fixed B.
    gain: SMatrix<f64, M, N>,
    law: Law<N, M>,
    /// The last input, the warm start of the input-penalty law's Newton iteration.
    last_input: SVector<f64, M>,
    /// How the last input-penalty solve went.
    last_report: Option<SolveReport>,
    /// Limits the controller clamps its input to, if any.
    input_limits: Option<(SVector<f64, M>, SVector<f64, M>)>,
}

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// A controller with G = −I/Δτ and h(x)·u linearised at the target; the law follows
    /// from the cost: eq 84, eq 97 when S ≠ 0, eq 108-110 when the plant has g(u).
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
        let (u_target, b) = crate::lqr::target_input(&plant, &cost.target)?;
        Self::assemble(plant, cost, linearisation, u_target, b)
    }

    /// A controller for a cost without an equilibrium target, such as the thesis's
    /// eq 111, J = ∫ ½uᵀRu + g(x) dt (a car that must keep moving has no equilibrium in
    /// its position states): the input reference u_T is `u_reference` (0 for eq 111)
    /// instead of the input that holds `cost.target`, and the target need not be an
    /// equilibrium. With [`InputLinearisation::AtTarget`], B and 𝒜 are still taken at
    /// `cost.target`; [`InputLinearisation::EveryStep`] takes them at the current state.
    pub fn with_input_reference(
        plant: P,
        cost: CostSpec<N, M>,
        linearisation: InputLinearisation,
        u_reference: SVector<f64, M>,
    ) -> Result<Self, FlopError> {
        check_cost(&cost)?;
        if !u_reference.iter().all(|v| v.is_finite()) {
            return Err(FlopError::NonFiniteSetting {
                what: "input reference",
            });
        }
        let b = plant.input_matrix(&cost.target);
        if !b.iter().all(|v| v.is_finite()) {
            return Err(FlopError::NonFiniteTarget);
        }
        Self::assemble(plant, cost, linearisation, u_reference, b)
    }

    /// The controller of a checked cost, an input reference and the B at the target.
    fn assemble(
        plant: P,
        cost: CostSpec<N, M>,
        linearisation: InputLinearisation,
        u_target: SVector<f64, M>,
        b: SMatrix<f64, N, M>,
    ) -> Result<Self, FlopError> {
        let has_s = cost.s.iter().any(|&v| v != 0.0);
        if has_s && P::HAS_INPUT_PENALTY {
            return Err(FlopError::UnsupportedCost {
                law: "input-penalty law (eq 108-110)",
                term: "a non-zero S together with g(u)",
                hint: "use S or an input penalty, not both",
            });
        }
        let x_t = cost.target;
        let input_jacobian = match linearisation {
            InputLinearisation::AtTarget => plant.input_jacobian(&x_t, &u_target),
            InputLinearisation::Constant | InputLinearisation::EveryStep => SMatrix::zeros(),
        };
        let r_inv = linalg::spd_inverse(&cost.r).ok_or(FlopError::NotPositiveDefinite)?;
        let law = if P::HAS_INPUT_PENALTY {
            Law::InputPenalty(NewtonSettings::default())
        } else if has_s {
            Law::StateDerivative(STerms::new(&b, &cost.s, &cost.r)?)
        } else {
            Law::Plain
        };
        Ok(Self {
            g: -SMatrix::identity() / cost.dtau,
            g_shift: Some(Shift::new(-1.0 / cost.dtau)),
            q_diagonal: (0..N)
                .all(|i| (0..N).all(|j| i == j || cost.q[(i, j)] == 0.0))
                .then(|| cost.q.diagonal()),
            input_jacobian_is_zero: linearisation != InputLinearisation::EveryStep
                && input_jacobian.iter().all(|&v| v == 0.0),
            offset: plant.offset() - input_jacobian * x_t,
            r_inv,
            gain: r_inv * b.transpose(),
            plant,
            cost,
            linearisation,
            u_target,
            b,
            input_jacobian,
            law,
            last_input: u_target,
            last_report: None,
            input_limits: None,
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

    /// 𝒜 = ∂(h(x)u)/∂x at (x_T, u_T), or zero with [`InputLinearisation::Constant`].
    pub fn input_jacobian(&self) -> &SMatrix<f64, N, N> {
        &self.input_jacobian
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

    /// The last input computed (u_T before the first step): the warm start of the
    /// input-penalty law and the re-linearisation point ū.
    pub fn last_input(&self) -> &SVector<f64, M> {
        &self.last_input
    }

    /// How the last input-penalty solve went (`None` for the other laws).
    pub fn last_solve(&self) -> Option<SolveReport> {
        self.last_report
    }

    /// Sets the Newton iteration of the input-penalty law (no effect on the others).
    pub fn set_newton_settings(&mut self, new: NewtonSettings) {
        if let Law::InputPenalty(settings) = &mut self.law {
            *settings = new;
        }
    }

    /// A controller whose G = −(Q P⁻¹ + Aᵀ) makes it exactly LQR on the linearisation at
    /// the target (P the Riccati solution), while g(x) still acts away from it.
    #[cfg(feature = "std")]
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
        let shift = g[(0, 0)];
        let scalar = (0..N).all(|i| (0..N).all(|j| g[(i, j)] == if i == j { shift } else { 0.0 }));
        self.g_shift = scalar.then(|| Shift::new(shift));
        self.g = g;
        Ok(())
    }

    /// B and A of the linearisation of h(x)·u the law uses at `x`, given h(x) there.
    fn local_ba(
        &self,
        x: &SVector<f64, N>,
        h: &SMatrix<f64, N, M>,
    ) -> (SMatrix<f64, N, M>, SMatrix<f64, N, N>) {
        match self.linearisation {
            InputLinearisation::EveryStep => (
                *h,
                self.plant.input_jacobian(x, &self.relinearisation_input()),
            ),
            _ => (self.b, self.input_jacobian),
        }
    }

    /// ū of [`InputLinearisation::EveryStep`]: the last input, or u_T before the first
    /// (or after a non-finite one).
    fn relinearisation_input(&self) -> SVector<f64, M> {
        if self.last_input.iter().all(|v| v.is_finite()) {
            self.last_input
        } else {
            self.u_target
        }
    }

    /// d = φ(x) + A (x − x̄) + C, the input-free rate of the linearised model (x̄ = x when
    /// re-linearising, so the A term vanishes). Only the S-weighted law needs it.
    fn input_free_rate(&self, x: &SVector<f64, N>, drift: &SVector<f64, N>) -> SVector<f64, N> {
        match self.linearisation {
            InputLinearisation::EveryStep => drift + self.plant.offset(),
            _ => drift + self.input_jacobian * x + self.offset,
        }
    }

    /// The linearisation of h(x)·u the law uses at `x`, given φ(x) and h(x) there.
    fn local(
        &self,
        x: &SVector<f64, N>,
        drift: &SVector<f64, N>,
        h: &SMatrix<f64, N, M>,
    ) -> LocalModel<N, M> {
        let (b, a) = self.local_ba(x, h);
        LocalModel {
            b,
            a,
            d: self.input_free_rate(x, drift),
        }
    }

    /// The linearisation the law uses at `x` (B, A and d of [`LocalModel`]): fixed at
    /// the target, or re-made from the current state and the last input.
    pub fn local_model(&self, x: &SVector<f64, N>) -> LocalModel<N, M> {
        self.local(x, &self.plant.drift(x), &self.plant.input_matrix(x))
    }

    #[inline(never)]
    fn solve_costate(
        &self,
        system: SMatrix<f64, N, N>,
        rhs: SVector<f64, N>,
        phi: &SMatrix<f64, N, N>,
    ) -> Result<SVector<f64, N>, FlopError> {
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

    /// λ of eq 84 with B fixed and 𝒜 = 0, so Φ̃ = Φ: the hot path.
    #[inline]
    fn fixed_b_costate(
        &self,
        x: &SVector<f64, N>,
        eval: &FusedEval<N, M>,
    ) -> Result<SVector<f64, N>, FlopError> {
        match self.g_shift {
            Some(shift) if P::STRUCTURED_SOLVE => {
                self.solve_structured(&eval.phi_jacobian, shift, self.rhs(x, eval))
            }
            _ => self.pivoted_costate(x, eval),
        }
    }

    /// λ of eq 84 with B fixed, by the pivoted solve.
    fn pivoted_costate(
        &self,
        x: &SVector<f64, N>,
        eval: &FusedEval<N, M>,
    ) -> Result<SVector<f64, N>, FlopError> {
        let phi = &eval.phi_jacobian;
        self.solve_costate(phi.transpose() + self.g, self.rhs(x, eval), phi)
    }

    /// `planned`, the result of one of the plant's planned eliminations, when its
    /// pivots are not small against the terms and its λ is finite; else the pivoted
    /// solve of `system()`, which also makes the singularity verdict.
    #[inline]
    fn trust_or_pivot(
        &self,
        planned: (SVector<f64, N>, Pivots),
        system: impl FnOnce() -> SMatrix<f64, N, N>,
        rhs: SVector<f64, N>,
        phi: &SMatrix<f64, N, N>,
    ) -> Result<SVector<f64, N>, FlopError> {
        let (lambda, pivots) = planned;
        if pivots.exceed(STRUCTURED_PIVOT_RATIO) && linalg::all_finite(&lambda) {
            Ok(lambda)
        } else {
            self.solve_costate(system(), rhs, phi)
        }
    }

    /// Q (x − x_T) + γ(x).
    #[inline]
    fn rhs(&self, x: &SVector<f64, N>, eval: &FusedEval<N, M>) -> SVector<f64, N> {
        let error = x - self.cost.target;
        let weighted = match &self.q_diagonal {
            Some(q) => q.component_mul(&error),
            None => self.cost.q * error,
        };
        weighted + eval.penalty_gradient
    }

    /// (Φ̃ᵀ + g I) λ = rhs by the plant's structured elimination; when one of its
    /// pivots (it does not pivot) is small against the matrix, or the result is not
    /// finite, by the pivoted solve, which also makes the singularity verdict.
    #[inline]
    fn solve_structured(
        &self,
        phi: &SMatrix<f64, N, N>,
        shift: Shift,
        rhs: SVector<f64, N>,
    ) -> Result<SVector<f64, N>, FlopError> {
        let planned = self.plant.solve_shifted_transpose(phi, shift, &rhs);
        self.trust_or_pivot(planned, || phi.transpose() + self.g, rhs, phi)
    }

    /// λ of the S-weighted law's system by the plant's planned elimination when G is
    /// a scalar shift (the pattern it was planned for) and its pivots are not small
    /// against the terms, else by the pivoted solve, which also makes the singularity
    /// verdict.
    #[inline]
    fn solve_weighted(
        &self,
        system: SMatrix<f64, N, N>,
        rhs: SVector<f64, N>,
        phi: &SMatrix<f64, N, N>,
    ) -> Result<SVector<f64, N>, FlopError> {
        if P::STRUCTURED_SOLVE && self.g_shift.is_some() {
            let planned = self.plant.solve_weighted_system(&system, &rhs);
            self.trust_or_pivot(planned, || system, rhs, phi)
        } else {
            self.solve_costate(system, rhs, phi)
        }
    }

    /// The costate λ at `x`, with what the input then needs: B, and for the S-weighted
    /// law its matrices and z = d + B u_T (computed once per step, here).
    fn costate_step(&self, x: &SVector<f64, N>) -> Result<CostateStep<N, M>, FlopError> {
        if !linalg::all_finite(x) {
            return Err(non_finite_state(x));
        }
        if self.input_jacobian_is_zero && matches!(self.law, Law::Plain | Law::InputPenalty(_)) {
            let eval = self.plant.fused(x);
            return Ok(CostateStep {
                lambda: self.fixed_b_costate(x, &eval)?,
                b: self.b,
                weighted: None,
            });
        }
        // Φ̃ = Φ + A: re-linearised, from one generated body with h(x) and ∂(h ū)/∂x;
        // fixed, with the A taken at the target.
        let (eval, phi, b) = match self.linearisation {
            InputLinearisation::EveryStep => {
                let eval = self
                    .plant
                    .fused_relinearised(x, &self.relinearisation_input());
                (eval, eval.phi_jacobian, eval.input_matrix)
            }
            _ => {
                let eval = self.plant.fused(x);
                (eval, eval.phi_jacobian + self.input_jacobian, self.b)
            }
        };
        let rhs = self.rhs(x, &eval);
        match &self.law {
            Law::Plain | Law::InputPenalty(_) => {
                let lambda = match self.g_shift {
                    Some(shift) if P::STRUCTURED_SOLVE => {
                        self.solve_structured(&phi, shift, rhs)?
                    }
                    _ => self.solve_costate(phi.transpose() + self.g, rhs, &phi)?,
                };
                Ok(CostateStep {
                    lambda,
                    b,
                    weighted: None,
                })
            }
            Law::StateDerivative(fixed) => {
                let terms = match self.linearisation {
                    InputLinearisation::EveryStep => STerms::new(&b, &self.cost.s, &self.cost.r)?,
                    _ => *fixed,
                };
                let z = self.input_free_rate(x, &eval.drift) + b * self.u_target;
                let system = phi.transpose() * terms.t + self.g;
                let rhs = rhs + phi.transpose() * (terms.w * z);
                let lambda = self.solve_weighted(system, rhs, &phi)?;
                Ok(CostateStep {
                    lambda,
                    b,
                    weighted: Some((terms, z)),
                })
            }
        }
    }

    /// The costate λ of the law at `x`: (Φ̃ᵀ + G) λ = Q (x − x_T) + γ(x) for eq 84 and
    /// eq 108-110; [Φ̃ᵀ (I − S B R₁⁻¹ Bᵀ) + G] λ = Q (x − x_T) + γ(x) + Φ̃ᵀ S (I − B R₁⁻¹
    /// Bᵀ S)(d(x) + B u_T) for eq 97.
    pub fn costate(&self, x: &SVector<f64, N>) -> Result<SVector<f64, N>, FlopError> {
        self.costate_step(x).map(|step| step.lambda)
    }

    /// The FLOP input at state `x`. The input-penalty law starts its Newton iteration
    /// from the previous input, and re-linearisation uses it too, hence `&mut self`.
    /// A step that fails forgets that input (as [`FlopController::reset`] does): an
    /// input at which the re-linearised system is singular for every state would
    /// otherwise fail every later step too.
    #[inline]
    pub fn control(&mut self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        if self.input_jacobian_is_zero && matches!(self.law, Law::Plain) {
            self.control_fixed_b(x)
        } else {
            self.control_general(x)
        }
    }

    /// eq 84 with a fixed B and 𝒜 = 0: u = u_T + R⁻¹Bᵀλ, nothing else. Kept apart
    /// from the other laws so that it inlines into the caller's loop.
    #[inline]
    fn control_fixed_b(&mut self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        if !linalg::all_finite(x) {
            return Err(non_finite_state(x));
        }
        if let (Some(shift), true) = (self.g_shift, P::STRUCTURED_SOLVE) {
            let eval = self.plant.fused(x);
            let rhs = self.rhs(x, &eval);
            let (lambda, pivots) =
                self.plant
                    .solve_shifted_transpose(&eval.phi_jacobian, shift, &rhs);
            let u = self.input_from_costate(&lambda);
            // One finiteness test covers λ and u: u is formed from the entries of λ
            // that reach it, and a non-finite term (±inf, or NaN, times any finite
            // gain, 0 included) leaves every sum it enters non-finite. The entries
            // that cannot reach u are dead code here.
            if pivots.exceed(STRUCTURED_PIVOT_RATIO) && linalg::all_finite(&u) {
                return Ok(self.keep(u));
            }
        }
        let lambda = self.pivoted_fixed_b_costate(x)?;
        self.finish(self.input_from_costate(&lambda))
    }

    /// u_T + R⁻¹Bᵀλ over the costate entries that can reach the input
    /// ([`Plant::INPUT_ROWS`]): the others multiply zero columns of R⁻¹Bᵀ.
    #[inline]
    fn input_from_costate(&self, lambda: &SVector<f64, N>) -> SVector<f64, M> {
        let mut u = self.u_target;
        for i in 0..N {
            if P::INPUT_ROWS[i] {
                u += self.gain.column(i) * lambda[i];
            }
        }
        u
    }

    /// λ of eq 84 with B fixed by the pivoted solve, from a fresh evaluation at `x`.
    /// Out of line on purpose: the structured path above then keeps nothing alive for
    /// it (the fused evaluation is recomputed here, on the rare step whose structured
    /// elimination was refused), which spared that path its spills to the stack.
    #[inline(never)]
    fn pivoted_fixed_b_costate(&self, x: &SVector<f64, N>) -> Result<SVector<f64, N>, FlopError> {
        self.pivoted_costate(x, &self.plant.fused(x))
    }

    /// Every other law and linearisation: the laws that read the last input. A failed
    /// step resets it to u_T, so that it cannot poison the steps after it.
    #[inline(never)]
    fn control_general(&mut self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        let step = self.control_from_last_input(x);
        if step.is_err() {
            self.last_input = self.u_target;
        }
        step
    }

    /// [`FlopController::control_general`]'s step itself.
    fn control_from_last_input(
        &mut self,
        x: &SVector<f64, N>,
    ) -> Result<SVector<f64, M>, FlopError> {
        let CostateStep {
            lambda,
            b,
            weighted,
        } = self.costate_step(x)?;
        let u = match (&self.law, weighted) {
            (_, Some((terms, z))) => self.u_target + terms.r1_inv_bt * (lambda - self.cost.s * z),
            (Law::Plain, None) => match self.linearisation {
                InputLinearisation::EveryStep => {
                    self.u_target + self.r_inv * (b.transpose() * lambda)
                }
                _ => self.u_target + self.gain * lambda,
            },
            (Law::StateDerivative(_), None) => {
                unreachable!("the S-weighted law always returns its terms")
            }
            (Law::InputPenalty(settings), None) => {
                let pull = b.transpose() * lambda;
                let start = if self.last_input.iter().all(|v| v.is_finite()) {
                    self.last_input
                } else {
                    self.u_target
                };
                let (u, report) = minimise_input(
                    &self.plant,
                    &self.cost.r,
                    &self.u_target,
                    &pull,
                    start,
                    settings,
                );
                self.last_report = Some(report);
                u?
            }
        };
        self.finish(u)
    }

    /// Checks the law's input, clamps it to the input limits if set, and keeps it as
    /// the last input.
    #[inline]
    fn finish(&mut self, u: SVector<f64, M>) -> Result<SVector<f64, M>, FlopError> {
        if !linalg::all_finite(&u) {
            return Err(FlopError::NonFiniteOutput);
        }
        Ok(self.keep(u))
    }

    /// Clamps a finite input to the input limits if set and keeps it as the last input.
    #[inline]
    fn keep(&mut self, u: SVector<f64, M>) -> SVector<f64, M> {
        let u = match &self.input_limits {
            // max then min, not `clamp`: the limits were checked when set, and this
            // keeps the step free of `clamp`'s panic path.
            Some((lower, upper)) => u.zip_zip_map(lower, upper, |v, lo, hi| v.max(lo).min(hi)),
            None => u,
        };
        self.last_input = u;
        u
    }

    /// Clamps every input the controller returns to [`lower`, `upper`] (±inf for no
    /// limit), as the actuators will. The clamped input is also the last input: the
    /// input-penalty law's warm start and the point [`InputLinearisation::EveryStep`]
    /// re-linearises at, which should be the input the plant really gets.
    pub fn set_input_limits(
        &mut self,
        lower: SVector<f64, M>,
        upper: SVector<f64, M>,
    ) -> Result<(), FlopError> {
        if let Some(index) = (0..M).find(|&i| !(lower[i] <= upper[i])) {
            return Err(FlopError::InvalidInputLimits {
                index,
                lower: lower[index],
                upper: upper[index],
            });
        }
        self.input_limits = Some((lower, upper));
        Ok(())
    }

    /// Forgets the last input (the warm start and re-linearisation point): the next
    /// step starts from u_T.
    pub fn reset(&mut self) {
        self.last_input = self.u_target;
        self.last_report = None;
    }
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Controller<N, M> for FlopController<P, N, M> {
    fn control(&mut self, _t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        FlopController::control(self, x)
    }
}

/// The error for a state with a non-finite entry: the first such entry. Out of line
/// and cold, so that the control step's check is one branch-free test.
#[cold]
#[inline(never)]
fn non_finite_state<const N: usize>(x: &SVector<f64, N>) -> FlopError {
    let (index, value) = x
        .iter()
        .copied()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .unwrap_or((0, f64::NAN));
    FlopError::NonFiniteState { index, value }
}
