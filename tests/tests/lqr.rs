//! The Riccati solver, LQR on generated plants, controllability, and the G that makes
//! FLOP exactly LQR (thesis eq 78, corrected).

use flop_runtime::controllability::controllability_rank;
use flop_runtime::lqr::lqr;
use flop_runtime::lqr::{linearise, lqr_matched_g};
use flop_runtime::{lqr_design, CostSpec, FlopController, FlopError, Plant, SMatrix, SVector};
use models::cartpole::CartPole;

use crate::common;
use common::linear::LinearPlant;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn random<const R: usize, const C: usize>(rng: &mut StdRng) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|_, _| rng.gen_range(-1.0..1.0))
}

fn random_spd<const K: usize>(rng: &mut StdRng, floor: f64) -> SMatrix<f64, K, K> {
    let l: SMatrix<f64, K, K> = random(rng);
    l * l.transpose() + SMatrix::identity() * floor
}

fn riccati_cases<const N: usize, const M: usize>(rng: &mut StdRng, cases: usize) -> f64 {
    let mut worst = 0.0f64;
    for _ in 0..cases {
        let a: SMatrix<f64, N, N> = random::<N, N>(rng) * 2.0;
        let b: SMatrix<f64, N, M> = random(rng);
        let q = random_spd::<N>(rng, 0.0);
        let r = random_spd::<M>(rng, 0.1);
        let design = lqr(&a, &b, &q, &r).unwrap_or_else(|e| panic!("n = {N}, m = {M}: {e}"));
        let (p, k, rel) = (design.p, design.k, design.relative_residual);
        // Independent check of the residual, and of the properties of the solution.
        let res =
            a.transpose() * p + p * a - p * b * r.try_inverse().unwrap() * b.transpose() * p + q;
        let scale = q.norm()
            + 2.0 * (a.transpose() * p).norm()
            + (p * b * r.try_inverse().unwrap() * b.transpose() * p).norm();
        let mine = res.norm() / scale;
        assert!(
            mine <= 1e-9 && rel <= 1e-9,
            "n = {N}: residual {mine:e} (solver says {rel:e})"
        );
        assert!((p - p.transpose()).amax() <= 1e-12 * p.amax());
        let closed = a - b * k;
        let eig = nalgebra::DMatrix::from_fn(N, N, |i, j| closed[(i, j)]).complex_eigenvalues();
        assert!(eig.iter().all(|l| l.re < 0.0), "closed loop unstable");
        worst = worst.max(mine);
    }
    worst
}

#[test]
fn riccati_residuals_on_random_stabilisable_systems() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut worst = 0.0f64;
    worst = worst.max(riccati_cases::<1, 1>(&mut rng, 50));
    worst = worst.max(riccati_cases::<2, 1>(&mut rng, 50));
    worst = worst.max(riccati_cases::<4, 2>(&mut rng, 50));
    worst = worst.max(riccati_cases::<7, 3>(&mut rng, 30));
    worst = worst.max(riccati_cases::<10, 2>(&mut rng, 20));
    worst = worst.max(riccati_cases::<15, 4>(&mut rng, 10));
    worst = worst.max(riccati_cases::<20, 3>(&mut rng, 10));
    println!("worst relative Riccati residual {worst:e}");
}

#[test]
fn unstabilisable_systems_are_a_typed_error() {
    // An unstable mode that no input reaches.
    let a = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, -1.0);
    let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    let e = lqr(&a, &b, &SMatrix::identity(), &SMatrix::identity()).unwrap_err();
    assert!(matches!(e, FlopError::NotStabilisable { .. }), "{e:?}");
    // An undamped, unobserved, uncontrolled oscillator: imaginary-axis eigenvalues.
    let a = SMatrix::<f64, 3, 3>::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    let b = SMatrix::<f64, 3, 1>::new(0.0, 0.0, 1.0);
    let q = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([0.0, 0.0, 1.0]));
    let e = lqr(&a, &b, &q, &SMatrix::identity()).unwrap_err();
    assert!(matches!(e, FlopError::NotStabilisable { .. }), "{e:?}");
    // R not positive definite.
    let e = lqr(&a, &b, &q, &SMatrix::from([[0.0]])).unwrap_err();
    assert_eq!(e, FlopError::NotPositiveDefinite);
}

