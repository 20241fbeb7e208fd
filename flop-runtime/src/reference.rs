//! References that move: a target x_T(t) with its rate ẋ_T(t), followed by a FLOP
//! controller with the feed-forward u = B⁺(ẋ_T − φ(x_T) − C) (`docs/theory.md` §16).
//!
//! - [`Waypoints`]: fixed targets in turn, the next one taken on arrival near the
//!   current (monotone: it never goes back);
//! - [`CubicBezier`]: a cubic Bézier curve in some of the states, sampled in time, with
//!   the rates of those states (their velocities, when the plant has them) taken from
//!   the curve's derivatives so that the reference is one the plant can follow;
//! - [`Tracking`]: a FLOP controller and a reference, re-targeted every control period.
//!
//! Everything here is allocation-free and works without `std`.

use nalgebra::SVector;

use crate::angles;
use crate::controller::{Controller, FlopController};
use crate::error::FlopError;
use crate::plant::Plant;

/// A target that moves: its value and rate at a time, for a plant in a state.
pub trait Reference<const N: usize> {
    /// x_T(t) and ẋ_T(t) for the plant at `x` (a waypoint list advances on arrival).
    fn sample(&mut self, t: f64, x: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>);

    /// The index of the current segment or waypoint (recorded by the simulator as the
    /// phase).
    fn index(&self) -> usize {
        0
    }
}

/// Fixed targets taken in turn: the reference is waypoint k (with rate 0) until the
/// plant arrives within `radius` of it, |diag(weights) (x − x_k)|₂ ≤ radius (angle
/// states modulo a turn), then waypoint k + 1. The last one is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoints<const N: usize, const K: usize> {
    points: [SVector<f64, N>; K],
    radius: f64,
    weights: SVector<f64, N>,
    angles: [bool; N],
    current: usize,
}

impl<const N: usize, const K: usize> Waypoints<N, K> {
    /// The waypoints `points` (K ≥ 1), arrival within `radius` (≥ 0) of each in the
    /// weighted distance (`weights` ≥ 0; 0 leaves a state out, such as a velocity that
    /// need not be reached), with `angles` the plant's angle states
    /// ([`Plant::ANGLE_STATES`]). `NonFiniteSetting` for non-finite data;
    /// `SettingOutOfRange` for no waypoint, a negative radius or a negative weight.
    pub fn new(
        points: [SVector<f64, N>; K],
        radius: f64,
        weights: SVector<f64, N>,
        angles: [bool; N],
    ) -> Result<Self, FlopError> {
        if K == 0 {
            return Err(FlopError::SettingOutOfRange {
                what: "the number of waypoints",
                value: 0.0,
                allowed: "give at least one",
            });
        }
        if !points.iter().all(|p| p.iter().all(|v| v.is_finite())) {
            return Err(FlopError::NonFiniteSetting {
                what: "the waypoints",
            });
        }
        let at_least_zero = |v: f64| v >= 0.0;
        crate::validate::check_scalar(
            radius,
            "the waypoints' radius",
            "it must be ≥ 0",
            at_least_zero,
        )?;
        for &w in weights.iter() {
            crate::validate::check_scalar(
                w,
                "a waypoint weight",
                "each must be ≥ 0",
                at_least_zero,
            )?;
        }
        Ok(Self {
            points,
            radius,
            weights,
            angles,
            current: 0,
        })
    }

    /// The waypoint being approached.
    pub fn current(&self) -> &SVector<f64, N> {
        &self.points[self.current]
    }

    /// Whether the last waypoint is being approached (or held).
    pub fn on_last(&self) -> bool {
        self.current + 1 == K
    }

    /// Whether `x` is within the arrival radius of waypoint `k`.
    fn arrived(&self, k: usize, x: &SVector<f64, N>) -> bool {
        angles::state_error(x, &self.points[k], &self.angles)
            .component_mul(&self.weights)
            .norm()
            <= self.radius
    }
}

