//! The S-weighted law (thesis eq 94-97) and the input-penalty law (eq 108-110) against
//! the stationarity equations they solve.

use flop_runtime::angles::plant_near_target;
use flop_runtime::input_solve::NewtonSettings;
use flop_runtime::InputLinearisation;
use flop_runtime::{
    plant, simulate, CostSpec, FlopController, FlopError, Plant, SMatrix, SVector, SimConfig,
};
use models::cartpole::CartPole;

use crate::common;
use common::linear::LinearPlant;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn random_cartpole_state(rng: &mut StdRng) -> SVector<f64, 4> {
    SVector::from([
        rng.gen_range(-2.0..2.0),
        rng.gen_range(-3.5..3.5),
        rng.gen_range(-3.0..3.0),
        rng.gen_range(-6.0..6.0),
    ])
}

#[test]
fn s_weighted_law_solves_its_stationarity_equations() {
    // With E = ½eᵀQe + ½ẋᵀSẋ + ½(u−u_T)ᵀR(u−u_T) + g(x), ẋ = d(x) + Bu and λ̇ = Gλ:
    //   (u)  R (u − u_T) + BᵀS ẋ − Bᵀλ = 0
    //   (λ)  (Φ̃ᵀ + G) λ − Q e − γ − Φ̃ᵀ S ẋ = 0
    let plant = CartPole::default();
    let cost = CartPole::default_cost();
    let mut flop = FlopController::new(plant, cost).unwrap();
    let b = *flop.input_matrix();
    let a_lin = *flop.input_jacobian();
    let mut rng = StdRng::seed_from_u64(3);
    let (mut worst_u, mut worst_l, mut checked) = (0.0f64, 0.0f64, 0);
    for _ in 0..1500 {
        // θ is an angle state: the law evaluates at θ within half a turn of its target.
        let x = plant_near_target::<CartPole, 4, 1>(&random_cartpole_state(&mut rng), &cost.target);
        let (lambda, u) = match (flop.costate(&x), flop.control(&x)) {
            (Ok(l), Ok(u)) => (l, u),
            (Err(FlopError::SingularSystem { .. }), _) => continue,
            (Err(e), _) | (_, Err(e)) => panic!("{e}"),
        };
        let d = flop.local_model(&x).d;
        let xdot = d + b * u;
        let phi = plant.drift_jacobian(&x) + a_lin;
        let e = x - cost.target;
        let gamma = plant.penalty_gradient(&x);
        let ru = cost.r * (u - flop.target_input());
        let res_u = ru + b.transpose() * cost.s * xdot - b.transpose() * lambda;
        let scale_u = ru.amax().max((b.transpose() * lambda).amax()).max(1.0);
        let lhs = (phi.transpose() + flop.g()) * lambda;
        let rhs = cost.q * e + gamma + phi.transpose() * cost.s * xdot;
        let scale_l = lhs.amax().max(rhs.amax()).max(1.0);
        worst_u = worst_u.max(res_u.amax() / scale_u);
        worst_l = worst_l.max((lhs - rhs).amax() / scale_l);
        checked += 1;
    }
    println!("S-weighted law: {checked} states, worst residuals (u) {worst_u:e}, (λ) {worst_l:e}");
    assert!(checked >= 1000);
    assert!(
        worst_u <= 1e-9 && worst_l <= 1e-9,
        "residuals {worst_u:e} {worst_l:e}"
    );
}

#[test]
fn s_weighted_law_tends_to_eq_84_as_s_vanishes() {
    let plant = CartPole::default();
    let mut plain_cost = CartPole::default_cost();
    plain_cost.s = SMatrix::zeros();
    let mut tiny = plain_cost;
    tiny.s = SMatrix::from_diagonal(&SVector::from([1e-300, 1e-300, 1e-300, 0.0]));
    let mut plain = FlopController::new(plant, plain_cost).unwrap();
    let mut weighted = FlopController::new(plant, tiny).unwrap();
    let mut rng = StdRng::seed_from_u64(9);
    for _ in 0..200 {
        let x = random_cartpole_state(&mut rng);
        match (plain.control(&x), weighted.control(&x)) {
            (Ok(a), Ok(b)) => assert!((a - b).amax() <= 1e-12 * a.amax().max(1.0), "{a} vs {b}"),
            (Err(_), Err(_)) => {}
            (a, b) => panic!("{a:?} vs {b:?}"),
        }
    }
}

