//! The tuning every manoeuvre shares, and the manoeuvres.

use flop_runtime::Plant;

use super::LapError;
use crate::car::bike::Bike;
use crate::car::bike::{M, N};

/// The bike's terms in a lap: the weights that every manoeuvre shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LapTuning {
    /// Weight of the lane term (the line the car follows: the centre line).
    pub w_lane: f64,
    /// The lane term's preview distance (m), at least; it grows with speed as
    /// `preview_time` × V.
    pub preview: f64,
    /// The preview's time at speed (s).
    pub preview_time: f64,
    /// Weight of the yaw damping.
    pub w_yaw: f64,
    /// Weight of the track's edges.
    pub w_edge: f64,
    /// Weight of the speed term w (V − V_target)², the target the manoeuvre's:
    /// [`super::FLAT_OUT`] (maximum acceleration) or the corner's speed (maximum braking,
    /// then holding it). Small: any weight holds the torques at their limits (R's
    /// torque entries are 1e-4), and a large one makes the law spend the steering on
    /// the speed too (turning slows the car), which spun it braking from 38 m/s.
    pub w_speed: f64,
    /// The turning-radius term's weight k_r t_ref² (its relative error's weight).
    pub w_radius: f64,
    /// The steering command's weight in R (the torques keep the plant's).
    pub r_steer: f64,
    /// The FLOP horizon Δτ (s).
    pub dtau: f64,
    /// Below this radius (m) an arc is a corner with a plan; wider arcs are driven
    /// flat out.
    pub corner_radius: f64,
}

/// The tuning of the lap runs.
pub const LAP_TUNING: LapTuning = LapTuning {
    w_lane: 1.0e4,
    preview: 5.0,
    preview_time: 0.35,
    w_yaw: 3.0e4,
    w_edge: 1.0e3,
    w_speed: 10.0,
    w_radius: 800.0,
    r_steer: 1.0e4,
    dtau: 0.2,
    corner_radius: 250.0,
};

impl LapTuning {
    /// Refuses weights that are negative or not finite, and lengths, times, R and Δτ
    /// that are not positive.
    pub fn check(&self) -> Result<(), LapError> {
        let weights = [
            ("w_lane", self.w_lane),
            ("w_yaw", self.w_yaw),
            ("w_edge", self.w_edge),
            ("w_speed", self.w_speed),
            ("w_radius", self.w_radius),
            ("preview_time", self.preview_time),
        ];
        let positive = [
            ("preview", self.preview),
            ("r_steer", self.r_steer),
            ("dtau", self.dtau),
            ("corner_radius", self.corner_radius),
        ];
        for (name, value) in weights {
            crate::checks::non_negative(name, value)?;
        }
        for (name, value) in positive {
            crate::checks::positive(name, value)?;
        }
        Ok(())
    }

    /// The bike's cost with this tuning's R and Δτ.
    pub fn cost(&self) -> flop_runtime::CostSpec<N, M> {
        let mut cost = Bike::default_cost();
        cost.r[(0, 0)] = self.r_steer;
        cost.dtau = self.dtau;
        cost
    }
}

/// A manoeuvre: one of the penalty sets a lap switches between.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Manoeuvre {
    /// Straight alignment with maximum acceleration.
    Accelerate,
    /// Maximum braking with corner entry, towards the corner's speed.
    Brake,
    /// The steering manoeuvre at the corner's radius and speed.
    Steer,
    /// Steering with maximum acceleration.
    SteerAccelerate,
}

impl Manoeuvre {
    /// The four, in the order of their [`flop_runtime::Controller::phase`] index.
    pub const ALL: [Manoeuvre; 4] = [
        Manoeuvre::Accelerate,
        Manoeuvre::Brake,
        Manoeuvre::Steer,
        Manoeuvre::SteerAccelerate,
    ];

    /// Its name in reports and plots.
    pub fn name(self) -> &'static str {
        match self {
            Manoeuvre::Accelerate => "accelerate",
            Manoeuvre::Brake => "brake",
            Manoeuvre::Steer => "steer",
            Manoeuvre::SteerAccelerate => "steer + accelerate",
        }
    }
}
