//! Cornering (thesis §3.4-3.5): the turning-radius strategy (eq 111-113), the track
//! potential (eq 114), the grip limit (eq 115) and FLOP against LQR.

use flop_runtime::lqr;
use flop_runtime::{
    simulate, FlopError, LinearFeedback, Plant, SMatrix, SVector, SimError, Trajectory,
};

use super::bike::Bike;

// The bike's sizes, limits, simulation settings and controller: `super::bike`'s,
// re-exported here, where the cornering runs use them.
pub use super::bike::{
    config, flop, run_flop, straight, BRAKE_LIMIT, CONTROL_PERIOD, DRIVE_LIMIT, M, N, STEER_LIMIT,
    STEP,
};
use crate::car::bike::S;

/// Steady cornering: the state and input that hold a circle of `radius` (m, > 0 turns
/// left) at `speed` (m/s), with equal torques on both axles (the thesis's four-wheel
/// drive; the split is otherwise free). Solved by Newton's method on the five body-frame
/// rates and V = `speed`, with the plant's generated Jacobians; `None` if it does not
/// converge (beyond the grip limit no such state exists).
///
/// Hand-written because the unknowns mix states and inputs with the torque split tied:
/// six unknowns, a 6×6 Newton step, a few lines on the exact Jacobians.
pub fn steady_turn(
    plant: &Bike,
    radius: f64,
    speed: f64,
) -> Option<(SVector<f64, N>, SVector<f64, M>)> {
    let p = &plant.params;
    let mut x = straight(plant, speed).ok()?;
    x[S.w] = speed / radius;
    x[S.steer] = (p.wheelbase / radius).atan();
    let drag = 0.5 * p.rho * p.area * p.cd * speed * speed * p.r_w;
    let mut torque = 0.5 * drag;
    let rows = [3, 4, 5, 6, 7];
    let unknowns = [3, 4, 8, 6, 7];
    for _ in 0..100 {
        let u = SVector::from([x[S.steer], torque, torque]);
        let f = plant.dynamics(&x, &u);
        let mut residual = SVector::<f64, 6>::zeros();
        for (i, &r) in rows.iter().enumerate() {
            residual[i] = f[r];
        }
        residual[5] = (x[S.u].hypot(x[S.v]) - speed) * 10.0;
        let jx = plant.drift_jacobian(&x) + plant.input_jacobian(&x, &u);
        let h = plant.input_matrix(&x);
        let mut jac = SMatrix::<f64, 6, 6>::zeros();
        for (i, &r) in rows.iter().enumerate() {
            for (j, &c) in unknowns.iter().enumerate() {
                // δ is held by its command: d f/d δ includes the command's column.
                jac[(i, j)] = jx[(r, c)] + if c == 8 { h[(r, 0)] } else { 0.0 };
            }
            jac[(i, 5)] = h[(r, 1)] + h[(r, 2)];
        }
        let v = x[S.u].hypot(x[S.v]);
        jac[(5, 0)] = 10.0 * x[S.u] / v;
        jac[(5, 1)] = 10.0 * x[S.v] / v;
        if residual.amax() < 1e-10 {
            return Some((x, u));
        }
        let step = jac.lu().solve(&(-residual))?;
        // Damped: at most 0.05 rad of steering and 2 m/s per step.
        let scale: f64 = (0.05 / step[2].abs())
            .min(2.0 / step[0].abs().max(step[1].abs()))
            .min(1.0);
        for (j, &c) in unknowns.iter().enumerate() {
            x[c] += scale * step[j];
        }
        torque += scale * step[5];
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
    }
    None
}

/// The start of every cornering run: straight at this speed, in m/s.
pub const START_SPEED: f64 = 15.0;
/// The length of a cornering run, in seconds.
pub const HORIZON: f64 = 40.0;
/// The settled part of a run, at its end, in seconds.
pub const SETTLED_WINDOW: f64 = 10.0;

