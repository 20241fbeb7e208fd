//! A run of the micro-robot as the command line and the scenario files describe it: a
//! robot, a route (the waypoints from either start, or one of the four Bézier paths),
//! FLOP's tuning, the cameras or perfect state, and what the thesis measures of it.

use flop_runtime::SVector;

use super::camera::CameraNoise;
use super::flight::{
    fly_steered, path_result, waypoint_result, MicroRobotError, PathResult, Setup, Steering,
    WaypointResult,
};
use super::paths::{bezier, waypoint_starts, waypoint_states, waypoints, PathShape};
use super::pilot::Tuning;
use super::{Design, N};
use crate::checks::{above, within};
use crate::microrobot::S;

/// Where the robot goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(rename_all = "kebab-case"))]
pub enum Route {
    /// The nine waypoints to Table 9's pose from Table 10's first start.
    #[cfg_attr(feature = "studies", serde(rename = "waypoints-1"))]
    Waypoints1,
    /// The same from the second start.
    #[cfg_attr(feature = "studies", serde(rename = "waypoints-2"))]
    Waypoints2,
    /// A straight Bézier path.
    Linear,
    /// A quarter turn in the horizontal plane.
    Horizontal,
    /// A climb in the vertical plane.
    Vertical,
    /// A climbing turn.
    #[cfg_attr(feature = "studies", serde(rename = "3-d"))]
    Spatial,
}

impl Route {
    /// The Bézier path, if the route is one.
    pub fn path(self) -> Option<PathShape> {
        match self {
            Route::Waypoints1 | Route::Waypoints2 => None,
            Route::Linear => Some(PathShape::Linear),
            Route::Horizontal => Some(PathShape::Horizontal),
            Route::Vertical => Some(PathShape::Vertical),
            Route::Spatial => Some(PathShape::Spatial),
        }
    }
}

/// When a Bézier path starts (s): the robot first settles at its start.
pub const PATH_START: f64 = 5.0;

/// A run.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct Mission {
    /// The robot (`sfnu` or `ssnd`).
    pub design: Design,
    /// Where it goes.
    pub route: Route,
    /// The time a Bézier path takes (s), from [`PATH_START`].
    pub duration: f64,
    /// The waypoints' arrival radius (mm).
    pub radius: f64,
    /// The run's length (s).
    pub horizon: f64,
    /// Whether the controller sees the cameras' rebuilt state (else the true one).
    pub camera: bool,
    /// The cameras' noise.
    pub noise: CameraNoise,
    /// FLOP's weights.
    pub tuning: Tuning,
    /// How far the start is moved from the route's (mm, x y z; a campaign draws it):
    /// the waypoints are drawn from the moved start, a path is still the route's.
    #[cfg_attr(feature = "studies", serde(default))]
    pub start_shift: [f64; 3],
}

impl Mission {
    /// `route` for `design` with the tests' settings: 35 s paths in runs of 50 s, the
    /// waypoints within 1 mm in 120 s, perfect state.
    pub fn new(design: Design, route: Route) -> Self {
        let waypoints = route.path().is_none();
        Self {
            design,
            route,
            duration: 35.0,
            radius: 1.0,
            horizon: if waypoints { 120.0 } else { 50.0 },
            camera: false,
            noise: CameraNoise::default(),
            tuning: Tuning::default(),
            start_shift: [0.0; 3],
        }
    }

    /// Every value in its range, or what is not.
    pub fn check(&self) -> Result<(), MicroRobotError> {
        self.setup().check()?;
        above("duration", self.duration, 0.0, 3600.0, " s")?;
        // The pool is 50 mm wide.
        above("radius", self.radius, 0.0, 50.0, " mm")?;
        self.noise.check()?;
        for (k, d) in self.start_shift.iter().enumerate() {
            within(&format!("start_shift[{k}]"), *d, -25.0, 25.0, " mm")?;
        }
        Ok(())
    }

    /// The run's setup.
    pub fn setup(&self) -> Setup {
        Setup {
            robot: self.design.plant(),
            tuning: self.tuning,
            camera: self.camera.then_some(self.noise),
            horizon: self.horizon,
        }
    }

    /// The reference's points, for plots: the waypoints, or the path sampled.
    pub fn reference_points(&self) -> Vec<[f64; 3]> {
        match self.route.path() {
            Some(shape) => {
                let points = shape.control_points();
                (0..=100)
                    .map(|k| bezier(&points, k as f64 / 100.0).0)
                    .collect()
            }
            None => waypoint_states(&self.start_pose())
                .iter()
                .map(|x| [x[S.px], x[S.py], x[S.pz]])
                .collect(),
        }
    }

    /// Where the robot starts: the route's start moved by [`Mission::start_shift`].
    pub fn start_pose(&self) -> super::paths::Pose {
        let [one, two] = waypoint_starts();
        let mut pose = match self.route {
            Route::Waypoints1 => one,
            Route::Waypoints2 => two,
            _ => self.route.path().map_or(one, |p| p.start()),
        };
        for (p, d) in pose.position.iter_mut().zip(self.start_shift) {
            *p += d;
        }
        pose
    }
}

/// The old name of [`RobotOutcome`].
#[deprecated(since = "0.1.0", note = "renamed `RobotOutcome`")]
pub type Outcome = RobotOutcome;

/// What a run measured.
#[derive(Clone, Debug, PartialEq)]
pub enum RobotOutcome {
    /// A waypoint run.
    Waypoints(WaypointResult),
    /// A Bézier run.
    Path(PathResult),
}

impl RobotOutcome {
    /// The run.
    pub fn trajectory(&self) -> &flop_runtime::Trajectory<N, { super::M }> {
        match self {
            RobotOutcome::Waypoints(w) => &w.trajectory,
            RobotOutcome::Path(p) => &p.trajectory,
        }
    }

    /// The final pitch and yaw errors (rad).
    pub fn attitude_errors(&self) -> (f64, f64) {
        match self {
            RobotOutcome::Waypoints(w) => (w.pitch_error, w.yaw_error),
            RobotOutcome::Path(p) => (p.pitch_error, p.yaw_error),
        }
    }
}

/// Flies `mission` under FLOP once [`Mission::check`] accepts it.
pub fn fly_mission(mission: &Mission) -> Result<RobotOutcome, MicroRobotError> {
    fly_mission_steered(mission, Steering::Flop)
}

/// Flies `mission` steered by `steering` once [`Mission::check`] accepts it.
pub fn fly_mission_steered(
    mission: &Mission,
    steering: Steering,
) -> Result<RobotOutcome, MicroRobotError> {
    mission.check()?;
    let setup = mission.setup();
    let start = mission.start_pose();
    match mission.route.path() {
        Some(shape) => {
            let reference = shape.reference(PATH_START, mission.duration)?;
            let trajectory = fly_steered(&setup, steering, reference, true, &start)?;
            Ok(RobotOutcome::Path(path_result(
                trajectory,
                shape,
                PATH_START,
                mission.duration,
            )))
        }
        None => {
            let trajectory = fly_steered(
                &setup,
                steering,
                waypoints(&start, mission.radius)?,
                false,
                &start,
            )?;
            Ok(RobotOutcome::Waypoints(waypoint_result(
                trajectory,
                &waypoint_states(&start),
                mission.radius,
            )))
        }
    }
}

/// The state's position, for plots.
pub fn position(x: &SVector<f64, N>) -> [f64; 3] {
    [x[S.px], x[S.py], x[S.pz]]
}
