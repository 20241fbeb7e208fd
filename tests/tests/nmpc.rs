//! The NMPC baseline (`flop_runtime::nmpc`): its adjoint gradient against finite
//! differences, LQR on a linear-quadratic problem, its errors, and the swing-up.

use flop_runtime::{plant, FlopError, Nmpc, NmpcError, NmpcSettings, Plant, SVector};
use models::cartpole::{nmpc_settings, CartPole, Case, Law, Run};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

plant! {
    /// ẋ = a x + b u: LQR is the exact answer to a quadratic cost.
    pub Linear {
        params { a: 1.0, b: 1.0 }
        state { x }
        input { u }
        dynamics {
            der(x) = a * x + b * u;
        }
        cost {
            target { x: 0.0 }
            Q = diag(1.0);
            R = diag(1.0);
            dtau = 1.0;
        }
    }
}

#[test]
fn the_adjoint_gradient_matches_finite_differences() {
    // Bounded input (tanh change of variables), a wrapped angle, two Euler steps per
    // interval, the eq 95 penalty: every term of the recursion.
    let cost = CartPole::default_cost();
    let mut settings = nmpc_settings(&cost);
    settings.intervals = 30;
    settings.substeps = 2;
    let nmpc = Nmpc::new(CartPole::default(), cost, settings).expect("nmpc");
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..8 {
        let x0 = SVector::from([
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-2.0..2.0),
            rng.gen_range(-4.0..4.0),
        ]);
        let v: Vec<f64> = (0..30).map(|_| rng.gen_range(-1.5..1.5)).collect();
        let (_, grad) = nmpc.objective(&x0, &v);
        let mut worst = 0.0f64;
        for k in 0..v.len() {
            let d = 1e-6;
            let (mut up, mut down) = (v.clone(), v.clone());
            up[k] += d;
            down[k] -= d;
            let fd = (nmpc.objective(&x0, &up).0 - nmpc.objective(&x0, &down).0) / (2.0 * d);
            worst = worst.max((fd - grad[k]).abs() / grad[k].abs().max(1.0));
        }
        assert!(
            worst < 1e-6,
            "adjoint against central differences: {worst:e}"
        );
    }
}

#[test]
fn on_a_linear_quadratic_problem_nmpc_is_lqr() {
    // ẋ = x + u, q = r = 1: P = 1 + √2 solves the Riccati equation 2aP − P²b²/r + q = 0
    // and u = −(P b / r) x. With P as the terminal weight the finite horizon is exact,
    // and the Euler step of 5 ms leaves an O(h) error.
    let p = 1.0 + 2f64.sqrt();
    let cost = Linear::default_cost();
    let mut settings = NmpcSettings::new(200, 0.005, &cost);
    settings.terminal = flop_runtime::SMatrix::from([[p]]);
    settings.max_iterations = 200;
    settings.gradient_tolerance = 1e-12;
    let mut nmpc = Nmpc::new(Linear::default(), cost, settings).expect("nmpc");
    for x0 in [-2.0, 0.5, 3.0] {
        nmpc.reset();
        let u = nmpc.control(&SVector::from([x0])).expect("input")[0];
        let lqr = -p * x0;
        assert!(
            (u - lqr).abs() < 0.01 * lqr.abs(),
            "NMPC {u} against LQR {lqr} at x0 = {x0}"
        );
        let report = nmpc.last_report().expect("a report");
        assert!(report.converged && !report.failed, "{report:?}");
    }
}

