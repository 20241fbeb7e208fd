//! The attitudes the descent's phases ask for, as geometry: the shortest rotation to a
//! direction, the nose along a direction, a nose leaned from against the air, a unit
//! vector.

use flop_runtime::SVector;

use super::landing::hamilton;
use super::N;
use super::S;
use crate::rigid_bodies::rigid_body;

/// The unit quaternion of the shortest rotation taking the unit vector `a` to `b`.
pub(super) fn shortest_arc(a: [f64; 3], b: [f64; 3]) -> [f64; 4] {
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let axis = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let q = [1.0 + dot, axis[0], axis[1], axis[2]];
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm < 1e-9 {
        // Opposite: half a turn about any axis across `a`.
        let across = if a[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let c = [
            a[1] * across[2] - a[2] * across[1],
            a[2] * across[0] - a[0] * across[2],
            a[0] * across[1] - a[1] * across[0],
        ];
        let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        return [0.0, c[0] / n, c[1] / n, c[2] / n];
    }
    q.map(|v| v / norm)
}

/// The attitude with the nose along the unit vector `nose` (north, east, down), reached
/// from the present attitude by the shortest rotation, so that the roll is kept.
pub(super) fn pointing(x: &SVector<f64, N>, nose: [f64; 3]) -> [f64; 4] {
    let q = [x[S.q0], x[S.q1], x[S.q2], x[S.q3]];
    let (bx, by, bz) = rigid_body::to_world(q[0], q[1], q[2], q[3], 1.0, 0.0, 0.0);
    hamilton(shortest_arc([bx, by, bz], nose), q)
}

/// The unit vector along `v`, or `None` below 1e-9 of length.
pub(super) fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n > 1e-9).then(|| v.map(|c| c / n))
}

/// The nose along `against` (a unit vector against the air) leaned towards the horizontal
/// unit vector `e` by `lean` (rad, as the tangent's angle on the horizontal).
pub(super) fn leaned(against: [f64; 3], e: (f64, f64), lean: f64) -> Option<[f64; 3]> {
    let t = lean.tan();
    unit([against[0] + t * e.0, against[1] + t * e.1, against[2]])
}
