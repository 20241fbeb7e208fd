//! Checks of cost settings shared by the controllers.

#[allow(unused_imports)]
use crate::math::Real as _;
use nalgebra::SMatrix;

use crate::error::FlopError;
use crate::plant::CostSpec;

/// Checks a scalar setting: `NonFiniteSetting` for NaN or an infinity, and
/// `SettingOutOfRange` (naming the value and `allowed`) for a finite value that `ok`
/// refuses, so that a message never calls a finite number "non-finite".
pub(crate) fn check_scalar(
    value: f64,
    what: &'static str,
    allowed: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), FlopError> {
    if !value.is_finite() {
        return Err(FlopError::NonFiniteSetting { what });
    }
    if !ok(value) {
        return Err(FlopError::SettingOutOfRange {
            what,
            value,
            allowed,
        });
    }
    Ok(())
}

/// Relative tolerance of the symmetry and semi-definiteness checks: entries may differ
/// by rounding in the last few bits of the largest entry.
const RELATIVE_TOLERANCE: f64 = 1e-12;

fn scale<const K: usize>(m: &SMatrix<f64, K, K>) -> f64 {
    m.iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE)
}

fn check_symmetric<const K: usize>(
    m: &SMatrix<f64, K, K>,
    matrix: &'static str,
) -> Result<(), FlopError> {
    let asymmetry = (m - m.transpose())
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    if asymmetry > RELATIVE_TOLERANCE * scale(m) {
        return Err(FlopError::NotSymmetric { matrix, asymmetry });
    }
    Ok(())
}

pub(crate) fn check_semidefinite<const K: usize>(
    m: &SMatrix<f64, K, K>,
    matrix: &'static str,
) -> Result<(), FlopError> {
    check_symmetric(m, matrix)?;
    let min_eigenvalue = crate::linalg::min_symmetric_eigenvalue(m);
    if min_eigenvalue < -RELATIVE_TOLERANCE * scale(m) {
        return Err(FlopError::NotPositiveSemiDefinite {
            matrix,
            min_eigenvalue,
        });
    }
    Ok(())
}

/// Checks that a cost is usable: finite entries, Δτ > 0, Q and S symmetric positive
/// semi-definite, R symmetric positive definite.
pub fn check_cost<const N: usize, const M: usize>(cost: &CostSpec<N, M>) -> Result<(), FlopError> {
    let finite = |ok: bool, what| {
        if ok {
            Ok(())
        } else {
            Err(FlopError::NonFiniteSetting { what })
        }
    };
    finite(cost.target.iter().all(|v| v.is_finite()), "the target")?;
    finite(cost.q.iter().all(|v| v.is_finite()), "Q")?;
    finite(cost.s.iter().all(|v| v.is_finite()), "S")?;
    finite(cost.r.iter().all(|v| v.is_finite()), "R")?;
    if !(cost.dtau.is_finite() && cost.dtau > 0.0 && (1.0 / cost.dtau).is_finite()) {
        return Err(FlopError::InvalidDtau(cost.dtau));
    }
    check_semidefinite(&cost.q, "Q")?;
    check_semidefinite(&cost.s, "S")?;
    check_symmetric(&cost.r, "R")?;
    if crate::linalg::spd_inverse(&cost.r).is_none() {
        return Err(FlopError::NotPositiveDefinite);
    }
    Ok(())
}
