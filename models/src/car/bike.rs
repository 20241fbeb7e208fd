//! The bike model of thesis §3.2 (eq 99-106): a planar car with one front and one rear
//! axle, Pacejka tyres, aerodynamic drag, rolling resistance and longitudinal load
//! transfer, steered through a first-order steering actuator.
//!
//! Its cost carries both steering strategies of §3.4, chosen by the parameters: the
//! turning-radius penalty (eq 112-113, weight `k_r`) and the track potential (eq 114,
//! depth `amp_track`, off by default), each with the speed term of eq 112. Here too
//! is what every run of the car shares: the sizes [`N`] and [`M`], the actuators'
//! limits, the simulation settings ([`config`]), straight running ([`straight`]) and
//! the controller ([`flop`], [`run_flop`]). The scenarios are in [`super::cornering`],
//! [`super::obstacles`] and [`super::laps`].

pub use super::plants::{Bike, BikeParams, BikeStates};

use flop_runtime::{
    simulate, CostSpec, FlopController, FlopError, InputLinearisation, SVector, SimConfig,
    SimError, Trajectory,
};

use super::plants::car_model;
use super::{straight_spin, MagicFormula};

/// The bike's states by name, for `x[S.psi]` rather than `x[2]`.
pub(crate) const S: BikeStates = Bike::STATE;

/// The tyre forces of the bike at one state, in newtons: what the plots show and
/// `tests/tests/car.rs` checks against the plant's rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TyreForces {
    /// Normal load on the front axle.
    pub normal_front: f64,
    /// Normal load on the rear axle.
    pub normal_rear: f64,
    /// Front longitudinal force, in the wheel frame.
    pub long_front: f64,
    /// Front lateral force, in the wheel frame.
    pub lat_front: f64,
    /// Rear longitudinal force.
    pub long_rear: f64,
    /// Rear lateral force.
    pub lat_rear: f64,
}

impl BikeParams {
    /// The longitudinal magic formula of these parameters.
    pub fn longitudinal_tyre(&self) -> MagicFormula {
        MagicFormula {
            b: self.bx,
            c: self.cx,
            d: self.dx,
            e: self.ex,
        }
    }

    /// The lateral magic formula of these parameters (slip angle in rad).
    pub fn lateral_tyre(&self) -> MagicFormula {
        MagicFormula {
            b: self.by,
            c: self.cy,
            d: self.dy,
            e: self.ey,
        }
    }
}

impl Bike {
    /// The tyre forces at state `x` under torques `c_r`, `c_f` (N m): the plant's
    /// equations again in plain Rust, since the generated code returns only rates; the
    /// tyre models are the plant's own helpers ([`car_model`]).
    pub fn tyre_forces(&self, x: &SVector<f64, 9>, c_r: f64, c_f: f64) -> TyreForces {
        let p = &self.params;
        let (u, v, w, w_r, w_f, steer) = (x[S.u], x[S.v], x[S.w], x[S.w_r], x[S.w_f], x[S.steer]);
        let (sn, cs) = steer.sin_cos();
        let lateral_f = v + p.l_f * w;
        let u_f = u * cs + lateral_f * sn;
        let speed_r = u.abs().max(p.v_min);
        let speed_f = u_f.abs().max(p.v_min);
        let (long, lat) = (p.longitudinal_tyre(), p.lateral_tyre());
        let mx_r = long.at((w_r * p.r_w - u) / speed_r);
        let mx_f = long.at((w_f * p.r_w - u_f) / speed_f);
        let my_r = lat.at(-((v - p.l_r * w) / speed_r).atan());
        let my_f = lat.at(-((lateral_f * cs - u * sn) / speed_f).atan());
        let roll_r = car_model::rolling(u, w_r, p.mu0, p.mu1, p.r_w, p.v_roll);
        let roll_f = car_model::rolling(u_f, w_f, p.mu0, p.mu1, p.r_w, p.v_roll);
        let weight = p.m * p.g;
        let ax_f = mx_f * cs - my_f * sn;
        let n_f = (weight * p.l_r - p.h_g * weight * mx_r + p.r_w * weight * (mx_r + roll_r)
            - c_r * car_model::torque_share(w_r, p.r_w, p.v_roll)
            - c_f * car_model::torque_share(w_f, p.r_w, p.v_roll))
            / (p.wheelbase + p.h_g * (ax_f - mx_r) - p.r_w * (mx_f + roll_f)
                + p.r_w * (mx_r + roll_r));
        let n_r = weight - n_f;
        TyreForces {
            normal_front: n_f,
            normal_rear: n_r,
            long_front: n_f * mx_f,
            lat_front: n_f * my_f,
            long_rear: n_r * mx_r,
            lat_rear: n_r * my_r,
        }
    }
}

