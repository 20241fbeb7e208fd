//! Cruise control (thesis §3.3, eq 107-110): the forward motion of the car and the spin
//! of its two axles, driven by two torques, with Gaussian penalties at the driving and
//! braking limits of each torque (eq 109, corrected in `docs/theory.md` §10) and the
//! input-penalty law, whose stationarity in u is solved numerically.
//!
//! The normal loads follow eq 106, closed algebraically (see [`Cruise`]); the data are
//! those of [`super`].

use flop_runtime::plant;

use super::{straight_spin, MagicFormula};
use flop_runtime::{
    equilibrium, simulate, CostSpec, FlopError, Phase, PhaseError, Plant, SVector, Schedule,
    SimConfig, SimError, Switch, Trajectory,
};

plant! {
    /// The reduced car of eq 107: x = [u, ω_r, ω_f] (forward speed, rear and front axle
    /// spin), inputs the axle torques C_r, C_f (four-wheel drive, as the thesis assumes).
    ///
    /// Pacejka longitudinal forces F_x = F_N μ(σ) of the slips
    /// σ = (ω R_w − u)/max(|u|, v_min) (eq 101; v_min keeps them finite at standstill),
    /// aerodynamic drag (eq 102) and rolling resistance (eq 103) acting on the wheel spin
    /// (eq 107). The normal loads (eq 106) depend on u̇ and on the wheels' angular
    /// accelerations, which depend on the loads: the pitch balance of the whole car,
    /// L F_Nf = m g l_r − h (m u̇ + F_aero) − I_w (ω̇_r + ω̇_f), is linear in F_Nf once the
    /// tyre forces are written as load × coefficient, and is solved here in closed form
    /// (`docs/theory.md` §13). The torques enter it linearly, so the plant stays affine in
    /// them.
    pub Cruise {
        params {
            m: 1004.0,       // kerb mass 929 kg + a 75 kg driver [kg]
            wheelbase: 2.420, // [m]
            l_r: 1.452,      // CG to rear axle: 60 % of the weight on the front axle [m]
            h_g: 0.55,       // CG height [m]
            r_w: 0.28,       // rolling radius of a 14-inch wheel's tyre under load [m]
            i_w: 1.4,        // spin inertia of one axle (two wheels with tyres) [kg m²]
            rho: 1.225,      // air density, sea level [kg/m³]
            area: 2.06,      // frontal area, 0.85 × width × height [m²]
            cd: 0.32,        // drag coefficient
            mu0: 0.009545,   // rolling resistance at 2.2 bar, constant part
            mu1: 5.597e-6,   // rolling resistance at 2.2 bar, speed² part [s²/m²]
            bx: 10.0, cx: 1.9, dx: 1.0, ex: 0.97, // magic formula, dry tarmac
            g: 9.81,
            v_min: 1.0,      // slip denominator floor [m/s]
            v_roll: 0.5,     // rolling resistance fades in below this wheel speed [m/s]
            c_drive: 200.0,  // driving limit of each axle torque [N m]
            c_brake: -600.0, // braking limit of each axle torque [N m]
            amp_drive: 2000.0, sigma_drive: 10.0, // eq 109 at the driving limit
            amp_brake: 8000.0, sigma_brake: 20.0, // eq 109 at the braking limit
        }
        state { u, w_r, w_f }
        input { c_r, c_f }
        dynamics {
            let speed = u.abs().max(v_min);
            let s_r = (w_r * r_w - u) / speed;
            let s_f = (w_f * r_w - u) / speed;
            // Magic formula per unit load, eq 101.
            let mu_r = dx * (cx * (bx * s_r - ex * (bx * s_r - (bx * s_r).atan())).atan()).sin();
            let mu_f = dx * (cx * (bx * s_f - ex * (bx * s_f - (bx * s_f).atan())).atan()).sin();
            // Rolling resistance per unit load, eq 103, opposing the spin.
            let roll_r = (mu0 + mu1 * u.powi(2)) * (w_r * r_w / v_roll).tanh();
            let roll_f = (mu0 + mu1 * u.powi(2)) * (w_f * r_w / v_roll).tanh();
            let f_aero = 0.5 * rho * area * cd * u * u.abs(); // eq 102
            // Eq 106 closed: F_Nf from the pitch balance, linear in F_Nf.
            let weight = m * g;
            let n_f = (weight * l_r - h_g * weight * mu_r + r_w * weight * (mu_r + roll_r) - c_r - c_f)
                / (wheelbase + (h_g - r_w) * (mu_f - mu_r) + r_w * (roll_r - roll_f));
            let n_r = weight - n_f;
            der(u) = (n_f * mu_f + n_r * mu_r - f_aero) / m;
            der(w_r) = (c_r - r_w * n_r * (mu_r + roll_r)) / i_w;
            der(w_f) = (c_f - r_w * n_f * (mu_f + roll_f)) / i_w;
        }
        cost {
            // A placeholder: `cruise_cost(speed)` sets the equilibrium at a speed.
            target { u: 10.0, w_r: 35.7143, w_f: 35.7143 }
            Q = diag(30.0, 0.0, 0.0);
            R = diag(1.0e-3, 1.0e-3);
            // eq 109, corrected: each torque against each limit.
            input_penalty = amp_drive / ((2.0 * PI).sqrt() * sigma_drive)
                    * ((-0.5 * ((c_r - c_drive) / sigma_drive).powi(2)).exp()
                     + (-0.5 * ((c_f - c_drive) / sigma_drive).powi(2)).exp())
                + amp_brake / ((2.0 * PI).sqrt() * sigma_brake)
                    * ((-0.5 * ((c_r - c_brake) / sigma_brake).powi(2)).exp()
                     + (-0.5 * ((c_f - c_brake) / sigma_brake).powi(2)).exp());
            dtau = 0.5;
        }
    }
}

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
            .find(|(t, x)| **t >= from && hit(x[0]))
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
        final_speed: traj.x.last().map_or(f64::NAN, |x| x[0]),
    }
}
