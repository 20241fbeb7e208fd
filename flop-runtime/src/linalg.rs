//! Small dense linear algebra on fixed-size matrices, on the stack.
//!
//! nalgebra's decompositions on `SMatrix<f64, N, N>` require `typenum` bounds
//! (`Const<N>: ToTypenum`, `DimMin`, `DimSub`) that cannot be named in code generic over
//! `const N: usize` without leaking them into every user's signature. So the solves the
//! controllers need are written here, on the stack, which also lets them run without
//! `std` or an allocator:
//! - the hot-path solve (Gaussian elimination with partial pivoting, unrolled by the
//!   compiler for each N) and Cholesky;
//! - the set-up work, done when a controller is built or changed: the inverse of R,
//!   the eigenvalues that check Q ⪰ 0 (cyclic Jacobi), and the minimum-norm least
//!   squares of u_T = −B⁺(φ(x_T) + C) by a one-sided Jacobi SVD, so that a controller
//!   can re-target while it runs without allocating;
//! - the matrix exponential of the state estimator's transition (nalgebra's `exp`
//!   needs `DimMin`, one of those bounds), by scaling and squaring of a Taylor series.
//!
//! The tests check them against nalgebra's dynamically sized decompositions.

#[allow(unused_imports)]
use crate::math::Real as _;
use nalgebra::{SMatrix, SVector};

/// Whether every entry of `m` for which `counts(index)` holds is finite, without a
/// branch per entry: the entries' tests are and-ed with `&`, not `&&`, so there is no
/// early exit, and the compiler is free to test them side by side. The control step's
/// checks use it in place of `iter().all(is_finite)`, whose early exits cost a compare
/// and a branch per entry.
#[inline]
pub fn all_finite_where<const R: usize, const C: usize>(
    m: &SMatrix<f64, R, C>,
    counts: impl Fn(usize) -> bool,
) -> bool {
    m.iter()
        .enumerate()
        .fold(true, |ok, (k, v)| ok & (!counts(k) | v.is_finite()))
}

/// Whether every entry of `m` is finite: [`all_finite_where`] over all of them.
#[inline]
pub fn all_finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    all_finite_where(m, |_| true)
}

/// The largest |v| over `values` (0 for none), by one plain compare per entry (on
/// x86-64 one `maxsd`, where `f64::max` adds five instructions per call to order NaN).
/// A NaN after the first entry is passed over, as a fold of `f64::max` would; a NaN
/// first entry gives NaN, so that a pivot test against the result fails. The planned
/// eliminations of `plant!` size their terms with it.
#[inline(always)]
pub fn largest_magnitude<const K: usize>(values: [f64; K]) -> f64 {
    pick_magnitude(values, 0.0, |m, acc| m > acc)
}

/// The smallest |v| over `values` (+inf for none), by one plain compare per entry,
/// with NaN treated as in [`largest_magnitude`]: the planned eliminations' smallest
/// pivot.
#[inline(always)]
pub fn smallest_magnitude<const K: usize>(values: [f64; K]) -> f64 {
    pick_magnitude(values, f64::INFINITY, |m, acc| m < acc)
}

/// The |v| of `values` that `prefer(|v|, best so far)` keeps, by a plain compare per
/// entry from the first (`empty` for none): [`largest_magnitude`] and
/// [`smallest_magnitude`].
#[inline(always)]
fn pick_magnitude<const K: usize>(
    values: [f64; K],
    empty: f64,
    prefer: impl Fn(f64, f64) -> bool,
) -> f64 {
    match values.split_first() {
        None => empty,
        Some((first, rest)) => rest.iter().fold(first.abs(), |acc, v| {
            let m = v.abs();
            if prefer(m, acc) {
                m
            } else {
                acc
            }
        }),
    }
}

