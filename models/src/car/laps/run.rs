//! A run round a track: the simulation with the lap controller, measured as it goes
//! and ended at its goal.

use flop_runtime::{simulate_into, Perturbations, Recorder, SVector, Sample};

use super::controller::LapController;
use super::manoeuvres::{LapTuning, Manoeuvre};
use super::plan::Plan;
use super::{LapError, LAP_REAR_BRAKE_LIMIT};
use crate::car::bike::Bike;
use crate::car::bike::S;
use crate::car::bike::{config, straight, M, N};
use crate::car::track::Track;
use crate::car::traffic::{Pose, UP};

/// One recorded sample of a lap run (every [`RECORD_EVERY`] seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LapSample {
    /// Time (s).
    pub t: f64,
    /// The state.
    pub x: SVector<f64, N>,
    /// The inputs applied.
    pub u: SVector<f64, M>,
    /// The manoeuvre.
    pub manoeuvre: Manoeuvre,
    /// Distance travelled along the centre line since the start (m).
    pub distance: f64,
    /// Offset from the centre line (m).
    pub offset: f64,
}

/// How often a lap run keeps a sample (s).
pub const RECORD_EVERY: f64 = 0.05;

/// What a run round a track measured.
#[derive(Clone, Debug)]
pub struct LapOutcome {
    /// The time at which the car passed each multiple of the track's length (each
    /// lap's end, s), or the open track's end.
    pub crossings: Vec<f64>,
    /// The largest distance (m) by which any corner of the car's footprint was outside
    /// the track.
    pub worst_outside: f64,
    /// Time (s) with some part of the car outside the track.
    pub time_outside: f64,
    /// The largest lateral acceleration (g).
    pub peak_lateral_g: f64,
    /// Control periods whose steering command differs from the last one's by more
    /// than 0.1 rad (chatter: the servo then averages a command that flips).
    pub steering_jumps: usize,
    /// The highest and lowest speeds (m/s) after the start.
    pub speed_range: (f64, f64),
    /// The decimated run.
    pub samples: Vec<LapSample>,
}

impl LapOutcome {
    /// Each lap's time (s): the differences of the crossings, the first from the start.
    pub fn lap_times(&self) -> Vec<f64> {
        let mut last = 0.0;
        self.crossings
            .iter()
            .map(|&t| {
                let lap = t - last;
                last = t;
                lap
            })
            .collect()
    }

    /// Whether the car stayed on the track (every corner of its footprint on it).
    pub fn stayed_on_track(&self) -> bool {
        self.worst_outside == 0.0
    }
}

/// Drives `laps` laps of a closed `track` under `plan`, or an open track's first
/// `laps` × `lap` metres (a timed stretch before a run-out), from straight running at
/// `start_speed` m/s at its start, for `horizon` s; nothing is measured past the goal.
pub fn drive(
    track: &Track,
    plan: &Plan,
    tuning: &LapTuning,
    start_speed: f64,
    laps: usize,
    horizon: f64,
) -> Result<LapOutcome, LapError> {
    drive_for(
        track,
        plan,
        tuning,
        (start_speed, 0.0),
        lap_length(track),
        laps,
        horizon,
    )
}

/// [`drive`] from `offset` m left of the centre line, for an open track's first
/// `distance` m (a test of the lane keeping).
pub fn drive_from(
    track: &Track,
    plan: &Plan,
    tuning: &LapTuning,
    start_speed: f64,
    offset: f64,
    distance: f64,
    horizon: f64,
) -> Result<LapOutcome, LapError> {
    drive_for(
        track,
        plan,
        tuning,
        (start_speed, offset),
        distance,
        1,
        horizon,
    )
}

/// The distance a lap times (m): a closed track's length, or an open track's
/// stretch before its [`RUN_OUT`].
pub fn lap_length(track: &Track) -> f64 {
    if track.is_closed() {
        track.length()
    } else {
        track.length() - RUN_OUT
    }
}

/// The straight (m) after an open track's timed stretch: the car drives on past the
/// goal without leaving the centre line's reach.
pub const RUN_OUT: f64 = 300.0;

