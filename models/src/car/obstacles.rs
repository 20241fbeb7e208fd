//! Obstacle avoidance (thesis §3.5-3.6): the bike under FLOP on a two-lane road, with
//! another vehicle that its range sensors detect, fed to the penalty as run-time
//! parameters every control period.
//!
//! The penalty (`docs/theory.md` §20): a lane term and the road's edges at a preview
//! point ahead along the heading, yaw damping against the road's own yaw rate, a cruise
//! speed, and one bump per tracked vehicle at the relative position `look` seconds
//! ahead, shifted to the side the car is to pass on. The four scenarios are
//! [`corner_obstacle`], [`frontal`], [`rear_end`] and [`crossing`]. The road is in
//! [`super::road`] (re-exported here), and the seeded campaigns in [`super::campaign`].

use std::cell::RefCell;

use flop_runtime::estimator::{Ekf, Rates};
use flop_runtime::sensors::Estimated;
use flop_runtime::supervised::Supervised;
use flop_runtime::{
    simulate, FlopController, FlopError, Plant, SVector, Saturation, SimError, Trajectory,
};

use super::bike::Bike;
use super::bike::{config, flop, straight, M, N};
#[cfg(feature = "studies")]
pub use super::campaign::campaign;
pub use super::campaign::drawn;
pub use super::campaign::Campaign;
pub use super::road::{Road, STRAIGHT};
use super::sensing::{estimator, CarSensors, SensingError};
pub use super::supervisor::Pass;
use super::supervisor::{Bump, ExactView, Seen, Supervisor, Yield};
use super::tracking::Perception;
use super::traffic::{
    footprint_distance, Motion, Moving, Pose, RangeSensor, CORNER_RADAR_LEFT, CORNER_RADAR_RIGHT,
    RADAR, REAR_RADAR, UP,
};
use crate::car::bike::S;
use crate::checks::{finite, non_negative, positive, within, BadSetting};

/// The largest braking torque on the rear axle, in N m: the rear's share of the grip
/// under braking (about 30 % of the weight at 0.9 g: 0.3 m g μ R_w ≈ 750 N m), as a
/// brake-force proportioning valve sets it, so that the rear does not lock before the
/// front (`docs/theory.md` §20). The front keeps the cornering runs' limit.
pub const REAR_BRAKE_LIMIT: f64 = -750.0;

/// The controller's weights for a scenario (the [`Bike`]'s traffic parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning {
    /// Cruise speed (m/s).
    pub cruise_speed: f64,
    /// Weight of the cruise term w (V − V_cruise)². With the torques' weight in R it
    /// sets the speed loop's gain: too high a ratio puts the loop's poles beyond what
    /// the 1 kHz control period can follow, and the torques chatter ([`TUNING`]).
    pub w_cruise: f64,
    /// The steering command's weight in R (per rad²).
    pub r_steer: f64,
    /// Each axle torque's weight in R (per (N m)²).
    pub r_torque: f64,
    /// Weight of the lane term.
    pub w_lane: f64,
    /// The lane term's preview distance (m).
    pub preview: f64,
    /// Weight of the yaw damping.
    pub w_yaw: f64,
    /// Weight of the road's edges.
    pub w_edge: f64,
    /// Height of an obstacle's bump.
    pub w_obstacle: f64,
    /// The obstacle terms' look-ahead time (s).
    pub look: f64,
    /// The bump's widths along and across the obstacle (m).
    pub sigma: (f64, f64),
    /// How far (m) the bump's centre is shifted off the other vehicle, away from the
    /// side the car is to pass on ([`Pass`]).
    pub pass_by: f64,
    /// How long (s) a vehicle stays tracked after the sensors last saw it.
    pub hold: f64,
    /// For a vehicle crossing ahead ([`Pass::Behind`]): the margin (m) kept between the
    /// footprints when the car yields to it.
    pub yield_margin: f64,
    /// The speed term's weight while the car yields (and until the cruise speed is
    /// back): weak, so that braking does not steer (`docs/theory.md` §20). 0 turns the
    /// yield off: the bump alone then steers the car round the crossing vehicle.
    pub w_yield: f64,
    /// The lowest speed (m/s) at which the yielding car approaches its stop line (the
    /// runner's path less the margin), where it stands.
    pub yield_floor: f64,
    /// How a command outside the actuators' limits is brought back: per input (the
    /// thesis's runs), or as a whole, keeping the direction of the law's push.
    pub saturation: Saturation,
    /// With [`Saturation::Scale`], which commands are scaled together
    /// (`FlopController::set_saturation_groups`): steering, rear and front torque.
    pub saturation_groups: [u8; M],
}