/// |V| = √(u² + v²) of a state.
pub fn speed(x: &SVector<f64, N>) -> f64 {
    x[S.u].hypot(x[S.v])
}

/// The turning radius t_r = V/ψ̇ of eq 113, signed (> 0 turning left), infinite when
/// driving straight (|ψ̇| below 1e-9 rad/s).
pub fn turning_radius(x: &SVector<f64, N>) -> f64 {
    if x[S.w].abs() < 1e-9 {
        f64::INFINITY
    } else {
        speed(x) / x[S.w]
    }
}

/// What a cornering run settled to, over its last [`SETTLED_WINDOW`] seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settled {
    /// Mean speed |V|, m/s.
    pub speed: f64,
    /// The radius of the mean curvature, 1 / mean(ψ̇/V), m.
    pub radius: f64,
    /// The largest |t_r − radius| / radius in the window.
    pub radius_spread: f64,
    /// Mean lateral acceleration V ψ̇, in g.
    pub lateral_g: f64,
}

/// The settled figures of a run (over its last [`SETTLED_WINDOW`] seconds).
pub fn settled(traj: &Trajectory<N, M>, gravity: f64) -> Settled {
    let end = traj.t.last().copied().unwrap_or(0.0);
    let window: Vec<&SVector<f64, N>> = traj
        .t
        .iter()
        .zip(&traj.x)
        .filter(|(t, _)| **t >= end - SETTLED_WINDOW)
        .map(|(_, x)| x)
        .collect();
    let count = window.len().max(1) as f64;
    let mean =
        |f: &dyn Fn(&SVector<f64, N>) -> f64| window.iter().map(|x| f(x)).sum::<f64>() / count;
    let v = mean(&speed);
    let curvature = mean(&|x| x[S.w] / speed(x).max(1e-9));
    let radius = 1.0 / curvature;
    let radius_spread = window
        .iter()
        .map(|x| ((turning_radius(x) - radius) / radius).abs())
        .fold(0.0, f64::max);
    Settled {
        speed: v,
        radius,
        radius_spread,
        lateral_g: mean(&|x| speed(x) * x[S.w]) / gravity,
    }
}

/// The plant with its turning-radius reference set to `radius` (m), and k_r scaled by
/// (t_ref,default / t_ref)²: g_r ≈ k_r t_ref² e² for a relative radius error e, so the
/// scaling makes e cost the same against the speed term at every radius. (Unscaled, a
/// 140 m reference outweighs the speed term so far that FLOP brakes to tighten the
/// curvature ψ̇/V, and stops.)
pub fn plant_for(radius: f64) -> Bike {
    let mut plant = Bike::default();
    let reference = plant.params.t_ref;
    plant.params.t_ref = radius;
    plant.params.k_r *= (reference / radius).powi(2);
    plant
}

/// The turning-radius strategy on a corner of `radius` (m): FLOP from straight running
/// at [`START_SPEED`], for [`HORIZON`] seconds.
pub fn corner(radius: f64) -> Result<Trajectory<N, M>, SimError> {
    let plant = plant_for(radius);
    let x0 =
        straight(&plant, START_SPEED).map_err(|source| SimError::Controller { t: 0.0, source })?;
    run_flop(plant, Bike::default_cost(), x0, HORIZON)
}

/// Eq 115 with every tyre at its lateral peak: m V² / R = D_y m g, so V = √(D_y g R).
pub fn grip_speed(plant: &Bike, radius: f64) -> f64 {
    (plant.params.dy * plant.params.g * radius).sqrt()
}

