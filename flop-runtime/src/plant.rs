//! The interface between a generated plant and the controllers that run it.

use nalgebra::{SMatrix, SVector};

/// The cost settings of a plant, for E = ½(x−x_T)ᵀQ(x−x_T) + ½ẋᵀSẋ +
/// ½(u−u_T)ᵀR(u−u_T) + g(x) + g(u), and the FLOP horizon Δτ (G = −I/Δτ). The `plant!` macro provides the
/// defaults declared in the DSL; every entry may be changed at run time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostSpec<const N: usize, const M: usize> {
    /// The target state x_T.
    pub target: SVector<f64, N>,
    /// The state weight Q (symmetric, positive semi-definite).
    pub q: SMatrix<f64, N, N>,
    /// The state-derivative weight S of the S-weighted law (thesis eq 94-97).
    pub s: SMatrix<f64, N, N>,
    /// The input weight R (symmetric, positive definite).
    pub r: SMatrix<f64, M, M>,
    /// The FLOP horizon Δτ > 0.
    pub dtau: f64,
}

/// φ(x), Φ(x) = ∂φ/∂x, h(x) and γ(x) = ∂g/∂x from one evaluation that shares every
/// temporary: the controller's hot path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FusedEval<const N: usize, const M: usize> {
    /// The drift φ(x).
    pub drift: SVector<f64, N>,
    /// Φ(x) = ∂φ/∂x, with `phi_jacobian[(i, k)]` = ∂φ_i/∂x_k.
    pub phi_jacobian: SMatrix<f64, N, N>,
    /// The input matrix h(x) = ∂f/∂u.
    pub input_matrix: SMatrix<f64, N, M>,
    /// γ(x) = ∂g/∂x, the gradient of the penalty.
    pub penalty_gradient: SVector<f64, N>,
}

