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
    if crate::linalg::is_diagonal(m) {
        return Ok(());
    }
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
    checked_cost(cost, None).map(|_| ())
}

/// A cost already checked, and its R⁻¹: [`checked_cost`] does not check again the
/// weights a new cost shares with it.
pub(crate) struct Known<'a, const N: usize, const M: usize> {
    /// The cost.
    pub cost: &'a CostSpec<N, M>,
    /// Its R⁻¹.
    pub r_inv: &'a SMatrix<f64, M, M>,
}

/// [`check_cost`], returning R⁻¹; the weights (Q, S, R) equal to `known`'s are not
/// checked again (a change of Δτ or of the target alone checks only those), and R⁻¹ is
/// then `known`'s. The errors come in [`check_cost`]'s order.
pub(crate) fn checked_cost<const N: usize, const M: usize>(
    cost: &CostSpec<N, M>,
    known: Option<Known<'_, N, M>>,
) -> Result<SMatrix<f64, M, M>, FlopError> {
    let same_q = known.as_ref().is_some_and(|k| k.cost.q == cost.q);
    let same_s = known.as_ref().is_some_and(|k| k.cost.s == cost.s);
    let same_r = known.as_ref().is_some_and(|k| k.cost.r == cost.r);
    let finite = |ok: bool, what| {
        if ok {
            Ok(())
        } else {
            Err(FlopError::NonFiniteSetting { what })
        }
    };
    finite(cost.target.iter().all(|v| v.is_finite()), "the target")?;
    finite(same_q || cost.q.iter().all(|v| v.is_finite()), "Q")?;
    finite(same_s || cost.s.iter().all(|v| v.is_finite()), "S")?;
    finite(same_r || cost.r.iter().all(|v| v.is_finite()), "R")?;
    if !(cost.dtau.is_finite() && cost.dtau > 0.0 && (1.0 / cost.dtau).is_finite()) {
        return Err(FlopError::InvalidDtau(cost.dtau));
    }
    if !same_q {
        check_semidefinite(&cost.q, "Q")?;
    }
    if !same_s {
        check_semidefinite(&cost.s, "S")?;
    }
    if let (true, Some(k)) = (same_r, known) {
        return Ok(*k.r_inv);
    }
    check_symmetric(&cost.r, "R")?;
    crate::linalg::spd_inverse(&cost.r).ok_or(FlopError::NotPositiveDefinite)
}
