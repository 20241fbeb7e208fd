//! The FLOP law (thesis eq 84) against the equations it solves, the scalar LQR
//! equivalence of thesis §2.4, and the typed errors of bad tuning and bad states.

use crate::common;
use flop_runtime::angles::plant_near_target;
use flop_runtime::lqr::scalar_lqr_gain;
use flop_runtime::{
    plant, CostSpec, FlopController, FlopError, InputLinearisation, Plant, SMatrix, SVector,
};

use common::lever::Lever;
use models::cartpole::CartPole;
use models::scalar::ScalarTanh;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

plant! {
    /// ẋ = a x + b u: the linear scalar plant of thesis §2.4.
    pub Linear {
        params { a: 1.0, b: 1.0 }
        state { x }
        input { u }
        dynamics { der(x) = a * x + b * u; }
        cost { target { x: 0.0 } Q = diag(1.0); R = diag(1.0); dtau = 1.0; }
    }
}

plant! {
    /// A double integrator pushed by a constant drift no input can cancel.
    pub Drifting {
        state { x, v }
        input { u }
        dynamics { der(x) = v + 1.0; der(v) = u; }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

plant! {
    /// A plant with an input penalty, which the eq 84 law does not handle.
    pub Penalised {
        state { x }
        input { u }
        dynamics { der(x) = -x + u; }
        cost { Q = diag(1.0); R = diag(1.0); input_penalty = u.powi(4); dtau = 0.1; }
    }
}

plant! {
    /// ẋ = −x + x u: h(x) = x, so the re-linearised Φ̃ = −1 + ū, and with Δτ = 1 the
    /// system Φ̃ + g = ū − 2 is singular at ū = 2 whatever the state.
    pub Bilinear {
        state { x }
        input { u }
        dynamics { der(x) = -x + x * u; }
        cost { target { x: 1.0 } Q = diag(1.0); R = diag(1.0); dtau = 1.0; }
    }
}

fn linear_cost(q: f64, r: f64, dtau: f64) -> CostSpec<1, 1> {
    CostSpec {
        target: SVector::from([0.0]),
        q: SMatrix::from([[q]]),
        s: SMatrix::zeros(),
        r: SMatrix::from([[r]]),
        dtau,
    }
}

#[test]
fn scalar_flop_with_g0_is_lqr() {
    // Thesis §2.4: with g0 = −sqrt(a² + b²q/r) (eq 45) the FLOP law is the LQR law.
    let cases: [(f64, f64, f64, f64); 5] = [
        (1.0, 1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0, 0.1),
        (0.3, -2.0, 10.0, 2.0),
        (5.0, 1e-2, 1.0, 1e-4),
        (-0.1, 3.0, 0.2, 7.0),
    ];
    for (a, b, q, r) in cases {
        let g0 = -(a * a + b * b * q / r).sqrt();
        let plant = Linear {
            params: LinearParams { a, b },
        };
        let mut flop = FlopController::new(plant, linear_cost(q, r, -1.0 / g0)).unwrap();
        let k = scalar_lqr_gain(a, b, q, r).unwrap();
        for x in [-3.0, -0.5, 0.25, 2.0] {
            let u = flop.control(&SVector::from([x])).unwrap()[0];
            let gain = -u / x;
            assert!(
                (gain - k).abs() <= 1e-12 * k.abs().max(1.0),
                "a={a} b={b} q={q} r={r}: FLOP gain {gain} vs LQR {k}"
            );
        }
    }
}

#[test]
fn scalar_lqr_gain_solves_the_riccati_equation() {
    for (a, b, q, r) in [
        (1.0, 1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0, 0.1),
        (0.3, -2.0, 10.0, 2.0),
    ] {
        let k = scalar_lqr_gain(a, b, q, r).unwrap();
        let p = k * r / b;
        let residual = 2.0 * a * p - p * p * b * b / r + q;
        assert!(
            residual.abs() < 1e-12 * q.max(1.0),
            "Riccati residual {residual}"
        );
        assert!(a - b * k < 0.0, "closed loop stable");
    }
}

/// Checks at many random states that the controller's λ and u solve the law's
/// equations: (Φ̃ᵀ + G) λ = Q (x − x_T) + γ(x) and R (u − u_T) = Bᵀ λ.
fn check_residuals<P: Plant<N, M> + Copy, const N: usize, const M: usize>(
    plant: P,
    cost: CostSpec<N, M>,
    sample: impl Fn(&mut StdRng) -> SVector<f64, N>,
) {
    let mut flop = FlopController::new(plant, cost).unwrap();
    let b = plant.input_matrix(&cost.target);
    let a_lin = plant.input_jacobian(&cost.target, flop.target_input());
    let mut rng = StdRng::seed_from_u64(7);
    let mut checked = 0;
    for _ in 0..1000 {
        // Angle states are evaluated within half a turn of their target.
        let x = plant_near_target::<P, N, M>(&sample(&mut rng), &cost.target);
        let (lambda, u) = match (flop.costate(&x), flop.control(&x)) {
            (Ok(l), Ok(u)) => (l, u),
            (Err(FlopError::SingularSystem { .. }), _) => continue,
            (Err(e), _) | (_, Err(e)) => panic!("{e}"),
        };
        let system = (plant.drift_jacobian(&x) + a_lin).transpose() + flop.g();
        let rhs = cost.q * (x - cost.target) + plant.penalty_gradient(&x);
        let r1 = (system * lambda - rhs).amax() / rhs.amax().max(1.0);
        let r2 = (cost.r * (u - flop.target_input()) - b.transpose() * lambda).amax()
            / lambda.amax().max(1.0);
        assert!(r1 < 1e-9 && r2 < 1e-12, "residuals {r1:e} {r2:e} at {x:?}");
        checked += 1;
    }
    assert!(checked > 900, "only {checked} states were regular");
}

#[test]
fn flop_law_residuals_on_the_cartpole() {
    let mut cost = CartPole::default_cost();
    cost.s = SMatrix::zeros();
    check_residuals(CartPole::default(), cost, |rng| {
        SVector::from([
            rng.gen_range(-2.0..2.0),
            rng.gen_range(-3.5..3.5),
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-6.0..6.0),
        ])
    });
}

#[test]
fn flop_law_residuals_with_an_input_jacobian_at_the_target() {
    // u_T ≠ 0 and h depends on θ: the law's Φ̃ = Φ + 𝒜 with 𝒜 = ∂(h u_T)/∂x ≠ 0.
    let plant = Lever::default();
    assert!(
        plant
            .input_jacobian(&Lever::default_cost().target, &SVector::from([3.0]))
            .amax()
            > 0.1
    );
    check_residuals(plant, Lever::default_cost(), |rng| {
        SVector::from([rng.gen_range(-3.0..3.0), rng.gen_range(-4.0..4.0)])
    });
    // With an obstacle in the penalty too (γ ≠ 0).
    let mut with_obstacle = plant;
    with_obstacle.params.w_obs = 30.0;
    check_residuals(with_obstacle, Lever::default_cost(), |rng| {
        SVector::from([rng.gen_range(-3.0..3.0), rng.gen_range(-4.0..4.0)])
    });
}

#[test]
fn flop_law_residuals_on_the_scalar_plant() {
    check_residuals(ScalarTanh::default(), ScalarTanh::default_cost(), |rng| {
        SVector::from([rng.gen_range(-3.0..3.0)])
    });
}

#[test]
fn target_input_holds_the_target() {
    let mut flop = FlopController::new(ScalarTanh::default(), ScalarTanh::default_cost()).unwrap();
    assert!((flop.target_input()[0] + 1f64.tanh()).abs() < 1e-15);
    let u = flop.control(&SVector::from([1.0])).unwrap();
    assert!(
        (u[0] + 1f64.tanh()).abs() < 1e-15,
        "at the target the law gives u_T"
    );
}

#[test]
fn the_linearisation_at_the_target_is_the_default_and_differs_from_the_constant_one() {
    // u_T ≠ 0 and h depends on θ: 𝒜 ≠ 0, and the two choices give other inputs.
    let plant = Lever::default();
    let cost = Lever::default_cost();
    let mut at_target = FlopController::new(plant, cost).unwrap();
    let mut constant =
        FlopController::with_linearisation(plant, cost, InputLinearisation::Constant).unwrap();
    assert!(at_target.target_input()[0].abs() > 1.0);
    assert!(at_target.input_jacobian().amax() > 0.1);
    assert_eq!(*constant.input_jacobian(), SMatrix::<f64, 2, 2>::zeros());
    let x = SVector::from([0.4, -0.5]);
    let (a, c) = (
        at_target.control(&x).unwrap(),
        constant.control(&x).unwrap(),
    );
    assert!((a - c).amax() > 1e-3, "{a} against {c}");
    assert_eq!(at_target.linearisation(), InputLinearisation::AtTarget);
}

#[test]
fn invalid_tuning_is_a_typed_error() {
    let plant = Linear::default();
    let base = linear_cost(1.0, 1.0, 0.5);
    let err = |c: CostSpec<1, 1>| FlopController::new(plant, c).unwrap_err();
    assert_eq!(
        err(CostSpec { dtau: 0.0, ..base }),
        FlopError::InvalidDtau(0.0)
    );
    assert_eq!(
        err(CostSpec { dtau: -1.0, ..base }),
        FlopError::InvalidDtau(-1.0)
    );
    assert!(
        matches!(err(CostSpec { dtau: f64::NAN, ..base }), FlopError::InvalidDtau(v) if v.is_nan())
    );
    assert_eq!(
        err(CostSpec {
            r: SMatrix::from([[0.0]]),
            ..base
        }),
        FlopError::NotPositiveDefinite
    );
    assert_eq!(
        err(CostSpec {
            r: SMatrix::from([[-2.0]]),
            ..base
        }),
        FlopError::NotPositiveDefinite
    );
    assert!(matches!(
        err(CostSpec {
            q: SMatrix::from([[-1.0]]),
            ..base
        }),
        FlopError::NotPositiveSemiDefinite { matrix: "Q", .. }
    ));
    assert!(matches!(
        err(CostSpec {
            q: SMatrix::from([[f64::INFINITY]]),
            ..base
        }),
        FlopError::NonFiniteSetting { .. }
    ));
    assert!(matches!(
        err(CostSpec {
            s: SMatrix::from([[-1.0]]),
            ..base
        }),
        FlopError::NotPositiveSemiDefinite { matrix: "S", .. }
    ));

    let two = Drifting::default_cost();
    let asym = CostSpec {
        r: SMatrix::from([[1.0]]),
        q: SMatrix::from([[1.0, 0.5], [0.0, 1.0]]),
        ..two
    };
    assert!(matches!(
        FlopController::new(Drifting::default(), asym).unwrap_err(),
        FlopError::NotSymmetric { matrix: "Q", .. }
    ));
    // S together with g(u) is not a law of the thesis.
    let both = CostSpec {
        s: SMatrix::from([[1.0]]),
        ..Penalised::default_cost()
    };
    assert!(matches!(
        FlopController::new(Penalised::default(), both).unwrap_err(),
        FlopError::UnsupportedCost { .. }
    ));
}

#[test]
fn unreachable_target_is_a_typed_error() {
    let e = FlopController::new(Drifting::default(), Drifting::default_cost()).unwrap_err();
    assert!(
        matches!(e, FlopError::TargetNotEquilibrium { residual } if (residual - 1.0).abs() < 1e-12),
        "{e:?}"
    );
}

#[test]
fn bad_states_are_typed_errors_not_nans() {
    let mut flop = FlopController::new(ScalarTanh::default(), ScalarTanh::default_cost()).unwrap();
    assert!(matches!(
        flop.control(&SVector::from([f64::NAN])),
        Err(FlopError::NonFiniteState { index: 0, .. })
    ));
    assert!(matches!(
        flop.control(&SVector::from([f64::INFINITY])),
        Err(FlopError::NonFiniteState { index: 0, .. })
    ));
    // On the cart-pole's fast path (structured solve, INPUT_ROWS): the first bad entry
    // is named, whichever it is, and a state entry whose costate cannot reach u is
    // still checked.
    let mut eq84 = CartPole::default_cost();
    eq84.s = SMatrix::zeros();
    assert_eq!(
        <CartPole as Plant<4, 1>>::INPUT_ROWS,
        [false, false, true, true],
        "the force acts on v and ω only"
    );
    let mut cart = FlopController::new(CartPole::default(), eq84).unwrap();
    for index in 0..4 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut x = SVector::from([0.1, 0.2, 0.3, 0.4]);
            x[index] = bad;
            match cart.control(&x) {
                Err(FlopError::NonFiniteState { index: i, value }) => {
                    assert_eq!(i, index);
                    assert!(value.is_nan() == bad.is_nan());
                }
                other => panic!("{other:?} for {bad} at {index}"),
            }
        }
    }
    // x tanh x overflows nothing here, but a huge state makes the law's output huge,
    // still finite or reported.
    match flop.control(&SVector::from([1e300])) {
        Ok(u) => assert!(u[0].is_finite()),
        Err(e) => assert!(matches!(
            e,
            FlopError::NonFiniteOutput | FlopError::SingularSystem { .. }
        )),
    }
}

