//! Eq 151 for the micro-robot: the rank of the Kalman matrix of the plant linearised at
//! a state and a force, in the thesis's Euler-angle formulation (12 states) and in the
//! plant's own quaternion formulation (13).
//!
//! The Euler-angle pair is the quaternion plant's, changed in coordinates:
//! x_q = T(x_e) maps position, roll, pitch, yaw, velocities and rates to the plant's
//! state, and A_e = T⁺ A_q T′, B_e = T⁺ B_q, with T′ the Jacobian of T and T⁺ its
//! pseudo-inverse. That is exact wherever the rates are zero: the quaternion's rate is
//! then zero, so the derivative of T⁺ multiplies nothing, and A_q maps T′'s columns
//! into the tangent space of the unit sphere, where T⁺ inverts T′.

use flop_runtime::controllability::{controllability, Controllability};
use flop_runtime::{FlopError, Plant, SMatrix, SVector};

use super::{quaternion, MicroRobot, M, N};

/// The Euler-angle formulation's state: position, roll, pitch, yaw, body velocities,
/// body rates.
pub const EULER_STATES: usize = 12;

/// A linearised pair (A, B).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearised<const K: usize> {
    /// ∂f/∂x with the input term's derivative, ∂(h(x) ū)/∂x.
    pub a: SMatrix<f64, K, K>,
    /// h(x̄).
    pub b: SMatrix<f64, K, M>,
}

/// The plant linearised at the state `x` and the force `u` (eq 149-150): A = Φ + ∂(h ū)/∂x.
pub fn quaternion_pair(
    plant: &MicroRobot,
    x: &SVector<f64, N>,
    u: &SVector<f64, M>,
) -> Linearised<N> {
    Linearised {
        a: plant.drift_jacobian(x) + plant.input_jacobian(x, u),
        b: plant.input_matrix(x),
    }
}

/// The plant's state at an Euler-angle state.
pub fn quaternion_state(e: &SVector<f64, EULER_STATES>) -> SVector<f64, N> {
    let q = quaternion(e[3], e[4], e[5]);
    SVector::from_fn(|i, _| match i {
        0..=2 => e[i],
        3..=6 => q[i - 3],
        _ => e[i - 1],
    })
}

/// ∂q/∂(roll, pitch, yaw) of [`quaternion`], column by column.
fn quaternion_partials(roll: f64, pitch: f64, yaw: f64) -> [[f64; 4]; 3] {
    // Each angle enters through its half-angle's sine and cosine: differentiating
    // swaps them, (s, c) → (c, −s)/2, in that angle's factors alone.
    let half = |a: f64, d: bool| {
        let (s, c) = (0.5 * a).sin_cos();
        if d {
            (0.5 * c, -0.5 * s)
        } else {
            (s, c)
        }
    };
    let column = |k: usize| {
        let (sr, cr) = half(roll, k == 0);
        let (sp, cp) = half(pitch, k == 1);
        let (sy, cy) = half(yaw, k == 2);
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    };
    [column(0), column(1), column(2)]
}

/// The pair in the Euler-angle formulation at the Euler-angle state `e` (whose rates
/// must be zero, where the change of coordinates is exact) and the force `u`.
/// `SettingOutOfRange` for non-zero rates or a pitch of ±90° (where the Euler angles
/// are singular), with the largest rate or the pitch.
pub fn euler_pair(
    plant: &MicroRobot,
    e: &SVector<f64, EULER_STATES>,
    u: &SVector<f64, M>,
) -> Result<Linearised<EULER_STATES>, FlopError> {
    let rate = e.fixed_rows::<3>(9).amax();
    if rate != 0.0 {
        return Err(FlopError::SettingOutOfRange {
            what: "the largest angular rate of the Euler-angle linearisation point",
            value: rate,
            allowed: "the rates must be zero, where the change of coordinates is exact",
        });
    }
    if !(e[4].cos().abs() >= 1e-6) {
        return Err(FlopError::SettingOutOfRange {
            what: "the pitch of the Euler-angle linearisation point",
            value: e[4],
            allowed: "it must be off ±90°, where the Euler angles are singular",
        });
    }
    let partials = quaternion_partials(e[3], e[4], e[5]);
    let t = SMatrix::<f64, N, EULER_STATES>::from_fn(|i, k| match (i, k) {
        (3..=6, 3..=5) => partials[k - 3][i - 3],
        (3..=6, _) | (_, 3..=5) => 0.0,
        _ => {
            let row = if i < 3 { i } else { i - 1 };
            if row == k {
                1.0
            } else {
                0.0
            }
        }
    });
    let t_plus = (t.transpose() * t)
        .try_inverse()
        .map(|inverse| inverse * t.transpose())
        .ok_or(FlopError::NonFiniteSetting {
            what: "the Euler-angle linearisation point (a singular change of coordinates)",
        })?;
    let pair = quaternion_pair(plant, &quaternion_state(e), u);
    Ok(Linearised {
        a: t_plus * pair.a * t,
        b: t_plus * pair.b,
    })
}

/// Eq 151 of a pair, with `rel_tol` as the rank's relative tolerance.
pub fn rank<const K: usize>(
    pair: &Linearised<K>,
    rel_tol: f64,
) -> Result<Controllability, FlopError> {
    controllability(&pair.a, &pair.b, rel_tol)
}