/// Solves `a · y = b` by Gaussian elimination with partial pivoting. Returns the solution
/// and the smallest |pivot| (0 when `a` is exactly singular): compared with the size of
/// the entries, a cheap indicator of near-singularity.
pub fn solve<const N: usize>(
    mut a: SMatrix<f64, N, N>,
    mut b: SVector<f64, N>,
) -> (SVector<f64, N>, f64) {
    let mut lo = f64::INFINITY;
    for k in 0..N {
        // Pivot: the largest |a_ik| at or below the diagonal.
        let mut p = k;
        for i in k + 1..N {
            if a[(i, k)].abs() > a[(p, k)].abs() {
                p = i;
            }
        }
        if p != k {
            a.swap_rows(k, p);
            b.swap_rows(k, p);
        }
        let pivot = a[(k, k)];
        lo = lo.min(pivot.abs());
        if pivot == 0.0 || !pivot.is_finite() {
            return (SVector::repeat(f64::NAN), 0.0);
        }
        for i in k + 1..N {
            let factor = a[(i, k)] / pivot;
            if factor != 0.0 {
                for j in k + 1..N {
                    a[(i, j)] -= factor * a[(k, j)];
                }
                b[i] -= factor * b[k];
            }
        }
    }
    for k in (0..N).rev() {
        let mut s = b[k];
        for j in k + 1..N {
            s -= a[(k, j)] * b[j];
        }
        b[k] = s / a[(k, k)];
    }
    (b, lo)
}

/// The lower Cholesky factor L of a symmetric positive definite `a` (a = L Lᵀ), on the
/// stack; `None` if `a` is not (numerically) positive definite.
pub fn cholesky_factor<const N: usize>(a: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    let mut l = SMatrix::<f64, N, N>::zeros();
    for i in 0..N {
        for j in 0..=i {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            if i == j {
                if !(s > 0.0) {
                    return None;
                }
                l[(i, i)] = s.sqrt();
            } else {
                l[(i, j)] = s / l[(j, j)];
            }
        }
    }
    Some(l)
}

/// Solves `a · y = b` for symmetric positive definite `a` by a Cholesky factorisation on
/// the stack; `None` if `a` is not (numerically) positive definite.
pub fn cholesky_solve<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let l = cholesky_factor(a)?;
    let mut y = *b;
    for i in 0..N {
        for k in 0..i {
            y[i] -= l[(i, k)] * y[k];
        }
        y[i] /= l[(i, i)];
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            y[i] -= l[(k, i)] * y[k];
        }
        y[i] /= l[(i, i)];
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// The inverse of a symmetric positive definite matrix, by Cholesky on the stack (one
/// solve per unit vector); `None` if it is not positive definite. A diagonal matrix (as
/// the DSL's `diag(..)` makes) takes the same operations entry by entry, (1/√d)/√d, so
/// its inverse is the one the factorisation gives, to the bit, in O(K²) instead of
/// O(K⁴).
pub fn spd_inverse<const K: usize>(m: &SMatrix<f64, K, K>) -> Option<SMatrix<f64, K, K>> {
    if is_diagonal(m) {
        let mut inverse = SMatrix::<f64, K, K>::zeros();
        for i in 0..K {
            let d = m[(i, i)];
            if !(d > 0.0) {
                return None;
            }
            let root = d.sqrt();
            let entry = (1.0 / root) / root;
            if !entry.is_finite() {
                return None;
            }
            inverse[(i, i)] = entry;
        }
        return Some(inverse);
    }
    let mut inverse = SMatrix::<f64, K, K>::zeros();
    for j in 0..K {
        let column = cholesky_solve(m, &SVector::<f64, K>::from_fn(|i, _| f64::from(i == j)))?;
        inverse.set_column(j, &column);
    }
    Some(inverse)
}

