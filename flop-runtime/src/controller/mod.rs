//! The FLOP feedback laws, in tracking form, with h(x)·u linearised as in eq 93:
//! B = h(x_T), 𝒜 = ∂(h(x)u)/∂x at (x_T, u_T), Φ̃ = Φ + 𝒜, u_T = −B⁺ (φ(x_T) + C).
//!
//! - eq 84 (`plain`): u = u_T + R⁻¹ Bᵀ λ,  (Φ̃(x)ᵀ + G) λ = Q (x − x_T) + γ(x),
//!   G = −I/Δτ;
//! - eq 97 (`weighted`), when S ≠ 0: ½(ẋ − ẋ_T)ᵀS(ẋ − ẋ_T) with ẋ = d(x) + B u,
//!   d = φ(x) + 𝒜 (x − x_T) + C, adds BᵀS (ẋ − ẋ_T) to the stationarity in u and
//!   Φ̃ᵀ S (ẋ − ẋ_T) to the costate equation;
//! - eq 108-110 (`input_penalty`), when the plant has g(u): λ as in eq 84, then u
//!   from R (u − u_T) + ∇g(u) − Bᵀλ = 0 by a safeguarded Newton iteration.
//!
//! The rooms: `setup` holds what the cost, the target and the plant's parameters
//! determine, rebuilt by the run-time changes of `changes` (target, reference,
//! parameters, cost); `linearisation` is the per-step linearisation of h(x)·u;
//! `costate` is the one guarded costate solve (the plant's planned elimination when
//! its pivots are sound, else the pivoted solve, which also diagnoses a non-finite
//! model); `saturation` brings an input back into its limits (per input, or as a
//! whole); `disturbance` makes the target follow the disturbance states. The derivations, and the signs the thesis gets wrong, are in
//! `docs/theory.md`.

mod changes;
#[cfg(feature = "std")]
mod clipped;
mod costate;
mod disturbance;
mod input_penalty;
mod linearisation;
mod plain;
mod saturation;
mod setup;
mod weighted;

use nalgebra::{SMatrix, SVector};

use crate::angles;
use crate::error::FlopError;
use crate::input_solve::{NewtonSettings, SolveReport};
use crate::linalg;
use crate::plant::{CostSpec, Plant};

#[cfg(feature = "std")]
pub use clipped::Push;
pub use costate::{SINGULAR_PIVOT_RATIO, STRUCTURED_PIVOT_RATIO};
pub use linearisation::{InputLinearisation, LocalModel};
pub use saturation::Saturation;

/// Input limits as (lower, upper), each entry's interval holding a finite input.
pub type InputBox<const M: usize> = (SVector<f64, M>, SVector<f64, M>);

/// What a controller that sees the plant through an estimator believes: the estimate
/// and the standard deviation of each of its entries (the square roots of the
/// covariance's diagonal). The simulator records it with every sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<const N: usize> {
    /// The estimated state.
    pub mean: SVector<f64, N>,
    /// Each entry's standard deviation.
    pub std_dev: SVector<f64, N>,
}
use setup::{InputReference, Law, Operating, Tuning};

/// A feedback controller: the simulator's view of FLOP, LQR and the others.
pub trait Controller<const N: usize, const M: usize> {
    /// Why the controller could not give an input.
    type Error: core::error::Error + 'static;

    /// The input to apply at time `t` in state `x`.
    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, Self::Error>;

    /// The index of the phase the controller is in ([`crate::phases`]): 0 for a
    /// controller without phases. The simulator records it with every sample.
    fn phase(&self) -> usize {
        0
    }

    /// The names of the penalty terms the controller can report (its plant's
    /// [`Plant::PENALTY_TERMS`]); none by default.
    fn penalty_terms(&self) -> &'static [&'static str] {
        &[]
    }

    /// The penalty terms' values as the controller sees them at `x` (its own plant's
    /// parameters, such as an obstacle's sensed position; angle states near its
    /// target), into the first entries of `values`. The simulator records them.
    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        let _ = (x, values);
    }

    /// The limits (lower, upper) the controller keeps its input in, if it has any: the
    /// one input-limit setting that an [`Estimated`](crate::sensors::Estimated)
    /// controller's filter and the simulator read (or refuse, when theirs disagree).
    fn input_limits(&self) -> Option<InputBox<M>> {
        None
    }

    /// The input the law asked for at the last step, when the controller's limits
    /// changed it (`None` when they did not, or it has none). The simulator records
    /// it, so that a run shows which limits acted and by how much.
    fn last_clip(&self) -> Option<SVector<f64, M>> {
        None
    }

    /// The controller's estimate of the state, for one that sees the plant through an
    /// estimator ([`Estimated`](crate::sensors::Estimated)); `None` for one that is
    /// given the state.
    fn estimate(&self) -> Option<Estimate<N>> {
        None
    }

    /// The cost the controller steers by now and its input reference u_T: its target,
    /// weights and u_T as they change (a phase entered, a reference followed, a
    /// disturbance estimated). A run told to ([`CostSource::Controller`](crate::sim::CostSource)) scores its J
    /// by it; `None` (the default) for a controller without one.
    fn current_cost(&self) -> Option<(CostSpec<N, M>, SVector<f64, M>)> {
        None
    }
}