impl<const N: usize, const K: usize> Reference<N> for Waypoints<N, K> {
    fn sample(&mut self, _t: f64, x: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        while self.current + 1 < K && self.arrived(self.current, x) {
            self.current += 1;
        }
        (self.points[self.current], SVector::zeros())
    }

    fn index(&self) -> usize {
        self.current
    }
}

/// A cubic Bézier curve through `K` of the states, traversed in `duration` seconds from
/// `start`: with s = (t − start)/duration, the curve's point
/// B(s) = (1−s)³P₀ + 3(1−s)²s P₁ + 3(1−s)s² P₂ + s³P₃ is the target of the states
/// `positions`, B′(s)/duration their rate, and, when `velocities` names the states that
/// are their derivatives, B′(s)/duration the target of those and B″(s)/duration² their
/// rate. The other states keep the target of `base`, with rate 0. Before `start` the
/// reference holds P₀ and after the end P₃, at rest (a velocity target of 0: choose
/// P₂ = P₃ to arrive without a jump in it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicBezier<const N: usize, const K: usize> {
    control: [SVector<f64, K>; 4],
    start: f64,
    duration: f64,
    base: SVector<f64, N>,
    positions: [usize; K],
    velocities: Option<[usize; K]>,
}

impl<const N: usize, const K: usize> CubicBezier<N, K> {
    /// The curve with control points `control` in the states `positions` (and their
    /// velocities `velocities`, if the plant has them), from `start` for `duration`
    /// seconds, the other states' targets from `base`. `NonFiniteSetting` for
    /// non-finite data; `SettingOutOfRange` for a duration ≤ 0, a state index beyond
    /// the plant's, or a state named twice (among the positions and the velocities).
    pub fn new(
        control: [SVector<f64, K>; 4],
        start: f64,
        duration: f64,
        base: SVector<f64, N>,
        positions: [usize; K],
        velocities: Option<[usize; K]>,
    ) -> Result<Self, FlopError> {
        let finite = control.iter().all(|p| p.iter().all(|v| v.is_finite()))
            && base.iter().all(|v| v.is_finite())
            && start.is_finite();
        if !finite {
            return Err(FlopError::NonFiniteSetting {
                what: "the Bézier curve (its control points, base or start)",
            });
        }
        crate::validate::check_scalar(
            duration,
            "the Bézier curve's duration",
            "it must be > 0",
            |d| d > 0.0,
        )?;
        check_state_indices::<N>(&positions, velocities.as_ref().map(|v| v.as_slice()))?;
        Ok(Self {
            control,
            start,
            duration,
            base,
            positions,
            velocities,
        })
    }

    /// B(s), B′(s) and B″(s) at s ∈ [0, 1].
    pub fn curve(&self, s: f64) -> [SVector<f64, K>; 3] {
        cubic(&self.control, s)
    }
}

impl<const N: usize, const K: usize> Reference<N> for CubicBezier<N, K> {
    fn sample(&mut self, t: f64, _x: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        let s = (t - self.start) / self.duration;
        let moving = (0.0..=1.0).contains(&s);
        let [point, slope, bend] = self.curve(s.clamp(0.0, 1.0));
        let (speed, turn) = if moving {
            (
                slope / self.duration,
                bend / (self.duration * self.duration),
            )
        } else {
            (SVector::zeros(), SVector::zeros())
        };
        on_states(
            &self.base,
            &self.positions,
            self.velocities.as_ref(),
            [point, speed, turn],
        )
    }

    fn index(&self) -> usize {
        0
    }
}

/// A FLOP controller following a [`Reference`]: every control period the reference is
/// sampled at (t, x) and the controller re-targeted with its feed-forward
/// ([`FlopController::set_reference`]) before the step.
#[derive(Clone, Debug)]
pub struct Tracking<P, R, const N: usize, const M: usize> {
    /// The controller.
    pub flop: FlopController<P, N, M>,
    /// The reference.
    pub reference: R,
    /// The last |B u_ff + φ(x_T) + C − ẋ_T|: how far the reference is from one the plant
    /// can follow.
    pub last_residual: f64,
}

