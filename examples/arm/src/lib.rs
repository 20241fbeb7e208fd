//! A user's own plant: a planar two-link arm (two revolute joints driven by
//! torque-limited motors, under gravity), seen through two 14-bit joint encoders and an
//! EKF, its tip taken to a target in the plane.
//!
//! The links are uniform rods; the joint angles are measured from the horizontal (the
//! shoulder's) and from link 1 (the elbow's). Two disturbance states, torques at the
//! joints that the model does not know (`d1, d2: disturbance`), are estimated by the
//! EKF from the encoders alone; the controller's target follows them, so that a payload
//! heavier than modelled still ends at its target (offset-free control,
//! `docs/theory.md` §26). The tip's position is the plant's output (`output { .. }`),
//! so goals are given in the plane and reached through the plant's own Jacobian, with
//! no inverse kinematics written here (`docs/theory.md` §27). [`Arm`] is the model the
//! controller and the filter use; [`reach`] flies a reach, and [`route`] a route
//! through goals, with a true arm whose parameters may differ.

use flop_runtime::sensors::{Estimated, Sensor};
use flop_runtime::{
    plant, simulate, solve_output, BezierChain, Controller, CostSpec, Ekf, FlopController,
    FlopError, Integral, MinimumJerk, OutputPath, OutputWaypoints, Outputs, Plant, Rates, SMatrix,
    SVector, Saturation, SimConfig, StateMeasurement, Tracking, Trajectory,
};

