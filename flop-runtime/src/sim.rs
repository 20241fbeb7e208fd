//! The closed-loop simulator: a controller sampled with zero-order hold, the plant
//! integrated between samples with its own step, input saturation, and the running cost.

use std::io::Write;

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
}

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
        }
    }

    /// Integrator steps per control period, or an error if the period is not a whole
    /// multiple of the step.
    fn steps_per_period(&self) -> Result<usize, SimError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(self.horizon) || !ok(self.step) || !ok(self.control_period) {
            return Err(SimError::InvalidConfig(
                "horizon, step and control period must be finite and > 0",
            ));
        }
        let ratio = self.control_period / self.step;
        let k = ratio.round();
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

/// Why a run stopped.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SimError {
    /// The settings are inconsistent.
    #[error("invalid simulation settings: {0}")]
    InvalidConfig(&'static str),
    /// The controller failed.
    #[error("the controller failed at t = {t}: {source}")]
    Controller {
        /// Time of the failure.
        t: f64,
        /// The controller's error.
        source: FlopError,
    },
    /// The state became NaN or infinite.
    #[error("the state diverged (non-finite) at t = {t}")]
    Diverged {
        /// Time of the failure.
        t: f64,
    },
}

/// A recorded run: one sample per integrator step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory<const N: usize, const M: usize> {
    /// Times, in seconds.
    pub t: Vec<f64>,
    /// States.
    pub x: Vec<SVector<f64, N>>,
    /// Inputs applied from each time on (after saturation).
    pub u: Vec<SVector<f64, M>>,
    /// Running cost J(t) = ∫ ½eᵀQe + ½(u−u_T)ᵀR(u−u_T) + g(x) dt, e = x − x_T.
    pub cost: Vec<f64>,
}

impl<const N: usize, const M: usize> Trajectory<N, M> {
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
    /// max_i |x_i − target_i| ≤ `tolerance`; `None` if the run never settles.
    pub fn settling_time(&self, target: &SVector<f64, N>, tolerance: f64) -> Option<f64> {
        let outside = |x: &SVector<f64, N>| (x - target).amax() > tolerance;
        match self.x.iter().rposition(outside) {
            None => self.t.first().copied(),
            Some(k) if k + 1 < self.t.len() => Some(self.t[k + 1]),
            Some(_) => None,
        }
    }

    /// Writes the run as CSV: a header `t,<states>,<inputs>,J`, then one row per sample.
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
        writeln!(out, "{}", header.join(","))?;
        for k in 0..self.t.len() {
            write!(out, "{}", self.t[k])?;
            for v in self.x[k].iter().chain(self.u[k].iter()) {
                write!(out, ",{v}")?;
            }
            writeln!(out, ",{}", self.cost[k])?;
        }
        Ok(())
    }
}

/// The running-cost integrand ½eᵀQe + ½(u−u_T)ᵀR(u−u_T) + g(x).
fn running_cost<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    x: &SVector<f64, N>,
    u: &SVector<f64, M>,
) -> f64 {
    let e = x - cost.target;
    let du = u - u_target;
    0.5 * e.dot(&(cost.q * e)) + 0.5 * du.dot(&(cost.r * du)) + plant.penalty(x)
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

/// Simulates the closed loop from `x0`. The controller is sampled at t = 0, T, 2T, …
/// (T the control period) and its input, saturated, is held in between. J uses `cost`
/// with `u_target` as the input reference, so that every controller of a comparison is
/// scored against the same cost.
pub fn simulate<P, C, const N: usize, const M: usize>(
    plant: &P,
    controller: &mut C,
    x0: SVector<f64, N>,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    config: &SimConfig<M>,
) -> Result<Trajectory<N, M>, SimError>
where
    P: Plant<N, M>,
    C: Controller<N, M>,
{
    let per_period = config.steps_per_period()?;
    if x0.iter().any(|v| !v.is_finite()) {
        return Err(SimError::Diverged { t: 0.0 });
    }
    let steps = (config.horizon / config.step).round().max(1.0) as usize;
    let mut traj = Trajectory {
        t: Vec::with_capacity(steps + 1),
        x: Vec::with_capacity(steps + 1),
        u: Vec::with_capacity(steps + 1),
        cost: Vec::with_capacity(steps + 1),
    };
    let mut x = x0;
    let mut j = 0.0;
    let mut u = SVector::<f64, M>::zeros();
    for k in 0..=steps {
        let t = k as f64 * config.step;
        if k % per_period == 0 && k < steps {
            let raw = controller
                .control(t, &x)
                .map_err(|source| SimError::Controller { t, source })?;
            u = raw.zip_zip_map(&config.u_min, &config.u_max, |v, lo, hi| v.clamp(lo, hi));
        }
        traj.t.push(t);
        traj.x.push(x);
        traj.u.push(u);
        traj.cost.push(j);
        if k == steps {
            break;
        }
        let held = u;
        let running = |s: &SVector<f64, N>| running_cost(plant, cost, u_target, s, &held);
        let (next, dj) = step(plant, config.integrator, config.step, &x, &u, &running);
        if next.iter().any(|v| !v.is_finite()) || !dj.is_finite() {
            return Err(SimError::Diverged { t: t + config.step });
        }
        x = next;
        j += dj;
    }
    Ok(traj)
}