/// The tuning of the scenarios, found by the scans in `docs/models/car.md`.
///
/// The cruise weight is 1e2 (it was 1e5 until issue 38): at 1e5 the law's torque gain
/// was 3.4e6 N m per m/s and put a pair of the local loop's poles at 2,900 rad/s,
/// |λ| T = 2.9 at the 1 ms period, so that the sampled loop chattered (the torques
/// changed sign 180 times a second with perfect state, the steering following through
/// the front tyre's drag); at 1e3 the fastest pole is at 356 rad/s (|λ| T = 0.36) and
/// at 1e2 the gain is 3.4e3 N m per m/s, which also keeps the speed estimate's noise
/// off the torques. Chosen on seed 0's runs, checked on seed 1's (`docs/models/car.md`).
pub const TUNING: Tuning = Tuning {
    cruise_speed: 15.0,
    w_cruise: 1.0e2,
    r_steer: 1.0e4,
    r_torque: 1.0e-4,
    w_lane: 1.0e3,
    preview: 5.0,
    w_yaw: 3.0e4,
    w_edge: 1.0e3,
    w_obstacle: 1.0e6,
    look: 1.5,
    sigma: (4.0, 1.8),
    pass_by: 1.0,
    hold: 3.0,
    yield_margin: 1.0,
    w_yield: 10.0,
    yield_floor: 2.0,
    saturation: Saturation::Clamp,
    saturation_groups: [0, 1, 1],
};

/// Where the other vehicle starts and how it moves, in the road's frame: `along` the
/// centre line of our lane (m; < 0 behind our start), `offset` to its left (m),
/// `heading` from the road's heading there (rad; π oncoming), at `speed` (m/s; 0
/// parked).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct Placement {
    /// Its start along our lane's centre line (m).
    pub along: f64,
    /// Its start's offset to the left of it (m).
    pub offset: f64,
    /// Its heading from the road's there (rad).
    pub heading: f64,
    /// Its speed along its heading (m/s; 0: parked).
    pub speed: f64,
}

impl Placement {
    /// Its motion on `road`: parked at 0 m/s, else straight along its heading.
    pub fn motion(&self, road: &Road) -> Motion {
        let at = road.pose_at(self.along, self.offset);
        let start = Pose {
            heading: at.heading + self.heading,
            ..at
        };
        if self.speed == 0.0 {
            Motion::Parked(start)
        } else {
            Motion::Straight {
                start,
                speed: self.speed,
            }
        }
    }

    /// `scenario` with its other vehicle placed here.
    pub fn apply(&self, scenario: &mut ObstacleScenario) {
        scenario.other = self.motion(&scenario.road);
        scenario.other_speed = self.speed;
    }
}

/// An obstacle scenario: the road, the other vehicle and the sensors that can see it.
#[derive(Clone, Debug, PartialEq)]
pub struct ObstacleScenario {
    /// The road.
    pub road: Road,
    /// The other vehicle.
    pub other: Motion,
    /// Its speed along its heading (m/s), which the penalty's prediction uses.
    pub other_speed: f64,
    /// The sensors that detect it.
    pub sensors: Vec<RangeSensor>,
    /// Which way to go round it.
    pub pass: Pass,
    /// The controller's weights.
    pub tuning: Tuning,
    /// Our car's speed at the start (m/s), straight running at the origin.
    pub start_speed: f64,
    /// Length of the run (s).
    pub horizon: f64,
}

