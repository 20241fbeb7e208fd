//! Phases: a FLOP controller whose cost (target, weights, Δτ), input reference and
//! parameters change when a condition on (t, x) is met, as the rocket's flip, re-entry
//! and descent (thesis eq 134) or a cruise that brakes at a given time.
//!
//! A [`Schedule`] holds the phases in order. Every control period it evaluates the
//! current phase's [`Switch`] on (t, x); when it holds, the schedule enters the next
//! phase, and goes on while the next one's switch holds too (a phase whose exit holds
//! on arrival is passed through in the same period). The order is monotone: a
//! schedule never goes back, so a condition that holds and then stops holding (a
//! pitch that overshoots and returns) cannot switch it back and forth. Every phase is
//! checked when the schedule is built (its cost, input reference and parameters, by
//! building its set-up at the plant's parameters then), so a phase with an invalid
//! cost is refused at once, with its index, not when the flight reaches it.
//!
//! Entering a phase re-makes the controller's set-up (u_T, B, 𝒜, the law's matrices:
//! the cost of a few steps, without allocation) from the plant's parameters at that
//! moment, so parameters changed while running (a mass that burns off) are honoured.

use nalgebra::SVector;

use crate::angles;
use crate::controller::{Controller, FlopController, InputLinearisation};
use crate::error::FlopError;
use crate::plant::{CostSpec, Plant, PlantParams};

/// A condition of your own on (t, x) and the controller's parameters, for
/// [`Switch::When`]: any `Fn(f64, &SVector<f64, N>, &P::Params) -> bool` is one (a plain
/// function, or a closure that captures what it compares with, such as a waypoint), and
/// so is a type of your own that implements it.
pub trait Condition<P: PlantParams, const N: usize> {
    /// Whether the condition holds at time `t` in state `x`, the controller's
    /// parameters being `params`.
    fn holds(&self, t: f64, x: &SVector<f64, N>, params: &P::Params) -> bool;
}

impl<P, F, const N: usize> Condition<P, N> for F
where
    P: PlantParams,
    F: Fn(f64, &SVector<f64, N>, &P::Params) -> bool,
{
    fn holds(&self, t: f64, x: &SVector<f64, N>, params: &P::Params) -> bool {
        self(t, x, params)
    }
}

/// The condition type of a [`Switch`] whose own conditions are plain functions (the
/// default).
pub type ConditionFn<P, const N: usize> =
    fn(f64, &SVector<f64, N>, &<P as PlantParams>::Params) -> bool;

/// When a phase ends. `W` is the type of the conditions of your own
/// ([`Switch::When`]): plain functions by default; a closure (one type for the whole
/// schedule: a function that returns the closure, called once per phase, gives one) or
/// a type of yours that implements [`Condition`].
#[derive(Clone, Copy)]
pub enum Switch<P: PlantParams, const N: usize, W = ConditionFn<P, N>> {
    /// Never: the last phase.
    Never,
    /// At time t ≥ this, in seconds.
    AtTime(f64),
    /// When state `state` is at or above `value`.
    StateAbove {
        /// The state's index.
        state: usize,
        /// The level.
        value: f64,
    },
    /// When state `state` is at or below `value`.
    StateBelow {
        /// The state's index.
        state: usize,
        /// The level.
        value: f64,
    },
    /// On arrival: when the weighted distance to the phase's target,
    /// |diag(`weights`) (x − x_T)|₂ (angle states modulo a turn), is at most `radius`.
    /// Weights of 0 leave a state out (arrival in position whatever the speed).
    Near {
        /// The arrival radius.
        radius: f64,
        /// The weight of each state in the distance.
        weights: SVector<f64, N>,
    },
    /// A condition of your own on (t, x) and the controller's parameters now, such as
    /// a pitch computed from a quaternion, an altitude that depends on a speed and a
    /// deceleration the phase has set, or the tip near a waypoint the closure holds.
    When(W),
    /// Never made (it holds no value): it ties the plant's type to the switch, which
    /// only the default condition type names otherwise.
    #[doc(hidden)]
    Unreachable(
        core::convert::Infallible,
        core::marker::PhantomData<fn() -> P>,
    ),
}