/// The eigenvalues of a symmetric matrix, by cyclic Jacobi rotations on the stack (in no
/// particular order). Written here rather than taken from nalgebra because nalgebra's
/// symmetric eigensolver needs `typenum` bounds that generic `const K` code cannot name
/// (see the module doc), and this one also runs without an allocator. Set-up work only:
/// at most 64 sweeps, each O(K³).
pub fn symmetric_eigenvalues<const K: usize>(m: &SMatrix<f64, K, K>) -> SVector<f64, K> {
    // Scaled to entries below 2, so that the sums of squares below cannot overflow
    // (entries past ~1e154 would make `size` infinite and stop the sweeps before the
    // first); the eigenvalues scale back exactly (a power of two). Each triangle is
    // scaled before the two are added, so that entries near f64::MAX do not overflow.
    let largest = m.amax();
    if !(largest > 0.0) || !largest.is_finite() {
        return m.diagonal();
    }
    let unit = power_of_two_at_least(largest);
    let half_scaled = m * (0.5 / unit);
    let mut a = half_scaled + half_scaled.transpose();
    let size: f64 = a.iter().map(|v| v * v).sum();
    for _ in 0..64 {
        let mut off = 0.0;
        for p in 0..K {
            for q in p + 1..K {
                off += a[(p, q)] * a[(p, q)];
            }
        }
        if !(off > 1e-32 * size) {
            break;
        }
        for p in 0..K {
            for q in p + 1..K {
                if a[(p, q)] == 0.0 {
                    continue;
                }
                // The rotation that zeroes a_pq (Golub & Van Loan, algorithm 8.5.2).
                let tau = (a[(q, q)] - a[(p, p)]) / (2.0 * a[(p, q)]);
                let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = t * c;
                for k in 0..K {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..K {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
            }
        }
    }
    a.diagonal() * unit
}

/// The largest power of two there is, 2¹⁰²³.
const LARGEST_POWER_OF_TWO: f64 = f64::from_bits(0x7FE0_0000_0000_0000);

/// The smallest power of two ≥ `v` (for finite v > 0), or 2¹⁰²³ for v above it (the
/// next, 2¹⁰²⁴, is not a finite f64): dividing by it is exact, and leaves `v` below 2.
/// At most 1,075 halvings or 1,023 doublings, so it ends for every finite v > 0.
fn power_of_two_at_least(v: f64) -> f64 {
    let mut p = 1.0f64;
    while p < v && p < LARGEST_POWER_OF_TWO {
        p *= 2.0;
    }
    while p / 2.0 >= v {
        p /= 2.0;
    }
    p
}

/// Whether every entry off the diagonal is exactly zero.
pub fn is_diagonal<const K: usize>(m: &SMatrix<f64, K, K>) -> bool {
    (0..K).all(|j| (0..K).all(|i| i == j || m[(i, j)] == 0.0))
}

/// The smallest eigenvalue of a symmetric matrix ([`symmetric_eigenvalues`]); of a
/// diagonal one, its smallest diagonal entry (what the rotations, which have nothing to
/// rotate, would return).
pub fn min_symmetric_eigenvalue<const K: usize>(m: &SMatrix<f64, K, K>) -> f64 {
    if is_diagonal(m) {
        return m.diagonal().iter().fold(f64::INFINITY, |a, &v| a.min(v));
    }
    symmetric_eigenvalues(m)
        .iter()
        .fold(f64::INFINITY, |a, &v| a.min(v))
}

/// The minimum-norm least-squares solution u = B⁺ rhs of `b · u ≈ rhs`, on the stack,
/// by a one-sided Jacobi SVD (Hestenes): singular values at or below
/// `rel_tol · σ_max` count as zero, so a rank-deficient B gets the minimum-norm
/// solution. `None` when an entry of `b` or `rhs` is not finite.
///
/// Written here rather than taken from nalgebra for the reason of the module doc (its
/// SVD on `SMatrix` needs `typenum` bounds); it also allocates nothing, so the
/// controllers can re-target while they run, with or without `std`. The matrix is
/// scaled by its largest entry first, so no product overflows.
pub fn min_norm_solve<const R: usize, const C: usize>(
    b: &SMatrix<f64, R, C>,
    rhs: &SVector<f64, R>,
    rel_tol: f64,
) -> Option<SVector<f64, C>> {
    if !(all_finite(b) && all_finite(rhs)) {
        return None;
    }
    let scale = b.amax();
    if scale == 0.0 {
        return Some(SVector::zeros());
    }
    let mut a = b / scale;
    let mut v = SMatrix::<f64, C, C>::identity();
    // Each sweep rotates every pair of columns of A (and of V) to orthogonality; the
    // method converges quadratically, in a handful of sweeps for these sizes.
    for _ in 0..64 {
        let mut rotated = false;
        for p in 0..C {
            for q in p + 1..C {
                let alpha = a.column(p).norm_squared();
                let beta = a.column(q).norm_squared();
                let gamma = a.column(p).dot(&a.column(q));
                if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                // The rotation that makes columns p and q orthogonal: t, the smaller root
                // of t² + 2ζt − 1 = 0 (Golub & Van Loan, §8.6.3).
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for k in 0..R {
                    let (ap, aq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * ap - s * aq;
                    a[(k, q)] = s * ap + c * aq;
                }
                for k in 0..C {
                    let (vp, vq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vp - s * vq;
                    v[(k, q)] = s * vp + c * vq;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    // A V = U Σ: column j of A is σ_j u_j, so (u_jᵀ rhs)/σ_j = (a_jᵀ rhs)/σ_j².
    let sigma_max = (0..C).fold(0.0f64, |m, j| m.max(a.column(j).norm()));
    let mut u = SVector::<f64, C>::zeros();
    for j in 0..C {
        let sigma = a.column(j).norm();
        if sigma > rel_tol * sigma_max {
            u += v.column(j) * (a.column(j).dot(rhs) / (sigma * sigma));
        }
    }
    let u = u / scale;
    all_finite(&u).then_some(u)
}

/// e^A by scaling and squaring: A/2^s with ‖A/2^s‖₁ ≤ 1/2, its Taylor series summed
/// until a term no longer changes the sum (at most 30 terms; 18 reach 1e-21 at the
/// bound), then squared s times. `None` for a non-finite A or result (an A whose
/// exponential overflows). The relative error is a few units of rounding times s and
/// the conditioning of e^A; tested against nalgebra's Padé exponential on dynamically
/// sized matrices.
pub fn expm<const N: usize>(a: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    if !all_finite(a) {
        return None;
    }
    let norm = (0..N)
        .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    // 2^-s ‖A‖₁ ≤ 1/2; a finite ‖A‖₁ below f64::MAX needs s ≤ 1025.
    let mut s = 0u32;
    let mut scaled_norm = norm;
    while scaled_norm > 0.5 && s < 1100 {
        scaled_norm *= 0.5;
        s += 1;
    }
    let b = a * 0.5f64.powi(s as i32);
    let mut sum = SMatrix::<f64, N, N>::identity();
    let mut term = SMatrix::<f64, N, N>::identity();
    for k in 1..=30 {
        term = term * b / f64::from(k);
        let before = sum;
        sum += term;
        if sum == before {
            break;
        }
    }
    for _ in 0..s {
        sum = sum * sum;
    }
    all_finite(&sum).then_some(sum)
}

// The oracles are nalgebra's dynamically sized decompositions: with `std` only.
#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    /// nalgebra's dynamically sized matrices, whose decompositions need no `typenum`
    /// bounds: the oracle of the solves written here.
    fn dynamic<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_fn(R, C, |i, j| m[(i, j)])
    }

    #[test]
    fn a_diagonal_inverse_and_eigenvalue_are_the_general_routes_to_the_bit() {
        let d = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([3.0, 0.1, 7e5]));
        let shortcut = spd_inverse(&d).unwrap();
        for j in 0..3 {
            let unit = SVector::<f64, 3>::from_fn(|i, _| f64::from(i == j));
            let column = cholesky_solve(&d, &unit).unwrap();
            assert_eq!(shortcut.column(j), column.column(0));
        }
        let mut negative = d;
        negative[(1, 1)] = -2.5;
        assert_eq!(min_symmetric_eigenvalue(&negative), -2.5);
        assert_eq!(
            symmetric_eigenvalues(&negative)
                .iter()
                .fold(f64::INFINITY, |a, &v| a.min(v)),
            -2.5
        );
        assert!(spd_inverse(&negative).is_none());
        let mut zero = d;
        zero[(0, 0)] = 0.0;
        assert!(spd_inverse(&zero).is_none());
        // A subnormal entry whose inverse overflows is refused, as the solve refuses it.
        let mut tiny = d;
        tiny[(2, 2)] = 1e-310;
        assert_eq!(
            spd_inverse(&tiny).is_none(),
            cholesky_solve(&tiny, &SVector::from([0.0, 0.0, 1.0])).is_none()
        );
        assert!(
            is_diagonal(&d) && !is_diagonal(&SMatrix::<f64, 2, 2>::from([[1.0, 0.1], [0.1, 1.0]]))
        );
    }

    #[test]
    fn the_exponential_matches_nalgebras_and_closed_forms() {
        // A rotation: exp([[0, −w], [w, 0]] t) is the rotation by w t.
        for wt in [0.0, 1e-8, 0.3, 2.0, 40.0] {
            let a = SMatrix::<f64, 2, 2>::new(0.0, -wt, wt, 0.0);
            let e = expm(&a).unwrap();
            let r = SMatrix::<f64, 2, 2>::new(wt.cos(), -wt.sin(), wt.sin(), wt.cos());
            assert!((e - r).amax() < 1e-13 * (1.0 + wt), "{wt}: {e}");
        }
        // Random matrices of several sizes and norms against nalgebra's Padé.
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for scale in [1e-6, 0.1, 1.0, 5.0] {
            let a = SMatrix::<f64, 5, 5>::from_fn(|_, _| next() * scale);
            let ours = expm(&a).unwrap();
            let theirs = dynamic(&a).exp();
            let err = (0..5)
                .flat_map(|i| (0..5).map(move |j| (i, j)))
                .map(|(i, j)| (ours[(i, j)] - theirs[(i, j)]).abs())
                .fold(0.0, f64::max);
            assert!(
                err < 1e-12 * theirs.amax().max(1.0),
                "scale {scale}: {err:e}"
            );
        }
        assert!(expm(&SMatrix::<f64, 2, 2>::new(f64::NAN, 0.0, 0.0, 0.0)).is_none());
        assert!(
            expm(&SMatrix::<f64, 1, 1>::new(800.0)).is_none(),
            "e^800 overflows"
        );
        assert_eq!(
            expm(&SMatrix::<f64, 3, 3>::zeros()),
            Some(SMatrix::identity())
        );
    }

    /// The Moore–Penrose pseudo-inverse by nalgebra's SVD.
    fn pseudo_inverse<const R: usize, const C: usize>(
        m: &SMatrix<f64, R, C>,
        rel_tol: f64,
    ) -> Option<SMatrix<f64, C, R>> {
        let svd = dynamic(m).svd(true, true);
        let max = svd.singular_values.iter().fold(0.0f64, |a, &v| a.max(v));
        let p = svd
            .pseudo_inverse(rel_tol * max.max(f64::MIN_POSITIVE))
            .ok()?;
        Some(SMatrix::from_fn(|i, j| p[(i, j)]))
    }

    #[test]
    fn magnitudes_agree_with_folds_of_max_and_min_and_fail_pivot_tests_on_a_first_nan() {
        let values = [-3.0, 0.5, -0.0, 7.25, -7.5, 1e-300];
        assert_eq!(largest_magnitude(values), 7.5);
        assert_eq!(smallest_magnitude(values), 0.0);
        assert_eq!(smallest_magnitude([-2.0, 4.0, -1.5]), 1.5);
        assert_eq!(largest_magnitude([f64::NEG_INFINITY, 1.0]), f64::INFINITY);
        assert_eq!(largest_magnitude::<0>([]), 0.0);
        assert_eq!(smallest_magnitude::<0>([]), f64::INFINITY);
        // A later NaN is passed over, as f64::max and f64::min pass it over.
        let later = [2.0, f64::NAN, -5.0];
        assert_eq!(largest_magnitude(later), 5.0);
        assert_eq!(smallest_magnitude(later), 2.0);
        // A NaN first entry gives NaN: a pivot test `smallest > ratio * scale` fails.
        let first = [f64::NAN, 2.0, -5.0];
        assert!(largest_magnitude(first).is_nan());
        assert!(smallest_magnitude(first).is_nan());
        let nan_pivot_trusted = smallest_magnitude(first) > 1e-6 * largest_magnitude(later);
        let nan_scale_trusted = smallest_magnitude(later) > 1e-6 * largest_magnitude(first);
        assert!(!nan_pivot_trusted && !nan_scale_trusted);
    }

    #[test]
    fn all_finite_tells_every_non_finite_value_and_only_those() {
        let ok = SVector::from([0.0, -0.0, 1e308, -1e308, f64::MIN_POSITIVE, 5e-324]);
        assert!(
            all_finite(&ok),
            "huge, tiny and signed-zero entries are finite"
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..6 {
                let mut v = ok;
                v[k] = bad;
                assert!(!all_finite(&v), "{bad} at {k}");
                // Not counted: ignored; counted: seen.
                assert!(all_finite_where(&v, |i| i != k));
                assert!(!all_finite_where(&v, |i| i == k));
            }
        }
    }

    #[test]
    fn solve_matches_a_known_system() {
        let a = SMatrix::<f64, 3, 3>::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let y = SVector::<f64, 3>::new(1.0, -2.0, 0.5);
        let (sol, pivot) = solve(a, a * y);
        assert!((sol - y).amax() < 1e-14);
        assert!(pivot > 0.1);
    }

    #[test]
    fn solve_reports_singular_matrices() {
        let a = SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 4.0);
        let (_, pivot) = solve(a, SVector::<f64, 2>::new(1.0, 1.0));
        assert!(pivot < 1e-15);
    }

    #[test]
    fn cholesky_solves_and_rejects() {
        let a = SMatrix::<f64, 2, 2>::new(4.0, 1.0, 1.0, 3.0);
        let y = SVector::<f64, 2>::new(0.5, -1.0);
        let sol = cholesky_solve(&a, &(a * y)).unwrap();
        assert!((sol - y).amax() < 1e-15);
        assert!(cholesky_solve(&SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0), &y).is_none());
    }

    #[test]
    fn jacobi_eigenvalues_match_nalgebra() {
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..200 {
            let a = SMatrix::<f64, 6, 6>::from_fn(|_, _| next());
            let m = a + a.transpose();
            let mut ours: Vec<f64> = symmetric_eigenvalues(&m).iter().copied().collect();
            let mut theirs: Vec<f64> = dynamic(&m)
                .symmetric_eigenvalues()
                .iter()
                .copied()
                .collect();
            ours.sort_by(f64::total_cmp);
            theirs.sort_by(f64::total_cmp);
            for (o, t) in ours.iter().zip(&theirs) {
                assert!((o - t).abs() < 1e-12 * m.amax().max(1.0), "{o} against {t}");
            }
            let inv = spd_inverse(&(a * a.transpose() + SMatrix::identity())).unwrap();
            let check = inv * (a * a.transpose() + SMatrix::identity());
            assert!((check - SMatrix::<f64, 6, 6>::identity()).amax() < 1e-12);
        }
        // Semi-definite and indefinite cases.
        let psd = SMatrix::<f64, 2, 2>::new(1.0, 1.0, 1.0, 1.0);
        assert!(min_symmetric_eigenvalue(&psd).abs() < 1e-15);
        let indefinite = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 1.0, 0.0);
        assert!((min_symmetric_eigenvalue(&indefinite) + 1.0).abs() < 1e-15);
        assert!(spd_inverse(&indefinite).is_none());
    }

    #[test]
    fn the_minimum_norm_solve_matches_the_pseudo_inverse() {
        let mut seed = 99u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for trial in 0..300 {
            let mut b = SMatrix::<f64, 5, 3>::from_fn(|_, _| next());
            let deficient = trial % 3 == 1;
            // Rank 2: the third column is a combination of the others, so B n = 0.
            let null = SVector::<f64, 3>::new(0.7, -1.3, -1.0);
            if deficient {
                let c = b.column(0) * 0.7 - b.column(1) * 1.3;
                b.set_column(2, &c);
            }
            // No overflow at 1e200: the solve scales (the checks are made unscaled).
            let size = if trial % 3 == 2 { 1e200 } else { 1.0 };
            let rhs = SVector::<f64, 5>::from_fn(|_, _| next());
            let ours = min_norm_solve(&(b * size), &rhs, 1e-12).unwrap() * size;
            // A least-squares solution: the normal equations Bᵀ(B u − rhs) = 0 hold.
            let normal = (b.transpose() * (b * ours - rhs)).amax();
            assert!(normal < 1e-13, "trial {trial}: normal equations {normal}");
            // The minimum-norm one: no component along B's null space.
            if deficient {
                let along = ours.dot(&null) / null.norm();
                assert!(
                    along.abs() < 1e-13,
                    "trial {trial}: {along} along the null space"
                );
            }
            // And nalgebra's pseudo-inverse agrees where B has full rank, to what its SVD
            // reaches (it meets the normal equations only to about 1e-9 on some of these;
            // at rank 2 its third singular value is left at rounding size, above the
            // tolerance, and its "solution" fails both checks above).
            if deficient {
                continue;
            }
            let theirs = pseudo_inverse(&b, 1e-12).unwrap() * rhs;
            assert!(
                (ours - theirs).amax() < 1e-6 * theirs.amax(),
                "trial {trial}: {ours} against {theirs}"
            );
        }
        // More inputs than states, a zero matrix, and non-finite data.
        let wide = SMatrix::<f64, 2, 3>::new(1.0, 0.0, 1.0, 0.0, 2.0, 0.0);
        let rhs = SVector::<f64, 2>::new(2.0, 4.0);
        let u = min_norm_solve(&wide, &rhs, 1e-12).unwrap();
        assert!(
            (wide * u - rhs).amax() < 1e-14 && (u - SVector::from([1.0, 2.0, 1.0])).amax() < 1e-14
        );
        assert_eq!(
            min_norm_solve(&SMatrix::<f64, 2, 2>::zeros(), &rhs, 1e-12),
            Some(SVector::zeros())
        );
        let mut bad = wide;
        bad[(0, 1)] = f64::NAN;
        assert!(min_norm_solve(&bad, &rhs, 1e-12).is_none());
        assert!(min_norm_solve(&wide, &SVector::from([f64::INFINITY, 0.0]), 1e-12).is_none());
    }

    #[test]
    fn eigenvalues_of_huge_matrices_tell_an_indefinite_one() {
        // Past ~1e154 the squares overflowed and the sweeps stopped at once, so the
        // diagonal (1e160, 1e160) passed for the eigenvalues of an indefinite matrix.
        let m = SMatrix::<f64, 2, 2>::new(1e160, 2e160, 2e160, 1e160);
        let ev = symmetric_eigenvalues(&m);
        let (lo, hi) = (ev.min(), ev.max());
        assert!(
            (lo + 1e160).abs() < 1e146 && (hi - 3e160).abs() < 1e146,
            "{ev}"
        );
        assert!(min_symmetric_eigenvalue(&m) < 0.0);
        assert_eq!(
            symmetric_eigenvalues(&SMatrix::<f64, 2, 2>::zeros()),
            SVector::<f64, 2>::zeros()
        );
    }

    #[test]
    fn eigenvalues_of_entries_up_to_the_largest_f64_end_and_are_right() {
        // From 2^1023 up the power of two above an entry is not finite: the search
        // doubled to infinity and halved it for ever (issue 37, item 1).
        assert_eq!(LARGEST_POWER_OF_TWO, 2f64.powi(1023));
        for v in [
            1e308,
            f64::MAX,
            LARGEST_POWER_OF_TWO,
            1.5 * LARGEST_POWER_OF_TWO,
        ] {
            assert_eq!(power_of_two_at_least(v), LARGEST_POWER_OF_TWO, "{v}");
        }
        for v in [f64::MIN_POSITIVE, 5e-324, 0.3, 1.0, 3.0, 1e300] {
            let p = power_of_two_at_least(v);
            assert!(p >= v && p / 2.0 < v, "{v}: {p}");
        }
        let diagonal = SMatrix::<f64, 2, 2>::new(f64::MAX, 0.0, 0.0, 1e308);
        let ev = symmetric_eigenvalues(&diagonal);
        assert_eq!((ev.max(), ev.min()), (f64::MAX, 1e308));
        // Indefinite at the top of the range: the eigenvalues ±1e308 of [[0, a], [a, 0]]
        // (the sum of the two triangles would overflow if they were added unscaled).
        let swap = SMatrix::<f64, 2, 2>::new(0.0, 1e308, 1e308, 0.0);
        let ev = symmetric_eigenvalues(&swap);
        assert!(
            (ev.max() - 1e308).abs() < 1e294 && (ev.min() + 1e308).abs() < 1e294,
            "{ev}"
        );
        assert!(min_symmetric_eigenvalue(&swap) < 0.0);
    }

    #[test]
    fn pseudo_inverse_of_a_column() {
        let b = SMatrix::<f64, 3, 1>::new(1.0, 2.0, 2.0);
        let p = pseudo_inverse(&b, 1e-12).unwrap();
        assert!(((p * b)[(0, 0)] - 1.0).abs() < 1e-14);
    }
}
