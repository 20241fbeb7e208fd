//! References in a plant's outputs y = c(x) (task space: a tool tip's position),
//! turned into state references through the plant's own Jacobian ∂c/∂x
//! (`docs/theory.md` §27), so that no inverse kinematics is written by hand:
//!
//! - [`OutputWaypoints`]: goals in the outputs taken in turn, each solved for a state
//!   when the reference is built (a goal out of reach is an error then, not in flight),
//!   the next taken when the outputs arrive within a radius of the current;
//! - [`OutputPath`]: a [`Path`] in the outputs (a [`crate::BezierChain`] or a
//!   [`crate::MinimumJerk`] segment), followed with the positions from
//!   [`solve_output`] and their rates q̇ = J⁺ẏ and q̈ = J⁺(ÿ − J̇q̇).
//!
//! Both are [`Reference`]s: give them to [`crate::Tracking`]. Everything here is
//! allocation-free and works without `std`.

use nalgebra::{SMatrix, SVector};

use crate::error::FlopError;
use crate::outputs::{nearest_state, solve_output, Outputs};
use crate::paths::Path;
use crate::reference::{check_state_indices, Reference};

/// Goals in the outputs taken in turn: the reference is the state that puts the outputs
/// at goal k (at rest: the states not moved keep `base`'s target) until the outputs are
/// within `radius` of it, |c(x) − y_k|₂ ≤ radius, then goal k + 1; the last is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputWaypoints<P, const N: usize, const K: usize, const W: usize> {
    plant: P,
    goals: [SVector<f64, K>; W],
    targets: [SVector<f64, N>; W],
    radius: f64,
    current: usize,
}

impl<P: Outputs<N, K>, const N: usize, const K: usize, const W: usize> OutputWaypoints<P, N, K, W> {
    /// The goals `goals` of `plant`'s outputs, each solved for a state by
    /// [`solve_output`] when built: goal 0 from `base`, each next from the one before
    /// (so an arm keeps its elbow's side along the route), moving the states the
    /// outputs read ([`Outputs::OUTPUT_STATES`]); `base` gives the other states'
    /// targets (velocities 0, a disturbance's). `NonFiniteSetting` for non-finite data;
    /// `SettingOutOfRange` for no goal, a negative radius, or a goal out of reach.
    pub fn new(
        plant: P,
        base: SVector<f64, N>,
        goals: [SVector<f64, K>; W],
        radius: f64,
    ) -> Result<Self, FlopError> {
        if W == 0 {
            return Err(FlopError::SettingOutOfRange {
                what: "the number of output goals",
                value: 0.0,
                allowed: "give at least one",
            });
        }
        crate::validate::check_scalar(
            radius,
            "the output goals' radius",
            "it must be ≥ 0",
            |r| r >= 0.0,
        )?;
        let mut targets = [base; W];
        let mut from = base;
        for (k, goal) in goals.iter().enumerate() {
            from = solve_output(&plant, goal, &from, &P::OUTPUT_STATES)?;
            targets[k] = from;
        }
        Ok(Self {
            plant,
            goals,
            targets,
            radius,
            current: 0,
        })
    }

    /// The state target of each goal, as solved.
    pub fn targets(&self) -> &[SVector<f64, N>; W] {
        &self.targets
    }

    /// The goal being approached.
    pub fn current(&self) -> &SVector<f64, K> {
        &self.goals[self.current]
    }

    /// Whether the last goal is being approached (or held).
    pub fn on_last(&self) -> bool {
        self.current + 1 == W
    }
}

impl<P: Outputs<N, K>, const N: usize, const K: usize, const W: usize> Reference<N>
    for OutputWaypoints<P, N, K, W>
{
    fn sample(&mut self, _t: f64, x: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        while self.current + 1 < W
            && (self.plant.output(x) - self.goals[self.current]).norm() <= self.radius
        {
            self.current += 1;
        }
        (self.targets[self.current], SVector::zeros())
    }

    fn index(&self) -> usize {
        self.current
    }
}

/// A [`Path`] in the outputs, followed by the plant's states: at each time the positions
/// `positions` that put the outputs on the path ([`solve_output`] from the last
/// solution, in a few steps), their velocity q̇ = J⁺ẏ and acceleration
/// q̈ = J⁺(ÿ − J̇q̇) with J the positions' columns of ∂c/∂x; when `velocities` names the
/// states that are the positions' derivatives, q̇ is their target and q̈ their rate.
/// The other states keep `base`'s target, at rest. The simulator records the path's
/// segment as the phase.
///
/// J̇q̇, the outputs' acceleration at a constant q̇, is the central difference of the
/// plant's exact Jacobian along q̇, (J(q + εq̇) − J(q − εq̇))q̇/(2ε) (the generated code
/// has first derivatives only), with ε a step of 1e-5 (1 + |q|∞) in the positions: its
/// error is O(ε²) (`docs/theory.md` §27).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputPath<P, Pa, const N: usize, const K: usize, const J: usize> {
    plant: P,
    path: Pa,
    base: SVector<f64, N>,
    positions: [usize; J],
    velocities: Option<[usize; J]>,
    last: SVector<f64, N>,
    miss: f64,
    segment: usize,
}