plant! {
    /// The arm's parameters and what its two plants compute alike: the joints'
    /// accelerations, the obstacle's wall and the tip.
    pub shared arm_model {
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
        /// q̈ = M(q)⁻¹(r) with r the joints' net torques (motor and disturbance, less
        /// the Coriolis and centrifugal torques, gravity and friction).
        fn accelerations(q1, q2, w1, w2, t1, t2, m1, m2, l1, l2, g, friction) {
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
            let h1 = -k * q2.sin() * (2.0 * w1 * w2 + w2 * w2);
            let h2 = k * q2.sin() * w1 * w1;
            let g1 = (m1 * c1 + m2 * l1) * g * q1.cos() + m2 * c2 * g * (q1 + q2).cos();
            let g2 = m2 * c2 * g * (q1 + q2).cos();
            let r1 = t1 - h1 - g1 - friction * w1;
            let r2 = t2 - h2 - g2 - friction * w2;
            ((m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)
        }
        /// The tip's position in the plane, m.
        fn tip(q1, q2, l1, l2) = (l1 * q1.cos() + l2 * (q1 + q2).cos(), l1 * q1.sin() + l2 * (q1 + q2).sin());
        /// The disc's wall: e^{−(gap / reach)}, gap the tip's distance from the disc's
        /// edge, squared out of the square root.
        fn wall(tx, ty, ox, oy, radius, reach) {
            let dx = tx - ox;
            let dy = ty - oy;
            (-(dx * dx + dy * dy - radius * radius) / (2.0 * radius * reach)).exp()
        }
    }

    /// A planar two-link arm: M(q) q̈ + c(q, q̇) + g(q) = τ + d, with d a torque at
    /// each joint the model does not know (constant in the model, found by the
    /// estimator).
    pub Arm {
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
            let (a1, a2) = accelerations(q1, q2, w1, w2, tau1 + d1, tau2 + d2, m1, m2, l1, l2, g, friction);
            der(q1) = w1;
            der(q2) = w2;
            der(w1) = a1;
            der(w2) = a2;
        }
        cost {
            target { q1: 0.3, q2: 1.2, w1: 0.0, w2: 0.0, d1: 0.0, d2: 0.0 }
            // Q's disturbance entries are moot: the target follows the estimate. With
            // R = ρ BᵀB (set by `weights_at`), each joint's local loop is
            // s² + (Δτ Q_v/ρ) s + Δτ² Q_p/ρ: about a double pole at −12 rad/s here.
            Q = diag(14400.0, 14400.0, 240.0, 240.0, 0.0, 0.0);
            R = diag(1.0, 1.0);
            let (tx, ty) = tip(q1, q2, l1, l2);
            penalty obstacle = w_obs * wall(tx, ty, ox, oy, radius, reach);
            dtau = 0.1;
        }
        output {
            /// The tip's position in the plane, m: the task space references are
            /// given in (`OutputWaypoints`, `OutputPath`).
            let (x, y) = tip(q1, q2, l1, l2);
            tip_x = x;
            tip_y = y;
        }
    }

    /// [`Arm`] with its torque limits in the cost as well, a steep even power of each
    /// torque over its limit (thesis eq 108-110: the law minimises Ψ(u) with it, so a
    /// torque near its limit is traded against the others, not cut). The DSL derives
    /// no plant from another: the sections below repeat `Arm`'s but for the input
    /// penalty.
    pub ArmSoftLimits {
        params {
            /// The limits' weight.
            w_lim: 1.0,
        }
        state { q1, q2, w1, w2, d1: disturbance, d2: disturbance }
        input { tau1, tau2 }
        dynamics {
            let (a1, a2) = accelerations(q1, q2, w1, w2, tau1 + d1, tau2 + d2, m1, m2, l1, l2, g, friction);
            der(q1) = w1;
            der(q2) = w2;
            der(w1) = a1;
            der(w2) = a2;
        }
        cost {
            target { q1: 0.3, q2: 1.2, w1: 0.0, w2: 0.0, d1: 0.0, d2: 0.0 }
            Q = diag(14400.0, 14400.0, 240.0, 240.0, 0.0, 0.0);
            R = diag(1.0, 1.0);
            let (tx, ty) = tip(q1, q2, l1, l2);
            penalty obstacle = w_obs * wall(tx, ty, ox, oy, radius, reach);
            input_penalty = w_lim * ((tau1 / 30.0).powi(8) + (tau2 / 15.0).powi(8));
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

/// The tip's position (x, y), m, at joint angles `q1`, `q2` of `arm`: the plant's
/// output.
pub fn tip(arm: &Arm, q1: f64, q2: f64) -> [f64; 2] {
    let y = arm.output(&SVector::from([q1, q2, 0.0, 0.0, 0.0, 0.0]));
    [y[0], y[1]]
}

/// The joint angles that put the tip of `arm` at `goal`, solved from `from` (joint
/// angles) by the plant's Jacobian ([`flop_runtime::solve_output`]): the solution on
/// `from`'s side of the elbow. A goal out of reach is an error.
pub fn joints_towards(arm: &Arm, goal: [f64; 2], from: [f64; 2]) -> Result<[f64; 2], FlopError> {
    let guess = SVector::from([from[0], from[1], 0.0, 0.0, 0.0, 0.0]);
    let x = solve_output(arm, &SVector::from(goal), &guess, &Arm::OUTPUT_STATES)?;
    Ok([x[0], x[1]])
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

/// What a reach or a route gives.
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
    /// The tip's least distance from each goal over the run, m, in the goals' order.
    pub closest: Vec<f64>,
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
    let (model, truth) = with_obstacle(truth, obstacle);
    let truth = &truth;
    let joints = joints_towards(&model, goal, start)?;
    let cost = weights_at(&model, joints);
    let (lower, upper) = limits();
    let mut flop = FlopController::new(model, cost)?;
    flop.set_input_limits(lower, upper)?;
    flop.set_saturation(saturation);
    let goals = [goal];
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
                &goals,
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
            &goals,
            seconds,
            compensation,
            seed,
        ),
    }
}

/// [`reach_past`] with the torque limits in the cost as well ([`ArmSoftLimits`], its
/// limits' weight `weight`), the disturbance states followed; the hard limits stay as
/// the backstop (clamped), so the torques never leave the motors' range.
#[allow(clippy::too_many_arguments)] // reach's, and the two things this one varies
pub fn reach_with_soft_limits(
    truth: &Arm,
    start: [f64; 2],
    goal: [f64; 2],
    seconds: f64,
    seed: u64,
    obstacle: Option<Obstacle>,
    weight: f64,
) -> Result<Reach, ReachError> {
    let (model, truth) = with_obstacle(truth, obstacle);
    let joints = joints_towards(&model, goal, start)?;
    let cost = weights_at(&model, joints);
    let (lower, upper) = limits();
    let mut flop = FlopController::new(soft_limits(&model, weight), cost)?;
    flop.set_input_limits(lower, upper)?;
    fly(
        &truth,
        model,
        flop,
        &cost,
        start,
        &[goal],
        seconds,
        Compensation::Disturbance,
        seed,
    )
}

/// `model` as an [`ArmSoftLimits`] with its limits' weight `weight`.
pub fn soft_limits(model: &Arm, weight: f64) -> ArmSoftLimits {
    let p = &model.params;
    ArmSoftLimits::new(ArmSoftLimitsParams {
        m1: p.m1,
        m2: p.m2,
        l1: p.l1,
        l2: p.l2,
        g: p.g,
        friction: p.friction,
        w_obs: p.w_obs,
        ox: p.ox,
        oy: p.oy,
        radius: p.radius,
        reach: p.reach,
        w_lim: weight,
    })
}

impl ArmSoftLimits {
    /// The same arm without the limits in its cost.
    pub fn hard(&self) -> Arm {
        let p = &self.params;
        Arm::new(ArmParams {
            m1: p.m1,
            m2: p.m2,
            l1: p.l1,
            l2: p.l2,
            g: p.g,
            friction: p.friction,
            w_obs: p.w_obs,
            ox: p.ox,
            oy: p.oy,
            radius: p.radius,
            reach: p.reach,
        })
    }
}

/// How [`route`] takes the tip through its goals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Route {
    /// Each goal the target in turn, the next taken when the tip is within `radius`
    /// (m) of the current ([`flop_runtime::OutputWaypoints`]).
    Waypoints {
        /// The arrival radius, m.
        radius: f64,
    },
    /// A chain of cubic Bézier segments from the start through the goals, `leg`
    /// seconds each, at rest at both ends ([`flop_runtime::BezierChain::through`],
    /// followed by [`flop_runtime::OutputPath`]).
    Bezier {
        /// Each segment's duration, s.
        leg: f64,
    },
    /// A minimum-jerk straight line to the one goal in `seconds`
    /// ([`flop_runtime::MinimumJerk`]).
    MinimumJerk {
        /// The segment's duration, s.
        seconds: f64,
    },
}