#[test]
fn singular_system_matrix_is_a_typed_error() {
    // Φᵀ + G = a − 1/Δτ = 0 when Δτ = 1/a.
    let plant = Linear {
        params: LinearParams { a: 2.0, b: 1.0 },
    };
    let mut flop = FlopController::new(plant, linear_cost(1.0, 1.0, 0.5)).unwrap();
    let e = flop.control(&SVector::from([1.0])).unwrap_err();
    assert!(
        matches!(e, FlopError::SingularSystem { pivot_ratio } if pivot_ratio == 0.0),
        "{e:?}"
    );
    // Singular up to rounding: a − 1/Δτ has cancelled to one ulp of a.
    let plant = Linear {
        params: LinearParams {
            a: 2.0 + 4.0 * f64::EPSILON,
            b: 1.0,
        },
    };
    let mut flop = FlopController::new(plant, linear_cost(1.0, 1.0, 0.5)).unwrap();
    let e = flop.control(&SVector::from([1.0])).unwrap_err();
    assert!(
        matches!(e, FlopError::SingularSystem { pivot_ratio } if pivot_ratio > 0.0 && pivot_ratio < 1e-12),
        "{e:?}"
    );
    // A little further from singular the law answers.
    let plant = Linear {
        params: LinearParams {
            a: 2.0 + 1e-6,
            b: 1.0,
        },
    };
    let mut flop = FlopController::new(plant, linear_cost(1.0, 1.0, 0.5)).unwrap();
    assert!(flop.control(&SVector::from([1.0])).is_ok());
}