impl<P: PlantParams, const N: usize, W> core::fmt::Debug for Switch<P, N, W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Switch::Never => f.write_str("Never"),
            Switch::AtTime(at) => f.debug_tuple("AtTime").field(at).finish(),
            Switch::StateAbove { state, value } => f
                .debug_struct("StateAbove")
                .field("state", state)
                .field("value", value)
                .finish(),
            Switch::StateBelow { state, value } => f
                .debug_struct("StateBelow")
                .field("state", state)
                .field("value", value)
                .finish(),
            Switch::Near { radius, weights } => f
                .debug_struct("Near")
                .field("radius", radius)
                .field("weights", weights)
                .finish(),
            Switch::When(_) => f.write_str("When(..)"),
            Switch::Unreachable(never, _) => match *never {},
        }
    }
}

impl<P: PlantParams, const N: usize, W: Condition<P, N>> Switch<P, N, W> {
    /// [`Switch::When`] with `condition`, a closure whose argument types are taken from
    /// here (`Switch::when(move |t, x, _| x[0] > goal)`).
    pub fn when(condition: W) -> Self
    where
        W: Fn(f64, &SVector<f64, N>, &P::Params) -> bool,
    {
        Switch::When(condition)
    }

    /// Whether the switch holds at (t, x) for a phase with target `target`, the
    /// controller's parameters being `params`; `angles` are the plant's angle states.
    pub fn holds(
        &self,
        t: f64,
        x: &SVector<f64, N>,
        target: &SVector<f64, N>,
        params: &P::Params,
        angles: &[bool; N],
    ) -> bool {
        match self {
            Switch::Never => false,
            Switch::AtTime(at) => t >= *at,
            Switch::StateAbove { state, value } => x[*state] >= *value,
            Switch::StateBelow { state, value } => x[*state] <= *value,
            Switch::Near { radius, weights } => {
                angles::state_error(x, target, angles)
                    .component_mul(weights)
                    .norm()
                    <= *radius
            }
            Switch::When(condition) => condition.holds(t, x, params),
            Switch::Unreachable(never, _) => match *never {},
        }
    }

    /// Why the switch cannot be evaluated, if it cannot.
    fn problem(&self) -> Option<&'static str> {
        let finite = |v: f64| v.is_finite();
        match *self {
            Switch::Never | Switch::When(_) => None,
            Switch::Unreachable(never, _) => match never {},
            Switch::AtTime(at) => (!finite(at)).then_some("its time is not finite"),
            Switch::StateAbove { state, value } | Switch::StateBelow { state, value } => {
                if state >= N {
                    Some("it names a state index beyond the plant's states")
                } else {
                    (!finite(value)).then_some("its level is not finite")
                }
            }
            Switch::Near { radius, weights } => (!(finite(radius)
                && radius >= 0.0
                && weights.iter().all(|w| finite(*w) && *w >= 0.0)))
            .then_some("its radius and weights must be finite and ≥ 0"),
        }
    }
}

/// One phase: a cost, how u_T is found, optionally parameter values, and when it ends
/// (`W`: the type of its own conditions, see [`Switch`]).
#[derive(Clone, Copy)]
pub struct Phase<P: PlantParams, const N: usize, const M: usize, W = ConditionFn<P, N>> {
    /// A name for reports and plots.
    pub name: &'static str,
    /// The phase's cost: target, Q, S, R and Δτ.
    pub cost: CostSpec<N, M>,
    /// The input reference u_T: `None` for the input that holds the target (which must
    /// then be an equilibrium), or given, for a target that is not one (a rocket at
    /// 100 km is not held there by any input).
    pub input: Option<SVector<f64, M>>,
    /// Parameter values the phase sets on entry (`None` keeps the plant's).
    pub params: Option<P::Params>,
    /// When the phase ends.
    pub until: Switch<P, N, W>,
}

impl<P: PlantParams, const N: usize, const M: usize, W> core::fmt::Debug for Phase<P, N, M, W>
where
    P::Params: core::fmt::Debug,
{
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Phase")
            .field("name", &self.name)
            .field("cost", &self.cost)
            .field("input", &self.input)
            .field("params", &self.params)
            .field("until", &self.until)
            .finish()
    }
}

impl<P: PlantParams, const N: usize, const M: usize> Phase<P, N, M> {
    /// A phase with `cost`, the input that holds its target, the plant's parameters,
    /// and no end; its own conditions, if it is given one, a plain function (for a
    /// closure, build it with [`Phase::ending`]).
    pub fn new(name: &'static str, cost: CostSpec<N, M>) -> Self {
        Phase::ending(name, cost, Switch::Never)
    }
}

