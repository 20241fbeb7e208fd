//! The drag the stage meets, measured in flight: the ratio of the specific force along
//! the air's flow, from the velocity's change over each control period, to the one the
//! entry burn's and the descent's predictions (`predictor.rs`) take for it. It takes up
//! what the controller's model does not know (the drag coefficients, the dry mass, the
//! drag of a lean and of the fins' trim), so that the predictions fly the stage's air,
//! not the model's. The drag coefficients ±20 % and the dry mass ±5 % of the campaign
//! moved its misses by hundreds of metres: without the ratio, 79 of its 200 descents
//! land within the limits (median miss 106 m), with it 189 (10.5 m). The coast above the
//! entry burn measures it: in the campaign's first descent (the base's coefficient
//! −18 %, the dry mass +2 %: a ratio of 0.847) it reads 0.856 at 61 km and 0.847 when
//! the entry burn lights.

use flop_runtime::SVector;

use super::ignition::{drag_area, gravity};
use super::N;
use super::{world_velocity, S};
use crate::rigid_bodies::{rigid_body, Rocket, RocketParams};

/// The estimate's time constant (s).
const SETTLING: f64 = 5.0;
/// Below this modelled drag (m/s²) a period teaches nothing: in thin air the ratio is
/// mostly the velocity's round-off.
const LEAST_DRAG: f64 = 0.05;
/// The ratio is kept within these bounds.
const RANGE: (f64, f64) = (0.5, 2.0);

/// The measured drag's ratio to the model's, filtered over [`SETTLING`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct DragRatio {
    /// The filtered ratio (1: the model's drag).
    pub ratio: f64,
    /// The last period's time and velocity (north, east, down).
    last: Option<(f64, [f64; 3])>,
}

impl Default for DragRatio {
    fn default() -> Self {
        DragRatio {
            ratio: 1.0,
            last: None,
        }
    }
}

impl DragRatio {
    /// Takes in the state `x` at time `t` on the model `p`; `coasting` says whether the
    /// engines are off (with them lit the thrust, which the controller knows only to a
    /// few per cent, would be read as drag: such a period only restarts the
    /// differencing).
    pub fn update(&mut self, t: f64, x: &SVector<f64, N>, p: &RocketParams, coasting: bool) {
        if !coasting {
            self.last = None;
            return;
        }
        let (vn, ve, vd) = world_velocity(x);
        let v = [vn, ve, vd];
        let last = self.last.replace((t, v));
        let Some((t0, v0)) = last else {
            return;
        };
        let dt = t - t0;
        if !(dt > 0.0) {
            return;
        }
        let altitude = -x[S.down];
        let (rho, _) = rigid_body::atmosphere(altitude);
        let g = gravity(p, altitude);
        let air = [vn - p.wind_n, ve - p.wind_e, vd];
        let speed = (air[0] * air[0] + air[1] * air[1] + air[2] * air[2]).sqrt();
        let mass = p.m_dry + x[S.fuel].max(0.0);
        let modelled = 0.5 * rho * drag_area(p) * speed * speed / mass;
        if !(modelled > LEAST_DRAG) {
            return;
        }
        // The specific force against the flow: the velocity's change less gravity's.
        let felt = [
            (v[0] - v0[0]) / dt,
            (v[1] - v0[1]) / dt,
            (v[2] - v0[2]) / dt - g,
        ];
        let against = -(felt[0] * air[0] + felt[1] * air[1] + felt[2] * air[2]) / speed;
        let measured = (against / modelled).clamp(RANGE.0, RANGE.1);
        if measured.is_finite() {
            self.ratio += (measured - self.ratio) * (dt / SETTLING).min(1.0);
        }
    }

    /// The model `p` with its axial drag scaled by the ratio (the base's and the nose's
    /// coefficients and the fins' lattices'): what a stage falling in line with the flow
    /// measures. The cross-flow's coefficient is kept (aligned, the flight cannot tell
    /// it; scaled along, in an earlier configuration, the campaign landed 3 fewer).
    pub fn scaled(&self, p: &RocketParams) -> RocketParams {
        let mut p = *p;
        p.c_axial_base *= self.ratio;
        p.c_axial_nose *= self.ratio;
        p.fin_axial *= self.ratio;
        p
    }