#[test]
fn the_scalar_scenario_reaches_the_target() {
    let traj = models::scalar::run_flop(-1.0 / models::scalar::g0()).unwrap();
    let last = traj.x.last().unwrap()[0];
    assert!((last - 1.0).abs() < 1e-3, "x(T) = {last}");
    // The trajectory crosses the origin, where the linearisation is poorest.
    assert!(traj.x.iter().any(|x| x[0] > 0.0) && traj.x[0][0] < 0.0);
}

#[test]
fn thesis_claim_tuned_flop_beats_lqr_at_every_instant_not_only_at_t() {
    // Thesis §2.5 (~line 684): J_FLOP(t) < J_LQR(t) for every t, not only at T. Measured:
    // with the best Δτ of the sweep it holds at every one of the 5,000 samples after
    // t = 0 (both start at 0); with g0 of eq 45 FLOP leads until t ≈ 0.686 s and trails
    // after (its J(T) is 3.8 % above LQR's).
    use models::scalar;
    let lqr = scalar::run_lqr().unwrap();
    let sweep = scalar::sweep().unwrap();
    let best = scalar::run_flop(sweep.best_dtau).unwrap();
    let g0 = scalar::run_flop(-1.0 / scalar::g0()).unwrap();
    assert_eq!(best.t, lqr.t);
    assert_eq!((best.cost[0], lqr.cost[0]), (0.0, 0.0));
    for k in 1..lqr.t.len() {
        assert!(
            best.cost[k] < lqr.cost[k],
            "t = {}: FLOP {} ≥ LQR {}",
            lqr.t[k],
            best.cost[k],
            lqr.cost[k]
        );
    }
    let crossing = (1..lqr.t.len())
        .find(|&k| g0.cost[k] > lqr.cost[k])
        .map(|k| lqr.t[k])
        .expect("FLOP with g0 ends above LQR");
    assert!(
        (crossing - 0.686).abs() < 0.01,
        "g0 crosses LQR at {crossing}"
    );
    assert!((1..lqr.t.len())
        .filter(|&k| lqr.t[k] >= crossing)
        .all(|k| g0.cost[k] > lqr.cost[k]));
}

