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

/// When a phase ends.
#[derive(Clone, Copy, Debug)]
pub enum Switch<P: PlantParams, const N: usize> {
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
    /// a pitch computed from a quaternion, or an altitude that depends on a speed and
    /// a deceleration the phase has set.
    When(fn(f64, &SVector<f64, N>, &P::Params) -> bool),
}

impl<P: PlantParams, const N: usize> Switch<P, N> {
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
        match *self {
            Switch::Never => false,
            Switch::AtTime(at) => t >= at,
            Switch::StateAbove { state, value } => x[state] >= value,
            Switch::StateBelow { state, value } => x[state] <= value,
            Switch::Near { radius, weights } => {
                angles::state_error(x, target, angles)
                    .component_mul(&weights)
                    .norm()
                    <= radius
            }
            Switch::When(condition) => condition(t, x, params),
        }
    }

    /// Why the switch cannot be evaluated, if it cannot.
    fn problem(&self) -> Option<&'static str> {
        let finite = |v: f64| v.is_finite();
        match *self {
            Switch::Never | Switch::When(_) => None,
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

/// One phase: a cost, how u_T is found, optionally parameter values, and when it ends.
#[derive(Clone, Copy, Debug)]
pub struct Phase<P: PlantParams, const N: usize, const M: usize> {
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
    pub until: Switch<P, N>,
}

impl<P: PlantParams, const N: usize, const M: usize> Phase<P, N, M> {
    /// A phase with `cost`, the input that holds its target, the plant's parameters,
    /// and no end.
    pub fn new(name: &'static str, cost: CostSpec<N, M>) -> Self {
        Self {
            name,
            cost,
            input: None,
            params: None,
            until: Switch::Never,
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
    pub fn until(mut self, switch: Switch<P, N>) -> Self {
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
#[derive(Clone, Debug)]
pub struct Schedule<P: PlantParams, const N: usize, const M: usize, const K: usize> {
    flop: FlopController<P, N, M>,
    phases: [Phase<P, N, M>; K],
    current: usize,
    /// When the current phase was entered (0 for the first).
    entered_at: f64,
}

impl<P, const N: usize, const M: usize, const K: usize> Schedule<P, N, M, K>
where
    P: Plant<N, M> + PlantParams,
{
    /// A schedule of `phases` for `plant`, h(x)·u linearised at each phase's target.
    /// Every phase is checked now.
    pub fn new(plant: P, phases: [Phase<P, N, M>; K]) -> Result<Self, PhaseError> {
        Self::with_linearisation(plant, phases, InputLinearisation::AtTarget)
    }

    /// [`Schedule::new`] with the chosen linearisation of h(x)·u.
    pub fn with_linearisation(
        plant: P,
        phases: [Phase<P, N, M>; K],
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
    pub fn phases(&self) -> &[Phase<P, N, M>; K] {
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

impl<P, const N: usize, const M: usize, const K: usize> Controller<N, M> for Schedule<P, N, M, K>
where
    P: Plant<N, M> + PlantParams,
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
}