/// ObstacleScenario (a), thesis §3.5 (Figs 24-25): the 70 m left-hand corner, a car parked in
/// our lane 80 m along it, seen first by the radar (±9° on a 70 m bend: from about
/// 22 m, 1.5 s at 15 m/s).
pub fn corner_obstacle() -> ObstacleScenario {
    let road = Road {
        curvature: 1.0 / 70.0,
        lane_width: 3.5,
    };
    let other = CORNER;
    ObstacleScenario {
        road,
        other: other.motion(&road),
        other_speed: other.speed,
        sensors: vec![RADAR],
        pass: Pass::Left,
        tuning: TUNING,
        start_speed: 15.0,
        horizon: 20.0,
    }
}

/// ObstacleScenario (b), thesis §3.6 (Figs 30-34): on a straight road an oncoming car at
/// 15 m/s is in our lane, 120 m ahead; the radar sees it at once. Our car goes round it
/// through the oncoming lane (which it has left free) and returns.
pub fn frontal() -> ObstacleScenario {
    ObstacleScenario {
        road: STRAIGHT,
        other: FRONTAL.motion(&STRAIGHT),
        other_speed: FRONTAL.speed,
        sensors: vec![RADAR],
        pass: Pass::Left,
        tuning: TUNING,
        start_speed: 15.0,
        horizon: 20.0,
    }
}

/// ObstacleScenario (c), thesis §3.6 (Figs 35-38): a car at 25 m/s comes up from 60 m behind in
/// our lane and does not brake; the rear radar sees it. Our car steps into the other
/// lane to let it by, and returns.
pub fn rear_end() -> ObstacleScenario {
    ObstacleScenario {
        road: STRAIGHT,
        other: REAR_END.motion(&STRAIGHT),
        other_speed: REAR_END.speed,
        sensors: vec![RADAR, REAR_RADAR],
        pass: Pass::Left,
        tuning: TUNING,
        start_speed: 15.0,
        horizon: 20.0,
    }
}

/// ObstacleScenario (d), thesis §3.6 (Figs 39-43): at a junction 100 m ahead a car runs the red
/// light, crossing our road from the left at 15 m/s, timed to reach our lane when we
/// do; the front corner radars see it. Our car lets it pass in front.
pub fn crossing() -> ObstacleScenario {
    ObstacleScenario {
        road: STRAIGHT,
        other: CROSSING.motion(&STRAIGHT),
        other_speed: CROSSING.speed,
        sensors: vec![RADAR, CORNER_RADAR_LEFT, CORNER_RADAR_RIGHT],
        pass: Pass::Behind,
        tuning: TUNING,
        start_speed: 15.0,
        horizon: 20.0,
    }
}

/// ObstacleScenario (a)'s parked car: 80 m along the bend, in our lane.
pub const CORNER: Placement = Placement {
    along: 80.0,
    offset: 0.0,
    heading: 0.0,
    speed: 0.0,
};

/// ObstacleScenario (b)'s oncoming car: 120 m ahead in our lane at 15 m/s.
pub const FRONTAL: Placement = Placement {
    along: 120.0,
    offset: 0.0,
    heading: std::f64::consts::PI,
    speed: 15.0,
};

/// ObstacleScenario (c)'s car from behind: 60 m back in our lane at 25 m/s.
pub const REAR_END: Placement = Placement {
    along: -60.0,
    offset: 0.0,
    heading: 0.0,
    speed: 25.0,
};

/// ObstacleScenario (d)'s red-light runner: crossing from the left at 15 m/s, 100 m from the
/// junction 100 m ahead, so that it reaches our lane's centre when we would, driving on
/// at our speed.
pub const CROSSING: Placement = Placement {
    along: 100.0,
    offset: 100.0,
    heading: -std::f64::consts::FRAC_PI_2,
    speed: 15.0,
};

