//! The closed-loop simulator: a controller sampled with zero-order hold, the plant
//! integrated between samples with its own step, input saturation, and the running cost;
//! optionally a first-order actuator lag per input, disturbances on chosen states and
//! seeded sensor noise ([`Perturbations`]). A plant whose parameters differ from the
//! controller's is simply a different `plant` argument: the controller keeps its own.
//!
//! Every sample goes to a [`Recorder`]: a [`Trajectory`] keeps them all (bounded by
//! [`SimConfig::max_samples`], checked before anything is allocated), a closure can
//! stream them, so a long run is possible on purpose ([`simulate_into`]). A run that
//! fails returns the samples up to the failure with the error ([`SimFailure`]).

use std::io::Write;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use nalgebra::SVector;
use thiserror::Error;

use crate::controller::Controller;
use crate::error::FlopError;
use crate::plant::{CostSpec, Plant};

/// The integration scheme of the plant between control updates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit Euler, first order.
    Euler,
    /// The classical fourth-order Runge–Kutta scheme.
    #[default]
    Rk4,
}

/// The largest number of integrator steps of one run: time is k · step in f64, exact
/// for integers up to 2⁵³.
const MAX_STEPS: f64 = 9_007_199_254_740_992.0;

/// Settings of a closed-loop run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig<const M: usize> {
    /// Length of the run, in seconds.
    pub horizon: f64,
    /// Control period: the controller is sampled every `control_period` seconds and its
    /// input held (zero-order hold). A whole multiple of `step`.
    pub control_period: f64,
    /// Integrator step, in seconds.
    pub step: f64,
    /// Integration scheme.
    pub integrator: Integrator,
    /// Lower input limits (saturation); `-inf` for none.
    pub u_min: SVector<f64, M>,
    /// Upper input limits; `+inf` for none.
    pub u_max: SVector<f64, M>,
    /// The most samples a [`Trajectory`] may be asked to hold (one per integrator step,
    /// and one at the end): a run that would record more is refused with
    /// [`SimError::TooManySamples`] before anything is allocated. Streaming with
    /// [`simulate_into`] and a recorder of your own has no such bound.
    pub max_samples: usize,
}

/// The default [`SimConfig::max_samples`]: ten million samples, about 1.8 GB for a
/// 13-state, 3-input plant.
pub const DEFAULT_MAX_SAMPLES: usize = 10_000_000;

impl<const M: usize> SimConfig<M> {
    /// A run of `horizon` seconds, control and integration every `step` seconds, RK4,
    /// no saturation.
    pub fn new(horizon: f64, step: f64) -> Self {
        Self {
            horizon,
            control_period: step,
            step,
            integrator: Integrator::Rk4,
            u_min: SVector::repeat(f64::NEG_INFINITY),
            u_max: SVector::repeat(f64::INFINITY),
            max_samples: DEFAULT_MAX_SAMPLES,
        }
    }

    /// The number of integrator steps of the run, checked: at most 2⁵³ (so that time
    /// k · step stays exact), or an error before anything is allocated.
    pub fn steps<E>(&self) -> Result<usize, SimError<E>> {
        self.steps_per_period()?;
        let steps = (self.horizon / self.step).round().max(1.0);
        if !(steps <= MAX_STEPS) || steps > usize::MAX as f64 {
            return Err(SimError::InvalidConfig(
                "the run has more than 2^53 integrator steps: a longer step or a shorter horizon",
            ));
        }
        Ok(steps as usize)
    }

    /// Integrator steps per control period, or an error if the period is not a whole
    /// multiple of the step.
    fn steps_per_period<E>(&self) -> Result<usize, SimError<E>> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(self.horizon) || !ok(self.step) || !ok(self.control_period) {
            return Err(SimError::InvalidConfig(
                "horizon, step and control period must be finite and > 0",
            ));
        }
        let ratio = self.control_period / self.step;
        let k = ratio.round();
        if !(k <= MAX_STEPS) {
            return Err(SimError::InvalidConfig(
                "the control period holds more than 2^53 integrator steps",
            ));
        }
        if k < 1.0 || (ratio - k).abs() > 1e-9 * ratio {
            return Err(SimError::InvalidConfig(
                "the control period must be a whole multiple of the integrator step",
            ));
        }
        if self
            .u_min
            .iter()
            .zip(self.u_max.iter())
            .any(|(lo, hi)| !(lo <= hi))
        {
            return Err(SimError::InvalidConfig("every u_min must be ≤ its u_max"));
        }
        Ok(k as usize)
    }
}