impl<P: Plant<N, M>, R: Reference<N>, const N: usize, const M: usize> Tracking<P, R, N, M> {
    /// `flop` following `reference`.
    pub fn new(flop: FlopController<P, N, M>, reference: R) -> Self {
        Self {
            flop,
            reference,
            last_residual: 0.0,
        }
    }
}

impl<P: Plant<N, M>, R: Reference<N>, const N: usize, const M: usize> Controller<N, M>
    for Tracking<P, R, N, M>
{
    type Error = FlopError;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        let (target, rate) = self.reference.sample(t, x);
        self.last_residual = self.flop.set_reference(target, rate)?;
        self.flop.control(x)
    }

    fn phase(&self) -> usize {
        self.reference.index()
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.flop.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.flop.penalty_term_values(x, values)
    }

    fn input_limits(&self) -> Option<crate::controller::InputBox<M>> {
        self.flop.input_limits()
    }

    fn last_clip(&self) -> Option<SVector<f64, M>> {
        self.flop.last_clip()
    }

    fn current_cost(&self) -> Option<(crate::plant::CostSpec<N, M>, SVector<f64, M>)> {
        self.flop.current_cost()
    }
}

/// B(s), B′(s) and B″(s) of the cubic Bézier curve with control points `control`, at
/// s ∈ [0, 1].
pub(crate) fn cubic<const K: usize>(
    control: &[SVector<f64, K>; 4],
    s: f64,
) -> [SVector<f64, K>; 3] {
    let [p0, p1, p2, p3] = *control;
    let r = 1.0 - s;
    let point =
        p0 * (r * r * r) + p1 * (3.0 * r * r * s) + p2 * (3.0 * r * s * s) + p3 * (s * s * s);
    let slope = ((p1 - p0) * (r * r) + (p2 - p1) * (2.0 * r * s) + (p3 - p2) * (s * s)) * 3.0;
    let bend = ((p2 - p1 * 2.0 + p0) * r + (p3 - p2 * 2.0 + p1) * s) * 6.0;
    [point, slope, bend]
}

/// The target and rate of a reference whose states `positions` follow a point moving
/// at `speed` with acceleration `turn`: the positions take the point with rate `speed`;
/// the `velocities`, if named, take `speed` with rate `turn`; the rest keep `base`, at
/// rest.
pub(crate) fn on_states<const N: usize, const K: usize>(
    base: &SVector<f64, N>,
    positions: &[usize; K],
    velocities: Option<&[usize; K]>,
    [point, speed, turn]: [SVector<f64, K>; 3],
) -> (SVector<f64, N>, SVector<f64, N>) {
    let mut target = *base;
    let mut rate = SVector::zeros();
    for k in 0..K {
        target[positions[k]] = point[k];
        rate[positions[k]] = speed[k];
        if let Some(v) = velocities {
            target[v[k]] = speed[k];
            rate[v[k]] = turn[k];
        }
    }
    (target, rate)
}

/// Every index below N, and no state named twice among the positions and the
/// velocities (the later would overwrite the earlier's target without a word).
pub(crate) fn check_state_indices<const N: usize>(
    positions: &[usize],
    velocities: Option<&[usize]>,
) -> Result<(), FlopError> {
    let rates = velocities.unwrap_or(&[]);
    let all = || positions.iter().chain(rates);
    if let Some(&beyond) = all().find(|&&i| i >= N) {
        return Err(FlopError::SettingOutOfRange {
            what: "a state index of the curve or path",
            value: beyond as f64,
            allowed: "each must be below the plant's number of states",
        });
    }
    if let Some((_, &twice)) = all()
        .enumerate()
        .find(|&(k, i)| all().skip(k + 1).any(|j| j == i))
    {
        return Err(FlopError::SettingOutOfRange {
            what: "a state index of the curve or path",
            value: twice as f64,
            allowed: "each state at most once among the positions and the velocities",
        });
    }
    Ok(())
}