    /// The plant `plant` with its drag scaled ([`DragRatio::scaled`]): the model the
    /// descent's lean and the landing burn's guidance read, as the predictions do.
    pub fn scaled_plant(&self, plant: &Rocket) -> Rocket {
        let mut model = *plant;
        model.params = self.scaled(&plant.params);
        model
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rocket::landing::{self, Landing};
    use crate::rocket::pitched;

    /// The descent's model, and the stage falling engines first at `altitude` with
    /// velocity `v` (north, east, down), 8 t aboard.
    fn stage(altitude: f64, v: [f64; 3]) -> (RocketParams, SVector<f64, N>) {
        let mut p = landing::plant(&Landing::nominal()).params;
        (p.engines, p.fins) = (0.0, 1.0);
        let q = pitched(std::f64::consts::FRAC_PI_2);
        let mut x = SVector::<f64, N>::zeros();
        x[S.down] = -altitude;
        (x[S.q0], x[S.q1], x[S.q2], x[S.q3]) = (q[0], q[1], q[2], q[3]);
        let (u, w, z) = rigid_body::to_body(q[0], q[1], q[2], q[3], v[0], v[1], v[2]);
        (x[S.u], x[S.v], x[S.w], x[S.fuel]) = (u, w, z, 8000.0);
        (p, x)
    }

    /// The velocity after `dt` of a point mass under gravity and `ratio` times the
    /// model's drag (explicit Euler: the estimate reads the same difference).
    fn fallen(p: &RocketParams, altitude: f64, v: [f64; 3], ratio: f64, dt: f64) -> [f64; 3] {
        let (rho, _) = rigid_body::atmosphere(altitude);
        let g = gravity(p, altitude);
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let k = ratio * 0.5 * rho * drag_area(p) * speed / (p.m_dry + 8000.0);
        [
            v[0] - dt * k * v[0],
            v[1] - dt * k * v[1],
            v[2] + dt * (g - k * v[2]),
        ]
    }

    /// Falls at `altitude` from `v` for `steps` periods of 50 ms under `ratio` times the
    /// model's drag, each period taken in (`coasting` or not) by `estimate`; the velocity
    /// reached.
    fn fall(
        estimate: &mut DragRatio,
        altitude: f64,
        mut v: [f64; 3],
        ratio: f64,
        steps: usize,
        coasting: bool,
    ) -> [f64; 3] {
        let dt = 0.05;
        for k in 0..steps {
            let (p, x) = stage(altitude, v);
            estimate.update(k as f64 * dt, &x, &p, coasting);
            v = fallen(&p, altitude, v, ratio, dt);
        }
        v
    }

    #[test]
    fn the_ratio_settles_on_the_drag_the_stage_meets() {
        let mut ratio = DragRatio::default();
        let altitude = 12e3;
        let v = fall(&mut ratio, altitude, [300.0, 0.0, 400.0], 0.8, 2000, true);
        assert!((ratio.ratio - 0.8).abs() < 2e-3, "{}", ratio.ratio);
        let (p, _) = stage(altitude, v);
        let scaled = ratio.scaled(&p);
        assert!((drag_area(&scaled) / drag_area(&p) - ratio.ratio).abs() < 1e-12);
        assert_eq!(scaled.c_cross, p.c_cross);
    }

    #[test]
    fn lit_engines_and_thin_air_teach_nothing() {
        let mut ratio = DragRatio::default();
        // With the engines lit: the differencing restarts, the ratio stays.
        fall(&mut ratio, 12e3, [300.0, 0.0, 400.0], 0.5, 200, false);
        assert_eq!(ratio.ratio, 1.0);
        // At 120 km the model's drag is under the floor.
        fall(&mut ratio, 120e3, [2000.0, 0.0, 100.0], 0.5, 200, true);
        assert_eq!(ratio.ratio, 1.0);
        // Lit between two coasting stretches on one clock: the lit periods' thrust is not
        // read as drag when the coast resumes.
        let mut settled = DragRatio::default();
        let mut v = fall(&mut settled, 12e3, [300.0, 0.0, 400.0], 0.8, 2000, true);
        let before = settled.ratio;
        for k in 2000..2020 {
            let (p, x) = stage(12e3, v);
            settled.update(k as f64 * 0.05, &x, &p, false);
            // Three engines' braking, 60 m/s² against the fall.
            v = fallen(&p, 12e3, v, 0.8, 0.05);
            v[2] -= 60.0 * 0.05;
        }
        for k in 2020..2022 {
            let (p, x) = stage(12e3, v);
            settled.update(k as f64 * 0.05, &x, &p, true);
            v = fallen(&p, 12e3, v, 0.8, 0.05);
        }
        assert!(
            (settled.ratio - before).abs() < 1e-3,
            "{before} to {}",
            settled.ratio
        );
        // A state that is not finite moves nothing.
        let (p, mut x) = stage(12e3, [300.0, 0.0, 400.0]);
        x[S.u] = f64::NAN;
        ratio.update(20.0, &x, &p, true);
        ratio.update(20.05, &x, &p, true);
        assert_eq!(ratio.ratio, 1.0);
    }
}
