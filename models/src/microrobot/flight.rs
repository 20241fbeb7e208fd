//! Runs of the micro-robot: FLOP following waypoints or a Bézier path, with perfect
//! state or behind the cameras, at 10 Hz, and what the thesis measures of them.

use flop_runtime::{
    simulate, Controller, FlopError, Plant, Reference, SVector, SimConfig, SimError, Trajectory,
};

use crate::checks::{above, BadSetting};

use super::baseline::{PdGains, PdPilot};
use super::camera::{Camera, CameraNoise};
use super::paths::{bezier, waypoint_target, PathShape, Pose, WAYPOINTS};
use super::pilot::{Pilot, Tuning};
use super::{axis, pitch_yaw, MicroRobot, CONTROL_PERIOD, FORCE_LIMIT, M, N};
use crate::microrobot::S;

/// The integrator's step (s), RK4: 0.4 of the robot's fastest time constant (SSND's
/// roll rate's, 2.6 ms; its pitch rate's are 4-7 ms), where RK4 is accurate to well
/// under the cameras' noise.
pub const STEP: f64 = 1e-3;

/// Why a run did not happen or stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MicroRobotError {
    /// A setting out of its range, named by its key.
    #[error("invalid setting: {0}")]
    Setting(#[from] BadSetting),
    /// The controller refused a setting.
    #[error("the run failed: {0}")]
    Controller(#[from] FlopError),
    /// The simulation stopped.
    #[error("the run failed: {0}")]
    Sim(#[from] SimError),
}

/// A run: the robot (the truth and the controller's model), FLOP's tuning, the
/// cameras (`None`: perfect state) and the horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// The robot: a design's plant ([`super::Design::plant`]), or one of other data.
    pub robot: MicroRobot,
    /// FLOP's weights.
    pub tuning: Tuning,
    /// The cameras, or perfect state.
    pub camera: Option<CameraNoise>,
    /// Length of the run (s).
    pub horizon: f64,
}

impl Setup {
    /// Checks every value, each fault a [`MicroRobotError::Setting`] named by its key
    /// (`tuning.dtau`, `noise.smoothing`, `horizon`).
    pub fn check(&self) -> Result<(), MicroRobotError> {
        self.tuning
            .check_settings()
            .map_err(|e| e.within("tuning"))?;
        if let Some(c) = &self.camera {
            c.check()?;
        }
        // An hour is 3.6 million steps.
        above("horizon", self.horizon, 0.0, 3600.0, " s")?;
        Ok(())
    }
}

/// Who steers the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Steering {
    /// FLOP with the setup's tuning ([`Pilot`]).
    Flop,
    /// The PD baseline with these gains ([`PdPilot`]).
    Pd(PdGains),
}

/// Flies `reference` from `start` under `setup`, steered by FLOP.
pub fn fly<R: Reference<N>>(
    setup: &Setup,
    reference: R,
    along_path: bool,
    start: &Pose,
) -> Result<Trajectory<N, M>, MicroRobotError> {
    fly_steered(setup, Steering::Flop, reference, along_path, start)
}

/// Flies `reference` from `start` under `setup`, steered by `steering`.
pub fn fly_steered<R: Reference<N>>(
    setup: &Setup,
    steering: Steering,
    reference: R,
    along_path: bool,
    start: &Pose,
) -> Result<Trajectory<N, M>, MicroRobotError> {
    setup.check()?;
    let plant = setup.robot;
    if let Steering::Pd(gains) = steering {
        if !gains.is_sound() {
            return Err(BadSetting::new(
                "baseline",
                "the PD gains must be finite, the position's > 0 and the velocity's ≥ 0",
            )
            .into());
        }
        let pd = PdPilot::new(&plant, gains, reference);
        return run_controller(setup, pd, start);
    }
    let mut pilot = Pilot::new(plant, &setup.tuning, reference, along_path)?;
    // A path begins at rest: until it moves, the nose holds the start's direction.
    pilot.held = along_path.then(|| start.direction());
    run_controller(setup, pilot, start)
}

/// Simulates `controller` on the setup's robot from `start`, behind the cameras if the
/// setup has them.
fn run_controller<C: Controller<N, M, Error = FlopError>>(
    setup: &Setup,
    controller: C,
    start: &Pose,
) -> Result<Trajectory<N, M>, MicroRobotError> {
    let plant = setup.robot;
    let cost = setup.tuning.cost();
    let mut sim = SimConfig::new(setup.horizon, STEP);
    sim.control_period = CONTROL_PERIOD;
    sim.u_min = SVector::repeat(-FORCE_LIMIT);
    sim.u_max = SVector::repeat(FORCE_LIMIT);
    let run = |controller: &mut dyn Controller<N, M, Error = FlopError>| {
        simulate(
            &plant,
            &mut &mut *controller,
            start.state(),
            &cost,
            &SVector::zeros(),
            &sim,
        )
        .map_err(|f| MicroRobotError::Sim(f.error))
    };
    match setup.camera {
        None => run(&mut { controller }),
        Some(noise) => run(&mut Camera::new(controller, noise)),
    }
}

/// Pitch and yaw of the state `x` (rad).
pub fn attitude(x: &SVector<f64, N>) -> (f64, f64) {
    pitch_yaw(axis([x[S.q0], x[S.q1], x[S.q2], x[S.q3]]))
}