plant! {
    /// A cart pushed by a torque-limited motor: the Gaussian limits of thesis eq 109
    /// as g(u), amplitude `amp`, width `sigma`, at ±`umax`.
    pub Limited {
        params { umax: 2.0, amp: 2.0, sigma: 0.15 }
        state { x, v }
        input { u }
        dynamics { der(x) = v; der(v) = -0.1 * v + u; }
        cost {
            target { x: 0.0, v: 0.0 }
            Q = diag(4.0, 1.0);
            R = diag(0.1);
            input_penalty = amp / ((2.0 * PI).sqrt() * sigma)
                * ((-0.5 * ((u - umax) / sigma).powi(2)).exp() + (-0.5 * ((u + umax) / sigma).powi(2)).exp());
            dtau = 0.3;
        }
    }
}

#[test]
fn input_penalty_law_solves_its_stationarity_and_keeps_inside_the_limits() {
    let plant = Limited::default();
    let cost = Limited::default_cost();
    let mut flop = FlopController::new(plant, cost).unwrap();
    let b = *flop.input_matrix();
    let r_inv_bt = cost.r.try_inverse().unwrap() * b.transpose();
    let mut rng = StdRng::seed_from_u64(1);
    let (mut beyond, mut worst) = (0, 0.0f64);
    for _ in 0..1000 {
        let x = SVector::from([rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)]);
        let lambda = flop.costate(&x).unwrap();
        let unconstrained = flop.target_input() + r_inv_bt * lambda;
        let u = flop.control(&x).unwrap();
        let report = flop.last_solve().unwrap();
        assert!(report.converged);
        // Stationarity: R (u − u_T) + ∇g(u) − Bᵀλ = 0.
        let res = cost.r * (u - flop.target_input()) + plant.input_penalty_gradient(&u)
            - b.transpose() * lambda;
        worst = worst.max(res.amax() / (b.transpose() * lambda).amax().max(1.0));
        assert!(res.amax() <= report.threshold, "residual {res} at {x}");
        if unconstrained[0].abs() > plant.params.umax {
            beyond += 1;
            assert!(
                u[0].abs() < plant.params.umax,
                "u = {u} crossed the limit (unconstrained {unconstrained})"
            );
        }
    }
    println!("input-penalty law: {beyond} of 1000 states beyond the limit unconstrained; worst residual {worst:e}");
    assert!(beyond > 300, "the test must exercise the limits: {beyond}");
}

#[test]
fn input_penalty_keeps_a_closed_loop_inside_the_limits() {
    let plant = Limited::default();
    let cost = Limited::default_cost();
    let mut flop = FlopController::new(plant, cost).unwrap();
    let u_t = *flop.target_input();
    let traj = simulate(
        &plant,
        &mut flop,
        SVector::from([4.0, 0.0]),
        &cost,
        &u_t,
        &SimConfig::new(15.0, 0.01),
    )
    .unwrap();
    let peak = traj.peak_input()[0];
    assert!(peak < plant.params.umax, "peak |u| = {peak}");
    assert!(
        traj.x.last().unwrap().amax() < 0.05,
        "reaches the target: {}",
        traj.x.last().unwrap()
    );

    // The same tuning without the penalty crosses the limit.
    let lin = flop_runtime::lqr::linearise(&plant, &cost.target).unwrap();
    let mut plain =
        FlopController::new(LinearPlant { a: lin.a, b: lin.b }, CostSpec { ..cost }).unwrap();
    let traj = simulate(
        &LinearPlant { a: lin.a, b: lin.b },
        &mut plain,
        SVector::from([4.0, 0.0]),
        &cost,
        &u_t,
        &SimConfig::new(15.0, 0.01),
    )
    .unwrap();
    assert!(
        traj.peak_input()[0] > plant.params.umax,
        "without g(u): peak {}",
        traj.peak_input()[0]
    );
}

#[test]
fn a_newton_iteration_that_cannot_converge_is_a_typed_error() {
    let mut flop = FlopController::new(Limited::default(), Limited::default_cost()).unwrap();
    flop.set_newton_settings(NewtonSettings {
        max_iterations: 1,
        ..NewtonSettings::default()
    });
    let e = flop.control(&SVector::from([4.0, 3.0])).unwrap_err();
    assert!(
        matches!(e, FlopError::InputSolveFailed { iterations: 1, .. }),
        "{e:?}"
    );
    assert!(!flop.last_solve().unwrap().converged);
}