/// Why a run stopped. `E` is the controller's error type ([`Controller::Error`]).
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SimError<E = FlopError> {
    /// The settings are inconsistent.
    #[error("invalid simulation settings: {0}")]
    InvalidConfig(&'static str),
    /// Recording the run in a [`Trajectory`] would take more samples than
    /// [`SimConfig::max_samples`].
    #[error("the run would record {samples} samples, more than the limit of {limit}: take a longer step or a shorter horizon, raise `SimConfig::max_samples`, or stream the samples with `simulate_into`")]
    TooManySamples {
        /// The samples the run would record.
        samples: usize,
        /// [`SimConfig::max_samples`].
        limit: usize,
    },
    /// The controller failed.
    #[error("the controller failed at t = {t}: {source}")]
    Controller {
        /// Time of the failure.
        t: f64,
        /// The controller's error.
        source: E,
    },
    /// The state became NaN or infinite.
    #[error("the state diverged (non-finite) at t = {t}")]
    Diverged {
        /// Time of the failure.
        t: f64,
    },
}

/// A run that stopped early: why, and every sample recorded up to the failure, so that
/// what went wrong can be plotted.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{error}{}", recorded(partial.t.len()))]
pub struct SimFailure<const N: usize, const M: usize, E = FlopError> {
    /// Why the run stopped.
    #[source]
    pub error: SimError<E>,
    /// The samples up to the failure (empty when the settings were refused).
    pub partial: Box<Trajectory<N, M>>,
}

/// How many samples a failed run recorded, for its message (nothing for a run refused
/// before its first sample).
fn recorded(samples: usize) -> String {
    if samples == 0 {
        String::new()
    } else {
        format!(" ({samples} samples recorded before)")
    }
}

impl<const N: usize, const M: usize, E> From<SimFailure<N, M, E>> for SimError<E> {
    fn from(failure: SimFailure<N, M, E>) -> Self {
        failure.error
    }
}

/// The most penalty terms the simulator records per sample (the first ones in the
/// controller's [`Controller::penalty_terms`] order).
pub const MAX_RECORDED_TERMS: usize = 16;

/// One sample of a run, as a [`Recorder`] receives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<'a, const N: usize, const M: usize> {
    /// Time, in seconds.
    pub t: f64,
    /// The state.
    pub x: SVector<f64, N>,
    /// The input applied to the plant (after saturation and actuator lag).
    pub u: SVector<f64, M>,
    /// The controller's command held from this time on, after saturation.
    pub command: SVector<f64, M>,
    /// The running cost J(t) so far.
    pub cost: f64,
    /// The controller's phase ([`Controller::phase`]).
    pub phase: usize,
    /// The penalty terms as the controller sees them at `x`
    /// ([`Controller::penalty_term_values`], named by [`Controller::penalty_terms`]; at
    /// most [`MAX_RECORDED_TERMS`]).
    pub penalty_terms: &'a [f64],
}