/// The difference of two angles, wrapped to (−π, π].
pub fn angle_error(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// What the thesis measures of a waypoint run (§6.6.2).
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointResult {
    /// Each waypoint's closest approach (mm), in order.
    pub misses: [f64; WAYPOINTS],
    /// When the last waypoint was first within its radius (s), if it was.
    pub arrival: Option<f64>,
    /// The final position's distance from the target (mm).
    pub final_miss: f64,
    /// Final pitch and yaw minus the target's (rad).
    pub pitch_error: f64,
    /// See `pitch_error`.
    pub yaw_error: f64,
    /// The run.
    pub trajectory: Trajectory<N, M>,
}

/// The closest approach of each waypoint and the final errors of a waypoint run.
pub fn waypoint_result(
    trajectory: Trajectory<N, M>,
    waypoints: &[SVector<f64, N>; WAYPOINTS],
    radius: f64,
) -> WaypointResult {
    let distance = |x: &SVector<f64, N>, w: &SVector<f64, N>| {
        (x.fixed_rows::<3>(0) - w.fixed_rows::<3>(0)).norm()
    };
    let misses = waypoints.map(|w| {
        trajectory
            .x
            .iter()
            .map(|x| distance(x, &w))
            .fold(f64::INFINITY, f64::min)
    });
    let last = &waypoints[WAYPOINTS - 1];
    let arrival = trajectory
        .x
        .iter()
        .position(|x| distance(x, last) <= radius)
        .map(|k| trajectory.t[k]);
    let end = trajectory.x.last().copied().unwrap_or_default();
    let target = waypoint_target();
    let (pitch, yaw) = attitude(&end);
    WaypointResult {
        misses,
        arrival,
        final_miss: distance(&end, last),
        pitch_error: angle_error(pitch, target.pitch),
        yaw_error: angle_error(yaw, target.yaw),
        trajectory,
    }
}

/// What the thesis measures of a Bézier run (§6.6.3).
#[derive(Clone, Debug, PartialEq)]
pub struct PathResult {
    /// The path.
    pub shape: PathShape,
    /// RMS of the distance to the reference point over the traversal (mm).
    pub rms_error: f64,
    /// Its largest value (mm).
    pub max_error: f64,
    /// The final position's distance from the path's end (mm).
    pub final_error: f64,
    /// The final height minus the end's, z down (mm): > 0 below the path.
    pub final_below: f64,
    /// Final pitch and yaw minus the end's (rad).
    pub pitch_error: f64,
    /// See `pitch_error`.
    pub yaw_error: f64,
    /// The run.
    pub trajectory: Trajectory<N, M>,
}

/// The errors of a Bézier run of `shape` traversed from `start` over `duration` s.
pub fn path_result(
    trajectory: Trajectory<N, M>,
    shape: PathShape,
    start: f64,
    duration: f64,
) -> PathResult {
    let points = shape.control_points();
    let errors: Vec<f64> = trajectory
        .t
        .iter()
        .zip(&trajectory.x)
        .filter(|(t, _)| **t >= start && **t <= start + duration)
        .map(|(t, x)| {
            let (p, _) = bezier(&points, (t - start) / duration);
            (0..3).map(|i| (x[i] - p[i]).powi(2)).sum::<f64>().sqrt()
        })
        .collect();
    let rms_error = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    let max_error = errors.iter().copied().fold(0.0, f64::max);
    let end = trajectory.x.last().copied().unwrap_or_default();
    let goal = shape.end();
    let (pitch, yaw) = attitude(&end);
    let final_error = (0..3)
        .map(|i| (end[i] - goal.position[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    PathResult {
        shape,
        rms_error,
        max_error,
        final_error,
        final_below: end[2] - goal.position[2],
        pitch_error: angle_error(pitch, goal.pitch),
        yaw_error: angle_error(yaw, goal.yaw),
        trajectory,
    }
}

/// The pitch the robot settles at in still oil with no force, from level (rad), and the
/// time it took to come within 0.1° of it for good (s).
pub fn resting_pitch(plant: &MicroRobot, horizon: f64) -> Result<(f64, f64), MicroRobotError> {
    struct Idle;
    impl Controller<N, M> for Idle {
        type Error = FlopError;
        fn control(&mut self, _t: f64, _x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
            Ok(SVector::zeros())
        }
    }
    let mut sim = SimConfig::new(horizon, STEP);
    sim.control_period = CONTROL_PERIOD;
    let level = Pose {
        position: [0.0; 3],
        pitch: 0.0,
        yaw: 0.0,
    };
    let trajectory = simulate(
        plant,
        &mut Idle,
        level.state(),
        &MicroRobot::default_cost(),
        &SVector::zeros(),
        &sim,
    )
    .map_err(|f| MicroRobotError::Sim(f.error))?;
    let pitches: Vec<f64> = trajectory.x.iter().map(|x| attitude(x).0).collect();
    let last = pitches.last().copied().unwrap_or(0.0);
    let settled = pitches
        .iter()
        .rposition(|p| (p - last).abs() > 0.1f64.to_radians())
        .map_or(0.0, |k| trajectory.t[k + 1]);
    Ok((last, settled))
}
