//! FLOP against LQR in the corner on one cost (thesis ~line 1522: "FLOP reaches a
//! higher speed at 40 m and at 140 m"). The study in [`super::cornering`] gives the two
//! controllers different costs, and takes the LQR's operating speed from a sweep that
//! sees the result: an oracle. Here both get the same cost, and the LQR gets one
//! operating point fixed by a rule. The oracle stays as a labelled upper bound.
//!
//! **The cost**, for both: the turning-radius term of eq 112, k_r t_ref² (1 − t_ref κ)²
//! (as FLOP's), plus a quadratic speed term q_V (V − V_T)². Its target
//! V_T = [`TARGET_OVER_GRIP`] × √(D_y g R) lies above the grip speed, so it asks for
//! "as fast as the turn allows". R is the plant's, and the eq 112 speed hill is off.
//!
//! The weight q_V decides the trade between speed and radius, and so the result. Three
//! weights are compared ([`SPEED_WEIGHTS`]):
//! - 50, fixed before any run: its curvature 2 q_V = 100 is the older study's LQR weight
//!   on u, [`super::cornering::LQR_SPEED_WEIGHT`];
//! - 4, about the slope of eq 112's speed hill at 22 m/s, so near FLOP's old cost;
//! - 1.
//!
//! **FLOP** is the cornering law on this cost, u_T = 0, re-linearised every step.
//!
//! **LQR** regulates the body states about the steady turn at
//! [`OPERATING_FRACTION`] × the highest steady speed the actuators hold. Its Q is the
//! Hessian of the same g there (by central differences of the generated gradient, with
//! its negative eigenvalues set to 0).
//!
//! Both start straight at 10, 15 or 20 m/s, and both are scored by the same J.

use flop_runtime::{lqr, simulate, LinearFeedback, Plant, SMatrix, SVector, SimError, Trajectory};

use super::bike::{config, flop, straight, Bike, M, N};
use super::cornering::{
    grip_speed, plant_for, settled, steady_speed_limit, steady_turn, Settled, HORIZON,
};
use crate::car::bike::S;

/// The speed target, a multiple of the grip speed √(D_y g R).
pub const TARGET_OVER_GRIP: f64 = 1.2;
/// The speed term's weights q_V compared; the first was fixed before any run.
pub const SPEED_WEIGHTS: [f64; 3] = [50.0, 4.0, 1.0];
/// The LQR's operating speed, a fraction of [`steady_speed_limit`].
pub const OPERATING_FRACTION: f64 = 0.9;
/// The start speeds of the comparison (m/s).
pub const START_SPEEDS: [f64; 3] = [10.0, 15.0, 20.0];

/// The bike on `radius` with the comparison's cost: the radius term as in
/// [`plant_for`], the speed hill of eq 112 off, the quadratic speed term of weight
/// `weight` on.
pub fn plant(radius: f64, weight: f64) -> Bike {
    let mut plant = plant_for(radius);
    let target = TARGET_OVER_GRIP * grip_speed(&plant, radius);
    let p = &mut plant.params;
    p.amp_s = 0.0;
    p.w_cruise = weight;
    p.v_cruise = target;
    plant
}

/// The body states the LQR feeds back: u, v, ω, ω_r, ω_f, δ.
const BODY: [usize; 6] = [3, 4, 5, 6, 7, 8];

/// The Hessian of g over the body states at `x`, by central differences of the
/// generated gradient (exact to rounding), symmetrised, its negative eigenvalues set to
/// 0 so that it is a valid LQR weight.
pub fn body_hessian(plant: &Bike, x: &SVector<f64, N>) -> SMatrix<f64, 6, 6> {
    let mut h = SMatrix::<f64, 6, 6>::zeros();
    for (j, &state) in BODY.iter().enumerate() {
        let step = 1e-5 * x[state].abs().max(1.0);
        let (mut up, mut down) = (*x, *x);
        up[state] += step;
        down[state] -= step;
        let gradient = plant.fused(&up).penalty_gradient - plant.fused(&down).penalty_gradient;
        for (i, &row) in BODY.iter().enumerate() {
            h[(i, j)] = gradient[row] / (2.0 * step);
        }
    }
    let symmetric = (h + h.transpose()) * 0.5;
    let eigen = symmetric.symmetric_eigen();
    let clipped = eigen.eigenvalues.map(|v| v.max(0.0));
    eigen.eigenvectors * SMatrix::from_diagonal(&clipped) * eigen.eigenvectors.transpose()
}

