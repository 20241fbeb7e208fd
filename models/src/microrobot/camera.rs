//! The two cameras of the thesis's set-up (§6.3, Fig 70): every control period they
//! give the robot's position and its direction vector (from the blue end to the red),
//! with noise; the controller sees the state rebuilt from them, never the true one.
//!
//! The rebuilt state: the position as measured; the attitude from the direction's pitch
//! and yaw with roll 0 (roll is not observable); the velocity and rates by differencing
//! consecutive measurements, smoothed by a first-order filter. The noise values are
//! assumed (`docs/models/microrobot.md`): the thesis gives none.

use flop_runtime::{Controller, SVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{axis, direction, pitch_yaw, quaternion, M, N};
use crate::microrobot::S;
use crate::rigid_bodies::rigid_body;

/// The cameras' measurement noise.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields, default))]
pub struct CameraNoise {
    /// Standard deviation of each position coordinate (mm).
    pub position: f64,
    /// Standard deviation of the pitch and of the yaw of the direction vector (rad).
    pub angle: f64,
    /// The smoothing of the differenced velocities and rates: the weight of the new
    /// difference, in (0, 1] (1: none).
    pub smoothing: f64,
    /// The noise's seed.
    pub seed: u64,
}

impl Default for CameraNoise {
    /// 0.05 mm and 1°: about half a pixel of a 640-pixel image across the 50 mm pool,
    /// and the direction of a 9 mm robot from two such points. Smoothing 0.5.
    fn default() -> Self {
        Self {
            position: 0.05,
            angle: 1f64.to_radians(),
            smoothing: 0.5,
            seed: 0,
        }
    }
}

impl CameraNoise {
    /// Checks that the deviations are finite and ≥ 0 and the smoothing in (0, 1], each
    /// fault named by its key under `noise`.
    pub fn check(&self) -> Result<(), crate::checks::BadSetting> {
        use crate::checks::{above, non_negative};
        non_negative("noise.position", self.position)?;
        non_negative("noise.angle", self.angle)?;
        above("noise.smoothing", self.smoothing, 0.0, 1.0, "")
    }

    /// Whether every value is finite, the deviations ≥ 0 and the smoothing in (0, 1].
    pub fn is_sound(&self) -> bool {
        self.position.is_finite()
            && self.position >= 0.0
            && self.angle.is_finite()
            && self.angle >= 0.0
            && self.smoothing > 0.0
            && self.smoothing <= 1.0
    }
}

/// `inner` fed the state the cameras rebuild instead of the true one.
#[derive(Clone, Debug)]
pub struct Camera<C> {
    /// The controller that sees the rebuilt state.
    pub inner: C,
    noise: CameraNoise,
    rng: ChaCha8Rng,
    /// The last measurement: time, position, direction.
    last: Option<(f64, [f64; 3], [f64; 3])>,
    /// The smoothed world velocity and world rate.
    velocity: [f64; 3],
    rate: [f64; 3],
}

impl<C> Camera<C> {
    /// `inner` behind cameras with `noise` (checked by the caller with
    /// [`CameraNoise::is_sound`]).
    pub fn new(inner: C, noise: CameraNoise) -> Self {
        Self {
            inner,
            noise,
            rng: ChaCha8Rng::seed_from_u64(noise.seed),
            last: None,
            velocity: [0.0; 3],
            rate: [0.0; 3],
        }
    }

    /// A measurement of the true state `x`: position and direction, with noise.
    fn measure(&mut self, x: &SVector<f64, N>) -> ([f64; 3], [f64; 3]) {
        let gauss =
            |rng: &mut ChaCha8Rng, sd: f64| Normal::new(0.0, sd).map_or(0.0, |n| n.sample(rng));
        let p = [0, 1, 2].map(|i| x[i] + gauss(&mut self.rng, self.noise.position));
        let (pitch, yaw) = pitch_yaw(axis([x[S.q0], x[S.q1], x[S.q2], x[S.q3]]));
        let pitch = pitch + gauss(&mut self.rng, self.noise.angle);
        let yaw = yaw + gauss(&mut self.rng, self.noise.angle);
        (p, direction(pitch, yaw))
    }

    /// The state rebuilt from a measurement at `t`.
    fn rebuild(&mut self, t: f64, p: [f64; 3], d: [f64; 3]) -> SVector<f64, N> {
        let a = self.noise.smoothing;
        if let Some((t0, p0, d0)) = self.last {
            let dt = t - t0;
            if dt > 0.0 {
                let v = [0, 1, 2].map(|i| (p[i] - p0[i]) / dt);
                // The rate that turns d0 into d: d0 × d / dt (small angles).
                let w = [
                    (d0[1] * d[2] - d0[2] * d[1]) / dt,
                    (d0[2] * d[0] - d0[0] * d[2]) / dt,
                    (d0[0] * d[1] - d0[1] * d[0]) / dt,
                ];
                for i in 0..3 {
                    self.velocity[i] += a * (v[i] - self.velocity[i]);
                    self.rate[i] += a * (w[i] - self.rate[i]);
                }
            }
        }
        self.last = Some((t, p, d));
        let (pitch, yaw) = pitch_yaw(d);
        let q = quaternion(0.0, pitch, yaw);
        let (u, v, w) = rigid_body::to_body(
            q[0],
            q[1],
            q[2],
            q[3],
            self.velocity[0],
            self.velocity[1],
            self.velocity[2],
        );
        let (_, rq, rr) = rigid_body::to_body(
            q[0],
            q[1],
            q[2],
            q[3],
            self.rate[0],
            self.rate[1],
            self.rate[2],
        );
        // Roll's rate is not seen: 0.
        SVector::from([
            p[0], p[1], p[2], q[0], q[1], q[2], q[3], u, v, w, 0.0, rq, rr,
        ])
    }
}

impl<C: Controller<N, M>> Controller<N, M> for Camera<C> {
    type Error = C::Error;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, C::Error> {
        let (p, d) = self.measure(x);
        let seen = self.rebuild(t, p, d);
        self.inner.control(t, &seen)
    }

    fn phase(&self) -> usize {
        self.inner.phase()
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.inner.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.inner.penalty_term_values(x, values)
    }
}
