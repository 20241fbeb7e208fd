//! The costate solves `plant!` plans for each plant's sparsity (no pivoting), of eq 84
//! and of the S-weighted eq 97, against the pivoted solve, and the controller's
//! fallback when a pivot of the planned elimination vanishes.

use flop_runtime::{linalg, plant, FlopController, Pivots, Plant, SMatrix, SVector, Shift};
use models::cartpole::CartPole;
use models::scalar::ScalarTanh;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

plant! {
    /// A six-state chain with cross-couplings: a sparse Φ with fill under elimination.
    pub Chain6 {
        params { k: 0.7 }
        state { a, b, c, d, e, f }
        input { u, w }
        dynamics {
            der(a) = b.sin() + k * f;
            der(b) = c * a - d.cos();
            der(c) = (a * e).tanh() + u;
            der(d) = e - k * a.powi(2);
            der(e) = f.exp().min(10.0) + w * c.cos();
            der(f) = -k * f + a * b + u * d;
        }
        cost { Q = diag(1.0, 1.0, 1.0, 1.0, 1.0, 1.0); R = diag(1.0, 1.0); dtau = 0.2; }
    }
}

plant! {
    /// Φ = [[k, 1], [1, 0]]: with g = −k the planned elimination's first pivot is
    /// exactly zero while Φᵀ + g I = [[0, 1], [1, −k]] is regular.
    pub ZeroPivot {
        params { k: 2.0 }
        state { p, q }
        input { u }
        dynamics {
            der(p) = k * p + q;
            der(q) = p + u;
        }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.5; }
    }
}

/// Over 2,000 random trials from `seed`, each giving a planned solution, its pivots and
/// the pivoted solution of the same system: the worst relative difference where the
/// planned solve trusts itself, and how many trials it trusted.
fn compare_trials<const N: usize>(
    seed: u64,
    mut trial: impl FnMut(&mut StdRng) -> (SVector<f64, N>, Pivots, SVector<f64, N>),
) -> (f64, usize) {
    let mut rng = StdRng::seed_from_u64(seed);
    let threshold = flop_runtime::controller::STRUCTURED_PIVOT_RATIO;
    let (mut worst, mut trusted) = (0.0f64, 0);
    for _ in 0..2000 {
        let (planned, pivots, pivoted) = trial(&mut rng);
        assert_eq!(pivots.exceed(threshold), pivots.ratio() > threshold);
        if pivots.exceed(threshold) {
            trusted += 1;
            worst = worst.max((planned - pivoted).amax() / pivoted.amax().max(1.0));
        }
    }
    (worst, trusted)
}

/// The worst relative difference between the planned and the pivoted solve over
/// random states, Δτ and right-hand sides, where the planned solve trusts itself.
fn worst<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    sample: impl Fn(&mut StdRng) -> (SVector<f64, N>, SVector<f64, M>),
) -> (f64, usize) {
    compare_trials(7, |rng| {
        let (x, u) = sample(rng);
        let phi = plant.drift_jacobian(&x) + plant.input_jacobian(&x, &u);
        let g = -1.0 / rng.gen_range(0.01..2.0);
        let rhs = SVector::<f64, N>::from_fn(|_, _| rng.gen_range(-10.0..10.0));
        let (planned, pivots) = plant.solve_shifted_transpose(&phi, Shift::new(g), &rhs);
        let (pivoted, _) = linalg::solve(phi.transpose() + SMatrix::identity() * g, rhs);
        (planned, pivots, pivoted)
    })
}

#[test]
fn the_planned_solve_matches_the_pivoted_one() {
    let u = |r: &mut StdRng| r.gen_range(-3.0..3.0);
    let (w, n) = worst(&CartPole::default(), |r| {
        (SVector::from_fn(|_, _| u(r)), SVector::from([u(r)]))
    });
    println!("cart-pole: worst {w:e} over {n} trusted solves");
    assert!(n > 1900 && w < 1e-10, "{w} over {n}");
    let (w, n) = worst(&ScalarTanh::default(), |r| {
        (SVector::from([u(r)]), SVector::from([u(r)]))
    });
    println!("scalar: worst {w:e} over {n}");
    assert!(n > 1900 && w < 1e-12, "{w} over {n}");
    let (w, n) = worst(&Chain6::default(), |r| {
        (SVector::from_fn(|_, _| u(r)), SVector::from_fn(|_, _| u(r)))
    });
    println!("six-state chain: worst {w:e} over {n}");
    assert!(n > 1500 && w < 1e-9, "{w} over {n}");
}

/// The worst relative difference between the planned and the pivoted solve of the
/// S-weighted law's system M = Φ̃ᵀ(I − S B R₁⁻¹Bᵀ) + g I, with random S ⪰ 0, R ≻ 0
/// (dense: the plan must hold for any), states, inputs and Δτ, where the plan trusts
/// itself.
fn worst_weighted<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    sample: impl Fn(&mut StdRng) -> (SVector<f64, N>, SVector<f64, M>),
) -> (f64, usize) {
    compare_trials(11, |rng| {
        let (x, u) = sample(rng);
        let phi = plant.drift_jacobian(&x) + plant.input_jacobian(&x, &u);
        let b = plant.input_matrix(&x);
        let l = SMatrix::<f64, N, N>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let s = l * l.transpose();
        let lr = SMatrix::<f64, M, M>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let r = lr * lr.transpose() + SMatrix::<f64, M, M>::identity();
        let r1 = r + b.transpose() * s * b;
        let r1_inv = r1.try_inverse().expect("R + BᵀSB ≻ 0");
        let t = SMatrix::<f64, N, N>::identity() - s * b * r1_inv * b.transpose();
        let g = -1.0 / rng.gen_range(0.01..2.0);
        let system = phi.transpose() * t + SMatrix::identity() * g;
        let rhs = SVector::<f64, N>::from_fn(|_, _| rng.gen_range(-10.0..10.0));
        let (planned, pivots) = plant.solve_weighted_system(&system, &rhs);
        let (pivoted, _) = linalg::solve(system, rhs);
        (planned, pivots, pivoted)
    })
}