/// A plant ẋ = f(x, u) = φ(x) + h(x)·u + C with N states and M inputs, as generated
/// by [`plant!`](macro@crate::plant). Every method is straight-line code without allocation.
pub trait Plant<const N: usize, const M: usize> {
    /// The plant's name, as declared.
    const NAME: &'static str;
    /// The states' names, in order.
    const STATE_NAMES: [&'static str; N];
    /// The inputs' names, in order.
    const INPUT_NAMES: [&'static str; M];
    /// Whether the plant declares an input penalty g(u) (thesis eq 108-110).
    const HAS_INPUT_PENALTY: bool;
    /// Which states are angles (`state { theta: angle }` in the DSL): compared with
    /// their target modulo a turn by the laws, the simulator's running cost, the NMPC
    /// baseline and the campaigns ([`crate::angles`]). The plant's equations must be
    /// 2π-periodic in them. The default declares none.
    const ANGLE_STATES: [bool; N] = [false; N];
    /// Which states are disturbances (`state { d: disturbance }` in the DSL): constant
    /// in the model (ḋ = 0), found by an estimator from the plant's measurements, and
    /// never an error for the controller, whose target takes the state's value at every
    /// step (offset-free control, `docs/theory.md` §26). The default declares none.
    const DISTURBANCE_STATES: [bool; N] = [false; N];

    /// The names of the plant's named penalty terms (`penalty obstacle = ..;` in the
    /// DSL), in declaration order: their sum is g(x). Empty for a plant whose g has no
    /// named terms.
    const PENALTY_TERMS: &'static [&'static str] = &[];

    /// The cost settings declared in the DSL.
    fn default_cost() -> CostSpec<N, M>;
    /// f(x, u).
    fn dynamics(&self, state: &SVector<f64, N>, input: &SVector<f64, M>) -> SVector<f64, N>;
    /// The drift φ(x).
    fn drift(&self, state: &SVector<f64, N>) -> SVector<f64, N>;
    /// The input matrix h(x) = ∂f/∂u.
    fn input_matrix(&self, state: &SVector<f64, N>) -> SMatrix<f64, N, M>;
    /// The constant offset C: the summands of f(x, 0) that depend on no state.
    fn offset(&self) -> SVector<f64, N>;
    /// Φ(x) = ∂φ/∂x.
    fn drift_jacobian(&self, state: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// ∂(h(x)·u)/∂x at (x, u): the 𝒜 of thesis eq 93 when taken at (x_T, u_T).
    fn input_jacobian(
        &self,
        state: &SVector<f64, N>,
        input: &SVector<f64, M>,
    ) -> SMatrix<f64, N, N>;
    /// The penalty g(x).
    fn penalty(&self, state: &SVector<f64, N>) -> f64;
    /// γ(x) = ∂g/∂x.
    fn penalty_gradient(&self, state: &SVector<f64, N>) -> SVector<f64, N>;
    /// Each named penalty term's value at `state`, in [`Plant::PENALTY_TERMS`] order,
    /// written to the first entries of `values` (as many as both hold). The default,
    /// for a plant without named terms, writes nothing.
    fn penalty_term_values(&self, state: &SVector<f64, N>, values: &mut [f64]) {
        let _ = (state, values);
    }
    /// The input penalty g(u).
    fn input_penalty(&self, input: &SVector<f64, M>) -> f64;
    /// ∂g(u)/∂u.
    fn input_penalty_gradient(&self, input: &SVector<f64, M>) -> SVector<f64, M>;
    /// ∂²g(u)/∂u².
    fn input_penalty_hessian(&self, input: &SVector<f64, M>) -> SMatrix<f64, M, M>;
    /// φ, Φ, h and γ in one evaluation.
    fn fused(&self, state: &SVector<f64, N>) -> FusedEval<N, M>;

    /// As [`Plant::fused`], with `phi_jacobian` holding Φ̃ = Φ(x) + ∂(h(x)·u)/∂x at
    /// (x, `input`), the Jacobian of f: what a law re-linearised about the last input
    /// needs, from one body (`plant!` emits it). The default adds
    /// [`Plant::input_jacobian`] to [`Plant::fused`].
    fn fused_relinearised(
        &self,
        state: &SVector<f64, N>,
        input: &SVector<f64, M>,
    ) -> FusedEval<N, M> {
        let mut eval = self.fused(state);
        eval.phi_jacobian += self.input_jacobian(state, input);
        eval
    }

    /// Which rows of h(x) can be non-zero: `false` at row i promises that h_i(x) = 0
    /// for every x, so that no input acts on state i directly and λ_i never reaches
    /// u = u_T + R⁻¹Bᵀλ. `plant!` emits the structural pattern; the default claims
    /// nothing. `FlopController` skips the costate entries that cannot reach the input.
    const INPUT_ROWS: [bool; N] = [true; N];

    /// Whether [`Plant::solve_shifted_transpose`] is an elimination planned for the
    /// plant's sparsity, without pivoting (what `plant!` emits), rather than the pivoted
    /// default.
    const STRUCTURED_SOLVE: bool = false;

    /// Solves (Φ̃ᵀ + g I) λ = rhs, for a Φ̃ with the sparsity of Φ + ∂(h u)/∂x; returns λ
    /// and its [`Pivots`]: the smallest |pivot| and the size of the terms,
    /// max(|g|, max |Φ̃_ij|) (a pivot that cancelled to rounding noise is small against
    /// them). The default is the
    /// pivoted solve of
    /// [`crate::linalg::solve`]; `plant!` emits a straight-line elimination that skips
    /// the structural zeros and does not pivot, so callers check the pivot and fall
    /// back to the default when it is small (as `FlopController` does).
    fn solve_shifted_transpose(
        &self,
        phi: &SMatrix<f64, N, N>,
        shift: Shift,
        rhs: &SVector<f64, N>,
    ) -> (SVector<f64, N>, Pivots) {
        let g = shift.g();
        let scale = phi.amax().max(g.abs());
        let (lambda, smallest) =
            crate::linalg::solve(phi.transpose() + SMatrix::<f64, N, N>::identity() * g, *rhs);
        (lambda, Pivots { smallest, scale })
    }

    /// Solves M λ = rhs for the S-weighted law's system M = Φ̃ᵀ(I − S B R₁⁻¹Bᵀ) + g I
    /// (eq 97), assembled by the caller; returns λ and its [`Pivots`] (the size of the
    /// terms is max |M_ij|). The default is the pivoted solve; `plant!` emits an
    /// elimination planned for the pattern that any S and R give the plant's Φ̃ and h,
    /// without pivoting, which callers guard as for [`Plant::solve_shifted_transpose`].
    fn solve_weighted_system(
        &self,
        system: &SMatrix<f64, N, N>,
        rhs: &SVector<f64, N>,
    ) -> (SVector<f64, N>, Pivots) {
        let (lambda, smallest) = crate::linalg::solve(*system, *rhs);
        (
            lambda,
            Pivots {
                smallest,
                scale: system.amax(),
            },
        )
    }
}

/// The scalar shift g of the system Φ̃ᵀ + g I (g = −1/Δτ for G = −I/Δτ) and its
/// reciprocal, formed once, when the controller is set up: the planned elimination of
/// [`Plant::solve_shifted_transpose`] multiplies by 1/g where a pivot is g alone, rather
/// than dividing on every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shift {
    g: f64,
    inv: f64,
}

impl Shift {
    /// The shift `g` and 1/g (±inf for g = 0, as `1.0 / g` gives it).
    pub fn new(g: f64) -> Self {
        Self { g, inv: 1.0 / g }
    }