/// Where a run's samples go: one call per integrator step (and one at the end).
pub trait Recorder<const N: usize, const M: usize> {
    /// Takes one sample.
    fn record(&mut self, sample: &Sample<'_, N, M>);
}

impl<const N: usize, const M: usize, F: FnMut(&Sample<'_, N, M>)> Recorder<N, M> for F {
    fn record(&mut self, sample: &Sample<'_, N, M>) {
        self(sample)
    }
}

/// A recorded run: one sample per integrator step.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory<const N: usize, const M: usize> {
    /// Times, in seconds.
    pub t: Vec<f64>,
    /// States.
    pub x: Vec<SVector<f64, N>>,
    /// Inputs applied to the plant at each time (after saturation and actuator lag).
    pub u: Vec<SVector<f64, M>>,
    /// The controller's commands held from each time on, after saturation.
    pub command: Vec<SVector<f64, M>>,
    /// Running cost J(t) = ∫ ½eᵀQe + ½(u−u_T)ᵀR(u−u_T) + g(x) dt, e = x − x_T (angle
    /// states' errors modulo a turn).
    pub cost: Vec<f64>,
    /// The controller's phase at each time ([`Controller::phase`]; 0 without phases).
    pub phase: Vec<usize>,
    /// Which states are angles (the plant's [`Plant::ANGLE_STATES`]): compared with a
    /// target modulo a turn by [`Trajectory::settling_time`].
    pub angle_states: [bool; N],
    /// The names of the penalty terms recorded (the controller's
    /// [`Controller::penalty_terms`], at most [`MAX_RECORDED_TERMS`]).
    pub penalty_term_names: &'static [&'static str],
    /// The penalty terms at each time, sample-major: those of sample k are
    /// `penalty_terms[k * names.len()..(k + 1) * names.len()]`
    /// ([`Trajectory::penalty_term`] gives one term's series).
    pub penalty_terms: Vec<f64>,
}

impl<const N: usize, const M: usize> Default for Trajectory<N, M> {
    fn default() -> Self {
        Self {
            t: Vec::new(),
            x: Vec::new(),
            u: Vec::new(),
            command: Vec::new(),
            cost: Vec::new(),
            phase: Vec::new(),
            angle_states: [false; N],
            penalty_term_names: &[],
            penalty_terms: Vec::new(),
        }
    }
}

impl<const N: usize, const M: usize> Recorder<N, M> for Trajectory<N, M> {
    fn record(&mut self, sample: &Sample<N, M>) {
        self.t.push(sample.t);
        self.x.push(sample.x);
        self.u.push(sample.u);
        self.command.push(sample.command);
        self.cost.push(sample.cost);
        self.phase.push(sample.phase);
        self.penalty_terms.extend_from_slice(sample.penalty_terms);
    }
}