#[test]
fn thesis_claim_tuned_flop_beats_lqr_on_the_scalar_plant() {
    // Thesis §2.5: FLOP with a tuned g beats LQR on ẋ = x tanh x + u. Measured here
    // (x0 = −1, T = 5 s): FLOP best Δτ ≈ 0.394 gives J ≈ 0.7543, LQR J ≈ 0.7606,
    // FLOP with g0 J ≈ 0.7895.
    use models::scalar;
    let lqr = scalar::summary(&scalar::run_lqr().unwrap());
    let g0 = scalar::summary(&scalar::run_flop(-1.0 / scalar::g0()).unwrap());
    let sweep = scalar::sweep().unwrap();
    let (dtau, best) = (sweep.best_dtau, sweep.best.clone());
    assert!(
        best.final_cost < lqr.final_cost,
        "FLOP best {best:?} vs LQR {lqr:?}"
    );
    assert!(
        g0.final_cost > lqr.final_cost,
        "FLOP g0 {g0:?} vs LQR {lqr:?}"
    );
    assert!((best.final_cost - 0.7543).abs() < 1e-3 && (lqr.final_cost - 0.7606).abs() < 1e-3);
    assert!((dtau - 0.394).abs() < 0.01, "best Δτ {dtau}");
    // Δτ ≥ 1/max Φ ≈ 0.83 makes Φ(x) − 1/Δτ vanish on the path: all those runs fail
    // or never settle; below, the runs that settle form one interval (small Δτ is too
    // weak a gain to settle within the horizon).
    let max_phi = (0..=4000)
        .map(|k| -2.0 + k as f64 * 1e-3)
        .map(|x: f64| x.tanh() + x / x.cosh().powi(2))
        .fold(0.0, f64::max);
    let grid = scalar::sweep_grid();
    let bad: Vec<bool> = grid
        .iter()
        .map(|d| sweep.failed.contains(d) || sweep.unsettled.contains(d))
        .collect();
    for (d, b) in grid.iter().zip(&bad) {
        assert!(
            *d <= 1.0 / max_phi || *b,
            "Δτ = {d} beyond 1/max Φ = {} settled",
            1.0 / max_phi
        );
    }
    let first = bad.iter().position(|b| !b).unwrap();
    let last = bad.iter().rposition(|b| !b).unwrap();
    assert!(
        bad[first..=last].iter().all(|b| !b),
        "the settling Δτ form one interval"
    );
    assert!(grid[last] < 1.0 / max_phi && grid[first] < 0.3);
}