/// The other vehicle's placement in the scenario `name` (`corner`, `frontal`,
/// `rear-end`, `crossing`).
pub fn placement(name: &str) -> Option<Placement> {
    match name {
        "corner" => Some(CORNER),
        "frontal" => Some(FRONTAL),
        "rear-end" => Some(REAR_END),
        "crossing" => Some(CROSSING),
        _ => None,
    }
}

/// The four scenarios of §3.5-3.6, by name: `corner`, `frontal`, `rear-end`, `crossing`.
pub fn scenarios() -> [(&'static str, ObstacleScenario); 4] {
    [
        ("corner", corner_obstacle()),
        ("frontal", frontal()),
        ("rear-end", rear_end()),
        ("crossing", crossing()),
    ]
}

impl ObstacleScenario {
    /// Checks the settings the plant's parameters do not: the start speed (finite,
    /// 1-60 m/s: the straight-running state is solved for it), the lane width (finite
    /// and positive), the cruise's speed (finite, > 0) and weight (finite, >= 0), the
    /// yield's margin and weight (finite, >= 0) and lowest speed (> 0, below the cruise
    /// speed), the other vehicle's speed (finite) and, on a bend,
    /// two lanes narrower than its radius, and each sensor's settings
    /// ([`RangeSensor::check`]).
    pub fn check(&self) -> Result<(), RunError> {
        within("start_speed", self.start_speed, 1.0, 60.0, " m/s")?;
        positive("road.lane_width", self.road.lane_width)?;
        let t = &self.tuning;
        positive("tuning.cruise_speed", t.cruise_speed)?;
        non_negative("tuning.w_cruise", t.w_cruise)?;
        positive("tuning.r_steer", t.r_steer)?;
        positive("tuning.r_torque", t.r_torque)?;
        non_negative("tuning.yield_margin", t.yield_margin)?;
        non_negative("tuning.w_yield", t.w_yield)?;
        if self.road.curvature.is_finite()
            && 2.0 * self.road.lane_width * self.road.curvature.abs() >= 1.0
        {
            return Err(BadSetting::new(
                "road.curvature",
                format!(
                    "a bend of radius {} m cannot hold two lanes of {} m",
                    1.0 / self.road.curvature.abs(),
                    self.road.lane_width
                ),
            )
            .into());
        }
        if !(t.yield_floor > 0.0 && t.yield_floor < t.cruise_speed) {
            return Err(BadSetting::new(
                "tuning.yield_floor",
                format!(
                    "must be > 0 m/s and below the cruise speed ({} m/s), found {}",
                    t.cruise_speed, t.yield_floor
                ),
            )
            .into());
        }
        finite("other_speed", self.other_speed)?;
        for (k, sensor) in self.sensors.iter().enumerate() {
            sensor.check().map_err(|e| {
                BadSetting::new(
                    format!("sensors[{k}].{}", e.key),
                    format!("{} (the {})", e.message, sensor.name),
                )
            })?;
        }
        Ok(())
    }
}

/// The old name of [`ObstacleScenario`].
#[deprecated(since = "0.1.0", note = "renamed `ObstacleScenario`")]
pub type Scenario = ObstacleScenario;

/// The old name of [`ObstacleOutcome`].
#[deprecated(since = "0.1.0", note = "renamed `ObstacleOutcome`")]
pub type Outcome = ObstacleOutcome;

/// The bike with a scenario's road and tuning (every obstacle term off until a sensor
/// reports one).
pub fn plant(scenario: &ObstacleScenario) -> Bike {
    let mut plant = Bike::default();
    let (p, t) = (&mut plant.params, &scenario.tuning);
    // The cornering strategies of §3.4 are off: the lane term steers.
    p.k_r = 0.0;
    p.amp_s = 0.0;
    p.road_kappa = scenario.road.curvature;
    p.w_lane = t.w_lane;
    p.preview = t.preview;
    p.w_yaw = t.w_yaw;
    p.w_edge = t.w_edge;
    // The walls: the car's centre at half a car's width inside each road edge.
    let half = scenario.road.lane_width / 2.0;
    p.edge_right = -(half - UP.width / 2.0);
    p.edge_left = 3.0 * half - UP.width / 2.0;
    p.s_edge = 0.1;
    p.w_cruise = t.w_cruise;
    p.v_cruise = t.cruise_speed;
    p.look = t.look;
    p.sigma_ahead = t.sigma.0;
    p.sigma_beside = t.sigma.1;
    plant
}

/// What a scenario's run measured.
#[derive(Clone, Debug)]
pub struct ObstacleOutcome {
    /// The smallest distance between the two footprints (m); 0 is contact.
    pub min_distance: f64,
    /// When the other vehicle was first detected (s), if ever.
    pub detected_at: Option<f64>,
    /// Time with some part of our car outside our lane (s).
    pub time_out_of_lane: f64,
    /// From first leaving the lane until back in it for good (s); `None` if it never
    /// left, and infinite if it had not returned by the end.
    pub time_to_return: Option<f64>,
    /// The largest lateral acceleration, v̇ + u ψ̇ (in g).
    pub peak_lateral_g: f64,
    /// The lowest speed (m/s).
    pub min_speed: f64,
    /// The run.
    pub trajectory: Trajectory<N, M>,
}

/// The clearance (m) between the two footprints a run must keep to succeed (issue 38).
///
/// The footprints are bare rectangles of the body, 3.54 m × 1.64 m: the mirrors, which
/// stand out about 0.1-0.15 m a side on a car of this class (assumed), are not in
/// them, nor is the error of where a real car knows it is (here 0.065 m at worst,
/// `docs/models/car.md`). Half a metre leaves a quarter of a metre for what the model
/// does not hold, at the scenarios' 15 m/s; a driver's lateral margin to a parked car
/// is usually larger (about 1 m), which the campaigns report beside it.
pub const SAFETY_MARGIN: f64 = 0.5;

impl ObstacleOutcome {
    /// The footprints touched.
    pub fn contact(&self) -> bool {
        self.min_distance <= 0.0
    }

    /// Kept the [`SAFETY_MARGIN`]: the footprints never came closer than 0.5 m. (Until
    /// issue 38 this was "no contact", now [`ObstacleOutcome::contact`].)
    pub fn success(&self) -> bool {
        self.min_distance >= SAFETY_MARGIN
    }
}

/// The pose of our car in a state.
pub fn pose(x: &SVector<f64, N>) -> Pose {
    Pose {
        x: x[S.x_pos],
        y: x[S.y_pos],
        heading: x[S.psi],
    }
}

/// Our car's pose, velocity in the road frame and yaw rate in a state.
pub fn moving(x: &SVector<f64, N>) -> Moving {
    let (s, c) = x[S.psi].sin_cos();
    let (u, v) = (x[S.u], x[S.v]);
    Moving {
        pose: pose(x),
        velocity: (c * u - s * v, s * u + c * v),
        yaw_rate: x[S.w],
    }
}

/// Why a scenario's run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A setting out of range, named by its key.
    #[error(transparent)]
    Setting(#[from] BadSetting),
    /// The controller refused a setting.
    #[error("the run failed: {0}")]
    Controller(#[from] FlopError),
    /// The simulation stopped: the simulator's error, whatever its controller's type.
    #[error("the run failed: {0}")]
    Sim(Box<dyn std::error::Error + Send + Sync>),
    /// The sensors or the estimator could not be set up.
    #[error(transparent)]
    Sensing(#[from] SensingError),
}

impl<E: std::error::Error + Send + Sync + 'static> From<SimError<E>> for RunError {
    fn from(e: SimError<E>) -> Self {
        RunError::Sim(Box::new(e))
    }
}

/// What every run of a scenario shares: the plant, its start, the cost, the simulation
/// settings and the controller (FLOP, with the commands saturated at the limits).
struct Setup {
    plant: Bike,
    x0: SVector<f64, N>,
    cost: flop_runtime::CostSpec<N, M>,
    sim: flop_runtime::SimConfig<M>,
    controller: FlopController<Bike, N, M>,
}

fn setup(scenario: &ObstacleScenario) -> Result<Setup, RunError> {
    scenario.check()?;
    let plant = plant(scenario);
    let at_start = |source: FlopError| SimError::Controller { t: 0.0, source };
    let x0 = straight(&plant, scenario.start_speed).map_err(at_start)?;
    let cost = cost(scenario);
    let sim = sim_config(scenario);
    let controller = controller(scenario)?;
    Ok(Setup {
        plant,
        x0,
        cost,
        sim,
        controller,
    })
}

/// The simulation settings of a scenario's run: [`config`] over its horizon, the rear
/// axle's braking limited to [`REAR_BRAKE_LIMIT`].
fn sim_config(scenario: &ObstacleScenario) -> flop_runtime::SimConfig<M> {
    let mut sim = config(scenario.horizon);
    sim.u_min[1] = REAR_BRAKE_LIMIT;
    sim
}

/// The bike's cost with the scenario's weights in R ([`Tuning::r_steer`],
/// [`Tuning::r_torque`]); the penalty's weights are the plant's parameters ([`plant`]).
pub fn cost(scenario: &ObstacleScenario) -> flop_runtime::CostSpec<N, M> {
    let mut cost = Bike::default_cost();
    let t = &scenario.tuning;
    cost.r[(0, 0)] = t.r_steer;
    cost.r[(1, 1)] = t.r_torque;
    cost.r[(2, 2)] = t.r_torque;
    cost
}

/// The scenario's controller as every run starts it: FLOP on [`plant`] and [`cost`],
/// its commands saturated at the limits of [`config`] (the rear axle's braking at
/// [`REAR_BRAKE_LIMIT`]) as [`Tuning::saturation`] says, every obstacle term off. What
/// `flop_runtime::local_loop::local_loop` reads to tell whether the 1 kHz loop can
/// follow the law's gains.
pub fn controller(scenario: &ObstacleScenario) -> Result<FlopController<Bike, N, M>, RunError> {
    scenario.check()?;
    let at_start = |source: FlopError| SimError::Controller { t: 0.0, source };
    let sim = sim_config(scenario);
    let mut controller = flop(plant(scenario), cost(scenario)).map_err(at_start)?;
    controller
        .set_input_limits(sim.u_min, sim.u_max)
        .map_err(at_start)?;
    controller.set_saturation(scenario.tuning.saturation);
    controller
        .set_saturation_groups(scenario.tuning.saturation_groups)
        .map_err(at_start)?;
    Ok(controller)
}

/// Runs a scenario with perfect state and perfect sight: the supervisor detects the
/// other vehicle with the sensors (their field of view and range, without noise), holds
/// it for [`Tuning::hold`] seconds after it was last seen, and sets its true pose and
/// speed as the obstacle's run-time parameters every control period.
pub fn run(scenario: &ObstacleScenario) -> Result<ObstacleOutcome, RunError> {
    let Setup {
        plant,
        x0,
        cost,
        sim,
        controller,
    } = setup(scenario)?;
    let mut supervisor = supervisor(scenario);
    let mut view = ExactView::new(
        scenario.other,
        scenario.other_speed,
        &scenario.sensors,
        scenario.tuning.hold,
    );
    let mut supervised = Supervised::new(controller, |t, x: &SVector<f64, N>, c| {
        let seen = view.see(t, &pose(x));
        supervisor.apply(&pose(x), x[S.u].hypot(x[S.v]), seen, c)
    });
    let trajectory = simulate(&plant, &mut supervised, x0, &cost, &SVector::zeros(), &sim)
        .map_err(|failure| RunError::from(failure.error))?;
    Ok(measure(scenario, &plant, trajectory, view.first_seen))
}

/// What a run with the estimator in the loop measured besides the scenario's figures.
#[derive(Clone, Debug)]
pub struct EstimatedOutcome {
    /// The scenario's figures, on the true state.
    pub outcome: ObstacleOutcome,
    /// The largest position error of the estimate after its first second (m).
    pub worst_position_error: f64,
    /// The RMS position error of the estimate after its first second (m).
    pub rms_position_error: f64,
    /// The position error of the estimate (m) at each control period from its first
    /// second on, with its time (s).
    pub position_errors: Vec<(f64, f64)>,
    /// The other vehicle's track against the truth at each control period while it was
    /// tracked: the time (s), the error of its centre (m) and of its speed (m/s).
    pub track_errors: Vec<(f64, f64, f64)>,
    /// How many of the range sensors' readings the track could not fuse (dropped).
    pub rejected_readings: usize,
}

impl EstimatedOutcome {
    /// The RMS and the largest error of the track's centre (m) and speed (m/s), from
    /// `after` seconds past its start (the track's first readings come from a guess):
    /// `((rms centre, worst centre), (rms speed, worst speed))`, zeros if never tracked.
    pub fn track_error_summary(&self, after: f64) -> ((f64, f64), (f64, f64)) {
        let start = self.track_errors.first().map_or(0.0, |e| e.0);
        let settled: Vec<_> = self
            .track_errors
            .iter()
            .filter(|e| e.0 >= start + after)
            .collect();
        let count = settled.len().max(1) as f64;
        let rms = |f: fn(&&(f64, f64, f64)) -> f64| {
            (settled.iter().map(|e| f(e).powi(2)).sum::<f64>() / count).sqrt()
        };
        let worst = |f: fn(&&(f64, f64, f64)) -> f64| {
            settled.iter().map(|e| f(e).abs()).fold(0.0, f64::max)
        };
        (
            (rms(|e| e.1), worst(|e| e.1)),
            (rms(|e| e.2), worst(|e| e.2)),
        )
    }
}

/// Runs a scenario with the controller and the supervisor seeing only what the car's
/// sensors report, with their noise seeded from `seed`: its own state through the
/// bike's extended Kalman filter ([`CarSensors`]; the filter starts 1 m and 0.02 rad
/// off), the other vehicle through the range sensors' noisy detections, fused into a
/// track of its outline ([`Perception`]) from where the car thinks it is.
pub fn run_estimated(scenario: &ObstacleScenario, seed: u64) -> Result<EstimatedOutcome, RunError> {
    let Setup {
        plant,
        x0,
        cost,
        sim,
        controller,
    } = setup(scenario)?;
    let mut start = x0;
    start[S.x_pos] += 1.0;
    start[S.y_pos] -= 1.0;
    start[S.psi] += 0.02;
    let ekf = estimator(plant, start).map_err(SensingError::from)?;
    let mut sensors = CarSensors::new(seed)?;
    let mut supervisor = supervisor(scenario);
    let perception = RefCell::new(Perception::new(
        &scenario.sensors,
        UP,
        scenario.road,
        scenario.tuning.hold,
        seed ^ PERCEPTION_SEED,
    ));
    let supervised = Supervised::new(controller, |t, x: &SVector<f64, N>, c| {
        let seen = perception.borrow().tracked(t).map(|track| Seen {
            pose: track.pose,
            speed: track.speed,
        });
        supervisor.apply(&pose(x), x[S.u].hypot(x[S.v]), seen, c)
    });
    let mut errors = Vec::new();
    let mut track_errors = Vec::new();
    let mut estimated = Estimated::new(
        supervised,
        ekf,
        |t, x: &SVector<f64, N>, rates: &Rates<N>, ekf: &mut Ekf<Bike, N, M>| {
            sensors.sense(t, x, rates, ekf)?;
            let e = ekf.estimate();
            let other = scenario.other.moving_at(t);
            let mut perception = perception.borrow_mut();
            perception.sense(t, &moving(x), &moving(e), &other);
            if let Some(track) = perception.tracked(t) {
                let centre = (track.pose.x - other.pose.x).hypot(track.pose.y - other.pose.y);
                let speed = track.speed - other.velocity.0.hypot(other.velocity.1);
                track_errors.push((t, centre, speed));
            }
            if t >= 1.0 {
                errors.push((t, (e[0] - x[S.x_pos]).hypot(e[1] - x[S.y_pos])));
            }
            Ok(())
        },
    )
    .with_input_limits(sim.u_min, sim.u_max)
    .reading_rates();
    let trajectory = simulate(&plant, &mut estimated, x0, &cost, &SVector::zeros(), &sim)
        .map_err(|failure| RunError::from(failure.error))?;
    let perception = perception.into_inner();
    let outcome = measure(scenario, &plant, trajectory, perception.first_seen());
    let count = errors.len().max(1) as f64;
    Ok(EstimatedOutcome {
        outcome,
        worst_position_error: errors.iter().map(|e| e.1).fold(0.0, f64::max),
        rms_position_error: (errors.iter().map(|e| e.1 * e.1).sum::<f64>() / count).sqrt(),
        position_errors: errors,
        track_errors,
        rejected_readings: perception.rejected(),
    })
}

/// The scenario's supervisor: the bump (its road, the side to pass on, and the
/// tuning's height, shift and length) and, for a vehicle to be let by in front
/// ([`Pass::Behind`]), the yield.
fn supervisor(scenario: &ObstacleScenario) -> Supervisor {
    let t = &scenario.tuning;
    let bump = Bump::new(
        scenario.road,
        scenario.pass,
        t.w_obstacle,
        t.pass_by,
        t.sigma.0,
    );
    let yielding = (scenario.pass == Pass::Behind && t.w_yield > 0.0).then(|| {
        Yield::new(
            scenario.road,
            t.yield_margin,
            t.w_yield,
            t.yield_floor,
            (t.w_cruise, t.cruise_speed),
        )
    });
    Supervisor::new(bump, yielding)
}

/// Seeds the object perception's noise apart from the state sensors' ([`CarSensors`]
/// seeds from the run's seed up).
const PERCEPTION_SEED: u64 = 0x5EE5_0B1E_C7ED_0001;

/// The figures of a run.
fn measure(
    scenario: &ObstacleScenario,
    plant: &Bike,
    trajectory: Trajectory<N, M>,
    detected_at: Option<f64>,
) -> ObstacleOutcome {
    let road = &scenario.road;
    let mut min_distance = f64::INFINITY;
    let mut time_out_of_lane = 0.0;
    let mut left_at: Option<f64> = None;
    let mut back_at: Option<f64> = None;
    let mut peak_lateral: f64 = 0.0;
    let mut min_speed = f64::INFINITY;
    let dt = trajectory.t.get(1).map_or(0.0, |t1| t1 - trajectory.t[0]);
    for ((t, x), u) in trajectory.t.iter().zip(&trajectory.x).zip(&trajectory.u) {
        let car = pose(x);
        let them = scenario.other.pose_at(*t);
        min_distance = min_distance.min(footprint_distance(&car, &UP, &them, &UP));
        if road.out_of_lane(&car, &UP) > 0.0 {
            time_out_of_lane += dt;
            left_at.get_or_insert(*t);
            back_at = None;
        } else if left_at.is_some() && back_at.is_none() {
            back_at = Some(*t);
        }
        let rates = plant.dynamics(x, u);
        peak_lateral = peak_lateral.max((rates[S.v] + x[S.u] * x[S.w]).abs());
        min_speed = min_speed.min(x[S.u].hypot(x[S.v]));
    }
    let time_to_return = left_at.map(|left| back_at.map_or(f64::INFINITY, |back| back - left));
    ObstacleOutcome {
        min_distance,
        detected_at,
        time_out_of_lane,
        time_to_return,
        peak_lateral_g: peak_lateral / plant.params.g,
        min_speed,
        trajectory,
    }
}