#[test]
fn bad_settings_and_states_are_typed_errors() {
    let cost = CartPole::default_cost();
    let plant = CartPole::default();
    let mut s = nmpc_settings(&cost);
    s.intervals = 0;
    // A finite count out of range is named with its value, not called non-finite
    // (issue 37, item 8).
    let e = Nmpc::new(plant, cost, s).expect_err("refused");
    assert!(
        matches!(e, FlopError::SettingOutOfRange { what, value, .. } if what.contains("intervals") && value == 0.0),
        "{e}"
    );
    let mut s = nmpc_settings(&cost);
    s.interval = -0.1;
    let e = Nmpc::new(plant, cost, s).expect_err("refused");
    assert!(
        matches!(e, FlopError::SettingOutOfRange { value, .. } if value == -0.1),
        "{e}"
    );
    assert!(!e.to_string().contains("non-finite"), "{e}");
    let mut s = nmpc_settings(&cost);
    s.interval = f64::NAN;
    assert!(matches!(
        Nmpc::new(plant, cost, s),
        Err(FlopError::NonFiniteSetting { .. })
    ));
    let mut s = nmpc_settings(&cost);
    s.input_upper = SVector::from([f64::INFINITY]); // one-sided: not supported
    assert!(matches!(
        Nmpc::new(plant, cost, s),
        Err(FlopError::InvalidInputLimits { index: 0, .. })
    ));
    let mut s = nmpc_settings(&cost);
    s.input_lower = SVector::from([6.0]); // lower above upper
    assert!(matches!(
        Nmpc::new(plant, cost, s),
        Err(FlopError::InvalidInputLimits { index: 0, .. })
    ));
    let mut s = nmpc_settings(&cost);
    s.terminal[(0, 1)] = 1.0; // P must be symmetric: λ_T = P e_T assumes it
    assert!(matches!(
        Nmpc::new(plant, cost, s),
        Err(FlopError::NotSymmetric { .. })
    ));
    // A plan no machine holds is refused before anything is allocated (issue 37, item 6:
    // usize::MAX intervals aborted on the allocation).
    for (intervals, substeps, memory, what) in [
        (usize::MAX, 1, 7, "intervals"),
        (100_001, 1, 7, "intervals"),
        (10, usize::MAX, 7, "substeps"),
        (10, 1, usize::MAX, "memory"),
    ] {
        let mut s = nmpc_settings(&cost);
        (s.intervals, s.substeps, s.memory) = (intervals, substeps, memory);
        let e = Nmpc::new(plant, cost, s).expect_err("refused");
        assert!(
            matches!(e, FlopError::SettingOutOfRange { what: w, .. } if w.ends_with(what)),
            "{e}"
        );
    }
    let mut s = nmpc_settings(&cost);
    s.intervals = flop_runtime::nmpc::MAX_INTERVALS;
    assert!(
        Nmpc::new(plant, cost, s).is_ok(),
        "the bound itself is allowed"
    );
    let mut nmpc = Nmpc::new(plant, cost, nmpc_settings(&cost)).expect("nmpc");
    assert!(matches!(
        nmpc.control(&SVector::from([0.0, f64::NAN, 0.0, 0.0])),
        Err(NmpcError::NonFiniteState { index: 1, .. })
    ));
}

#[test]
fn a_target_input_on_a_bound_does_not_start_the_plan_saturated() {
    // Bounds [0, 5] N put u_T = 0 on the lower bound. Mapped to v unguarded, that is
    // |v| ≈ 10, where du/dv ≈ 1e-9 and the first minimisation would stop at once with
    // a vanishing gradient; the plan starts at |v| ≤ 3 instead.
    let cost = CartPole::default_cost();
    let mut s = nmpc_settings(&cost);
    s.input_lower = SVector::from([0.0]);
    let mut nmpc = Nmpc::new(CartPole::default(), cost, s).expect("nmpc");
    let first = nmpc.planned_inputs()[0][0];
    assert!(
        first > 0.01 && first < 0.02,
        "2.5 N (1 − tanh 3) = 0.0124 N: {first}"
    );
    nmpc.control(&SVector::from([0.2, 0.3, 0.0, 0.0]))
        .expect("input");
    let report = nmpc.last_report().expect("a report");
    assert!(report.iterations >= 1, "{report:?}");
}

#[test]
fn nmpc_swings_the_cart_pole_up_within_5_s() {
    // Case 1, cut to 10 s: the NMPC (1 s prediction, 50 L-BFGS iterations per step)
    // with FLOP's cost and FLOP's unmodelled 0.1 s actuator lag. Measured: upright
    // from 4.47 s; FLOP needs 9.36 s (docs/models/cartpole.md).
    let mut run = Run::case(Law::Nmpc, Case::Hanging);
    run.config.horizon = 10.0;
    let (_, f) = run.figures().expect("runs");
    let upright = f.time_to_upright.expect("NMPC swings up");
    assert!((4.0..5.0).contains(&upright), "upright from {upright} s");
    assert!(f.up_at_end && f.max_travel < 3.0, "{f:?}");
}
