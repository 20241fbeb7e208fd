//! Choosing G: eq 45, the min-norm g0 of eq 65-66, the eigenvalue iteration of eq 71 and
//! the a-posteriori error of eq 52.

use flop_runtime::tuning::{
    closure_mismatch, eigen_iteration, min_norm_g0, relative_error, scalar_g0,
};
use flop_runtime::{FlopError, SMatrix, SVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn one(v: f64) -> SMatrix<f64, 1, 1> {
    SMatrix::from([[v]])
}

#[test]
fn min_norm_g0_is_eq_45_in_one_dimension() {
    for (a, b, q, r) in [
        (1.181568, 1.0, 1.0, 0.1),
        (-2.0, 0.5, 3.0, 0.1),
        (0.3, -2.0, 10.0, 2.0),
    ] {
        let found = min_norm_g0(
            &one(a),
            &SMatrix::<f64, 1, 1>::from([[b]]),
            &one(q),
            &one(r),
        )
        .unwrap();
        let exact = scalar_g0(a, b, q, r);
        assert!(
            (found.g0 - exact).abs() <= 1e-8 * exact.abs(),
            "a={a}: {} vs {exact}",
            found.g0
        );
        assert!(found.mismatch <= 1e-7 * exact.abs());
        assert!((found.dtau + 1.0 / found.g0).abs() < 1e-15);
    }
}

#[test]
fn min_norm_g0_is_a_minimum_in_n_dimensions() {
    let mut rng = StdRng::seed_from_u64(2);
    for _ in 0..20 {
        let phi = SMatrix::<f64, 4, 4>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let b = SMatrix::<f64, 4, 2>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let q =
            SMatrix::<f64, 4, 4>::from_diagonal(&SVector::from_fn(|_, _| rng.gen_range(0.5..5.0)));
        let r =
            SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from_fn(|_, _| rng.gen_range(0.1..2.0)));
        let found = min_norm_g0(&phi, &b, &q, &r).unwrap();
        let norm = |g: f64| {
            closure_mismatch(&(SMatrix::identity() * g), &phi, &b, &q, &r)
                .map_or(f64::INFINITY, |e| e.norm())
        };
        assert!((norm(found.g0) - found.mismatch).abs() < 1e-12 * found.mismatch.max(1.0));
        for factor in [0.999, 1.001, 0.9, 1.1, 0.5, 2.0] {
            assert!(
                found.mismatch <= norm(found.g0 * factor) * (1.0 + 1e-12),
                "not a minimum at factor {factor}"
            );
        }
    }
}

#[test]
fn eigen_iteration_converges_for_a_stable_scalar_plant() {
    // g ← a + b²q/(r (g + a)) contracts near g0 when a < 0.
    let (a, b, q, r) = (-2.0, 0.5, 3.0, 0.1);
    let it = eigen_iteration(
        &one(a),
        &SMatrix::<f64, 1, 1>::from([[b]]),
        &one(q),
        &one(r),
        -1.0,
        200,
        1e-13,
    )
    .unwrap();
    assert!(
        (it.g[0] - scalar_g0(a, b, q, r)).abs() < 1e-10,
        "{} vs {}",
        it.g[0],
        scalar_g0(a, b, q, r)
    );
}

#[test]
fn eigen_iteration_reports_divergence() {
    // For a > 0 the fixed point g0 = −s repels: |dA/dg| = (s + a)/(s − a) > 1 there, and
    // the iteration goes to the other root +s, which has no Δτ > 0. The §2.5 plant
    // linearised at its target is such a case.
    let (a, b, q, r) = (1.181568, 1.0, 1.0, 0.1);
    let e = eigen_iteration(
        &one(a),
        &SMatrix::<f64, 1, 1>::from([[b]]),
        &one(q),
        &one(r),
        -1.0,
        500,
        1e-13,
    )
    .unwrap_err();
    assert!(matches!(e, FlopError::NotConverged { .. }), "{e:?}");
}

#[test]
fn eigen_iteration_on_decoupled_modes_finds_each_modes_g0() {
    let phi = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([-1.0, -2.0, -0.5]));
    let b = SMatrix::<f64, 3, 3>::identity();
    let q = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([1.0, 4.0, 2.0]));
    let r = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([1.0, 0.5, 2.0]));
    let it = eigen_iteration(&phi, &b, &q, &r, -1.0, 500, 1e-13).unwrap();
    let expected = [
        scalar_g0(-1.0, 1.0, 1.0, 1.0),
        scalar_g0(-2.0, 1.0, 4.0, 0.5),
        scalar_g0(-0.5, 1.0, 2.0, 2.0),
    ];
    for k in 0..3 {
        assert!(
            (it.g[k] - expected[k]).abs() < 1e-9,
            "{} vs {expected:?}",
            it.g
        );
    }
    // And the G it finds zeroes the mismatch (the modes decouple).
    let e = closure_mismatch(&SMatrix::from_diagonal(&it.g), &phi, &b, &q, &r).unwrap();
    assert!(e.amax() < 1e-9, "{e}");
}

#[test]
fn relative_error_of_eq_52() {
    assert_eq!(relative_error(-2.0, 1, 5.0, 10.0), 1.0);
    // The §2.5 run with g0: ½ g0² T / J(T).
    let g0 = models::scalar::g0();
    let traj = models::scalar::run_flop(-1.0 / g0).unwrap();
    let e = relative_error(g0, 1, models::scalar::HORIZON, traj.final_cost());
    println!("e_relative of the §2.5 run with g0 = {g0}: {e}");
    assert!((e - 0.5 * g0 * g0 * 5.0 / traj.final_cost()).abs() < 1e-12);
}
