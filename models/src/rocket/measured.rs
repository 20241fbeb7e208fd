//! What a whole descent measured ([`MissionResult`]), and the recorder that writes one
//! phase's stretch of the run into it.

use flop_runtime::{Recorder, SVector, Sample, Trajectory};

use super::landing::{self, Touchdown};
use super::{M, N};
use crate::rigid_bodies::Rocket;

/// What a mission measured: when each phase began, the state then, each phase's peak
/// accelerations, and the touchdown.
#[derive(Clone, Debug)]
pub struct MissionResult {
    /// When each phase was entered (s), `None` for a phase never reached.
    pub entered: [Option<f64>; 5],
    /// The altitude (m) and speed (m/s) on entering each phase.
    pub entry_state: [Option<(f64, f64)>; 5],
    /// Each phase's largest specific force along the body's axis, in g.
    pub peak_axial: [f64; 5],
    /// ... and across it.
    pub peak_lateral: [f64; 5],
    /// The touchdown, if the stage reached the pad's height (its `trajectory` is
    /// empty: the run is [`MissionResult::trajectory`]; its fuel is the mission's).
    pub touchdown: Option<Touchdown>,
    /// The whole run (its samples' `phase` say which phase flew them).
    pub trajectory: Trajectory<N, M>,
}

/// Records one phase's stretch of the run into the mission's trajectory, ending it
/// when the phase changes or the base reaches the pad.
pub(super) struct Stretch<'a> {
    /// The stage flown (for the base's height).
    pub plant: &'a Rocket,
    /// The mission's trajectory, written into.
    pub trajectory: &'a mut Trajectory<N, M>,
    /// The phase this stretch flies.
    pub phase: usize,
    /// The first sample repeats the last stretch's last; it is skipped after the first.
    pub skip_first: bool,
    /// The last sample's time, state and phase.
    pub last: Option<(f64, SVector<f64, N>, usize)>,
    /// Whether the base has reached the pad.
    pub down: bool,
}

impl Recorder<N, M> for Stretch<'_> {
    fn record(&mut self, sample: &Sample<'_, N, M>) {
        if self.skip_first {
            self.skip_first = false;
        } else {
            self.trajectory.record(sample);
        }
        self.last = Some((sample.t, sample.x, sample.phase));
        self.down = landing::base_altitude(self.plant, &sample.x) <= 0.0;
    }

    fn finished(&self) -> bool {
        self.down || self.last.is_some_and(|(_, _, phase)| phase != self.phase)
    }
}
