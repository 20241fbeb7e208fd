//! What perturbs a run besides the plant and the controller: actuator lag,
//! disturbances on states, seeded sensor noise; and the integrator step that applies
//! them.

use std::sync::Arc;

use nalgebra::SVector;

use super::{Integrator, SimError};
use crate::plant::Plant;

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
    /// through 1/(1 + τ s), starting from 0, in closed form over each integrator step
    /// (exact for every τ > 0, however short against the step). 0 means an ideal
    /// actuator.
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
    pub(super) fn check<E>(&self) -> Result<(), SimError<E>> {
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

/// One integrator step of the perturbed plant: ẋ = f(x, u_a) + disturbance(t), and the
/// running cost at the applied input u_a.
///
/// The lag u̇_a = (command − u_a)/τ is linear and its command is held through the step,
/// so u_a is taken in closed form at each stage, u_a(t + c h) = command + (u_a(t) −
/// command) e^(−c h/τ), rather than integrated with x: an explicit integrator of the lag
/// is unstable for τ below about 0.36 h (RK4's stability bound h/τ < 2.785), where the
/// closed form is exact for every τ > 0 (issue 37, item 4). u_a = command where τ = 0.
#[allow(clippy::too_many_arguments)]
pub(super) fn perturbed_step<P: Plant<N, M>, const N: usize, const M: usize>(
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
    // e^(−h/(2τ)) per lagged input, and its square for the whole step.
    let half = SVector::<f64, M>::from_fn(|j, _| {
        if lag[j] > 0.0 {
            (-0.5 * h / lag[j]).exp()
        } else {
            0.0
        }
    });
    let at = |decay: &SVector<f64, M>| {
        SVector::<f64, M>::from_fn(|j, _| {
            if lag[j] > 0.0 {
                command[j] + (applied[j] - command[j]) * decay[j]
            } else {
                command[j]
            }
        })
    };
    let start =
        SVector::<f64, M>::from_fn(|j, _| if lag[j] > 0.0 { applied[j] } else { command[j] });
    let (middle, end) = (at(&half), at(&half.component_mul(&half)));
    let deriv = |t: f64, x: &SVector<f64, N>, ua: &SVector<f64, M>| {
        let dx = plant.dynamics(x, ua) + extras.rate(t, step_start);
        (dx, running(x, ua))
    };
    match integrator {
        Integrator::Euler => {
            let (dx, l) = deriv(t, x, &start);
            (x + dx * h, end, l * h)
        }
        Integrator::Rk4 => {
            let (k1, l1) = deriv(t, x, &start);
            let (k2, l2) = deriv(t + h / 2.0, &(x + k1 * (h / 2.0)), &middle);
            let (k3, l3) = deriv(t + h / 2.0, &(x + k2 * (h / 2.0)), &middle);
            let (k4, l4) = deriv(t + h, &(x + k3 * h), &end);
            let dx = (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            (x + dx, end, (l1 + 2.0 * l2 + 2.0 * l3 + l4) * (h / 6.0))
        }
    }
}
