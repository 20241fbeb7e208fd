//! The landing burn's aim point in the whole descent (`super::mission`): where the
//! landing guidance is told the pad is, moved every control period against the point
//! where the burn is predicted to bring the stage to rest (`predictor.rs`), and the
//! attitude at the ignition slewed into the guidance's.
//!
//! The guidance's law is feedback on the offset and the drift, and from the ignition it
//! is mostly at its tilt limit: what it does not see (the air's lean on the body, the
//! throttle's floor, a drag it does not know) leaves the stage where it leaves it. With
//! the aim point moved by the prediction, the law is asked for what brings the predicted
//! rest point onto the pad. Of the 200-descent campaign (`campaign::descent_campaign`,
//! seed 0), 189 land within the limits with the aim point and 159 without (median miss
//! 10.5 m against 21.0 m).

use flop_runtime::SVector;

use super::guidance::guided_attitude;
use super::landing::LandingTuning;
use super::predictor::burn_rest_point;
use super::N;
use super::S;
use crate::rigid_bodies::{Rocket, RocketParams};

/// How fast the aim point moves against the predicted miss (1/s): a twentieth of the
/// miss each 50 ms period. Measured before the approach speed was raised, a fifth each
/// period (4/s) landed one fewer of 200 within the limits and crashed one stage.
pub const AIM_RATE: f64 = 1.0;
/// The farthest the aim point moves from the pad (m): a saturated burn, whose rest point
/// the aim no longer moves, would otherwise wind it up (to 1.3 km in a run of the
/// campaign), and a wound-up aim point threw stages at the ground once the burn had the
/// authority back. Measured with a 40 m/s approach speed and before its reach bound
/// (`guidance.rs`): with 300 m, 7 of 200 came down too fast; with 100 m, 11 fewer
/// landed within the limits.
pub const AIM_LIMIT: f64 = 200.0;
/// The time (s) over which the attitude asked for goes from the stage's own at the
/// ignition to the guidance's: at once, the jump (the descent's lean to the burn's 25°)
/// swung the stage past 40° at full thrust, and the body's cross-flow then pushed it off
/// its track. Without the slew, 177 of the 200 descents land within the limits; with
/// 2 s, 189 (with 1 s, measured earlier, one fewer than 2 s).
pub const SLEW_TIME: f64 = 2.0;

/// The landing burn's aim point and slew.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct BurnAim {
    /// The aim point (north, east; m from the pad).
    pub aim: (f64, f64),
    /// The last update's time.
    last: Option<f64>,
    /// The ignition's time and attitude.
    lit: Option<(f64, [f64; 4])>,
}

impl BurnAim {
    /// The attitude to ask for at `t` in state `x`: the landing guidance's
    /// ([`guided_attitude`], on the controller's `plant` and `tuning`) towards the aim
    /// point, moved first against the rest point predicted on the model `known` (kept
    /// where it was if the prediction fails), blended from the attitude at the ignition
    /// over [`SLEW_TIME`].
    pub fn attitude(
        &mut self,
        t: f64,
        x: &SVector<f64, N>,
        plant: &Rocket,
        tuning: &LandingTuning,
        known: &RocketParams,
    ) -> [f64; 4] {
        let dt = self.last.map_or(0.0, |last| (t - last).max(0.0));
        self.last = Some(t);
        if let Some(rest) = burn_rest_point(known, tuning, x, self.aim) {
            let k = (AIM_RATE * dt).min(1.0);
            let moved = (self.aim.0 - k * rest[0], self.aim.1 - k * rest[1]);
            let far = moved.0.hypot(moved.1);
            self.aim = if far > AIM_LIMIT {
                (moved.0 * AIM_LIMIT / far, moved.1 * AIM_LIMIT / far)
            } else {
                moved
            };
        }
        let wanted = guided_attitude(plant, tuning, x, self.aim);
        let (t0, from) = *self
            .lit
            .get_or_insert((t, [x[S.q0], x[S.q1], x[S.q2], x[S.q3]]));
        let w = ((t - t0) / SLEW_TIME).clamp(0.0, 1.0);
        blend(from, wanted, w)
    }
}

/// The unit quaternion a share `w` of the way from `a` to `b` (normalised linear
/// interpolation, `a` taken on `b`'s side so that q and −q are one attitude).
fn blend(a: [f64; 4], b: [f64; 4], w: f64) -> [f64; 4] {
    let dot: f64 = a.iter().zip(&b).map(|(p, q)| p * q).sum();
    let side = if dot < 0.0 { -1.0 } else { 1.0 };
    let m = [0, 1, 2, 3].map(|i| (1.0 - w) * side * a[i] + w * b[i]);
    let n = m.iter().map(|c| c * c).sum::<f64>().sqrt();
    if n > 1e-12 {
        m.map(|c| c / n)
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blend_goes_from_one_attitude_to_the_other_and_treats_q_and_minus_q_alike() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let (a, b) = ([1.0, 0.0, 0.0, 0.0], [s, 0.0, s, 0.0]);
        assert_eq!(blend(a, b, 0.0), a);
        assert!(blend(a, b, 1.0)
            .iter()
            .zip(&b)
            .all(|(p, q)| (p - q).abs() < 1e-15));
        // Half way: half the rotation (45° of the 90°), as the two are symmetric.
        let half = blend(a, b, 0.5);
        let (sin, cos) = 22.5f64.to_radians().sin_cos();
        assert!(
            (half[0] - cos).abs() < 1e-15 && (half[2] - sin).abs() < 1e-15,
            "{half:?}"
        );
        // −a is a's attitude: the blend from it is the same.
        let minus = blend(a.map(|c| -c), b, 0.5);
        assert!(minus.iter().zip(&half).all(|(p, q)| (p - q).abs() < 1e-15));
    }
}

#[cfg(test)]
mod aim_tests {
    use super::*;
    use crate::rocket::landing::{self, Landing};

    #[test]
    fn the_aim_point_moves_against_the_predicted_miss_within_its_bound() {
        // Lit 3 km short of the pad with no drift: the burn cannot reach it, and the aim
        // point runs ahead to its bound and stops there.
        let mut burn = Landing::nominal();
        burn.offset = (-3000.0, 0.0);
        let plant = landing::plant(&burn);
        let x = landing::start(&burn);
        let mut aim = BurnAim::default();
        let up = [x[S.q0], x[S.q1], x[S.q2], x[S.q3]];
        // At the ignition the attitude asked for is the stage's own.
        let first = aim.attitude(0.0, &x, &plant, &burn.tuning, &plant.params);
        assert!(
            first.iter().zip(&up).all(|(a, b)| (a - b).abs() < 1e-12),
            "{first:?}"
        );
        assert_eq!(aim.aim, (0.0, 0.0), "no time step yet");
        for k in 1..200 {
            aim.attitude(k as f64 * 0.05, &x, &plant, &burn.tuning, &plant.params);
        }
        assert!(aim.aim.0 > 0.0 && aim.aim.1.abs() < 1e-9, "{:?}", aim.aim);
        assert!(
            (aim.aim.0.hypot(aim.aim.1) - AIM_LIMIT).abs() < 1e-9,
            "{:?}",
            aim.aim
        );
        // Past the slew, the guidance's own attitude towards the aim point.
        let late = aim.attitude(SLEW_TIME + 10.0, &x, &plant, &burn.tuning, &plant.params);
        let guided = guided_attitude(&plant, &burn.tuning, &x, aim.aim);
        assert!(late.iter().zip(&guided).all(|(a, b)| (a - b).abs() < 1e-12));
    }
}