/// The bike's state dimension (8 declared states and the steering actuator).
pub const N: usize = 9;
/// The bike's inputs: steering command, rear and front torques.
pub const M: usize = 3;
/// The integrator step, in seconds (the tyres' slip dynamics are fast).
pub const STEP: f64 = 2.5e-4;
/// The control period (1 kHz), in seconds.
pub const CONTROL_PERIOD: f64 = 1e-3;

/// The largest steering angle the servo is commanded to, in rad (about 34°).
pub const STEER_LIMIT: f64 = 0.6;
/// The largest driving torque per axle, in N m: the engine's 44 kW shared by two axles at
/// 20 m/s (P R_w / 2V).
pub const DRIVE_LIMIT: f64 = 300.0;
/// The largest braking torque per axle, in N m (about 0.6 g over both axles).
pub const BRAKE_LIMIT: f64 = -1500.0;

/// The simulation settings of a cornering run: RK4 at [`STEP`], control at 1 kHz, the
/// steering and torque commands saturated at the limits above.
pub fn config(horizon: f64) -> SimConfig<M> {
    let mut config = SimConfig::new(horizon, STEP);
    config.control_period = CONTROL_PERIOD;
    config.u_min = SVector::from([-STEER_LIMIT, BRAKE_LIMIT, BRAKE_LIMIT]);
    config.u_max = SVector::from([STEER_LIMIT, DRIVE_LIMIT, DRIVE_LIMIT]);
    config
}

/// Straight-line running at `speed` (m/s), at the origin heading along X: both axles at
/// the slip whose force balances the drag, an equilibrium of every state but X.
pub fn straight(plant: &Bike, speed: f64) -> Result<SVector<f64, N>, FlopError> {
    let p = &plant.params;
    let spin = straight_spin(
        &p.longitudinal_tyre(),
        p.rho * p.area * p.cd,
        p.m * p.g,
        p.r_w,
        speed,
    )
    .ok_or(FlopError::NonFiniteTarget)?;
    let mut x = SVector::zeros();
    x[S.u] = speed;
    x[S.w_r] = spin;
    x[S.w_f] = spin;
    Ok(x)
}

/// FLOP on the plant's cost (eq 111-112): u_T = 0, B and 𝒜 re-linearised every step.
pub fn flop(plant: Bike, cost: CostSpec<N, M>) -> Result<FlopController<Bike, N, M>, FlopError> {
    FlopController::with_input_reference(
        plant,
        cost,
        InputLinearisation::EveryStep,
        SVector::zeros(),
    )
}

/// A run of `horizon` seconds from `x0` under FLOP.
pub fn run_flop(
    plant: Bike,
    cost: CostSpec<N, M>,
    x0: SVector<f64, N>,
    horizon: f64,
) -> Result<Trajectory<N, M>, SimError> {
    let at_start = |source| SimError::Controller { t: 0.0, source };
    let config = config(horizon);
    let mut controller = flop(plant, cost).map_err(at_start)?;
    controller
        .set_input_limits(config.u_min, config.u_max)
        .map_err(at_start)?;
    Ok(simulate(
        &plant,
        &mut controller,
        x0,
        &cost,
        &SVector::zeros(),
        &config,
    )?)
}