impl<P: PlantParams, const N: usize, const M: usize, W> Phase<P, N, M, W> {
    /// A phase with `cost`, the input that holds its target and the plant's
    /// parameters, ending when `until` holds; the type of the schedule's own
    /// conditions is `until`'s (a closure's: `Switch::when(move |t, x, _| ..)`).
    pub fn ending(name: &'static str, cost: CostSpec<N, M>, until: Switch<P, N, W>) -> Self {
        Self {
            name,
            cost,
            input: None,
            params: None,
            until,
        }
    }

    /// The phase with a given input reference u_T.
    pub fn with_input(mut self, input: SVector<f64, M>) -> Self {
        self.input = Some(input);
        self
    }

    /// The phase with parameter values set on entry.
    pub fn with_params(mut self, params: P::Params) -> Self {
        self.params = Some(params);
        self
    }

    /// The phase, ending when `switch` holds.
    pub fn until(mut self, switch: Switch<P, N, W>) -> Self {
        self.until = switch;
        self
    }
}

/// Why a [`Schedule`] could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PhaseError {
    /// A schedule needs at least one phase.
    #[error("a schedule needs at least one phase")]
    Empty,
    /// A phase's cost, input reference or parameters are refused.
    #[error("phase {index} (`{name}`): {source}")]
    Invalid {
        /// The phase's index.
        index: usize,
        /// Its name.
        name: &'static str,
        /// Why.
        source: FlopError,
    },
    /// A phase's switch cannot be evaluated.
    #[error("phase {index} (`{name}`): its switch is invalid: {reason}")]
    InvalidSwitch {
        /// The phase's index.
        index: usize,
        /// Its name.
        name: &'static str,
        /// Why.
        reason: &'static str,
    },
}

/// A FLOP controller that runs `K` phases in order (see the module documentation).
///
/// # Example
/// ```
/// use flop_runtime::phases::{Phase, Schedule, Switch};
/// use flop_runtime::{plant, Controller, Plant, SVector};
///
/// plant! {
///     /// A cart on a rail.
///     Cart {
///         state { p, v }
///         input { f }
///         dynamics { der(p) = v; der(v) = f; }
///         cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.5; }
///     }
/// }
///
/// // Go to p = 1, then, once past 0.9, to p = 3.
/// let mut first = Cart::default_cost();
/// first.target = SVector::from([1.0, 0.0]);
/// let mut second = first;
/// second.target = SVector::from([3.0, 0.0]);
/// let mut schedule = Schedule::new(
///     Cart::default(),
///     [
///         Phase::new("first", first).until(Switch::StateAbove { state: 0, value: 0.9 }),
///         Phase::new("second", second),
///     ],
/// )
/// .unwrap();
/// let u = schedule.control(0.0, &SVector::from([0.0, 0.0])).unwrap();
/// assert!(u[0] > 0.0 && schedule.phase() == 0);
/// schedule.control(1.0, &SVector::from([0.95, 0.0])).unwrap();
/// assert_eq!(schedule.phase(), 1);
/// ```
#[derive(Clone)]
pub struct Schedule<
    P: PlantParams,
    const N: usize,
    const M: usize,
    const K: usize,
    W = ConditionFn<P, N>,
> {
    flop: FlopController<P, N, M>,
    phases: [Phase<P, N, M, W>; K],
    current: usize,
    /// When the current phase was entered (0 for the first).
    entered_at: f64,
}

impl<P, const N: usize, const M: usize, const K: usize, W> core::fmt::Debug
    for Schedule<P, N, M, K, W>
where
    P: PlantParams + core::fmt::Debug,
    P::Params: core::fmt::Debug,
    FlopController<P, N, M>: core::fmt::Debug,
{
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Schedule")
            .field("flop", &self.flop)
            .field("phases", &self.phases)
            .field("current", &self.current)
            .field("entered_at", &self.entered_at)
            .finish()
    }
}