#[test]
fn a_cost_without_an_equilibrium_takes_an_input_reference() {
    // ẋ = v + 1 has no equilibrium; eq 111's form (u_T given) still has its law:
    // (Φᵀ + G) λ = Q (x − x_T), u = u_ref + R⁻¹ Bᵀ λ.
    let cost = Drifting::default_cost();
    assert!(matches!(
        FlopController::new(Drifting::default(), cost),
        Err(FlopError::TargetNotEquilibrium { .. })
    ));
    let u_ref = SVector::from([0.25]);
    let mut flop = FlopController::with_input_reference(
        Drifting::default(),
        cost,
        InputLinearisation::AtTarget,
        u_ref,
    )
    .expect("no equilibrium is needed");
    let x = SVector::from([0.7, -0.4]);
    let u = flop.control(&x).expect("a finite input");
    let phi = Drifting::default().drift_jacobian(&x);
    let g = -SMatrix::<f64, 2, 2>::identity() / cost.dtau;
    let lambda = (phi.transpose() + g)
        .lu()
        .solve(&(cost.q * (x - cost.target)))
        .expect("regular");
    let b = Drifting::default().input_matrix(&x);
    let expected = u_ref + cost.r.try_inverse().expect("R ≻ 0") * b.transpose() * lambda;
    assert!((u - expected).amax() < 1e-14, "{u} against {expected}");
    assert!(matches!(
        FlopController::with_input_reference(
            Drifting::default(),
            cost,
            InputLinearisation::AtTarget,
            SVector::from([f64::NAN])
        ),
        Err(FlopError::NonFiniteSetting { .. })
    ));
}