/// The highest speed, to 0.01 m/s, at which [`steady_turn`] finds a steady state on
/// `radius` that the actuators can hold (|δ| ≤ [`STEER_LIMIT`], torques within
/// [`BRAKE_LIMIT`], [`DRIVE_LIMIT`]): eq 115 solved with the whole model (drag, load
/// transfer, the front tyre's longitudinal force), not only the lateral peaks.
///
/// Without the actuator limits the model has steady "drifts" well past the grip speed
/// (at 70 m and 28 m/s: δ = 0.83 rad, body slip −0.37 rad, the front axle braking at
/// slip −0.57 while the rear drives): the thesis's tyres give their longitudinal and
/// lateral peaks at once, with no friction ellipse, so those states are artefacts.
pub fn steady_speed_limit(plant: &Bike, radius: f64) -> f64 {
    let holdable = |speed: f64| {
        steady_turn(plant, radius, speed).is_some_and(|(x, u)| {
            x[S.steer].abs() <= STEER_LIMIT && (BRAKE_LIMIT..=DRIVE_LIMIT).contains(&u[1])
        })
    };
    let (mut lo, mut hi) = (1.0, 1.5 * grip_speed(plant, radius));
    while hi - lo > 0.01 {
        let mid = 0.5 * (lo + hi);
        if holdable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The body states the LQR baseline feeds back: u, v, ω, ω_r, ω_f, δ (X, Y and ψ do
/// not enter the dynamics).
const BODY: [usize; 6] = [3, 4, 5, 6, 7, 8];

/// LQR's weights on the body states about a steady turn of `radius` at `speed`:
/// the curvature of FLOP's radius term in ω there, ∂²g_r/∂ω² = 2 k_r t_ref⁴ / V², and
/// [`LQR_SPEED_WEIGHT`] on u; R is FLOP's.
pub fn lqr_weights(plant: &Bike, speed: f64) -> SMatrix<f64, 6, 6> {
    let p = &plant.params;
    let q_w = 2.0 * p.k_r * p.t_ref.powi(4) / (speed * speed);
    SMatrix::from_diagonal(&SVector::from([LQR_SPEED_WEIGHT, 0.0, q_w, 0.0, 0.0, 0.0]))
}

/// LQR's weight on the surge speed error, (N m)²-scaled like R's torque entries.
pub const LQR_SPEED_WEIGHT: f64 = 100.0;

/// The LQR baseline of the comparison (thesis Figure 26-27): the bike linearised at the
/// steady turn of `radius` at `speed` (its operating point, which it tracks), with the
/// weights of [`lqr_weights`]; u = u* − K (x − x*).
pub fn lqr(plant: &Bike, radius: f64, speed: f64) -> Result<LinearFeedback<N, M>, FlopError> {
    let (x_star, u_star) = steady_turn(plant, radius, speed).ok_or(FlopError::NotConverged {
        what: "the steady turn (Newton)",
        iterations: 100,
    })?;
    let a_full = plant.drift_jacobian(&x_star) + plant.input_jacobian(&x_star, &u_star);
    let b_full = plant.input_matrix(&x_star);
    let a = SMatrix::<f64, 6, 6>::from_fn(|i, j| a_full[(BODY[i], BODY[j])]);
    let b = SMatrix::<f64, 6, M>::from_fn(|i, j| b_full[(BODY[i], j)]);
    let k_body = lqr::lqr(&a, &b, &lqr_weights(plant, speed), &Bike::default_cost().r)?.k;
    let mut gain = SMatrix::<f64, M, N>::zeros();
    for (j, &state) in BODY.iter().enumerate() {
        gain.set_column(state, &k_body.column(j));
    }
    Ok(LinearFeedback {
        gain,
        x_target: x_star,
        u_target: u_star,
    })
}

/// A run of the LQR baseline on `radius`, linearised at `speed`, from straight running at
/// [`START_SPEED`], commands saturated as FLOP's.
pub fn run_lqr(radius: f64, speed: f64) -> Result<Trajectory<N, M>, SimError> {
    let plant = plant_for(radius);
    let at_start = |source| SimError::Controller { t: 0.0, source };
    let mut controller = lqr(&plant, radius, speed).map_err(at_start)?;
    let x0 = straight(&plant, START_SPEED).map_err(at_start)?;
    let u_ref = controller.u_target;
    Ok(simulate(
        &plant,
        &mut controller,
        x0,
        &Bike::default_cost(),
        &u_ref,
        &config(HORIZON),
    )?)
}

/// Whether a run settled onto its turn: the mean radius within 5 % of `radius`, every
/// radius of the window within 1 % of the mean, and the speed within 2 % of `speed`
/// (`None`: any speed).
pub fn holds(settled: &Settled, radius: f64, speed: Option<f64>) -> bool {
    (settled.radius / radius - 1.0).abs() < 0.05
        && settled.radius_spread < 0.01
        && speed.is_none_or(|v| (settled.speed / v - 1.0).abs() < 0.02)
}

/// The fastest LQR baseline on `radius`: operating points from [`START_SPEED`] up in
/// 0.5 m/s steps while the run holds its turn at its operating speed; the last one that
/// does, with its settled figures, or `None` if even the first fails.
pub fn best_lqr(radius: f64) -> Option<(f64, Settled)> {
    let plant = plant_for(radius);
    let mut best = None;
    let mut speed = START_SPEED;
    while speed <= steady_speed_limit(&plant, radius) {
        let run = run_lqr(radius, speed)
            .ok()
            .map(|t| settled(&t, plant.params.g));
        match run {
            Some(s) if holds(&s, radius, Some(speed)) => best = Some((speed, s)),
            _ => break,
        }
        speed += 0.5;
    }
    best
}

/// Distance from a state's position to a ring of `radius` about `centre`: ρ − radius.
pub fn ring_offset(x: &SVector<f64, N>, centre: (f64, f64), radius: f64) -> f64 {
    (x[S.x_pos] - centre.0).hypot(x[S.y_pos] - centre.1) - radius
}

/// The largest and the root-mean-square |ρ − radius| over the settled window of a run.
pub fn ring_error(traj: &Trajectory<N, M>, centre: (f64, f64), radius: f64) -> (f64, f64) {
    let end = traj.t.last().copied().unwrap_or(0.0);
    let offsets: Vec<f64> = traj
        .t
        .iter()
        .zip(&traj.x)
        .filter(|(t, _)| **t >= end - SETTLED_WINDOW)
        .map(|(_, x)| ring_offset(x, centre, radius))
        .collect();
    let max = offsets.iter().fold(0.0_f64, |m, o| m.max(o.abs()));
    let rms = (offsets.iter().map(|o| o * o).sum::<f64>() / offsets.len().max(1) as f64).sqrt();
    (max, rms)
}

/// The steering strategies of §3.4 on the single turn of the plant's track (a ring of
/// `rho_ref` about (`x_c`, `y_c`), entered tangentially at the origin).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// The turning-radius penalty (eq 112-113) alone.
    TurningRadius,
    /// The track potential (eq 114) alone.
    Track,
    /// Both.
    TrackAndRadius,
}

/// The depth of the track valley (eq 114) when a strategy uses it.
pub const TRACK_DEPTH: f64 = 1.0e5;
/// The half-width σ_track of the valley, in m.
pub const TRACK_WIDTH: f64 = 10.0;

/// The plant of a strategy on the 70 m turn.
pub fn strategy_plant(strategy: Strategy) -> Bike {
    let mut plant = Bike::default();
    let p = &mut plant.params;
    if strategy != Strategy::TurningRadius {
        p.amp_track = TRACK_DEPTH;
        p.sigma_track = TRACK_WIDTH;
    }
    if strategy == Strategy::Track {
        p.k_r = 0.0;
    }
    plant
}

/// A strategy's run on the 70 m turn, from straight running at [`START_SPEED`].
pub fn run_strategy(strategy: Strategy) -> Result<Trajectory<N, M>, SimError> {
    let plant = strategy_plant(strategy);
    let x0 =
        straight(&plant, START_SPEED).map_err(|source| SimError::Controller { t: 0.0, source })?;
    run_flop(plant, Bike::default_cost(), x0, HORIZON)
}
