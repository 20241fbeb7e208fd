//! Outputs y = c(x) of a plant (a tool tip's position), declared in its `output`
//! section, and the state that puts them at a goal: [`solve_output`], a Gauss–Newton
//! iteration on the plant's own Jacobian ∂c/∂x, so that a reference given in the
//! outputs needs no inverse kinematics written by hand (`docs/theory.md` §27).
//!
//! Everything here is allocation-free and works without `std`.

use nalgebra::{SMatrix, SVector};

use crate::error::FlopError;

/// Outputs y = c(x) of the states (and the parameters), with their Jacobian; `plant!`
/// implements it for a plant with an `output { .. }` section.
pub trait Outputs<const N: usize, const K: usize> {
    /// The outputs' names, in order.
    const OUTPUT_NAMES: [&'static str; K];
    /// Which states the outputs read: the columns of ∂c/∂x that are not zero for every
    /// state (found when the plant is compiled).
    const OUTPUT_STATES: [bool; N];

    /// y = c(x).
    fn output(&self, state: &SVector<f64, N>) -> SVector<f64, K>;

    /// ∂c/∂x at `state`, outputs × states.
    fn output_jacobian(&self, state: &SVector<f64, N>) -> SMatrix<f64, K, N>;
}

/// The most steps [`solve_output`] takes.
pub const OUTPUT_SOLVE_ITERATIONS: usize = 100;

/// The state that puts the outputs at `goal`: from `guess`, only the states marked in
/// `free` moved (usually the positions that [`Outputs::OUTPUT_STATES`] names), by
/// Levenberg–Marquardt steps (JᵀJ + μI) δ = Jᵀ(goal − c(x)) with J the free columns of
/// ∂c/∂x, μ raised until the miss |goal − c(x)|₂ falls and lowered after each step
/// that made it fall (a redundant plant moves little; near a singular pose, an arm
/// stretched or folded, the steps shorten). It stops when the miss is at most
/// `1e-13 · (1 + |goal|∞)`, after [`OUTPUT_SOLVE_ITERATIONS`] steps, or when no step
/// makes the miss fall, and accepts a miss up to `1e-10 · (1 + |goal|∞)`. The solution is the one the iteration reaches from the guess:
/// give a guess near the one you want (a route solves each goal from the one before);
/// from a guess far from the goal it may end on another branch (an arm's elbow
/// flipped), or on the same pose turned a whole turn.
///
/// `NonFiniteSetting` for a non-finite goal or guess; `NonFiniteOutput` for a
/// non-finite output or Jacobian on the way; `SettingOutOfRange` when the
/// goal is out of the outputs' reach from the guess (the iteration stalls, its value
/// the least miss found).
pub fn solve_output<P: Outputs<N, K>, const N: usize, const K: usize>(
    plant: &P,
    goal: &SVector<f64, K>,
    guess: &SVector<f64, N>,
    free: &[bool; N],
) -> Result<SVector<f64, N>, FlopError> {
    let (state, miss) = nearest_state(plant, goal, guess, free)?;
    if miss > tolerance(goal) {
        return Err(FlopError::SettingOutOfRange {
            what: "the least distance of the outputs from their goal",
            value: miss,
            allowed: "the goal must be within the outputs' reach",
        });
    }
    Ok(state)
}

/// The miss at which [`solve_output`] stops.
fn tolerance<const K: usize>(goal: &SVector<f64, K>) -> f64 {
    1e-10 * (1.0 + goal.amax())
}

/// [`solve_output`]'s iteration: the best state found and its miss, whether or not it
/// reached the tolerance (a reference sampled while running uses the best it has).
pub(crate) fn nearest_state<P: Outputs<N, K>, const N: usize, const K: usize>(
    plant: &P,
    goal: &SVector<f64, K>,
    guess: &SVector<f64, N>,
    free: &[bool; N],
) -> Result<(SVector<f64, N>, f64), FlopError> {
    if !(crate::linalg::all_finite(goal) && crate::linalg::all_finite(guess)) {
        return Err(FlopError::NonFiniteSetting {
            what: "the output goal or the state it is solved from",
        });
    }
    // Iterate past the tolerance to a thousandth of it (a step or two more of the
    // quadratic convergence), so that the state is the goal's to rounding and a target
    // solved here is the closed form's where a plant has one.
    let polished = tolerance(goal) * 1e-3;
    let mut x = *guess;
    let mut residual = goal - checked_output(plant, &x)?;
    let mut miss = length(&residual);
    let mut damping = 1e-3;
    for _ in 0..OUTPUT_SOLVE_ITERATIONS {
        if miss <= polished {
            break;
        }
        let mut jacobian = plant.output_jacobian(&x);
        if !crate::linalg::all_finite(&jacobian) {
            return Err(FlopError::NonFiniteOutput);
        }
        for (k, &moves) in free.iter().enumerate() {
            if !moves {
                jacobian.column_mut(k).fill(0.0);
            }
        }
        // Levenberg–Marquardt: (JᵀJ + μI) δ = Jᵀr, μ raised until the miss falls and
        // lowered after a step that made it fall, so that near a singular pose (an arm
        // stretched or folded) the step shortens instead of leaping to the other
        // branch. A column that does not move gives δ = 0 there.
        let normal = jacobian.transpose() * jacobian;
        let gradient = jacobian.transpose() * residual;
        let size = normal.diagonal().amax();
        if size == 0.0 || !size.is_finite() {
            break;
        }
        let mut improved = false;
        for _ in 0..40 {
            let damped = normal + SMatrix::<f64, N, N>::identity() * (damping * size);
            let Some(step) = crate::linalg::cholesky_solve(&damped, &gradient) else {
                damping *= 4.0;
                continue;
            };
            let trial = x + step;
            let trial_residual = goal - checked_output(plant, &trial)?;
            let trial_miss = length(&trial_residual);
            if trial_miss < miss {
                (x, residual, miss) = (trial, trial_residual, trial_miss);
                damping = (damping / 4.0).max(1e-15);
                improved = true;
                break;
            }
            damping *= 4.0;
        }
        if !improved {
            break;
        }
    }
    Ok((x, miss))
}

/// |v|₂ without overflow: scaled by its largest entry (a goal of 1e300 m is out of
/// reach by a finite distance, not by an infinite one).
fn length<const K: usize>(v: &SVector<f64, K>) -> f64 {
    let scale = v.amax();
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    scale * (v / scale).norm()
}

/// c(x), or `NonFiniteOutput`.
fn checked_output<P: Outputs<N, K>, const N: usize, const K: usize>(
    plant: &P,
    x: &SVector<f64, N>,
) -> Result<SVector<f64, K>, FlopError> {
    let y = plant.output(x);
    if crate::linalg::all_finite(&y) {
        Ok(y)
    } else {
        Err(FlopError::NonFiniteOutput)
    }
}
