//! A user's own plant: a planar two-link arm (two revolute joints driven by
//! torque-limited motors, under gravity), seen through two 14-bit joint encoders and an
//! EKF, its tip taken to a target in the plane.
//!
//! The links are uniform rods; the joint angles are measured from the horizontal (the
//! shoulder's) and from link 1 (the elbow's). Two disturbance states, torques at the
//! joints that the model does not know (`d1, d2: disturbance`), are estimated by the
//! EKF from the encoders alone; the controller's target follows them, so that a payload
//! heavier than modelled still ends at its target (offset-free control,
//! `docs/theory.md` §26). [`Arm`] is the model the controller and the filter use;
//! [`reach`] flies a reach with a true arm whose parameters may differ.

use flop_runtime::sensors::{Estimated, Sensor};
use flop_runtime::{
    plant, simulate, Controller, CostSpec, Ekf, FlopController, FlopError, Integral, Plant, Rates,
    SMatrix, SVector, Saturation, SimConfig, StateMeasurement, Trajectory,
};

plant! {
    /// A planar two-link arm: M(q) q̈ + c(q, q̇) + g(q) = τ + d, with d a torque at
    /// each joint the model does not know (constant in the model, found by the
    /// estimator).
    pub Arm {
        params {
            /// Link 1's mass, kg.
            m1: 1.0,
            /// Link 2's mass, kg (with whatever it carries).
            m2: 0.8,
            /// Link 1's length, m.
            l1: 0.5,
            /// Link 2's length, m.
            l2: 0.4,
            /// Gravity, m/s².
            g: 9.81,
            /// Viscous friction at each joint, N m s.
            friction: 0.05,
            /// The obstacle's weight (0: no obstacle; the term is then skipped).
            w_obs: 0.0,
            /// The obstacle's centre, m.
            ox: 0.55,
            oy: 0.45,
            /// The obstacle's radius, m.
            radius: 0.08,
            /// How far outside the radius the obstacle is felt, m.
            reach: 0.05,
        }
        state {
            /// Shoulder angle from the horizontal, rad.
            q1,
            /// Elbow angle from link 1, rad.
            q2,
            /// Shoulder rate, rad/s.
            w1,
            /// Elbow rate, rad/s.
            w2,
            /// Torque at the shoulder the model does not know, N m.
            d1: disturbance,
            /// Torque at the elbow the model does not know, N m.
            d2: disturbance,
        }
        input {
            /// Shoulder motor torque, N m.
            tau1,
            /// Elbow motor torque, N m.
            tau2,
        }
        dynamics {
            // Uniform rods: centres of mass at half length, inertias m l² / 12.
            let c1 = l1 / 2.0;
            let c2 = l2 / 2.0;
            let i1 = m1 * l1 * l1 / 12.0;
            let i2 = m2 * l2 * l2 / 12.0;
            let k = m2 * l1 * c2;
            let m11 = i1 + i2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2) + 2.0 * k * q2.cos();
            let m12 = i2 + m2 * c2 * c2 + k * q2.cos();
            let m22 = i2 + m2 * c2 * c2;
            let det = m11 * m22 - m12 * m12;
            // Coriolis and centrifugal torques, gravity, friction.
            let h1 = -k * q2.sin() * (2.0 * w1 * w2 + w2 * w2);
            let h2 = k * q2.sin() * w1 * w1;
            let g1 = (m1 * c1 + m2 * l1) * g * q1.cos() + m2 * c2 * g * (q1 + q2).cos();
            let g2 = m2 * c2 * g * (q1 + q2).cos();
            let r1 = tau1 + d1 - h1 - g1 - friction * w1;
            let r2 = tau2 + d2 - h2 - g2 - friction * w2;
            der(q1) = w1;
            der(q2) = w2;
            der(w1) = (m22 * r1 - m12 * r2) / det;
            der(w2) = (m11 * r2 - m12 * r1) / det;
        }
        cost {
            target { q1: 0.3, q2: 1.2, w1: 0.0, w2: 0.0, d1: 0.0, d2: 0.0 }
            // Q's disturbance entries are moot: the target follows the estimate. With
            // R = ρ BᵀB (set by `weights_at`), each joint's local loop is
            // s² + (Δτ Q_v/ρ) s + Δτ² Q_p/ρ: about a double pole at −12 rad/s here.
            Q = diag(14400.0, 14400.0, 240.0, 240.0, 0.0, 0.0);
            R = diag(1.0, 1.0);
            // The tip kept off a disc: a wall that grows as e^{−(gap / reach)}, gap the
            // tip's distance from the disc's edge, squared out of the square root.
            let tx = l1 * q1.cos() + l2 * (q1 + q2).cos();
            let ty = l1 * q1.sin() + l2 * (q1 + q2).sin();
            let dx = tx - ox;
            let dy = ty - oy;
            penalty obstacle = w_obs * (-(dx * dx + dy * dy - radius * radius) / (2.0 * radius * reach)).exp();
            dtau = 0.1;
        }
    }
}