#[test]
fn input_limits_clamp_the_input_and_bad_limits_are_typed_errors() {
    // ẋ = x + u with Δτ = 0.5: λ = (1 − 2)⁻¹ x, u = −x.
    let mut flop = FlopController::new(Linear::default(), linear_cost(1.0, 1.0, 0.5)).unwrap();
    let x = SVector::from([5.0]);
    let free = flop.control(&x).unwrap()[0];
    assert!((free + 5.0).abs() < 1e-14, "the unclamped input {free}");
    flop.set_input_limits(SVector::from([-1.0]), SVector::from([1.0]))
        .unwrap();
    assert_eq!(flop.control(&x).unwrap()[0], -1.0);
    assert_eq!(
        flop.last_input()[0],
        -1.0,
        "the clamped input is the last input"
    );
    assert_eq!(flop.control(&SVector::from([0.1])).unwrap()[0], free / 50.0);
    for (lo, hi) in [(1.0, -1.0), (f64::NAN, 1.0), (0.0, f64::NAN)] {
        assert!(matches!(
            flop.set_input_limits(SVector::from([lo]), SVector::from([hi])),
            Err(FlopError::InvalidInputLimits { index: 0, .. })
        ));
    }
}

#[test]
fn a_failed_re_linearised_step_does_not_poison_the_steps_after_it() {
    let mut flop = FlopController::with_linearisation(
        Bilinear::default(),
        Bilinear::default_cost(),
        InputLinearisation::EveryStep,
    )
    .expect("controller");
    assert_eq!(*flop.target_input(), SVector::from([1.0]));
    // Every input clamped to 2, the input at which the re-linearised system is singular.
    flop.set_input_limits(SVector::from([2.0]), SVector::from([2.0]))
        .expect("limits");
    let x = SVector::from([0.5]);
    // Linearised at u_T = 1: Φ̃ + g = −1, a step (1.25, clamped to 2).
    assert_eq!(flop.control(&x).expect("a step at u_T")[0], 2.0);
    assert_eq!(*flop.last_input(), SVector::from([2.0]));
    // Linearised at ū = 2: Φ̃ + g = 0.
    assert!(
        matches!(flop.control(&x), Err(FlopError::SingularSystem { .. })),
        "at ū = 2 the system is singular"
    );
    // The failure forgot ū = 2: the next step is linearised at u_T again, and succeeds
    // (without the reset, every later step would fail the same way).
    assert_eq!(*flop.last_input(), *flop.target_input());
    assert_eq!(flop.control(&x).expect("a step after the failure")[0], 2.0);
}