fn flop_matches_lqr<const N: usize, const M: usize>(rng: &mut StdRng) -> f64 {
    let plant = LinearPlant::<N, M> {
        a: random::<N, N>(rng) * 2.0,
        b: random(rng),
    };
    let cost = CostSpec {
        target: SVector::zeros(),
        q: random_spd(rng, 0.5),
        s: SMatrix::zeros(),
        r: random_spd(rng, 0.1),
        dtau: 0.1,
    };
    let design = lqr_design(&plant, &cost).unwrap();
    let mut flop = FlopController::lqr_matched(plant, cost).unwrap();
    // FLOP's gain, column by column: u(e_j) = −K e_j.
    let mut worst = 0.0f64;
    for j in 0..N {
        let mut x = SVector::<f64, N>::zeros();
        x[j] = 1.0;
        let u = flop.control(&x).unwrap();
        let k_col = design.controller.gain.column(j);
        let err = (u + k_col).amax() / design.controller.gain.amax().max(1.0);
        worst = worst.max(err);
    }
    assert!(worst <= 1e-9, "n = {N}: FLOP vs LQR gain {worst:e}");
    worst
}

#[test]
fn flop_with_the_lqr_matched_g_is_lqr_on_linear_plants() {
    let mut rng = StdRng::seed_from_u64(5);
    let mut worst = 0.0f64;
    for _ in 0..10 {
        worst = worst.max(flop_matches_lqr::<1, 1>(&mut rng));
        worst = worst.max(flop_matches_lqr::<2, 1>(&mut rng));
        worst = worst.max(flop_matches_lqr::<3, 2>(&mut rng));
        worst = worst.max(flop_matches_lqr::<5, 2>(&mut rng));
        worst = worst.max(flop_matches_lqr::<8, 3>(&mut rng));
        worst = worst.max(flop_matches_lqr::<10, 4>(&mut rng));
    }
    println!("worst FLOP-vs-LQR gain difference {worst:e}");
}

#[test]
fn the_uncorrected_eq_78_g_is_not_lqr() {
    // Thesis eq 78 prints G = QP⁻¹ + Aᵀ: with it the law is not LQR (here, not even
    // stabilising for the double integrator).
    let plant = LinearPlant::<2, 1> {
        a: SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0),
        b: SMatrix::<f64, 2, 1>::new(0.0, 1.0),
    };
    let cost = CostSpec::<2, 1> {
        q: SMatrix::identity(),
        ..LinearPlant::<2, 1>::default_cost()
    };
    let design = lqr_design(&plant, &cost).unwrap();
    let g = lqr_matched_g(&plant.a, &cost.q, &design.p).unwrap();
    let mut flop = FlopController::new(plant, cost).unwrap();
    flop.set_g(-g).unwrap();
    let k1 = -flop.control(&SVector::from([1.0, 0.0])).unwrap()[0];
    let k2 = -flop.control(&SVector::from([0.0, 1.0])).unwrap()[0];
    let lqr_k = design.controller.gain;
    // LQR for Q = I, R = 1: K = [1, √3].
    assert!((lqr_k[(0, 0)] - 1.0).abs() < 1e-12 && (lqr_k[(0, 1)] - 3f64.sqrt()).abs() < 1e-12);
    // With eq 78's sign the closed loop ẍ = −k1 x − k2 ẋ has k2 < 0: unstable.
    println!("eq 78 as printed gives K = [{k1}, {k2}], LQR K = {lqr_k}");
    assert!(
        k1 <= 0.0 || k2 <= 0.0,
        "K = [{k1}, {k2}] would be stabilising"
    );
}