impl<const N: usize, const M: usize> Trajectory<N, M> {
    /// An empty trajectory with room for `samples` samples, for a plant with
    /// `angle_states`, recording the penalty terms `penalty_term_names`.
    pub fn with_capacity(
        samples: usize,
        angle_states: [bool; N],
        penalty_term_names: &'static [&'static str],
    ) -> Self {
        Self {
            t: Vec::with_capacity(samples),
            x: Vec::with_capacity(samples),
            u: Vec::with_capacity(samples),
            command: Vec::with_capacity(samples),
            cost: Vec::with_capacity(samples),
            phase: Vec::with_capacity(samples),
            angle_states,
            penalty_term_names,
            penalty_terms: Vec::with_capacity(samples.saturating_mul(penalty_term_names.len())),
        }
    }

    /// The recorded series of the penalty term `name`, one value per sample; `None` if
    /// no such term was recorded.
    pub fn penalty_term(&self, name: &str) -> Option<Vec<f64>> {
        let width = self.penalty_term_names.len();
        let k = self.penalty_term_names.iter().position(|n| *n == name)?;
        Some(
            self.penalty_terms
                .iter()
                .skip(k)
                .step_by(width)
                .copied()
                .collect(),
        )
    }

    /// J at the end of the run.
    pub fn final_cost(&self) -> f64 {
        self.cost.last().copied().unwrap_or(0.0)
    }

    /// The largest |u_j| over the run, per input.
    pub fn peak_input(&self) -> SVector<f64, M> {
        self.u.iter().fold(SVector::zeros(), |acc, u| {
            acc.zip_map(u, |a, b| a.max(b.abs()))
        })
    }

    /// The first time from which every later sample satisfies
    /// max_i |x_i − target_i| ≤ `tolerance` (angle states modulo a turn); `None` if
    /// the run never settles.
    pub fn settling_time(&self, target: &SVector<f64, N>, tolerance: f64) -> Option<f64> {
        let outside = |x: &SVector<f64, N>| {
            crate::angles::state_error(x, target, &self.angle_states).amax() > tolerance
        };
        match self.x.iter().rposition(outside) {
            None => self.t.first().copied(),
            Some(k) if k + 1 < self.t.len() => Some(self.t[k + 1]),
            Some(_) => None,
        }
    }

    /// Writes the run as CSV: a header `t,<states>,<inputs>,J,phase` and one column
    /// `g_<name>` per recorded penalty term, then one row per sample.
    ///
    /// Hand-written rather than with the `csv` crate: the columns are plain numbers and
    /// names without separators, so no quoting is ever needed.
    pub fn write_csv<W: Write>(
        &self,
        mut out: W,
        state_names: &[&str; N],
        input_names: &[&str; M],
    ) -> std::io::Result<()> {
        let mut header = vec!["t".to_string()];
        header.extend(state_names.iter().map(|s| s.to_string()));
        header.extend(input_names.iter().map(|s| s.to_string()));
        header.push("J".into());
        header.push("phase".into());
        header.extend(self.penalty_term_names.iter().map(|n| format!("g_{n}")));
        writeln!(out, "{}", header.join(","))?;
        let width = self.penalty_term_names.len();
        for k in 0..self.t.len() {
            write!(out, "{}", self.t[k])?;
            for v in self.x[k].iter().chain(self.u[k].iter()) {
                write!(out, ",{v}")?;
            }
            let phase = self.phase.get(k).copied().unwrap_or(0);
            write!(out, ",{},{phase}", self.cost[k])?;
            for v in self.penalty_terms.iter().skip(k * width).take(width) {
                write!(out, ",{v}")?;
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

/// The running-cost integrand ½eᵀQe + ½(u−u_T)ᵀR(u−u_T) + g(x), with the angle states
/// taken within half a turn of the target ([`crate::angles`]): their error the short
/// way round, the penalty on the turn centred on the target.
pub fn running_cost<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    x: &SVector<f64, N>,
    u: &SVector<f64, M>,
) -> f64 {
    let x = crate::angles::near_target(x, &cost.target, &P::ANGLE_STATES);
    let e = x - cost.target;
    let du = u - u_target;
    0.5 * e.dot(&(cost.q * e)) + 0.5 * du.dot(&(cost.r * du)) + plant.penalty(&x)
}

/// One integrator step of ẋ = f(x, u) with u held, together with the running cost.
pub fn step<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    integrator: Integrator,
    h: f64,
    x: &SVector<f64, N>,
    u: &SVector<f64, M>,
    running: &dyn Fn(&SVector<f64, N>) -> f64,
) -> (SVector<f64, N>, f64) {
    match integrator {
        Integrator::Euler => (x + plant.dynamics(x, u) * h, running(x) * h),
        Integrator::Rk4 => {
            let k1 = plant.dynamics(x, u);
            let x2 = x + k1 * (h / 2.0);
            let k2 = plant.dynamics(&x2, u);
            let x3 = x + k2 * (h / 2.0);
            let k3 = plant.dynamics(&x3, u);
            let x4 = x + k3 * h;
            let k4 = plant.dynamics(&x4, u);
            let dx = (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            // J is integrated as an extra state with the same stages, so it is as
            // accurate as x.
            let dj =
                (running(x) + 2.0 * running(&x2) + 2.0 * running(&x3) + running(&x4)) * (h / 6.0);
            (x + dx, dj)
        }
    }
}

/// A disturbance on one state.
#[derive(Clone)]
pub enum DisturbanceKind {
    /// The state jumps by `magnitude` at `time` (an impulse on its derivative), at the
    /// first integrator step at or after `time`.
    Impulse {
        /// When, in seconds.
        time: f64,
        /// The jump.
        magnitude: f64,
    },
    /// `magnitude` is added to the state's derivative from `time` on (from the first
    /// integrator step that starts at or after `time`).
    Step {
        /// When, in seconds.
        time: f64,
        /// The added rate.
        magnitude: f64,
    },
    /// `signal(t)` is added to the state's derivative.
    Signal(Arc<dyn Fn(f64) -> f64 + Send + Sync>),
}

impl std::fmt::Debug for DisturbanceKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Impulse { time, magnitude } => {
                write!(f, "Impulse {{ time: {time}, magnitude: {magnitude} }}")
            }
            Self::Step { time, magnitude } => {
                write!(f, "Step {{ time: {time}, magnitude: {magnitude} }}")
            }
            Self::Signal(_) => write!(f, "Signal(..)"),
        }
    }
}