/// The LQR of the comparison on `radius` with speed weight `weight`: the steady turn at
/// the operating speed, Q the Hessian of the shared g there, R the plant's; with the
/// operating speed.
pub fn lqr_controller(radius: f64, weight: f64) -> Result<(LinearFeedback<N, M>, f64), SimError> {
    let plant = plant(radius, weight);
    let speed = OPERATING_FRACTION * steady_speed_limit(&plant, radius);
    let failed = |what| SimError::Controller {
        t: 0.0,
        source: flop_runtime::FlopError::NotConverged {
            what,
            iterations: 100,
        },
    };
    let (x_star, u_star) =
        steady_turn(&plant, radius, speed).ok_or_else(|| failed("the steady turn (Newton)"))?;
    let a_full = plant.drift_jacobian(&x_star) + plant.input_jacobian(&x_star, &u_star);
    let b_full = plant.input_matrix(&x_star);
    let a = SMatrix::<f64, 6, 6>::from_fn(|i, j| a_full[(BODY[i], BODY[j])]);
    let b = SMatrix::<f64, 6, M>::from_fn(|i, j| b_full[(BODY[i], j)]);
    let q = body_hessian(&plant, &x_star);
    let k_body = lqr::lqr(&a, &b, &q, &Bike::default_cost().r)
        .map_err(|source| SimError::Controller { t: 0.0, source })?
        .k;
    let mut gain = SMatrix::<f64, M, N>::zeros();
    for (j, &state) in BODY.iter().enumerate() {
        gain.set_column(state, &k_body.column(j));
    }
    Ok((
        LinearFeedback {
            gain,
            x_target: x_star,
            u_target: u_star,
        },
        speed,
    ))
}

/// One controller's run on the comparison's cost: its settled figures, the time to
/// 95 % of its final speed, and J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    /// What it settled to.
    pub settled: Settled,
    /// Whether it holds its turn (the mean radius within 5 % of the reference, the
    /// radius steady to 1 %).
    pub holds: bool,
    /// The first time (s) the speed has covered 95 % of the way from its start to its
    /// final (settled) value; `None` if it never does.
    pub time_to_95: Option<f64>,
    /// The cost J over the run, the same for both controllers.
    pub cost: f64,
}

/// The figures of a run that started at `start` (m/s).
fn figures(traj: &Trajectory<N, M>, radius: f64, start: f64, gravity: f64) -> Run {
    let s = settled(traj, gravity);
    let mark = start + 0.95 * (s.speed - start);
    let rising = s.speed >= start;
    let time_to_95 = traj
        .t
        .iter()
        .zip(&traj.x)
        .find(|(_, x)| {
            let v = x[S.u].hypot(x[S.v]);
            if rising {
                v >= mark
            } else {
                v <= mark
            }
        })
        .map(|(t, _)| *t);
    Run {
        settled: s,
        holds: super::cornering::holds(&s, radius, None),
        time_to_95,
        cost: traj.final_cost(),
    }
}

/// FLOP on `radius` with speed weight `weight`, from straight running at `start` (m/s).
pub fn run_flop(radius: f64, weight: f64, start: f64) -> Result<Run, SimError> {
    fly_flop(radius, weight, start, HORIZON).map(|(_, run)| run)
}

/// [`run_flop`] over `horizon` seconds, with its trajectory.
pub fn fly_flop(
    radius: f64,
    weight: f64,
    start: f64,
    horizon: f64,
) -> Result<(Trajectory<N, M>, Run), SimError> {
    let plant = plant(radius, weight);
    let at_start = |source| SimError::Controller { t: 0.0, source };
    let x0 = straight(&plant, start).map_err(at_start)?;
    let cost = Bike::default_cost();
    let sim = config(horizon);
    let mut controller = flop(plant, cost).map_err(at_start)?;
    controller
        .set_input_limits(sim.u_min, sim.u_max)
        .map_err(at_start)?;
    let traj = simulate(&plant, &mut controller, x0, &cost, &SVector::zeros(), &sim)
        .map_err(|failure| failure.error)?;
    let run = figures(&traj, radius, start, plant.params.g);
    Ok((traj, run))
}

/// The comparison's LQR on `radius` with speed weight `weight`, from straight running at
/// `start` (m/s), with its operating speed.
pub fn run_lqr(radius: f64, weight: f64, start: f64) -> Result<(Run, f64), SimError> {
    fly_lqr(radius, weight, start, HORIZON).map(|(_, run, speed)| (run, speed))
}

/// [`run_lqr`] over `horizon` seconds, with its trajectory.
pub fn fly_lqr(
    radius: f64,
    weight: f64,
    start: f64,
    horizon: f64,
) -> Result<(Trajectory<N, M>, Run, f64), SimError> {
    let plant = plant(radius, weight);
    let (mut controller, speed) = lqr_controller(radius, weight)?;
    let at_start = |source| SimError::Controller { t: 0.0, source };
    let x0 = straight(&plant, start).map_err(at_start)?;
    // Scored against the same cost and input reference (u_T = 0) as FLOP.
    let traj = simulate(
        &plant,
        &mut controller,
        x0,
        &Bike::default_cost(),
        &SVector::zeros(),
        &config(horizon),
    )
    .map_err(|failure| failure.error)?;
    let run = figures(&traj, radius, start, plant.params.g);
    Ok((traj, run, speed))
}