    /// g.
    #[inline]
    pub fn g(&self) -> f64 {
        self.g
    }

    /// 1/g.
    #[inline]
    pub fn inv(&self) -> f64 {
        self.inv
    }
}

/// The pivots of an elimination, against the size of the matrix's terms: what a
/// caller needs to judge whether to trust an elimination that did not pivot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pivots {
    /// The smallest |pivot| (0 for an exactly singular matrix).
    pub smallest: f64,
    /// The size of the terms, max |entry|.
    pub scale: f64,
}

impl Pivots {
    /// smallest / scale: 0 for a zero matrix.
    pub fn ratio(&self) -> f64 {
        if self.scale > 0.0 {
            self.smallest / self.scale
        } else {
            0.0
        }
    }

    /// Whether [`Pivots::ratio`] exceeds `ratio`, tested without the division (the
    /// control step makes this test every time). False for NaN pivots.
    #[inline]
    pub fn exceed(&self, ratio: f64) -> bool {
        self.smallest > ratio * self.scale
    }
}

/// A plant whose parameters can be read and changed at run time: every plant `plant!`
/// generates (its `params { .. }` block becomes [`PlantParams::Params`]). The
/// controllers use it to change parameters while they run
/// ([`FlopController::set_params`](crate::FlopController::set_params)), refreshing only
/// what a changed parameter can reach.
pub trait PlantParams {
    /// The parameter struct (`<Name>Params`).
    type Params: Copy + PartialEq + core::fmt::Debug;
    /// The parameters' names, in declaration order (actuator rates `<input>_k` last).
    const PARAM_NAMES: &'static [&'static str];
    /// Whether the dynamics f(x, u) read parameter `i` (in [`PlantParams::PARAM_NAMES`]
    /// order). A parameter read only by the penalties g(x) and g(u) changes nothing a
    /// controller caches: moving an obstacle costs nothing beyond the next step.
    const PARAM_IN_DYNAMICS: &'static [bool];
    /// The parameters.
    fn params(&self) -> &Self::Params;
    /// The parameters, to change. A controller's own plant is changed through the
    /// controller instead, which refreshes what it caches.
    fn params_mut(&mut self) -> &mut Self::Params;
    /// Parameter `index` (in [`PlantParams::PARAM_NAMES`] order), `None` past the end.
    fn param(params: &Self::Params, index: usize) -> Option<f64>;
    /// Parameter `index`, to change; `None` past the end.
    fn param_mut(params: &mut Self::Params, index: usize) -> Option<&mut f64>;
}