/// A disturbance acting on state `state`.
#[derive(Clone, Debug)]
pub struct Disturbance {
    /// The index of the disturbed state.
    pub state: usize,
    /// What it does.
    pub kind: DisturbanceKind,
}

/// Gaussian sensor noise on the state the controller sees, from a seeded generator
/// (ChaCha8, whose stream is fixed for a seed), so a run is reproducible bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorNoise<const N: usize> {
    /// Standard deviation per state (0 for an exact sensor).
    pub std_dev: SVector<f64, N>,
    /// The generator's seed.
    pub seed: u64,
}

/// What perturbs a run besides the plant and the controller.
#[derive(Clone, Debug)]
pub struct Perturbations<const N: usize, const M: usize> {
    /// Actuator time constant τ per input, in seconds: the applied input follows the command
    /// through 1/(1 + τ s), starting from 0. 0 means an ideal actuator.
    pub actuator_lag: SVector<f64, M>,
    /// Disturbances on states.
    pub disturbances: Vec<Disturbance>,
    /// Sensor noise, if any.
    pub noise: Option<SensorNoise<N>>,
}

impl<const N: usize, const M: usize> Default for Perturbations<N, M> {
    fn default() -> Self {
        Self {
            actuator_lag: SVector::zeros(),
            disturbances: Vec::new(),
            noise: None,
        }
    }
}

impl<const N: usize, const M: usize> Perturbations<N, M> {
    fn check<E>(&self) -> Result<(), SimError<E>> {
        if self
            .actuator_lag
            .iter()
            .any(|t| !(t.is_finite() && *t >= 0.0))
        {
            return Err(SimError::InvalidConfig(
                "actuator time constants must be finite and ≥ 0",
            ));
        }
        for d in &self.disturbances {
            if d.state >= N {
                return Err(SimError::InvalidConfig(
                    "a disturbance names a state index beyond the plant's states",
                ));
            }
            if let DisturbanceKind::Impulse { time, magnitude }
            | DisturbanceKind::Step { time, magnitude } = d.kind
            {
                if !(time.is_finite() && magnitude.is_finite()) {
                    return Err(SimError::InvalidConfig(
                        "disturbance times and magnitudes must be finite",
                    ));
                }
            }
        }
        if let Some(n) = &self.noise {
            if n.std_dev.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
                return Err(SimError::InvalidConfig(
                    "noise standard deviations must be finite and ≥ 0",
                ));
            }
        }
        Ok(())
    }

    /// The disturbances' added rate on ẋ at stage time `t` of the integrator step that
    /// starts at `step_start`. A step disturbance switches on at the first integrator
    /// step starting at or after its time (exact when the time is on the step grid;
    /// otherwise up to one step late), so that no RK4 stage straddles the switch.
    fn rate(&self, t: f64, step_start: f64) -> SVector<f64, N> {
        let mut out = SVector::zeros();
        for d in &self.disturbances {
            out[d.state] += match &d.kind {
                DisturbanceKind::Impulse { .. } => 0.0,
                DisturbanceKind::Step { time, magnitude } => {
                    if step_start >= *time {
                        *magnitude
                    } else {
                        0.0
                    }
                }
                DisturbanceKind::Signal(f) => f(t),
            };
        }
        out
    }
}

