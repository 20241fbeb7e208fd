//! Lap-time optimisation (thesis §3.7): the bike driven round a track by manoeuvres,
//! penalty sets that a plan switches on the car's position along the track.
//!
//! **The manoeuvres** ([`Manoeuvre`]), built from the bike's own terms:
//! - *straight alignment with maximum acceleration*: the lane term at the preview
//!   point, yaw damping against the road's own yaw rate (ψ̇ → V κ, so v and ω settle to
//!   the road's), and a speed term towards a speed the car cannot reach, which holds
//!   the drive torques at their (power) limit;
//! - *maximum braking with corner entry*: the speed term towards the corner's speed,
//!   which holds the brakes at their limits until it is reached;
//! - *the steering manoeuvre* (eq 112, 118): the turning-radius term
//!   k_r t_ref² (1 − t_ref ψ̇/V)² at the corner's radius, with the corner's speed held;
//! - *steering with maximum acceleration*: the turning-radius term and the drive at its
//!   limit, as the thesis overlaps them (Fig 47).
//!
//! The lane and edge terms (the thesis's g_checkpoints and g_boundaries: they orient the
//! velocity towards a point ahead on the line, and wall the track's edges) stay on in
//! every manoeuvre. Each control period the supervisor ([`LapController`]) hands them
//! the centre line at the preview point ([`crate::car::track`]).
//!
//! **The plan** ([`Plan`], a [`CornerPlan`] per corner): where braking starts before the
//! corner, the corner's speed, where steering starts, and where in the corner the
//! acceleration starts. [`optimise_hairpin`] finds them with argmin's Nelder-Mead for
//! the thesis's 180° turn; a [`Rule`] plans every corner of a circuit from four numbers,
//! which [`optimise_rule`] searches on the whole lap. What made the laps work is in
//! `docs/theory.md` §21.

mod controller;
mod manoeuvres;
mod plan;
mod run;
mod search;

pub use controller::LapController;
pub use manoeuvres::{LapTuning, Manoeuvre, LAP_TUNING};
pub use plan::{braking_distance, corner_segments, flat_out_speed, CornerPlan, Plan, Rule};
pub use run::{drive, drive_from, lap_length, LapOutcome, LapSample, RECORD_EVERY, RUN_OUT};
pub use search::{
    hairpin_run, hairpin_score, lap_score, Optimised, HAIRPIN_HORIZON, HAIRPIN_OPTIMUM,
    HAIRPIN_START_PLAN, HAIRPIN_START_SPEED, MONZA_FLYING_START, MONZA_LAPS, MONZA_RULE,
    MONZA_START_SPEED,
};
#[cfg(feature = "studies")]
pub use search::{optimise_hairpin, optimise_rule};

use flop_runtime::FlopError;

/// The engine's power at the wheels (W): the up! 1.0's 44 kW (VW's data) less 10 % in
/// the gearbox and final drive (**assumed**). The drive limit of each axle is
/// P / (2 ω) below the cornering runs' 300 N m, which holds above about 36 m/s: the car
/// tops out near 43 m/s (155 km/h; VW quotes 160 km/h).
pub const WHEEL_POWER: f64 = 0.9 * 44.0e3;

/// The largest braking torque on the rear axle in a lap (N m): at 0.8 g the rear axle
/// carries about 2,100 N, so its brake must stay below μ N R_w ≈ 530 N m or the rear
/// locks and the car spins (with the obstacle runs' −750 N m it did, braking from
/// 37 m/s for the Roggia).
pub const LAP_REAR_BRAKE_LIMIT: f64 = -450.0;

/// The deceleration (m/s²) the plans assume under full braking: the brakes' limits,
/// (1,500 + 450) N m / R_w over the car's mass, 6.9 m/s², less a margin.
pub const BRAKING: f64 = 6.0;

/// A speed (m/s) no corner's plan reaches: the cruise term's target while accelerating,
/// so that the drive stays at its limit.
pub const FLAT_OUT: f64 = 70.0;

/// The width (m) of the lap studies' tracks: Monza's narrower parts (8.3-9 m through
/// the chicanes and the Lesmos in TUM's data, 9.4 m on average).
pub const TRACK_WIDTH: f64 = 9.0;

/// Why a plan or a lap run was refused or failed.
#[derive(Debug, thiserror::Error)]
pub enum LapError {
    /// A corner plan's value is not finite or out of its range.
    #[error("corner at segment {segment}: {what}")]
    BadPlan {
        /// The corner's segment.
        segment: usize,
        /// What is wrong.
        what: String,
    },
    /// A tuning's setting out of range, named by its key.
    #[error("the lap tuning's {0}")]
    Setting(#[from] crate::checks::BadSetting),
    /// The controller refused a setting.
    #[error("the run failed: {0}")]
    Controller(#[from] FlopError),
    /// The simulation stopped.
    #[error("the run failed: {0}")]
    Sim(#[from] flop_runtime::SimError),
    /// The track could not be built.
    #[error("the track: {0}")]
    Track(#[from] crate::car::track::TrackError),
    /// argmin's search stopped.
    #[error("Nelder-Mead: {0}")]
    Search(String),
}