#[test]
fn the_planned_weighted_solve_matches_the_pivoted_one() {
    let u = |r: &mut StdRng| r.gen_range(-3.0..3.0);
    let (w, n) = worst_weighted(&CartPole::default(), |r| {
        (SVector::from_fn(|_, _| u(r)), SVector::from([u(r)]))
    });
    println!("cart-pole: worst {w:e} over {n} trusted solves");
    assert!(n > 1800 && w < 1e-10, "{w} over {n}");
    let (w, n) = worst_weighted(&Chain6::default(), |r| {
        (SVector::from_fn(|_, _| u(r)), SVector::from_fn(|_, _| u(r)))
    });
    println!("six-state chain: worst {w:e} over {n}");
    assert!(n > 1500 && w < 1e-9, "{w} over {n}");
}

#[test]
fn the_weighted_pattern_covers_the_s_terms() {
    use flop_engine::solve::weighted_system_pattern;
    // The cart-pole: the force reaches v and ω (rows 2, 3 of h), so columns 2 and 3 of
    // M fill wherever a state enters a rate; columns 0 and 1 keep Φᵀ + g I's pattern.
    let phi =
        |i: usize, j: usize| matches!((i, j), (0, 2) | (1, 3) | (2, 1) | (2, 3) | (3, 1) | (3, 3));
    let pattern: Vec<Vec<bool>> = (0..4)
        .map(|i| (0..4).map(|j| phi(i, j)).collect())
        .collect();
    let m = weighted_system_pattern(&pattern, &[false, false, true, true]);
    // Row i, column j: the diagonal, Φ_ji, or j ∈ {2, 3} for a state i that enters
    // some rate (x enters none, so row 0 stays alone).
    let expect = vec![
        vec![true, false, false, false],
        vec![false, true, true, true],
        vec![true, false, true, true],
        vec![false, true, true, true],
    ];
    assert_eq!(m, expect);
}

#[test]
fn the_plans_cost_what_the_sparsity_says() {
    use flop_engine::solve::{plan_cost, system_pattern};
    // The cart-pole: Φ's rows 0 and 1 are constants, rows 2 and 3 depend on θ and θ̇.
    let phi =
        |i: usize, j: usize| matches!((i, j), (0, 2) | (1, 3) | (2, 1) | (2, 3) | (3, 1) | (3, 3));
    let pattern: Vec<Vec<bool>> = (0..4)
        .map(|i| (0..4).map(|j| phi(i, j)).collect())
        .collect();
    let m = system_pattern(&pattern);
    assert!(m[2][0] && !m[0][2]); // M = Φᵀ + g I: Φ_02 lands at (2, 0)
    let cost = plan_cost(&m);
    assert_eq!(cost.nonzeros, 4 + 6 - 1); // the diagonal, Φ's six, (3, 3) counted once
    assert_eq!(cost.fill, 0);
    // Dense 4 × 4: the LU's 2/3 n³ ≈ 42 + back substitution; nothing to fill.
    let dense = vec![vec![true; 4]; 4];
    let d = plan_cost(&dense);
    assert_eq!(d.fill, 0);
    assert!(
        cost.flops * 2 < d.flops,
        "{} against {}",
        cost.flops,
        d.flops
    );
    // An arrow pointing up-left fills the whole lower-right block.
    let arrow: Vec<Vec<bool>> = (0..4)
        .map(|i| (0..4).map(|j| i == j || i == 0 || j == 0).collect())
        .collect();
    assert_eq!(plan_cost(&arrow).fill, 6);
}

#[test]
fn a_vanishing_pivot_falls_back_to_the_pivoted_solve() {
    let plant = ZeroPivot::default();
    let mut cost = ZeroPivot::default_cost();
    cost.dtau = 1.0 / plant.params.k; // g = −k: the planned first pivot is 0
    let x = SVector::from([0.3, -0.2]);
    let phi = plant.drift_jacobian(&x);
    let (_, pivots) = plant.solve_shifted_transpose(&phi, Shift::new(-plant.params.k), &x);
    assert_eq!(pivots.ratio(), 0.0);
    assert!(!pivots.exceed(0.0));
    let mut flop = FlopController::new(plant, cost).expect("controller");
    let u = flop.control(&x).expect("the pivoted solve handles it")[0];
    let (lambda, _) = linalg::solve(
        phi.transpose() - SMatrix::identity() * plant.params.k,
        cost.q * x,
    );
    // B = [0, 1], R = 1, u_T = 0.
    assert!((u - lambda[1]).abs() < 1e-14, "{u} against {}", lambda[1]);
}