/// How many points of a path [`OutputPath::new`] solves to check that it is within
/// reach.
pub const PATH_CHECKS: usize = 200;

impl<P: Outputs<N, K>, Pa: Path<K>, const N: usize, const K: usize, const J: usize>
    OutputPath<P, Pa, N, K, J>
{
    /// `path` in `plant`'s outputs, followed by the states `positions` (and their
    /// velocities), the others' targets from `base`, the first solve from `base`. The
    /// path is solved at its start and [`PATH_CHECKS`] times along it when built, so a
    /// path that leaves the outputs' reach is an error here, not in flight.
    /// `NonFiniteSetting` for a non-finite base; `SettingOutOfRange` for a state index
    /// beyond the plant's, one named twice, or a point out of reach.
    pub fn new(
        plant: P,
        path: Pa,
        base: SVector<f64, N>,
        positions: [usize; J],
        velocities: Option<[usize; J]>,
    ) -> Result<Self, FlopError> {
        if !crate::linalg::all_finite(&base) {
            return Err(FlopError::NonFiniteSetting {
                what: "the output path's base target",
            });
        }
        check_state_indices::<N>(&positions, velocities.as_ref().map(|v| v.as_slice()))?;
        let free = free_states::<N, J>(&positions);
        // The path's start, then points along it: each solved from the one before, as
        // the run will.
        let (begin, end) = (path.start(), path.end());
        let [first, ..] = path.at(begin);
        let mut last = solve_output(&plant, &first, &base, &free)?;
        let start = last;
        for i in 1..=PATH_CHECKS {
            let t = begin + (end - begin) * i as f64 / PATH_CHECKS as f64;
            let [point, ..] = path.at(t);
            last = solve_output(&plant, &point, &last, &free)?;
        }
        Ok(Self {
            plant,
            path,
            base,
            positions,
            velocities,
            last: start,
            miss: 0.0,
            segment: 0,
        })
    }

    /// How far the last sampled target's outputs were from the path's point (0 but
    /// for rounding: the solve's tolerance is 1e-10 of the point's size).
    pub fn last_miss(&self) -> f64 {
        self.miss
    }

    /// The path.
    pub fn path(&self) -> &Pa {
        &self.path
    }

    /// The positions' columns of ∂c/∂x at `x`.
    fn columns(&self, x: &SVector<f64, N>) -> SMatrix<f64, K, J> {
        let full = self.plant.output_jacobian(x);
        SMatrix::from_fn(|i, j| full[(i, self.positions[j])])
    }

    /// `x` with the positions moved by `v` (a J-vector) times `by`.
    fn moved(&self, x: &SVector<f64, N>, v: &SVector<f64, J>, by: f64) -> SVector<f64, N> {
        let mut out = *x;
        for (j, &i) in self.positions.iter().enumerate() {
            out[i] += v[j] * by;
        }
        out
    }
}

/// The positions as a mask of the states.
fn free_states<const N: usize, const J: usize>(positions: &[usize; J]) -> [bool; N] {
    let mut free = [false; N];
    for &i in positions {
        free[i] = true;
    }
    free
}

impl<P: Outputs<N, K>, Pa: Path<K>, const N: usize, const K: usize, const J: usize> Reference<N>
    for OutputPath<P, Pa, N, K, J>
{
    fn sample(&mut self, t: f64, _x: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        let [point, speed, turn] = self.path.at(t);
        self.segment = self.path.segment(t);
        let free = free_states::<N, J>(&self.positions);
        // Solved from the last target: a few steps along a smooth path. A failed solve
        // (which the check when built rules out along the path) keeps the last target.
        let mut target = self.base;
        for &i in &self.positions {
            target[i] = self.last[i];
        }
        if let Ok((solved, miss)) = nearest_state(&self.plant, &point, &target, &free) {
            target = solved;
            self.miss = miss;
        }
        self.last = target;
        let jacobian = self.columns(&target);
        let zero = SVector::<f64, J>::zeros();
        let q_rate = crate::linalg::min_norm_solve(&jacobian, &speed, 1e-10).unwrap_or(zero);
        // J̇q̇ by a central difference of the exact Jacobian along q̇.
        let size = 1.0
            + self
                .positions
                .iter()
                .map(|&i| target[i].abs())
                .fold(0.0, f64::max);
        let norm = q_rate.amax();
        let drift = if norm > 0.0 {
            let eps = 1e-5 * size / norm;
            let ahead = self.columns(&self.moved(&target, &q_rate, eps));
            let behind = self.columns(&self.moved(&target, &q_rate, -eps));
            (ahead - behind) * q_rate / (2.0 * eps)
        } else {
            SVector::zeros()
        };
        let q_accel =
            crate::linalg::min_norm_solve(&jacobian, &(turn - drift), 1e-10).unwrap_or(zero);
        let mut rate = SVector::zeros();
        for (j, &i) in self.positions.iter().enumerate() {
            rate[i] = q_rate[j];
            if let Some(v) = &self.velocities {
                target[v[j]] = q_rate[j];
                rate[v[j]] = q_accel[j];
            }
        }
        (target, rate)
    }

    fn index(&self) -> usize {
        self.segment
    }
}
