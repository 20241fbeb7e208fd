//! The settings of a run and why a run stops.

use thiserror::Error;

use nalgebra::SVector;

use super::trajectory::Trajectory;
use crate::error::FlopError;

/// The integration scheme of the plant between control updates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit Euler, first order.
    Euler,
    /// The classical fourth-order Runge–Kutta scheme.
    #[default]
    Rk4,
}

/// Which cost a run's J is scored by.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CostSource {
    /// The cost given to [`simulate`](super::simulate), with its input reference: one
    /// yardstick for every controller of a comparison.
    #[default]
    Given,
    /// The cost the controller steers by at each control period
    /// ([`Controller::current_cost`](crate::Controller::current_cost)): its target,
    /// weights and u_T as a schedule, a reference or a disturbance estimate change
    /// them; the given cost for a controller that reports none.
    Controller,
}

/// The largest number of integrator steps of one run: time is k · step in f64, exact
/// for integers up to 2⁵³.
const MAX_STEPS: f64 = 9_007_199_254_740_992.0;

/// Settings of a closed-loop run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig<const M: usize> {
    /// Length of the run, in seconds.
    pub horizon: f64,
    /// The time the run starts at, in seconds: 0 for a run of its own, the last run's end
    /// for one resumed from it (a flight flown phase by phase), so that the controller
    /// and the samples see one clock. The run covers `start` to `start + horizon`.
    pub start: f64,
    /// Control period: the controller is sampled every `control_period` seconds and its
    /// input held (zero-order hold). A whole multiple of `step`.
    pub control_period: f64,
    /// Integrator step, in seconds.
    pub step: f64,
    /// Integration scheme.
    pub integrator: Integrator,
    /// Lower input limits (the actuator's saturation); `-inf` for none. With every
    /// limit ±∞ (the default) the run saturates at the controller's own limits
    /// ([`Controller::input_limits`](crate::Controller::input_limits)), if it has
    /// any; a controller whose limits are not within these is refused
    /// ([`SimError::InputLimitsDisagree`]).
    pub u_min: SVector<f64, M>,
    /// Upper input limits; `+inf` for none.
    pub u_max: SVector<f64, M>,
    /// The most samples a [`Trajectory`] may be asked to hold (one per integrator step,
    /// and one at the end): a run that would record more is refused with
    /// [`SimError::TooManySamples`] before anything is allocated. Streaming with
    /// [`simulate_into`](super::simulate_into) and a recorder of your own has no such bound.
    pub max_samples: usize,
    /// Which cost J is scored by: the given one (the default) or the controller's own
    /// as it changes.
    pub cost_source: CostSource,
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
            start: 0.0,
            control_period: step,
            step,
            integrator: Integrator::Rk4,
            u_min: SVector::repeat(f64::NEG_INFINITY),
            u_max: SVector::repeat(f64::INFINITY),
            max_samples: DEFAULT_MAX_SAMPLES,
            cost_source: CostSource::Given,
        }
    }

    /// The number of integrator steps of the run, checked: at most 2⁵³ (so that time
    /// k · step stays exact), and a step no longer than the horizon (a run ends at the
    /// step nearest the horizon, and one step past a shorter horizon would be a run
    /// longer than asked: [`SimError::StepLongerThanHorizon`]), or an error before
    /// anything is allocated.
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
    pub(super) fn steps_per_period<E>(&self) -> Result<usize, SimError<E>> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        // The step first: a step ≤ 0 does not move the clock either, and the start
        // time is not to blame for it.
        if !ok(self.horizon) || !ok(self.step) || !ok(self.control_period) {
            return Err(SimError::InvalidConfig(
                "horizon, step and control period must be finite and > 0",
            ));
        }
        if !(self.start.is_finite() && self.start + self.step > self.start) {
            return Err(SimError::InvalidConfig(
                "the start time must be finite, and small enough that one step moves the clock",
            ));
        }
        if self.step > self.horizon {
            return Err(SimError::StepLongerThanHorizon {
                step: self.step,
                horizon: self.horizon,
            });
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
        // ±∞ is no limit; a u_min of +∞ or a u_max of −∞ clamps every input to an
        // infinity, which no plant can take.
        if self.u_min.iter().any(|&lo| lo == f64::INFINITY)
            || self.u_max.iter().any(|&hi| hi == f64::NEG_INFINITY)
        {
            return Err(SimError::InvalidConfig(
                "a u_min of +∞ or a u_max of −∞ holds no finite input; use ±∞ for no limit",
            ));
        }
        Ok(k as usize)
    }
}

/// Why a run stopped. `E` is the controller's error type ([`crate::Controller::Error`]).
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SimError<E = FlopError> {
    /// The settings are inconsistent.
    #[error("invalid simulation settings: {0}")]
    InvalidConfig(&'static str),
    /// The integrator step is longer than the horizon: the run would end at t = step.
    #[error("invalid simulation settings: the step {step:?} s is longer than the horizon {horizon:?} s: take a step no longer than the horizon")]
    StepLongerThanHorizon {
        /// [`SimConfig::step`].
        step: f64,
        /// [`SimConfig::horizon`].
        horizon: f64,
    },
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
    /// The controller keeps an input within limits that the simulator's
    /// ([`SimConfig::u_min`], [`SimConfig::u_max`]) do not contain: it would ask for
    /// inputs the actuator cannot give, and a filter predicting with the controller's
    /// input would not see what the plant gets.
    #[error("the controller's limits of input {index}, [{controller_lower}, {controller_upper}], are not within the simulator's, [{lower}, {upper}]: set the limits once (on the controller; the simulator reads them when its own are ±∞), or make the controller's the tighter")]
    InputLimitsDisagree {
        /// Which input.
        index: usize,
        /// The controller's lower limit.
        controller_lower: f64,
        /// The controller's upper limit.
        controller_upper: f64,
        /// The simulator's lower limit.
        lower: f64,
        /// The simulator's upper limit.
        upper: f64,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_longer_than_the_horizon_is_refused() {
        let config = SimConfig::<1>::new(0.01, 0.1);
        assert_eq!(
            config.steps::<FlopError>(),
            Err(SimError::StepLongerThanHorizon {
                step: 0.1,
                horizon: 0.01
            })
        );
        let message = config.steps::<FlopError>().unwrap_err().to_string();
        assert!(
            message.contains("0.1 s") && message.contains("0.01 s"),
            "{message}"
        );
        // A step equal to the horizon is one step, as before.
        assert_eq!(SimConfig::<1>::new(0.1, 0.1).steps::<FlopError>(), Ok(1));
        assert_eq!(SimConfig::<1>::new(0.14, 0.1).steps::<FlopError>(), Ok(1));
    }
}
