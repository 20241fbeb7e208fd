//! Paths in time through K coordinates (some states, or a plant's outputs): a point
//! with its velocity and acceleration at each time, so that a reference built on them
//! is one the plant can follow.
//!
//! - [`MinimumJerk`]: from rest to rest along a straight line, the profile that
//!   minimises the integral of the squared jerk (s = 10τ³ − 15τ⁴ + 6τ⁵);
//! - [`BezierChain`]: cubic Bézier segments joined with continuous velocity, given by
//!   their control points or through points ([`BezierChain::through`]);
//! - [`StatePath`]: a path followed by some of a plant's states (and their velocities),
//!   a [`Reference`]; [`crate::task_space::OutputPath`] follows one in the outputs.
//!
//! Before its start a path holds its first point and after its end its last, at rest.
//! Everything here is allocation-free and works without `std`.

use nalgebra::SVector;

use crate::error::FlopError;
use crate::reference::{check_state_indices, cubic, on_states, Reference};

/// A path in K coordinates: its point, velocity and acceleration at a time.
pub trait Path<const K: usize> {
    /// [y(t), ẏ(t), ÿ(t)]; the first point at rest before the start, the last after the
    /// end.
    fn at(&self, t: f64) -> [SVector<f64, K>; 3];

    /// When the path starts, s.
    fn start(&self) -> f64;

    /// When the path ends, s.
    fn end(&self) -> f64;

    /// The segment being followed at `t` (0 for a path of one).
    fn segment(&self, _t: f64) -> usize {
        0
    }
}

/// From `from` at rest to `to` at rest in `duration` seconds from `start`, along the
/// straight line with the minimum-jerk profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = (t −
/// start)/duration (Flash and Hogan's model of a reaching hand): velocity and
/// acceleration are zero at both ends, the peak speed 1.875 |to − from|/duration at
/// mid-way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinimumJerk<const K: usize> {
    from: SVector<f64, K>,
    to: SVector<f64, K>,
    start: f64,
    duration: f64,
}

impl<const K: usize> MinimumJerk<K> {
    /// The segment; `NonFiniteSetting` for non-finite points or start,
    /// `SettingOutOfRange` for a duration ≤ 0.
    pub fn new(
        from: SVector<f64, K>,
        to: SVector<f64, K>,
        start: f64,
        duration: f64,
    ) -> Result<Self, FlopError> {
        let finite = crate::linalg::all_finite(&from) && crate::linalg::all_finite(&to);
        if !(finite && start.is_finite()) {
            return Err(FlopError::NonFiniteSetting {
                what: "the minimum-jerk segment (its points or start)",
            });
        }
        crate::validate::check_scalar(
            duration,
            "the minimum-jerk segment's duration",
            "it must be > 0",
            |d| d > 0.0,
        )?;
        Ok(Self {
            from,
            to,
            start,
            duration,
        })
    }
}

impl<const K: usize> Path<K> for MinimumJerk<K> {
    fn at(&self, t: f64) -> [SVector<f64, K>; 3] {
        let tau = (t - self.start) / self.duration;
        let span = self.to - self.from;
        if tau <= 0.0 {
            return [self.from, SVector::zeros(), SVector::zeros()];
        }
        if tau >= 1.0 {
            return [self.to, SVector::zeros(), SVector::zeros()];
        }
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
        let ds = 30.0 * t2 * (1.0 - tau) * (1.0 - tau);
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau);
        let d = self.duration;
        [
            self.from + span * s,
            span * (ds / d),
            span * (dds / (d * d)),
        ]
    }

    fn start(&self) -> f64 {
        self.start
    }

    fn end(&self) -> f64 {
        self.start + self.duration
    }
}

/// S cubic Bézier segments one after another from `start`, segment k taking
/// `durations[k]` seconds: B_k(s) = (1−s)³P₀ + 3(1−s)²s P₁ + 3(1−s)s² P₂ + s³P₃ with
/// s the time into the segment over its duration. The segments join (P₃ of one is P₀
/// of the next) with a continuous velocity (3(P₃ − P₂)/T_k = 3(P₁′ − P₀′)/T_{k+1}); the
/// acceleration may jump at a joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BezierChain<const K: usize, const S: usize> {
    control: [[SVector<f64, K>; 4]; S],
    start: f64,
    durations: [f64; S],
}