/// What a flight of the arm is given besides its goals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flight {
    /// The joint angles at rest at the start, rad.
    pub start: [f64; 2],
    /// The run's length, s.
    pub seconds: f64,
    /// How the model's error is treated (a route takes `Disturbance` or `None`).
    pub compensation: Compensation,
    /// The encoders' noise seed.
    pub seed: u64,
    /// A disc the tip keeps off (known to the model and to the truth).
    pub obstacle: Option<Obstacle>,
    /// How the torque limits are brought back.
    pub saturation: Saturation,
}

/// The tip of `truth` taken through `goals` (tip positions, m) by `how`, the flight as
/// `flight` says, through the encoders and the EKF; goals are solved for joint angles
/// by the plant's Jacobian when the route is built (elbow on the start's side), so a
/// goal out of reach is an error before the run.
pub fn route<const W: usize>(
    truth: &Arm,
    flight: &Flight,
    goals: [[f64; 2]; W],
    how: Route,
) -> Result<Reach, ReachError> {
    let (model, truth) = with_obstacle(truth, flight.obstacle);
    let last = *goals.last().ok_or("a route needs a goal")?;
    let start = state_at(flight.start);
    let joints = joints_towards(&model, last, flight.start)?;
    let cost = weights_at(&model, joints);
    let (lower, upper) = limits();
    let mut flop = FlopController::new(model, cost)?;
    flop.set_input_limits(lower, upper)?;
    flop.set_saturation(flight.saturation);
    if let Compensation::Integral(_) = flight.compensation {
        return Err(
            "a route follows a moving target: take Compensation::Disturbance or None".into(),
        );
    }
    let goal_vectors = goals.map(SVector::from);
    let from = tip(&model, flight.start[0], flight.start[1]);
    let joints_only = [Arm::STATE.q1, Arm::STATE.q2];
    let rates = Some([Arm::STATE.w1, Arm::STATE.w2]);
    // One flight per kind of reference (each a type of its own).
    macro_rules! fly_with {
        ($controller:expr) => {
            fly(
                &truth,
                model,
                $controller,
                &cost,
                flight.start,
                &goals,
                flight.seconds,
                flight.compensation,
                flight.seed,
            )
        };
    }
    match how {
        Route::Waypoints { radius } => {
            let reference = OutputWaypoints::new(model, start, goal_vectors, radius)?;
            fly_with!(Tracking::new(flop, reference))
        }
        Route::Bezier { leg } => {
            let chain = BezierChain::through(SVector::from(from), goal_vectors, 0.0, [leg; W])?;
            let reference = OutputPath::new(model, chain, start, joints_only, rates)?;
            fly_with!(Tracking::new(flop, reference))
        }
        Route::MinimumJerk { seconds } => {
            if W != 1 {
                return Err("a minimum-jerk route goes to one goal".into());
            }
            let line = MinimumJerk::new(SVector::from(from), goal_vectors[0], 0.0, seconds)?;
            let reference = OutputPath::new(model, line, start, joints_only, rates)?;
            fly_with!(Tracking::new(flop, reference))
        }
    }
}

/// The model and the truth with `obstacle`'s disc and weight in their parameters.
fn with_obstacle(truth: &Arm, obstacle: Option<Obstacle>) -> (Arm, Arm) {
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
    (model, truth)
}

/// The state at rest at joint angles `q`, no disturbance.
fn state_at(q: [f64; 2]) -> SVector<f64, 6> {
    SVector::from([q[0], q[1], 0.0, 0.0, 0.0, 0.0])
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
    goals: &[[f64; 2]],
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
    let x0 = state_at(start);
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
    let goal = *goals.last().ok_or("no goal")?;
    let closest = goals
        .iter()
        .map(|g| {
            trajectory
                .x
                .iter()
                .map(|s| {
                    let [x, y] = tip(truth, s[0], s[1]);
                    (x - g[0]).hypot(y - g[1])
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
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
        closest,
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
    cost.target = state_at(joints);
    let b = model.input_matrix(&cost.target);
    cost.r = b.transpose() * b;
    cost
}

/// The torque limits as the controller, the filter and the simulator take them.
fn limits() -> (SVector<f64, 2>, SVector<f64, 2>) {
    let upper = SVector::from(TORQUE_LIMITS);
    (-upper, upper)
}