/// A controller borrowed, `&mut dyn Controller` among them: the simulator takes it as
/// it takes the controller itself.
impl<C: Controller<N, M> + ?Sized, const N: usize, const M: usize> Controller<N, M> for &mut C {
    type Error = C::Error;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, C::Error> {
        (**self).control(t, x)
    }

    fn phase(&self) -> usize {
        (**self).phase()
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        (**self).penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        (**self).penalty_term_values(x, values)
    }

    fn input_limits(&self) -> Option<InputBox<M>> {
        (**self).input_limits()
    }

    fn last_clip(&self) -> Option<SVector<f64, M>> {
        (**self).last_clip()
    }

    fn estimate(&self) -> Option<Estimate<N>> {
        (**self).estimate()
    }

    fn current_cost(&self) -> Option<(CostSpec<N, M>, SVector<f64, M>)> {
        (**self).current_cost()
    }
}

/// The FLOP controller for a generated plant `P` (thesis eq 84, eq 97, eq 108-110, as
/// the cost requires); monomorphised per plant, and allocation-free in
/// [`FlopController::control`] and in every run-time change (a new target, reference,
/// parameters or cost).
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
///
/// // A new target while running: u_T is recomputed (here −a x_T = −2).
/// flop.set_target(SVector::from([2.0])).unwrap();
/// assert!((flop.target_input()[0] + 2.0).abs() < 1e-15);
/// ```
#[derive(Clone, Debug)]
pub struct FlopController<P, const N: usize, const M: usize> {
    plant: P,
    cost: CostSpec<N, M>,
    linearisation: InputLinearisation,
    /// Where u_T comes from.
    reference: InputReference<N, M>,
    /// G when it is not −I/Δτ ([`FlopController::set_g`]).
    custom_g: Option<SMatrix<f64, N, N>>,
    /// What the cost's weights and G determine.
    tuning: Tuning<N, M>,
    /// What the target, the reference and the plant's dynamics determine.
    point: Operating<N, M>,
    /// The input-penalty law's Newton iteration.
    newton: NewtonSettings,
    /// The last input, the warm start of the input-penalty law's Newton iteration and
    /// the re-linearisation point ū.
    last_input: SVector<f64, M>,
    /// How the last input-penalty solve went.
    last_report: Option<SolveReport>,
    /// Limits the controller clamps its input to, if any.
    input_limits: Option<(SVector<f64, M>, SVector<f64, M>)>,
    /// A bound on the norm of some inputs (which, and the radius), if any.
    input_norm_limit: Option<([bool; M], f64)>,
    /// How an input outside `input_limits` is brought back.
    saturation: Saturation,
    /// Which group each input is scaled with ([`Saturation::Scale`]).
    saturation_groups: [u8; M],
    /// The last step's input before the box, when the box changed it.
    last_clip: Option<SVector<f64, M>>,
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
        Self::assemble(plant, cost, linearisation, InputReference::Equilibrium)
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
        Self::assemble(
            plant,
            cost,
            linearisation,
            InputReference::Given(u_reference),
        )
    }

    fn assemble(
        plant: P,
        cost: CostSpec<N, M>,
        linearisation: InputLinearisation,
        reference: InputReference<N, M>,
    ) -> Result<Self, FlopError> {
        let tuning = Tuning::new::<P>(&cost, None)?;
        let point = Operating::new(&plant, &cost, &tuning, linearisation, &reference)?;
        Ok(Self {
            last_input: point.u_target,
            plant,
            cost,
            linearisation,
            reference,
            custom_g: None,
            tuning,
            point,
            newton: NewtonSettings::default(),
            last_report: None,
            input_limits: None,
            input_norm_limit: None,
            saturation: Saturation::Clamp,
            saturation_groups: [0; M],
            last_clip: None,
        })
    }

    /// u_T: the input that holds the target (u_T = −B⁺ (φ(x_T) + C)), the given input
    /// reference, or a moving reference's feed-forward B⁺(ẋ_T − φ(x_T) − C).
    pub fn target_input(&self) -> &SVector<f64, M> {
        &self.point.u_target
    }

    /// B = h(x_T).
    pub fn input_matrix(&self) -> &SMatrix<f64, N, M> {
        &self.point.b
    }

    /// 𝒜 = ∂(h(x)u)/∂x at (x_T, u_T), or zero with [`InputLinearisation::Constant`] and
    /// [`InputLinearisation::EveryStep`].
    pub fn input_jacobian(&self) -> &SMatrix<f64, N, N> {
        &self.point.input_jacobian
    }

    /// G of the closure λ̇ = Gλ.
    pub fn g(&self) -> &SMatrix<f64, N, N> {
        &self.tuning.g
    }

    /// The cost in use (its target is the current one).
    pub fn cost(&self) -> &CostSpec<N, M> {
        &self.cost
    }

    /// The plant the controller evaluates. Change its parameters through
    /// [`FlopController::set_params`], which refreshes what they determine.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The linearisation of h(x)·u in use.
    pub fn linearisation(&self) -> InputLinearisation {
        self.linearisation
    }

    /// ẋ_T of a moving reference ([`FlopController::set_reference`]); zero for a fixed
    /// target.
    pub fn target_rate(&self) -> &SVector<f64, N> {
        &self.point.target_rate
    }

    /// |B u_T + φ(x_T) + C − ẋ_T|: the part of the moving reference's rate that no
    /// input gives (0 for an equilibrium, or a reference the plant can follow).
    pub fn reference_residual(&self) -> f64 {
        self.point.reference_residual
    }

    /// The last input computed (u_T before the first step): the warm start of the
    /// input-penalty law and the re-linearisation point ū.
    pub fn last_input(&self) -> &SVector<f64, M> {
        &self.last_input
    }

    /// The limits the controller keeps its input in ([`FlopController::set_input_limits`]),
    /// if set: (lower, upper).
    pub fn input_limits(&self) -> Option<InputBox<M>> {
        self.input_limits
    }

    /// How an input outside the limits is brought back (the clamp by default).
    pub fn saturation(&self) -> Saturation {
        self.saturation
    }

    /// Sets how an input outside the limits is brought back: per input
    /// ([`Saturation::Clamp`]) or as a whole, keeping the push's direction
    /// ([`Saturation::Scale`]).
    pub fn set_saturation(&mut self, saturation: Saturation) {
        self.saturation = saturation;
    }

    /// Groups the inputs for [`Saturation::Scale`]: inputs of one group (`groups[i]`,
    /// any label below M) are scaled together, each group on its own. For inputs that
    /// serve separate tasks (a car's steering, and its torques that hold the speed):
    /// one group would let a saturated torque shrink the steering too. All in one
    /// group by default.
    pub fn set_saturation_groups(&mut self, groups: [u8; M]) -> Result<(), FlopError> {
        if let Some(i) = (0..M).find(|&i| groups[i] as usize >= M) {
            return Err(FlopError::SettingOutOfRange {
                what: "a saturation group",
                value: f64::from(groups[i]),
                allowed: "a label below the number of inputs",
            });
        }
        self.saturation_groups = groups;
        Ok(())
    }

    /// The last step's input as the law asked for it, when the limits changed it
    /// (`None` when the last input was within them, or before the first step); the
    /// input given is [`FlopController::last_input`].
    pub fn last_clip(&self) -> Option<SVector<f64, M>> {
        self.last_clip
    }

    /// How the last input-penalty solve went (`None` for the other laws).
    pub fn last_solve(&self) -> Option<SolveReport> {
        self.last_report
    }

    /// Sets the Newton iteration of the input-penalty law (no effect on the others).
    pub fn set_newton_settings(&mut self, new: NewtonSettings) {
        self.newton = new;
    }

    /// The FLOP input at state `x`. Angle states ([`Plant::ANGLE_STATES`]) are first
    /// moved to within half a turn of their target ([`angles::near_target`]). The
    /// input-penalty law starts its Newton iteration from the previous input, and
    /// re-linearisation uses it too, hence `&mut self`. A step that fails forgets that
    /// input (as [`FlopController::reset`] does): an input at which the re-linearised
    /// system is singular for every state would otherwise fail every later step too.
    /// A plant with disturbance states ([`Plant::DISTURBANCE_STATES`]) first moves the
    /// target's disturbance entries to `x`'s (offset-free control, `docs/theory.md`
    /// §26); the target then keeps them.
    #[inline]
    pub fn control(&mut self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        if disturbance::any(&P::DISTURBANCE_STATES) {
            self.follow_disturbances(x)?;
        }
        if self.point.fast {
            self.plain_fixed_step(x)
        } else {
            self.general_step(x)
        }
    }

    /// Every law and linearisation but the hot path: the laws that read the last
    /// input. A failed step resets it to u_T, so that it cannot poison the steps after
    /// it.
    #[inline(never)]
    fn general_step(&mut self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        let law = self.point.law;
        let step = self.measured(x).and_then(|x| {
            let u = match &law {
                Law::Plain => self.plain_step(&x),
                Law::Weighted(terms) => self.weighted_step(&x, terms),
                Law::InputPenalty => self.input_penalty_step(&x),
            }?;
            self.finish(u)
        });
        if step.is_err() {
            self.last_input = self.point.u_target;
        }
        step
    }

    /// The state the laws evaluate at: `x`, checked finite, with its angle states
    /// within half a turn of their target.
    #[inline]
    fn measured(&self, x: &SVector<f64, N>) -> Result<SVector<f64, N>, FlopError> {
        if !linalg::all_finite(x) {
            return Err(non_finite_state(x));
        }
        Ok(angles::near_target(x, &self.cost.target, &P::ANGLE_STATES))
    }

    /// The costate λ of the law at `x`: (Φ̃ᵀ + G) λ = Q (x − x_T) + γ(x) for eq 84 and
    /// eq 108-110; [Φ̃ᵀ (I − S B R₁⁻¹ Bᵀ) + G] λ = Q (x − x_T) + γ(x) + Φ̃ᵀ S (I − B R₁⁻¹
    /// Bᵀ S)(d(x) + B u_T − ẋ_T) for eq 97.
    pub fn costate(&self, x: &SVector<f64, N>) -> Result<SVector<f64, N>, FlopError> {
        let x = self.measured(x)?;
        match &self.point.law {
            Law::Weighted(terms) => self.weighted_costate_at(&x, terms).map(|s| s.lambda),
            Law::Plain | Law::InputPenalty => self.eq84_costate(&x).map(|(_, lambda)| lambda),
        }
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

    /// Clamps a finite input to the input limits if set (the norm bound first, which
    /// keeps the direction, then the box) and keeps it as the last input.
    #[inline]
    fn keep(&mut self, u: SVector<f64, M>) -> SVector<f64, M> {
        let u = match &self.input_norm_limit {
            Some((inputs, radius)) => {
                let norm =
                    SVector::<f64, M>::from_fn(|i, _| if inputs[i] { u[i] } else { 0.0 }).norm();
                // `norm > radius` is false for a NaN norm, which `finish` has ruled out.
                if norm > *radius {
                    let shrink = radius / norm;
                    SVector::from_fn(|i, _| if inputs[i] { u[i] * shrink } else { u[i] })
                } else {
                    u
                }
            }
            None => u,
        };
        let kept = match &self.input_limits {
            Some((lower, upper)) => saturation::saturate(
                self.saturation,
                &self.saturation_groups,
                u,
                &self.point.u_target,
                lower,
                upper,
            ),
            None => u,
        };
        self.last_clip = (kept != u).then_some(u);
        self.last_input = kept;
        kept
    }

    /// Forgets the last input (the warm start and re-linearisation point): the next
    /// step starts from u_T.
    pub fn reset(&mut self) {
        self.last_input = self.point.u_target;
        self.last_report = None;
        self.last_clip = None;
    }
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Controller<N, M> for FlopController<P, N, M> {
    type Error = FlopError;

    fn control(&mut self, _t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        FlopController::control(self, x)
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        P::PENALTY_TERMS
    }

    fn input_limits(&self) -> Option<InputBox<M>> {
        self.input_limits
    }

    fn last_clip(&self) -> Option<SVector<f64, M>> {
        self.last_clip
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        let x = angles::near_target(x, &self.cost.target, &P::ANGLE_STATES);
        self.plant.penalty_term_values(&x, values);
    }

    fn current_cost(&self) -> Option<(CostSpec<N, M>, SVector<f64, M>)> {
        Some((self.cost, self.point.u_target))
    }
}

/// The error for a state with a non-finite entry: the first such entry. Out of line
/// and cold, so that the control step's check is one branch-free test.
#[cold]
#[inline(never)]
pub(crate) fn non_finite_state<const N: usize>(x: &SVector<f64, N>) -> FlopError {
    let (index, value) = x
        .iter()
        .copied()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .unwrap_or((0, f64::NAN));
    FlopError::NonFiniteState { index, value }
}