fn drive_for(
    track: &Track,
    plan: &Plan,
    tuning: &LapTuning,
    (start_speed, start_offset): (f64, f64),
    lap_length: f64,
    laps: usize,
    horizon: f64,
) -> Result<LapOutcome, LapError> {
    let plant = Bike::default();
    let mut x0 = straight(&plant, start_speed)?;
    let start = track.pose_at(0.0, start_offset);
    x0[S.x_pos] = start.x;
    x0[S.y_pos] = start.y;
    x0[S.psi] = start.heading;
    let mut controller = LapController::new(track.clone(), plan.clone(), *tuning, &x0)?;
    let mut sim = config(horizon);
    sim.u_min[1] = LAP_REAR_BRAKE_LIMIT;
    let mut recorder = LapRecorder {
        track,
        lap_length,
        goal: laps as f64 * lap_length,
        gravity: plant.params.g,
        segment: track.locate(x0[S.x_pos], x0[S.y_pos], None, 0).segment,
        distance: 0.0,
        last_s: 0.0,
        last_steer: 0.0,
        next_record: 0.0,
        outcome: LapOutcome {
            crossings: Vec::new(),
            worst_outside: 0.0,
            time_outside: 0.0,
            peak_lateral_g: 0.0,
            steering_jumps: 0,
            speed_range: (0.0, f64::INFINITY),
            samples: Vec::new(),
        },
    };
    simulate_into(
        &plant,
        &mut controller,
        x0,
        &tuning.cost(),
        &SVector::zeros(),
        &sim,
        &Perturbations::default(),
        &mut recorder,
    )
    .map_err(LapError::from)?;
    Ok(recorder.outcome)
}

/// Measures a lap run as it goes, and ends it at the goal.
struct LapRecorder<'a> {
    track: &'a Track,
    lap_length: f64,
    goal: f64,
    gravity: f64,
    /// Where the car is (a segment hint), how far it has come, where it was on the
    /// centre line last.
    segment: usize,
    distance: f64,
    last_s: f64,
    last_steer: f64,
    next_record: f64,
    outcome: LapOutcome,
}

impl Recorder<N, M> for LapRecorder<'_> {
    fn record(&mut self, sample: &Sample<'_, N, M>) {
        let (track, out) = (self.track, &mut self.outcome);
        let x = &sample.x;
        if (sample.command[0] - self.last_steer).abs() > 0.1 {
            out.steering_jumps += 1;
        }
        self.last_steer = sample.command[0];
        let at = track.locate(x[S.x_pos], x[S.y_pos], Some(self.segment), 2);
        self.segment = at.segment;
        let mut ds = at.s - self.last_s;
        if track.is_closed() {
            // Across the start line: the short way round.
            let half = track.length() / 2.0;
            if ds < -half {
                ds += track.length();
            } else if ds > half {
                ds -= track.length();
            }
        }
        self.last_s = at.s;
        let before = self.distance;
        self.distance += ds;
        let lap = self.lap_length;
        if self.distance > 0.0 && (self.distance / lap).floor() > (before / lap).floor() {
            out.crossings.push(sample.t);
        }
        let pose = Pose {
            x: x[S.x_pos],
            y: x[S.y_pos],
            heading: x[S.psi],
        };
        let outside = track.outside(&pose, &UP, self.segment);
        if outside > 0.0 {
            out.time_outside += crate::car::bike::STEP;
        }
        out.worst_outside = out.worst_outside.max(outside);
        let v = x[S.u].hypot(x[S.v]);
        out.peak_lateral_g = out.peak_lateral_g.max((v * x[S.w]).abs() / self.gravity);
        if sample.t > 1.0 {
            out.speed_range.0 = out.speed_range.0.max(v);
            out.speed_range.1 = out.speed_range.1.min(v);
        }
        if sample.t >= self.next_record {
            self.next_record += RECORD_EVERY;
            out.samples.push(LapSample {
                t: sample.t,
                x: *x,
                u: sample.u,
                manoeuvre: Manoeuvre::ALL[sample.phase.min(3)],
                distance: self.distance,
                offset: at.offset,
            });
        }
    }

    fn finished(&self) -> bool {
        self.distance >= self.goal
    }
}
