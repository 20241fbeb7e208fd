//! Typed errors of the controllers and the simulator.

use thiserror::Error;

/// Why a FLOP controller cannot be built or cannot compute an input.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum FlopError {
    /// Δτ must be a finite number > 0 whose 1/Δτ is finite too (G = −I/Δτ).
    #[error("invalid tuning: dtau must be finite and > 0, with a finite 1/dtau (above about 5.6e-309), got {0:e}")]
    InvalidDtau(f64),
    /// A weight matrix is not symmetric.
    #[error("invalid tuning: {matrix} must be symmetric (largest asymmetry {asymmetry:e})")]
    NotSymmetric {
        /// Which matrix.
        matrix: &'static str,
        /// max |M_ij − M_ji|.
        asymmetry: f64,
    },
    /// R must be positive definite.
    #[error("invalid tuning: R must be positive definite (its Cholesky factorisation fails)")]
    NotPositiveDefinite,
    /// Q or S must be positive semi-definite.
    #[error("invalid tuning: {matrix} must be positive semi-definite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveSemiDefinite {
        /// Which matrix.
        matrix: &'static str,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// A cost setting holds NaN or an infinity.
    #[error("invalid tuning: {what} holds a non-finite value")]
    NonFiniteSetting {
        /// Which setting.
        what: &'static str,
    },
    /// The cost uses a term this law does not implement.
    #[error("the {law} does not handle {term}; {hint}")]
    UnsupportedCost {
        /// The law.
        law: &'static str,
        /// The term it cannot handle.
        term: &'static str,
        /// What to do instead.
        hint: &'static str,
    },
    /// No input holds the target as an equilibrium: φ(x_T) + C is not in the range of
    /// B = h(x_T).
    #[error(
        "the target is not an equilibrium for any input: |(I − B B⁺)(φ(x_T) + C)| = {residual:e}"
    )]
    TargetNotEquilibrium {
        /// The part of φ(x_T) + C that no input can cancel.
        residual: f64,
    },
    /// The plant's target evaluation produced NaN or an infinity.
    #[error("the plant is not finite at the target state")]
    NonFiniteTarget,
    /// A state component is NaN or infinite.
    #[error("state component {index} is not finite ({value})")]
    NonFiniteState {
        /// Which component.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Input limits with a lower bound above its upper bound (or NaN).
    #[error("invalid input limits: input {index} has lower limit {lower} above upper limit {upper}; give lower ≤ upper, with ±inf for none")]
    InvalidInputLimits {
        /// Which input.
        index: usize,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// An entry of the plant's model (φ, its Jacobian, h or γ) is NaN or infinite at
    /// this state: a 0/0 at a kink of a function, or an overflow.
    #[error("{quantity} is not finite at this state: its entry [{row}, {column}] is {value} (a 0/0 at a kink of a function, or an overflow; `docs/dsl.md` lists the kinks and the values the derivatives take there)")]
    NonFiniteModel {
        /// Which quantity: "the Jacobian ∂f/∂x", "the input matrix h(x)", "the
        /// penalty gradient ∂g/∂x" or "the drift φ(x)".
        quantity: &'static str,
        /// The entry's row: the state whose rate it is (`g` for the penalty).
        row: &'static str,
        /// The entry's column: the state (or input) it is a derivative by; empty for
        /// a vector.
        column: &'static str,
        /// Its value.
        value: f64,
    },
    /// A parameter given at run time is NaN or infinite.
    #[error("parameter `{name}` must be finite, got {value}")]
    NonFiniteParameter {
        /// Its name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// Matrices of mismatched or empty shapes were given to a solver.
    #[error("invalid shapes: {what}")]
    InvalidShape {
        /// What does not fit.
        what: &'static str,
    },
    /// Φ(x)ᵀ + G is singular (or numerically so) at this state.
    #[error("the system matrix Φ(x)ᵀ + G is singular at this state (pivot ratio {pivot_ratio:e}); change dtau or G")]
    SingularSystem {
        /// Smallest |pivot| of its LU factorisation over the size of its terms.
        pivot_ratio: f64,
    },
    /// The Riccati equation has no stabilising solution.
    #[error("no stabilising Riccati solution: {reason}")]
    NotStabilisable {
        /// What failed.
        reason: &'static str,
    },
    /// The Riccati solver's refined residual stayed too large.
    #[error("the Riccati solution is inaccurate (relative residual {relative_residual:e} > 1e-9)")]
    RiccatiInaccurate {
        /// ‖residual‖ over the size of its terms.
        relative_residual: f64,
    },
    /// The input-penalty law's Newton iteration did not converge.
    #[error("the input-penalty law did not converge: |grad| = {gradient_norm:e} after {iterations} iterations")]
    InputSolveFailed {
        /// Steps taken.
        iterations: usize,
        /// ‖∇Ψ‖∞ at the last iterate.
        gradient_norm: f64,
    },
    /// An iterative choice of G did not converge.
    #[error("{what} did not converge ({iterations} iterations)")]
    NotConverged {
        /// Which procedure.
        what: &'static str,
        /// Iterations taken.
        iterations: usize,
    },
    /// The law produced NaN or an infinity (for example from an overflowing plant).
    #[error("the control law produced a non-finite input")]
    NonFiniteOutput,
    /// A finite setting outside the range the law accepts.
    #[error("invalid setting: {what} is {value}; {allowed}")]
    SettingOutOfRange {
        /// Which setting.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The range it must be in.
        allowed: &'static str,
    },
}