/// One integrator step of the perturbed plant: x and the applied input u_a together,
/// with ẋ = f(x, u_a) + disturbance(t), u̇_a = (command − u_a)/τ (u_a = command where
/// τ = 0), and the running cost at the applied input.
#[allow(clippy::too_many_arguments)]
fn perturbed_step<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    extras: &Perturbations<N, M>,
    integrator: Integrator,
    t: f64,
    h: f64,
    x: &SVector<f64, N>,
    applied: &SVector<f64, M>,
    command: &SVector<f64, M>,
    running: &dyn Fn(&SVector<f64, N>, &SVector<f64, M>) -> f64,
) -> (SVector<f64, N>, SVector<f64, M>, f64) {
    let lag = &extras.actuator_lag;
    let step_start = t;
    let ideal = |ua: &SVector<f64, M>| {
        SVector::<f64, M>::from_fn(|j, _| if lag[j] > 0.0 { ua[j] } else { command[j] })
    };
    let deriv = |t: f64, x: &SVector<f64, N>, ua: &SVector<f64, M>| {
        let ua = ideal(ua);
        let dx = plant.dynamics(x, &ua) + extras.rate(t, step_start);
        let dua = SVector::<f64, M>::from_fn(|j, _| {
            if lag[j] > 0.0 {
                (command[j] - ua[j]) / lag[j]
            } else {
                0.0
            }
        });
        (dx, dua, running(x, &ua))
    };
    match integrator {
        Integrator::Euler => {
            let (dx, du, l) = deriv(t, x, applied);
            (x + dx * h, ideal(&(applied + du * h)), l * h)
        }
        Integrator::Rk4 => {
            let (k1, q1, l1) = deriv(t, x, applied);
            let (k2, q2, l2) = deriv(
                t + h / 2.0,
                &(x + k1 * (h / 2.0)),
                &(applied + q1 * (h / 2.0)),
            );
            let (k3, q3, l3) = deriv(
                t + h / 2.0,
                &(x + k2 * (h / 2.0)),
                &(applied + q2 * (h / 2.0)),
            );
            let (k4, q4, l4) = deriv(t + h, &(x + k3 * h), &(applied + q3 * h));
            let dx = (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            let du = (q1 + q2 * 2.0 + q3 * 2.0 + q4) * (h / 6.0);
            (
                x + dx,
                ideal(&(applied + du)),
                (l1 + 2.0 * l2 + 2.0 * l3 + l4) * (h / 6.0),
            )
        }
    }
}

/// Simulates the closed loop from `x0`. The controller is sampled at t = 0, T, 2T, …
/// (T the control period) and its input, saturated, is held in between. J uses `cost`
/// with `u_target` as the input reference, so that every controller of a comparison is
/// scored against the same cost. On failure, the samples up to it come with the error.
pub fn simulate<P, C, const N: usize, const M: usize>(
    plant: &P,
    controller: &mut C,
    x0: SVector<f64, N>,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    config: &SimConfig<M>,
) -> Result<Trajectory<N, M>, SimFailure<N, M, C::Error>>
where
    P: Plant<N, M>,
    C: Controller<N, M>,
{
    simulate_with(
        plant,
        controller,
        x0,
        cost,
        u_target,
        config,
        &Perturbations::default(),
    )
}

/// [`simulate`] with actuator lag, disturbances and sensor noise.
pub fn simulate_with<P, C, const N: usize, const M: usize>(
    plant: &P,
    controller: &mut C,
    x0: SVector<f64, N>,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    config: &SimConfig<M>,
    extras: &Perturbations<N, M>,
) -> Result<Trajectory<N, M>, SimFailure<N, M, C::Error>>
where
    P: Plant<N, M>,
    C: Controller<N, M>,
{
    let refused = |error| SimFailure {
        error,
        partial: Box::default(),
    };
    let samples = config.steps().map_err(refused)?.saturating_add(1);
    if samples > config.max_samples {
        return Err(refused(SimError::TooManySamples {
            samples,
            limit: config.max_samples,
        }));
    }
    let names = controller.penalty_terms();
    let names = &names[..names.len().min(MAX_RECORDED_TERMS)];
    let mut traj = Trajectory::with_capacity(samples, P::ANGLE_STATES, names);
    match simulate_into(
        plant, controller, x0, cost, u_target, config, extras, &mut traj,
    ) {
        Ok(()) => Ok(traj),
        Err(error) => Err(SimFailure {
            error,
            partial: Box::new(traj),
        }),
    }
}

/// The closed loop of [`simulate_with`], each sample handed to `recorder` as it is
/// made (a [`Trajectory`], or a closure that streams or decimates): nothing is
/// allocated per step, and the run's length is bounded only by 2⁵³ steps. On failure,
/// the recorder holds every sample up to it.
#[allow(clippy::too_many_arguments)]
pub fn simulate_into<P, C, R, const N: usize, const M: usize>(
    plant: &P,
    controller: &mut C,
    x0: SVector<f64, N>,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    config: &SimConfig<M>,
    extras: &Perturbations<N, M>,
    recorder: &mut R,
) -> Result<(), SimError<C::Error>>
where
    P: Plant<N, M>,
    C: Controller<N, M>,
    R: Recorder<N, M> + ?Sized,
{
    let per_period = config.steps_per_period()?;
    let steps = config.steps()?;
    extras.check()?;
    if x0.iter().any(|v| !v.is_finite()) {
        return Err(SimError::Diverged { t: 0.0 });
    }
    let mut rng = extras.noise.map(|n| ChaCha8Rng::seed_from_u64(n.seed));
    let unit = Normal::new(0.0, 1.0).map_err(|_| SimError::InvalidConfig("noise distribution"))?;
    let mut impulses_done = vec![false; extras.disturbances.len()];
    let term_count = controller.penalty_terms().len().min(MAX_RECORDED_TERMS);
    let mut terms = [0.0; MAX_RECORDED_TERMS];
    let mut x = x0;
    let mut j = 0.0;
    let mut command = SVector::<f64, M>::zeros();
    let mut applied = SVector::<f64, M>::zeros();
    for k in 0..=steps {
        let t = k as f64 * config.step;
        for (done, d) in impulses_done.iter_mut().zip(&extras.disturbances) {
            if let DisturbanceKind::Impulse { time, magnitude } = d.kind {
                if !*done && t >= time {
                    x[d.state] += magnitude;
                    *done = true;
                }
            }
        }
        if k % per_period == 0 && k < steps {
            let mut measured = x;
            if let (Some(rng), Some(noise)) = (rng.as_mut(), extras.noise.as_ref()) {
                for i in 0..N {
                    measured[i] += noise.std_dev[i] * unit.sample(rng);
                }
            }
            let raw = controller
                .control(t, &measured)
                .map_err(|source| SimError::Controller { t, source })?;
            command = raw.zip_zip_map(&config.u_min, &config.u_max, |v, lo, hi| v.max(lo).min(hi));
            for jx in 0..M {
                if !(extras.actuator_lag[jx] > 0.0) {
                    applied[jx] = command[jx];
                }
            }
        }
        if term_count > 0 {
            controller.penalty_term_values(&x, &mut terms[..term_count]);
        }
        recorder.record(&Sample {
            t,
            x,
            u: applied,
            command,
            cost: j,
            phase: controller.phase(),
            penalty_terms: &terms[..term_count],
        });
        if k == steps {
            break;
        }
        let running =
            |s: &SVector<f64, N>, ua: &SVector<f64, M>| running_cost(plant, cost, u_target, s, ua);
        let (next, next_applied, dj) = perturbed_step(
            plant,
            extras,
            config.integrator,
            t,
            config.step,
            &x,
            &applied,
            &command,
            &running,
        );
        if next
            .iter()
            .chain(next_applied.iter())
            .any(|v| !v.is_finite())
            || !dj.is_finite()
        {
            return Err(SimError::Diverged { t: t + config.step });
        }
        x = next;
        applied = next_applied;
        j += dj;
    }
    Ok(())
}