#[test]
fn relinearisation_matches_finite_differences_of_the_plant() {
    // Eq 149-150: B̄ = h(x̄), Ā = ∂(h(x)ū)/∂x at (x̄, ū), here x̄ = x and ū the last input.
    let plant = CartPole::default();
    let mut flop = FlopController::with_linearisation(
        plant,
        CartPole::default_cost(),
        InputLinearisation::EveryStep,
    )
    .unwrap();
    let mut rng = StdRng::seed_from_u64(21);
    let mut checked = 0;
    for _ in 0..200 {
        // θ is an angle state: the law evaluates at θ within half a turn of its target.
        let x = plant_near_target::<CartPole, 4, 1>(
            &random_cartpole_state(&mut rng),
            &flop.cost().target,
        );
        let local = flop.local_model(&x);
        let u_bar = *flop.last_input();
        let h = 1e-6;
        for k in 0..4 {
            let (mut p, mut m) = (x, x);
            p[k] += h;
            m[k] -= h;
            let hu = |s: &SVector<f64, 4>| {
                plant.dynamics(s, &u_bar) - plant.dynamics(s, &SVector::zeros())
            };
            let col = (hu(&p) - hu(&m)) / (2.0 * h);
            assert!(
                (col - local.a.column(k)).amax() <= 1e-6 * col.amax().max(1.0),
                "Ā column {k} at {x}"
            );
        }
        let du = (plant.dynamics(&x, &(u_bar + SVector::from([h])))
            - plant.dynamics(&x, &(u_bar - SVector::from([h]))))
            / (2.0 * h);
        assert!(
            (du - local.b.column(0)).amax() <= 1e-6 * du.amax().max(1.0),
            "B̄ at {x}"
        );
        // d = f(x, ū) − B̄ ū at the linearisation point.
        let d = plant.dynamics(&x, &u_bar) - local.b * u_bar;
        assert!((d - local.d).amax() <= 1e-12 * d.amax().max(1.0));
        if flop.control(&x).is_ok() {
            checked += 1;
        }
    }
    assert!(checked > 150);
}

#[test]
fn relinearised_s_law_solves_its_stationarity_equations() {
    let plant = CartPole::default();
    let cost = CartPole::default_cost();
    let mut flop =
        FlopController::with_linearisation(plant, cost, InputLinearisation::EveryStep).unwrap();
    let mut rng = StdRng::seed_from_u64(4);
    let (mut worst, mut checked) = (0.0f64, 0);
    for _ in 0..1000 {
        // θ is an angle state: the law evaluates at θ within half a turn of its target.
        let x = plant_near_target::<CartPole, 4, 1>(&random_cartpole_state(&mut rng), &cost.target);
        let local = flop.local_model(&x);
        let (lambda, u) = match (flop.costate(&x), flop.control(&x)) {
            (Ok(l), Ok(u)) => (l, u),
            (Err(FlopError::SingularSystem { .. }), _) => continue,
            (Err(e), _) | (_, Err(e)) => panic!("{e}"),
        };
        let xdot = local.d + local.b * u;
        let phi = plant.drift_jacobian(&x) + local.a;
        let ru = cost.r * (u - flop.target_input());
        let res_u = ru + local.b.transpose() * cost.s * xdot - local.b.transpose() * lambda;
        let lhs = (phi.transpose() + flop.g()) * lambda;
        let rhs = cost.q * (x - cost.target)
            + plant.penalty_gradient(&x)
            + phi.transpose() * cost.s * xdot;
        worst = worst
            .max(
                res_u.amax()
                    / ru.amax()
                        .max((local.b.transpose() * lambda).amax())
                        .max(1.0),
            )
            .max((lhs - rhs).amax() / lhs.amax().max(rhs.amax()).max(1.0));
        checked += 1;
    }
    println!("re-linearised S-weighted law: {checked} states, worst residual {worst:e}");
    assert!(
        checked >= 900 && worst <= 1e-9,
        "{checked} states, residual {worst:e}"
    );
}
