//! What the whole descent's supervisor (`super::mission`) asks of each phase, every
//! control period: the attitude to hold and, in the entry burn, its aim. It keeps what
//! the flight has learnt: the drag it has met (`air_data.rs`), the entry burn's
//! corrector across the track and the landing burn's aim point.
//!
//! [`Aiming`] is re-exported by `mission`, whose settings hold it.

use flop_runtime::SVector;

use super::air_data::DragRatio;
use super::attitude::{pointing, unit};
use super::burn_aim::BurnAim;
use super::landing::{LandingTuning, FIN_LIMIT};
use super::lean::lean_for;
use super::phases::{COAST, DESCENT};
use super::steering::{
    against_the_air, descent_guidance, entry_velocity, EntryAim, EntryCorrector,
};
use super::N;
use super::{world_velocity, S};
use crate::rigid_bodies::{Rocket, RocketParams};

/// How the entry burn aims at the pad.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(rename_all = "kebab-case"))]
pub enum Aiming {
    /// Predictor-corrector cut-off: every control period a point-mass prediction of the
    /// rest of the descent (`rocket/predictor.rs`: the turn into the flow, the fall
    /// through the air the flight has measured, then the landing burn under its own
    /// guidance law) says where the stage would come to rest were the burn cut off now.
    /// The burn adds to v_T the velocity across the track that brings that point across
    /// onto the pad (`steering::CROSS_GAIN` times over, plus its integral over
    /// `steering::CROSS_INTEGRAL_TIME`), and ends once the point has come back to the
    /// pad along the track, at 0.5-1.5 times the re-entry speed
    /// ([`CUT_OFF_SLOWEST`](crate::rocket::mission::CUT_OFF_SLOWEST),
    /// [`CUT_OFF_FASTEST`](crate::rocket::mission::CUT_OFF_FASTEST)).
    #[default]
    Predicted,
    /// No aim: v_T along the velocity's heading at the mission's angle, the burn ended at
    /// the re-entry speed. The pad is where the calm flight came down with the descent's
    /// earlier guidance
    /// ([`NOMINAL_DOWNRANGE`](crate::rocket::mission::NOMINAL_DOWNRANGE)); the descent's
    /// and the landing's steering bring this calm flight within a metre of it.
    StopPoint,
}

/// The supervisor's state and settings.
pub(super) struct Targets {
    /// The descent's guidance time (s) and largest lean (rad).
    guidance: (f64, f64),
    /// How the entry burn aims.
    aiming: Aiming,
    /// The re-entry speed (m/s) and angle below the horizon (rad).
    entry: (f64, f64),
    /// The landing burn's guidance.
    landing: LandingTuning,
    /// The descent's model, on which the predictions fly.
    descent: RocketParams,
    /// The drag the flight has met.
    drag: DragRatio,
    /// The entry burn's corrector across the track.
    corrector: EntryCorrector,
    /// The landing burn's aim point.
    burn: BurnAim,
}

impl Targets {
    /// The targets of a mission: the descent's guidance time and largest lean
    /// `guidance`, the entry burn's `aiming` and its re-entry speed and angle `entry`, the
    /// landing burn's tuning `landing`; the predictions flown on the descent's model
    /// `descent`.
    pub fn new(
        guidance: (f64, f64),
        aiming: Aiming,
        entry: (f64, f64),
        landing: LandingTuning,
        descent: RocketParams,
    ) -> Targets {
        Targets {
            guidance,
            aiming,
            entry,
            landing,
            descent,
            drag: DragRatio::default(),
            corrector: EntryCorrector::default(),
            burn: BurnAim::default(),
        }
    }

    /// The attitude phase `k` asks for at `t` in state `x` (the controller's `plant` and
    /// parameters `p`), and the entry burn's aim if it flew one; `None` in the flip,
    /// whose target is its phase's own.
    pub fn period(
        &mut self,
        k: usize,
        t: f64,
        x: &SVector<f64, N>,
        plant: &Rocket,
        p: &RocketParams,
    ) -> Option<([f64; 4], Option<EntryAim>)> {
        // The drag the flight has met, in the coast and the descent (the engines off).
        self.drag
            .update(t, x, &self.descent, k == COAST || k == DESCENT);
        let known = self.drag.scaled(&self.descent);
        // The controller's plant with the measured drag, for the lean and the guidance.
        let model = self.drag.scaled_plant(plant);
        let (speed, angle) = self.entry;
        let mut entry = None;
        let q = match k {
            0 => return None,
            1 => against_the_air(x, p, (1.0, 0.0), 0.0),
            // The thrust along the velocity still to be gained, v_T − v.
            2 => {
                let (vn, ve, vd) = world_velocity(x);
                let target = match self.aiming {
                    Aiming::StopPoint => entry_velocity(x, speed, angle),
                    Aiming::Predicted => {
                        entry = self
                            .corrector
                            .aim(t, &known, &self.landing, x, speed, angle);
                        entry.map_or_else(|| entry_velocity(x, speed, angle), |aim| aim.target)
                    }
                };
                match unit([target[0] - vn, target[1] - ve, target[2] - vd]) {
                    Some(nose) => pointing(x, nose),
                    None => [x[S.q0], x[S.q1], x[S.q2], x[S.q3]],
                }
            }
            // The nose against the air, leaned to steer the predicted rest point.
            3 => {
                let (tau, max_lean) = self.guidance;
                let wanted = descent_guidance(&known, &self.landing, x, tau).unwrap_or((0.0, 0.0));
                let size = wanted.0.hypot(wanted.1).max(1e-12);
                let lean = lean_for(&model, x, wanted, FIN_LIMIT, max_lean);
                against_the_air(x, p, (wanted.0 / size, wanted.1 / size), lean)
            }
            _ => self.burn.attitude(t, x, &model, &self.landing, &known),
        };
        Some((q, entry))
    }
}