impl<P, const N: usize, const M: usize, const K: usize, W> Schedule<P, N, M, K, W>
where
    P: Plant<N, M> + PlantParams,
    W: Condition<P, N>,
{
    /// A schedule of `phases` for `plant`, h(x)·u linearised at each phase's target.
    /// Every phase is checked now.
    pub fn new(plant: P, phases: [Phase<P, N, M, W>; K]) -> Result<Self, PhaseError> {
        Self::with_linearisation(plant, phases, InputLinearisation::AtTarget)
    }

    /// [`Schedule::new`] with the chosen linearisation of h(x)·u.
    pub fn with_linearisation(
        plant: P,
        phases: [Phase<P, N, M, W>; K],
        linearisation: InputLinearisation,
    ) -> Result<Self, PhaseError> {
        let Some(first) = phases.first() else {
            return Err(PhaseError::Empty);
        };
        let invalid = |index: usize| {
            let name = phases[index].name;
            move |source| PhaseError::Invalid {
                index,
                name,
                source,
            }
        };
        for (index, phase) in phases.iter().enumerate() {
            if let Some(reason) = phase.until.problem() {
                return Err(PhaseError::InvalidSwitch {
                    index,
                    name: phase.name,
                    reason,
                });
            }
        }
        let original = *plant.params();
        // Built for the first phase's cost with a given input of zero: the target then
        // need not be an equilibrium; entering the phase below sets its own u_T.
        let mut flop = FlopController::with_input_reference(
            plant,
            first.cost,
            linearisation,
            SVector::zeros(),
        )
        .map_err(invalid(0))?;
        // Each phase is entered in order, as a run enters them, so that a phase that
        // keeps the parameters an earlier one set is checked with those.
        for (index, phase) in phases.iter().enumerate() {
            flop.enter(&phase.cost, phase.input, phase.params.as_ref())
                .map_err(invalid(index))?;
        }
        let start = first.params.unwrap_or(original);
        flop.enter(&first.cost, first.input, Some(&start))
            .map_err(invalid(0))?;
        Ok(Self {
            flop,
            phases,
            current: 0,
            entered_at: 0.0,
        })
    }

    /// The controller of the current phase. Change its parameters while running with
    /// [`Schedule::controller_mut`].
    pub fn controller(&self) -> &FlopController<P, N, M> {
        &self.flop
    }

    /// The controller of the current phase, to change: its parameters (a moving
    /// obstacle), its input limits. A phase entered later sets its own cost.
    pub fn controller_mut(&mut self) -> &mut FlopController<P, N, M> {
        &mut self.flop
    }

    /// The phases.
    pub fn phases(&self) -> &[Phase<P, N, M, W>; K] {
        &self.phases
    }

    /// The current phase's index.
    pub fn current(&self) -> usize {
        self.current
    }

    /// When the current phase was entered.
    pub fn entered_at(&self) -> f64 {
        self.entered_at
    }

    /// Enters the next phases while the current one's switch holds at (t, x). A phase
    /// that cannot be entered (its set-up fails at the plant's parameters now) is an
    /// error, and the schedule stays where it was.
    pub fn advance(&mut self, t: f64, x: &SVector<f64, N>) -> Result<(), FlopError> {
        while self.current + 1 < K {
            let phase = &self.phases[self.current];
            let params = self.flop.params();
            if !phase
                .until
                .holds(t, x, &phase.cost.target, params, &P::ANGLE_STATES)
            {
                break;
            }
            let next = &self.phases[self.current + 1];
            self.flop
                .enter(&next.cost, next.input, next.params.as_ref())?;
            self.current += 1;
            self.entered_at = t;
        }
        Ok(())
    }
}

impl<P, const N: usize, const M: usize, const K: usize, W> Controller<N, M>
    for Schedule<P, N, M, K, W>
where
    P: Plant<N, M> + PlantParams,
    W: Condition<P, N>,
{
    type Error = FlopError;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        self.advance(t, x)?;
        self.flop.control(x)
    }

    fn phase(&self) -> usize {
        self.current
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.flop.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.flop.penalty_term_values(x, values)
    }

    fn input_limits(&self) -> Option<crate::controller::InputBox<M>> {
        self.flop.input_limits()
    }

    fn last_clip(&self) -> Option<SVector<f64, M>> {
        self.flop.last_clip()
    }

    fn current_cost(&self) -> Option<(crate::plant::CostSpec<N, M>, SVector<f64, M>)> {
        self.flop.current_cost()
    }
}