#[test]
fn cartpole_linearisation_matches_finite_differences() {
    let plant = CartPole::default();
    let x_t = SVector::<f64, 4>::zeros();
    let lin = linearise(&plant, &x_t).unwrap();
    assert_eq!(lin.u_target, SVector::from([0.0]));
    let h = 1e-6;
    for k in 0..4 {
        let mut p = x_t;
        let mut m = x_t;
        p[k] += h;
        m[k] -= h;
        let col =
            (plant.dynamics(&p, &lin.u_target) - plant.dynamics(&m, &lin.u_target)) / (2.0 * h);
        assert!((col - lin.a.column(k)).amax() < 1e-6, "column {k}");
    }
    let du = (plant.dynamics(&x_t, &SVector::from([h]))
        - plant.dynamics(&x_t, &SVector::from([-h])))
        / (2.0 * h);
    assert!((du - lin.b.column(0)).amax() < 1e-6);
    // The upright cart-pole is controllable, and LQR stabilises its linearisation.
    assert_eq!(controllability_rank(&lin.a, &lin.b, 1e-10).unwrap(), 4);
    let mut cost = CartPole::default_cost();
    cost.q = SMatrix::from_diagonal(&SVector::from([10.0, 1.0, 8.0, 1.0]));
    let design = lqr_design(&plant, &cost).unwrap();
    assert!(design.relative_residual <= 1e-9);
}

#[test]
fn controllability_rank_of_known_systems() {
    let double = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0);
    assert_eq!(
        controllability_rank(&double, &SMatrix::<f64, 2, 1>::new(0.0, 1.0), 1e-10).unwrap(),
        2
    );
    assert_eq!(
        controllability_rank(&double, &SMatrix::<f64, 2, 1>::new(1.0, 0.0), 1e-10).unwrap(),
        1
    );
    // Two identical decoupled modes driven by one input: rank 1 of 2.
    let same = SMatrix::<f64, 2, 2>::new(-1.0, 0.0, 0.0, -1.0);
    assert_eq!(
        controllability_rank(&same, &SMatrix::<f64, 2, 1>::new(1.0, 1.0), 1e-10).unwrap(),
        1
    );
    // diag(1, 2, 3) with the third mode unreached: rank 2.
    let a = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::from([1.0, 2.0, 3.0]));
    assert_eq!(
        controllability_rank(&a, &SMatrix::<f64, 3, 1>::new(1.0, 1.0, 0.0), 1e-10).unwrap(),
        2
    );
    assert_eq!(
        controllability_rank(&a, &SMatrix::<f64, 3, 1>::new(1.0, 1.0, 1.0), 1e-10).unwrap(),
        3
    );
    assert_eq!(
        controllability_rank(&a, &SMatrix::<f64, 3, 1>::zeros(), 1e-10).unwrap(),
        0
    );
}

#[test]
fn lqr_runs_in_the_simulator_and_catches_the_cartpole() {
    use flop_runtime::{simulate, SimConfig};
    let plant = CartPole::default();
    let mut cost = CartPole::default_cost();
    cost.q = SMatrix::from_diagonal(&SVector::from([10.0, 10.0, 1.0, 1.0]));
    let design = lqr_design(&plant, &cost).unwrap();
    let mut lqr = design.controller;
    let x0 = SVector::from([0.2, 0.3, 0.0, 0.0]);
    let traj = simulate(
        &plant,
        &mut lqr,
        x0,
        &cost,
        &design.linearisation.u_target,
        &SimConfig::new(10.0, 0.002),
    )
    .unwrap();
    assert!(
        traj.x.last().unwrap().amax() < 1e-3,
        "x(T) = {}",
        traj.x.last().unwrap()
    );
}

#[test]
fn controllability_of_non_finite_data_is_a_typed_error() {
    let a = SMatrix::<f64, 2, 2>::new(f64::NAN, 0.0, 0.0, 1.0);
    let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    assert!(matches!(
        controllability_rank(&a, &b, 1e-10),
        Err(FlopError::NonFiniteSetting { .. })
    ));
}

/// `riccati::lqr`, the old form a user's crate called before `lqr::lqr`, still builds
/// and gives the same P and K.
#[test]
#[allow(deprecated)]
fn the_old_riccati_lqr_gives_the_new_ones_answer() {
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0);
    let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    let (q, r) = (SMatrix::identity(), SMatrix::identity());
    let (p, k, residual) = flop_runtime::riccati::lqr(&a, &b, &q, &r).unwrap();
    let new = flop_runtime::lqr::lqr(&a, &b, &q, &r).unwrap();
    assert_eq!((p, k, residual), (new.p, new.k, new.relative_residual));
}