impl<const K: usize, const S: usize> BezierChain<K, S> {
    /// The chain of the segments `control` (P₀..P₃ each). `NonFiniteSetting` for
    /// non-finite data; `SettingOutOfRange` for no segment, a duration ≤ 0, or two
    /// segments that do not join (a gap, or a jump in the velocity, beyond 1e-9 of the
    /// path's size).
    pub fn new(
        control: [[SVector<f64, K>; 4]; S],
        start: f64,
        durations: [f64; S],
    ) -> Result<Self, FlopError> {
        if S == 0 {
            return Err(FlopError::SettingOutOfRange {
                what: "the number of Bézier segments",
                value: 0.0,
                allowed: "give at least one",
            });
        }
        let finite = control.iter().flatten().all(crate::linalg::all_finite)
            && durations.iter().all(|d| d.is_finite())
            && start.is_finite();
        if !finite {
            return Err(FlopError::NonFiniteSetting {
                what: "the Bézier chain (its control points, start or durations)",
            });
        }
        for &d in &durations {
            crate::validate::check_scalar(
                d,
                "a Bézier segment's duration",
                "each must be > 0",
                |d| d > 0.0,
            )?;
        }
        let size = control
            .iter()
            .flatten()
            .map(|p| p.amax())
            .fold(1.0, f64::max);
        for k in 1..S {
            let (a, b) = (&control[k - 1], &control[k]);
            let gap = (a[3] - b[0]).amax();
            if gap > 1e-9 * size {
                return Err(FlopError::SettingOutOfRange {
                    what: "the gap between two Bézier segments (the end of one, the start of the next)",
                    value: gap,
                    allowed: "each segment must start where the one before ends",
                });
            }
            let jump = ((a[3] - a[2]) * (3.0 / durations[k - 1])
                - (b[1] - b[0]) * (3.0 / durations[k]))
                .amax();
            let speed = size / durations[k - 1].min(durations[k]);
            if jump > 1e-9 * speed {
                return Err(FlopError::SettingOutOfRange {
                    what: "the jump in velocity where two Bézier segments join",
                    value: jump,
                    allowed: "3(P3 − P2)/T of one segment must equal 3(P1 − P0)/T of the next (or build the chain with `through`)",
                });
            }
        }
        Ok(Self {
            control,
            start,
            durations,
        })
    }

    /// The chain from `first` through `points` in turn, segment k taking
    /// `durations[k]`, at rest at both ends, the velocity at each inner point the
    /// Catmull–Rom one, (p_{k+1} − p_{k−1})/(T_k + T_{k+1}), so that the chain has a
    /// continuous velocity by construction. Errors as [`BezierChain::new`].
    pub fn through(
        first: SVector<f64, K>,
        points: [SVector<f64, K>; S],
        start: f64,
        durations: [f64; S],
    ) -> Result<Self, FlopError> {
        let point = |j: usize| if j == 0 { first } else { points[j - 1] };
        // The velocity at point j (0 ..= S): zero at the ends.
        let velocity = |j: usize| {
            if j == 0 || j == S {
                SVector::zeros()
            } else {
                (point(j + 1) - point(j - 1)) / (durations[j - 1] + durations[j])
            }
        };
        let control = core::array::from_fn(|k| {
            let (p0, p3) = (point(k), point(k + 1));
            let third = durations[k] / 3.0;
            [
                p0,
                p0 + velocity(k) * third,
                p3 - velocity(k + 1) * third,
                p3,
            ]
        });
        Self::new(control, start, durations)
    }

    /// The segment at `t` and the time into it.
    fn locate(&self, t: f64) -> (usize, f64) {
        let mut begin = self.start;
        for (k, &d) in self.durations.iter().enumerate() {
            if t < begin + d || k + 1 == S {
                return (k, t - begin);
            }
            begin += d;
        }
        (S - 1, t - begin)
    }
}

impl<const K: usize, const S: usize> Path<K> for BezierChain<K, S> {
    fn at(&self, t: f64) -> [SVector<f64, K>; 3] {
        if t <= self.start {
            return [self.control[0][0], SVector::zeros(), SVector::zeros()];
        }
        if t >= self.end() {
            return [self.control[S - 1][3], SVector::zeros(), SVector::zeros()];
        }
        let (k, into) = self.locate(t);
        let d = self.durations[k];
        let s = (into / d).clamp(0.0, 1.0);
        let [point, slope, bend] = cubic(&self.control[k], s);
        [point, slope / d, bend / (d * d)]
    }

    fn start(&self) -> f64 {
        self.start
    }

    fn end(&self) -> f64 {
        self.start + self.durations.iter().sum::<f64>()
    }

    fn segment(&self, t: f64) -> usize {
        self.locate(t).0
    }
}

/// A [`Path`] followed by K of a plant's states (`positions`), with, when `velocities`
/// names the states that are their derivatives, the path's velocity as their target
/// and its acceleration as their rate; the other states keep the target of `base`, at
/// rest. The simulator records the path's segment as the phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StatePath<Pa, const N: usize, const K: usize> {
    path: Pa,
    base: SVector<f64, N>,
    positions: [usize; K],
    velocities: Option<[usize; K]>,
    segment: usize,
}

impl<Pa: Path<K>, const N: usize, const K: usize> StatePath<Pa, N, K> {
    /// `path` in the states `positions` (and their velocities), the others' targets from
    /// `base`. `NonFiniteSetting` for a non-finite base; `SettingOutOfRange` for a state
    /// index beyond the plant's or a state named twice.
    pub fn new(
        path: Pa,
        base: SVector<f64, N>,
        positions: [usize; K],
        velocities: Option<[usize; K]>,
    ) -> Result<Self, FlopError> {
        if !crate::linalg::all_finite(&base) {
            return Err(FlopError::NonFiniteSetting {
                what: "the path's base target",
            });
        }
        check_state_indices::<N>(&positions, velocities.as_ref().map(|v| v.as_slice()))?;
        Ok(Self {
            path,
            base,
            positions,
            velocities,
            segment: 0,
        })
    }

    /// The path.
    pub fn path(&self) -> &Pa {
        &self.path
    }
}

impl<Pa: Path<K>, const N: usize, const K: usize> Reference<N> for StatePath<Pa, N, K> {
    fn sample(&mut self, t: f64, _x: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        let [point, speed, turn] = self.path.at(t);
        self.segment = self.path.segment(t);
        on_states(
            &self.base,
            &self.positions,
            self.velocities.as_ref(),
            [point, speed, turn],
        )
    }

    fn index(&self) -> usize {
        self.segment
    }
}
