//! Cruise control (thesis §3.3, eq 107-110): the forward motion of the car and the spin
//! of its two axles, driven by two torques, with Gaussian penalties at the driving and
//! braking limits of each torque (eq 109, corrected in `docs/theory.md` §10) and the
//! input-penalty law, whose stationarity in u is solved numerically.
//!
//! The normal loads follow eq 106, closed algebraically (see [`Cruise`]); the data are
//! those of [`super`].

pub use super::plants::{Cruise, CruiseParams, CruiseStates};

/// The cruise plant's states by name, for `x[S.u]` rather than `x[0]`.
const S: CruiseStates = Cruise::STATE;

use super::{straight_spin, MagicFormula};
use flop_runtime::{
    equilibrium, simulate, CostSpec, FlopError, Phase, PhaseError, Plant, SVector, Schedule,
    SimConfig, SimError, Switch, Trajectory,
};

/// The scenario's low speed, start and end, in m/s.
pub const LOW_SPEED: f64 = 10.0;
/// The scenario's high speed, in m/s.
pub const HIGH_SPEED: f64 = 30.0;
/// When the target drops back to [`LOW_SPEED`], in seconds.
pub const BRAKE_TIME: f64 = 40.0;
/// The length of the scenario, in seconds.
pub const HORIZON: f64 = 70.0;
/// The integrator step, in seconds: the tyres' slip dynamics have time constants of a
/// few milliseconds (I_w u / (R_w² F_N B C D)).
pub const STEP: f64 = 2.5e-4;
/// The control period (1 kHz), in seconds.
pub const CONTROL_PERIOD: f64 = 1e-3;

/// The equilibrium at `speed` (m/s): both axles at the slip σ* whose tyre force balances
/// the drag, μ(σ*) m g = ½ ρ A C_d u², so that u̇ = 0 whatever the torque split; an
/// error if the tyres cannot give that force.
pub fn equilibrium(plant: &Cruise, speed: f64) -> Result<SVector<f64, 3>, FlopError> {
    let p = &plant.params;
    let spin = straight_spin(
        &p.longitudinal_tyre(),
        p.rho * p.area * p.cd,
        p.m * p.g,
        p.r_w,
        speed,
    )
    .ok_or(FlopError::NonFiniteTarget)?;
    Ok(SVector::from([speed, spin, spin]))
}

impl CruiseParams {
    /// The longitudinal magic formula of these parameters.
    pub fn longitudinal_tyre(&self) -> MagicFormula {
        MagicFormula {
            b: self.bx,
            c: self.cx,
            d: self.dx,
            e: self.ex,
        }
    }
}

/// The plant's cost with its target at the equilibrium of `speed`.
pub fn cruise_cost(plant: &Cruise, speed: f64) -> Result<CostSpec<3, 2>, FlopError> {
    let mut cost = Cruise::default_cost();
    cost.target = equilibrium(plant, speed)?;
    Ok(cost)
}

/// How the torque limits are handled in a cruise run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limits {
    /// Eq 109's Gaussian penalties, and no saturation: the law keeps inside the limits.
    Penalty,
    /// No penalty and no saturation: where the same tuning would take the torques.
    Ignored,
    /// No penalty, the commands clipped at the limits (what actuators do).
    Clipped,
}

/// The plant of a variant: eq 109's amplitudes zeroed unless it uses the penalty (the
/// same law and tuning, g(u) ≡ 0).
pub fn plant(limits: Limits) -> Cruise {
    let mut plant = Cruise::default();
    if limits != Limits::Penalty {
        plant.params.amp_drive = 0.0;
        plant.params.amp_brake = 0.0;
    }
    plant
}

/// The scenario: from the 10 m/s equilibrium, target 30 m/s, then 10 m/s from
/// [`BRAKE_TIME`] on. Only [`Limits::Clipped`] saturates the torques.
pub fn run(limits: Limits) -> Result<Trajectory<3, 2>, RunError> {
    let plant = plant(limits);
    let low = cruise_cost(&plant, LOW_SPEED)?;
    let high = cruise_cost(&plant, HIGH_SPEED)?;
    let u_low = equilibrium::target_input(&plant, &low.target)?.input;
    let mut schedule = Schedule::new(
        plant,
        [
            Phase::new("accelerate", high).until(Switch::AtTime(BRAKE_TIME)),
            Phase::new("brake", low),
        ],
    )?;
    let mut config = SimConfig::new(HORIZON, STEP);
    config.control_period = CONTROL_PERIOD;
    if limits == Limits::Clipped {
        let p = &plant.params;
        config.u_min = SVector::repeat(p.c_brake);
        config.u_max = SVector::repeat(p.c_drive);
    }
    Ok(simulate(&plant, &mut schedule, low.target, &low, &u_low, &config).map_err(|f| f.error)?)
}

/// Why a study of the car stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RunError {
    /// A controller, a schedule or a target could not be built.
    #[error(transparent)]
    SetUp(#[from] FlopError),
    /// A phase of the schedule is refused.
    #[error(transparent)]
    Phases(#[from] PhaseError),
    /// The simulation stopped.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// The figures of a cruise run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CruiseFigures {
    /// The first time u ≥ 29.5 m/s (within 0.5 m/s of the high target), if ever.
    pub up_time: Option<f64>,
    /// The first time after [`BRAKE_TIME`] that u ≤ 10.5 m/s, counted from
    /// [`BRAKE_TIME`], if ever.
    pub down_time: Option<f64>,
    /// The largest torque of either axle, N m.
    pub max_torque: f64,
    /// The smallest (most braking) torque of either axle, N m.
    pub min_torque: f64,
    /// The largest |u̇| over the run, in m/s².
    pub max_acceleration: f64,
    /// The speed at the end, m/s.
    pub final_speed: f64,
}

/// The figures of a run of `plant`.
pub fn figures(plant: &Cruise, traj: &Trajectory<3, 2>) -> CruiseFigures {
    let first = |from: f64, hit: &dyn Fn(f64) -> bool| {
        traj.t
            .iter()
            .zip(&traj.x)
            .find(|(t, x)| **t >= from && hit(x[S.u]))
            .map(|(t, _)| *t - from)
    };
    let torques = traj.u.iter().flat_map(|u| [u[0], u[1]]);
    let max_acceleration = traj
        .x
        .iter()
        .zip(&traj.u)
        .map(|(x, u)| plant.dynamics(x, u)[0].abs())
        .fold(0.0, f64::max);
    CruiseFigures {
        up_time: first(0.0, &|v| v >= HIGH_SPEED - 0.5),
        down_time: first(BRAKE_TIME, &|v| v <= LOW_SPEED + 0.5),
        max_torque: torques.clone().fold(f64::NEG_INFINITY, f64::max),
        min_torque: torques.fold(f64::INFINITY, f64::min),
        max_acceleration,
        final_speed: traj.x.last().map_or(f64::NAN, |x| x[S.u]),
    }
}
