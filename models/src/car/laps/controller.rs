//! The lap controller: the supervisor that switches the manoeuvres on the car's
//! position along the track.

use flop_runtime::{Controller, FlopController, FlopError, SVector};

use super::manoeuvres::{LapTuning, Manoeuvre};
use super::plan::Plan;
use super::{LapError, FLAT_OUT, LAP_REAR_BRAKE_LIMIT, WHEEL_POWER};
use crate::car::bike::Bike;
use crate::car::bike::S;
use crate::car::bike::{config, flop, M, N};
use crate::car::track::Track;
use crate::car::traffic::UP;

/// The lap controller: FLOP on the bike, whose manoeuvre, road reference and drive
/// limit the supervisor sets every control period from where the car is on the track.
#[derive(Clone, Debug)]
pub struct LapController {
    flop: FlopController<Bike, N, M>,
    track: Track,
    plan: Plan,
    tuning: LapTuning,
    /// Where the car and its preview point were last (segment hints).
    car_segment: usize,
    preview_segment: usize,
    manoeuvre: Manoeuvre,
    lower: SVector<f64, M>,
    upper: SVector<f64, M>,
}

impl LapController {
    /// The controller for `track` with `plan`, the car starting at `x0`.
    pub fn new(
        track: Track,
        plan: Plan,
        tuning: LapTuning,
        x0: &SVector<f64, N>,
    ) -> Result<Self, LapError> {
        tuning.check()?;
        let mut plant = Bike::default();
        let p = &mut plant.params;
        p.k_r = 0.0;
        p.amp_s = 0.0;
        p.w_lane = tuning.w_lane;
        p.preview = tuning.preview;
        p.w_yaw = tuning.w_yaw;
        p.w_edge = tuning.w_edge;
        let half = track.width() / 2.0;
        p.edge_right = -(half - UP.width / 2.0);
        p.edge_left = half - UP.width / 2.0;
        p.s_edge = 0.1;
        p.w_cruise = tuning.w_speed;
        p.v_cruise = FLAT_OUT;
        let sim = config(1.0);
        let (mut lower, upper) = (sim.u_min, sim.u_max);
        lower[1] = LAP_REAR_BRAKE_LIMIT;
        let mut flop = flop(plant, tuning.cost())?;
        flop.set_input_limits(lower, upper)?;
        let at = track.locate(x0[S.x_pos], x0[S.y_pos], None, 0);
        Ok(LapController {
            flop,
            track,
            plan,
            tuning,
            car_segment: at.segment,
            preview_segment: at.segment,
            manoeuvre: Manoeuvre::Accelerate,
            lower,
            upper,
        })
    }

    /// The track.
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The manoeuvre now.
    pub fn manoeuvre(&self) -> Manoeuvre {
        self.manoeuvre
    }

    /// Sets the manoeuvre, the road at the preview point and the drive limits for the
    /// car at `x`.
    fn supervise(&mut self, x: &SVector<f64, N>) -> Result<(), FlopError> {
        let car = self
            .track
            .locate(x[S.x_pos], x[S.y_pos], Some(self.car_segment), 2);
        self.car_segment = car.segment;
        let v = x[S.u].hypot(x[S.v]);
        let preview = self.tuning.preview.max(self.tuning.preview_time * v);
        let (sn, cs) = x[S.psi].sin_cos();
        let ahead = self.track.locate(
            x[S.x_pos] + preview * cs,
            x[S.y_pos] + preview * sn,
            Some(self.preview_segment),
            2,
        );
        self.preview_segment = ahead.segment;
        let mut to = ahead.s;
        if self.track.is_closed() && to < car.s - self.track.length() / 2.0 {
            to += self.track.length();
        }
        let kappa = self.track.mean_curvature(car.s, to);
        let event = self.plan.at(&self.track, car.s).copied();
        self.manoeuvre = event.map_or(Manoeuvre::Accelerate, |e| e.manoeuvre);
        let t = &self.tuning;
        let (speed, radius_term) = match (self.manoeuvre, event) {
            (Manoeuvre::Brake, Some(e)) => (e.speed, None),
            (Manoeuvre::Steer, Some(e)) => (e.speed, Some(e.radius)),
            (Manoeuvre::SteerAccelerate, Some(e)) => (e.cap, Some(e.radius)),
            (Manoeuvre::Accelerate, Some(e)) => (e.cap, None),
            (_, None) => (FLAT_OUT, None),
        };
        let w_radius = t.w_radius;
        self.flop.update_params(|p| {
            p.preview = preview;
            p.road_x = ahead.centre.x;
            p.road_y = ahead.centre.y;
            p.road_psi = ahead.centre.heading;
            // The curvature from the car to the preview point: it ramps into and out
            // of a corner (a jump in the yaw rate's reference spins the car). The
            // offsets are measured at the preview point's own projection, where the
            // reference circle touches the centre line whatever its curvature.
            p.road_kappa = kappa;
            p.v_cruise = speed;
            match radius_term {
                Some(radius) => {
                    p.t_ref = radius;
                    p.k_r = w_radius / (radius * radius);
                }
                None => p.k_r = 0.0,
            }
        })?;
        // The engine's power: P / (2 ω) per axle, below the torque limit.
        let mut upper = self.upper;
        for (input, spin) in [(1, x[S.w_r]), (2, x[S.w_f])] {
            upper[input] = upper[input].min(WHEEL_POWER / (2.0 * spin.abs().max(1.0)));
        }
        self.flop.set_input_limits(self.lower, upper)
    }
}

impl Controller<N, M> for LapController {
    type Error = FlopError;

    fn control(&mut self, _t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        self.supervise(x)?;
        self.flop.control(x)
    }

    fn phase(&self) -> usize {
        self.manoeuvre as usize
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.flop.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.flop.penalty_term_values(x, values)
    }
}