/// The motors' torque limits, N m (shoulder, elbow).
pub const TORQUE_LIMITS: [f64; 2] = [30.0, 15.0];

/// One count of a 14-bit encoder, rad.
pub const ENCODER_COUNT: f64 = std::f64::consts::TAU / 16384.0;

/// The control and encoder rate, Hz.
pub const RATE: f64 = 1000.0;

/// The tip's position (x, y), m, at joint angles `q1`, `q2` of `arm`.
pub fn tip(arm: &Arm, q1: f64, q2: f64) -> [f64; 2] {
    let p = &arm.params;
    [
        p.l1 * q1.cos() + p.l2 * (q1 + q2).cos(),
        p.l1 * q1.sin() + p.l2 * (q1 + q2).sin(),
    ]
}

/// The joint angles (elbow up: q2 > 0) that put the tip of `arm` at `(x, y)`, or
/// `None` out of reach.
pub fn joints_for(arm: &Arm, x: f64, y: f64) -> Option<[f64; 2]> {
    let p = &arm.params;
    let cos_q2 = (x * x + y * y - p.l1 * p.l1 - p.l2 * p.l2) / (2.0 * p.l1 * p.l2);
    if !(-1.0..=1.0).contains(&cos_q2) {
        return None;
    }
    let q2 = cos_q2.acos();
    let q1 = y.atan2(x) - (p.l2 * q2.sin()).atan2(p.l1 + p.l2 * q2.cos());
    Some([q1, q2])
}

/// How the controller treats the model's error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Compensation {
    /// The disturbance states are estimated and followed (offset-free).
    Disturbance,
    /// The disturbance states are held at zero, and the joints' targets shifted by the
    /// integral of their error with this time constant, s ([`flop_runtime::Integral`]).
    Integral(f64),
    /// The disturbance states are held at zero: the plain law of the nominal model.
    None,
}

/// What a reach gives.
#[derive(Debug)]
pub struct Reach {
    /// The closed loop, sampled every control period (the true arm's state).
    pub trajectory: Trajectory<6, 2>,
    /// The tip's distance from its target at the end, m.
    pub tip_error: f64,
    /// The estimated disturbance torques at the end, N m.
    pub disturbance: [f64; 2],
    /// The tip's least distance from the obstacle's edge over the run, m (negative: it
    /// went in); measured to the parameters' disc when there is no obstacle.
    pub clearance: f64,
}

/// Why a reach could not be flown.
pub type ReachError = Box<dyn std::error::Error>;

/// A disc the tip must keep off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Its centre, m.
    pub centre: [f64; 2],
    /// Its radius, m.
    pub radius: f64,
    /// The penalty's weight.
    pub weight: f64,
}

/// Takes the tip of `truth` (the real arm, whose parameters may differ from the model's
/// [`Arm::default`]) from rest at `start` (joint angles) to the tip position `goal`,
/// in `seconds`, through the encoders (seeded by `seed`) and the EKF, with the torque
/// limits clamped input by input.
pub fn reach(
    truth: &Arm,
    start: [f64; 2],
    goal: [f64; 2],
    seconds: f64,
    compensation: Compensation,
    seed: u64,
) -> Result<Reach, ReachError> {
    reach_past(
        truth,
        start,
        goal,
        seconds,
        compensation,
        seed,
        None,
        Saturation::Clamp,
    )
}

/// [`reach`] past `obstacle` (known to the controller's model and to the truth), the
/// torque limits brought back by `saturation`.
#[allow(clippy::too_many_arguments)] // reach's, and the two things this one varies
pub fn reach_past(
    truth: &Arm,
    start: [f64; 2],
    goal: [f64; 2],
    seconds: f64,
    compensation: Compensation,
    seed: u64,
    obstacle: Option<Obstacle>,
    saturation: Saturation,
) -> Result<Reach, ReachError> {
    let mut model = Arm::default();
    let mut truth = *truth;
    if let Some(o) = obstacle {
        for arm in [&mut model, &mut truth] {
            arm.params.ox = o.centre[0];
            arm.params.oy = o.centre[1];
            arm.params.radius = o.radius;
            arm.params.w_obs = o.weight;
        }
    }
    let truth = &truth;
    let joints = joints_for(&model, goal[0], goal[1]).ok_or("the goal is out of reach")?;
    let cost = weights_at(&model, joints);
    let (lower, upper) = limits();
    let mut flop = FlopController::new(model, cost)?;
    flop.set_input_limits(lower, upper)?;
    flop.set_saturation(saturation);
    match compensation {
        Compensation::Integral(time_constant) => {
            let joints = [true, true, false, false, false, false];
            let integral = Integral::new(flop, joints, time_constant)?;
            fly(
                truth,
                model,
                integral,
                &cost,
                start,
                goal,
                seconds,
                compensation,
                seed,
            )
        }
        Compensation::Disturbance | Compensation::None => fly(
            truth,
            model,
            flop,
            &cost,
            start,
            goal,
            seconds,
            compensation,
            seed,
        ),
    }
}

/// [`reach`] with `controller` behind the encoders and the filter; `cost` is the one
/// the simulator's running cost J is measured with.
#[allow(clippy::too_many_arguments)] // reach's arguments, and the controller it built
fn fly<C: Controller<6, 2, Error = FlopError>>(
    truth: &Arm,
    model: Arm,
    controller: C,
    cost: &CostSpec<6, 2>,
    start: [f64; 2],
    goal: [f64; 2],
    seconds: f64,
    compensation: Compensation,
    seed: u64,
) -> Result<Reach, ReachError> {
    // Two 14-bit encoders at 1 kHz: the reading's noise is a count's quantisation, of
    // standard deviation one count over √12.
    let noise = ENCODER_COUNT / 12f64.sqrt();
    let encoders = StateMeasurement::new::<Arm, _>([0, 1], [noise, noise])?;
    let mut sensor = Sensor::new(encoders, RATE, seed)?
        .with_resolution(SVector::from([ENCODER_COUNT, ENCODER_COUNT]))?;
    let x0 = SVector::from([start[0], start[1], 0.0, 0.0, 0.0, 0.0]);
    // The filter knows the start to a few counts and nothing of the disturbances;
    // these drift as a random walk of 2 N m/√s (its process noise).
    let p0 =
        SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([1e-6, 1e-6, 1e-4, 1e-4, 25.0, 25.0]));
    let drift = match compensation {
        Compensation::Disturbance => 0.25,
        Compensation::Integral(_) | Compensation::None => 0.0,
    };
    let qc =
        SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([1e-8, 1e-8, 1e-2, 1e-2, drift, drift]));
    let p0 = match compensation {
        Compensation::Disturbance => p0,
        // Held at zero: no initial uncertainty and no drift, so the filter never moves
        // them.
        Compensation::Integral(_) | Compensation::None => {
            let mut p = p0;
            p[(4, 4)] = 0.0;
            p[(5, 5)] = 0.0;
            p
        }
    };
    let ekf = Ekf::new(model, x0, p0, qc)?;
    let mut controller = Estimated::new(
        controller,
        ekf,
        move |t, x: &SVector<f64, 6>, rates: &Rates<6>, ekf: &mut Ekf<Arm, 6, 2>| {
            if let Some(reading) = sensor.poll(t, x, rates) {
                ekf.update(sensor.model(), &reading.value)?;
            }
            Ok(())
        },
    );

    // The torque limits are set once, on the controller: the filter and the simulator
    // read them from it.
    let mut config = SimConfig::new(seconds, 1.0 / RATE);
    config.control_period = 1.0 / RATE;
    let trajectory = simulate(truth, &mut controller, x0, cost, &SVector::zeros(), &config)
        .map_err(|failure| failure.error.to_string())?;
    let end = trajectory.x.last().ok_or("an empty trajectory")?;
    let [x, y] = tip(truth, end[0], end[1]);
    let estimate = controller.estimator().estimate();
    let p = &truth.params;
    let clearance = trajectory
        .x
        .iter()
        .map(|s| {
            let [x, y] = tip(truth, s[0], s[1]);
            (x - p.ox).hypot(y - p.oy) - p.radius
        })
        .fold(f64::INFINITY, f64::min);
    Ok(Reach {
        tip_error: (x - goal[0]).hypot(y - goal[1]),
        disturbance: [estimate[4], estimate[5]],
        clearance,
        trajectory,
    })
}

/// The model's cost with its target at the joint angles `joints` and R = BᵀB there:
/// each torque weighted by how hard it moves the joints. With a diagonal R the
/// elbow's torque, which moves the light outer link ten times faster than the
/// shoulder's moves the arm, gets a gain ~200 × too high (a pole near −10⁵ rad/s that
/// a 1 kHz loop turns into chattering between the limits).
pub fn weights_at(model: &Arm, joints: [f64; 2]) -> CostSpec<6, 2> {
    let mut cost = Arm::default_cost();
    cost.target = SVector::from([joints[0], joints[1], 0.0, 0.0, 0.0, 0.0]);
    let b = model.input_matrix(&cost.target);
    cost.r = b.transpose() * b;
    cost
}

/// The torque limits as the controller, the filter and the simulator take them.
fn limits() -> (SVector<f64, 2>, SVector<f64, 2>) {
    let upper = SVector::from(TORQUE_LIMITS);
    (-upper, upper)
}
