//! The closed loop linearised at the target (`flop_runtime::local_loop`, issue 36,
//! item 4) against the closed forms: the scalar law, the LQR-matched G, the double
//! integrator decoupled by R = ρ BᵀB; and what it warns of.

use flop_runtime::local_loop::{local_loop, Pole};
use flop_runtime::{lqr_design, plant, FlopController, Plant, SMatrix, SVector};
use models::cartpole::CartPole;

plant! {
    /// ẋ = a x + b u.
    Line {
        params { a: -0.5, b: 2.0 }
        state { x }
        input { u }
        dynamics { der(x) = a * x + b * u; }
        cost { target { x: 1.0 } Q = diag(4.0); R = diag(1.0); dtau = 0.2; }
    }
}

plant! {
    /// Two coupled masses: q̈ = M⁻¹ u with a constant, non-diagonal mass matrix
    /// M = [[2, 0.5], [0.5, 1]], M⁻¹ = [[1, −0.5], [−0.5, 2]] / 1.75.
    Coupled {
        state { p1, p2, v1, v2 }
        input { f1, f2 }
        dynamics {
            der(p1) = v1;
            der(p2) = v2;
            der(v1) = (f1 - 0.5 * f2) / 1.75;
            der(v2) = (2.0 * f2 - 0.5 * f1) / 1.75;
        }
        cost {
            target { p1: 0.3, p2: -0.2, v1: 0.0, v2: 0.0 }
            Q = diag(900.0, 400.0, 60.0, 40.0);
            R = diag(1.0, 1.0);
            dtau = 0.1;
        }
    }
}

fn close(p: &Pole, re: f64, im: f64, tol: f64) -> bool {
    (p.re - re).abs() <= tol * (1.0 + re.abs()) && (p.im - im).abs() <= tol * (1.0 + im.abs())
}

#[test]
fn the_scalar_pole_is_a_plus_b_k() {
    let flop = FlopController::new(Line::default(), Line::default_cost()).unwrap();
    let local = local_loop(&flop).unwrap();
    let (a, b, q, r, dtau) = (-0.5, 2.0, 4.0, 1.0, 0.2);
    let k = b / r * q / (a - 1.0 / dtau);
    assert_eq!(local.poles.len(), 1);
    assert!(close(&local.poles[0], a + b * k, 0.0, 1e-7), "{local}");
    assert!(close(&local.open_loop[0], a, 0.0, 1e-7), "{local}");
    assert!(local.is_stable());
    assert!(local.warnings(Some(0.01)).is_empty());
    // Δτ = 2 on an unstable plant (a = 1): a − 1/Δτ = 0.5 > 0 turns the gain round,
    // k = (2/1)·4/0.5 = 16 and a pole at 1 + 2·16 = 33.
    let mut unstable = Line::default();
    unstable.params.a = 1.0;
    let mut cost = Line::default_cost();
    cost.dtau = 2.0;
    let local = local_loop(&FlopController::new(unstable, cost).unwrap()).unwrap();
    assert!(!local.is_stable());
    assert!(close(&local.poles[0], 33.0, 0.0, 1e-7), "{local}");
    let warnings = local.warnings(None);
    assert!(warnings[0].starts_with("unstable"), "{warnings:?}");
}

#[test]
fn the_lqr_matched_g_has_the_lqr_poles() {
    // The cart-pole without its swing-up potential (whose curvature at the top would
    // add to Q): the LQR-matched G is LQR on the linearisation, so its poles are
    // eig(A − B K).
    let mut plant = CartPole::default();
    plant.params.k1 = 0.0;
    plant.params.k2 = 0.0;
    plant.params.k3 = 0.0;
    let mut cost = models::cartpole::catch_cost();
    cost.q = SMatrix::from_diagonal(&SVector::from([1.0, 20.0, 1.0, 1.0]));
    let design = lqr_design(&plant, &cost).unwrap();
    let a_cl = design.linearisation.a - design.linearisation.b * design.controller.gain;
    let mut expected: Vec<(f64, f64)> = a_cl
        .complex_eigenvalues()
        .iter()
        .map(|v| (v.re, v.im))
        .collect();
    expected.sort_by(|p, q| q.0.total_cmp(&p.0).then(q.1.total_cmp(&p.1)));
    let matched = FlopController::lqr_matched(plant, cost).unwrap();
    let local = local_loop(&matched).unwrap();
    for (p, (re, im)) in local.poles.iter().zip(&expected) {
        assert!(close(p, *re, *im, 1e-5), "{local}\nLQR: {expected:?}");
    }
    // The same Q and R with G = −I/Δτ are not LQR: other poles.
    let plain = local_loop(&FlopController::new(plant, cost).unwrap()).unwrap();
    let apart = plain
        .poles
        .iter()
        .zip(&expected)
        .map(|(p, (re, im))| (p.re - re).hypot(p.im - im))
        .fold(0.0, f64::max);
    assert!(apart > 0.1, "{plain}");
}

#[test]
fn r_proportional_to_b_transpose_b_decouples_a_double_integrator_into_pd_loops() {
    // With R = ρ BᵀB, v̇ = −(Δτ² Q_p e + Δτ Q_v ė)/ρ per coordinate (docs/tuning.md): each
    // joint's poles are the roots of s² + (Δτ q_v/ρ) s + Δτ² q_p/ρ, whatever M is.
    let plant = Coupled::default();
    let mut cost = Coupled::default_cost();
    let b = plant.input_matrix(&cost.target);
    let rho = 0.5;
    cost.r = b.transpose() * b * rho;
    let local = local_loop(&FlopController::new(plant, cost).unwrap()).unwrap();
    let dtau = cost.dtau;
    let mut expected = Vec::new();
    for (qp, qv) in [(900.0, 60.0), (400.0, 40.0)] {
        let (c1, c0): (f64, f64) = (dtau * qv / rho, dtau * dtau * qp / rho);
        let disc = c1 * c1 - 4.0 * c0;
        if disc >= 0.0 {
            expected.push((-c1 / 2.0 + disc.sqrt() / 2.0, 0.0));
            expected.push((-c1 / 2.0 - disc.sqrt() / 2.0, 0.0));
        } else {
            expected.push((-c1 / 2.0, (-disc).sqrt() / 2.0));
            expected.push((-c1 / 2.0, -(-disc).sqrt() / 2.0));
        }
    }
    expected.sort_by(|p, q| q.0.total_cmp(&p.0).then(q.1.total_cmp(&p.1)));
    for (p, (re, im)) in local.poles.iter().zip(&expected) {
        assert!(close(p, *re, *im, 1e-6), "{local}\nexpected {expected:?}");
    }
    // A diagonal R couples the joints: other poles.
    let coupled =
        local_loop(&FlopController::new(plant, Coupled::default_cost()).unwrap()).unwrap();
    assert!(
        coupled
            .poles
            .iter()
            .zip(&expected)
            .any(|(p, (re, im))| (p.re - re).hypot(p.im - im) > 0.1),
        "{coupled}"
    );
}

#[test]
fn a_pole_too_fast_for_the_period_is_named_and_disturbances_are_left_out() {
    // The arm with a diagonal R: the elbow's pole near −1.3e5 /s, which a 1 kHz loop
    // turns into chattering between the limits.
    let model = arm::Arm::default();
    let mut cost = arm::weights_at(&model, [0.3, 1.2]);
    cost.r = SMatrix::from_diagonal(&SVector::from([0.01, 0.01]));
    cost.q = SMatrix::from_diagonal(&SVector::from([400.0, 400.0, 8.0, 8.0, 0.0, 0.0]));
    let local = local_loop(&FlopController::new(model, cost).unwrap()).unwrap();
    assert_eq!(local.states, [0, 1, 2, 3]);
    assert_eq!(local.names, ["q1", "q2", "w1", "w2"]);
    assert!(local.is_stable(), "{local}");
    let fastest = local.poles.last().unwrap();
    assert!(fastest.re < -1e4, "{local}");
    let warnings = local.warnings(Some(1e-3));
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with("too fast for the loop's period 0.001 s")),
        "{warnings:?}"
    );
    // The example's R = BᵀB: every pole slower than 50 /s, nothing to warn of.
    let tuned = arm::weights_at(&model, [0.3, 1.2]);
    let local = local_loop(&FlopController::new(model, tuned).unwrap()).unwrap();
    assert!(local.poles.iter().all(|p| p.frequency() < 50.0), "{local}");
    assert!(local.warnings(Some(1e-3)).is_empty(), "{local}");
    println!("{local}");
}

/// The worked example of `docs/tuning.md`: at the top, the cart-pole's LQR weights with
/// eq 84 (G = −I/Δτ) are unstable for every Δτ tried, and with the min-norm g0 of
/// eq 65-66 too; the S-weighted law (eq 97) with the thesis's S, and the LQR-matched G,
/// are stable.
#[test]
fn the_cart_pole_at_the_top_needs_s_or_the_lqr_matched_g() {
    use flop_runtime::tuning::min_norm_g0;
    let mut plant = CartPole::default();
    plant.params.k1 = 0.0;
    plant.params.k2 = 0.0;
    plant.params.k3 = 0.0;
    let cost = models::cartpole::catch_cost();
    for dtau in [0.05, 0.1, 0.26, 0.5, 1.0, 2.0] {
        let mut c = cost;
        c.dtau = dtau;
        let local = local_loop(&FlopController::new(plant, c).unwrap()).unwrap();
        assert!(!local.is_stable(), "Δτ = {dtau}: {local}");
    }
    let design = lqr_design(&plant, &cost).unwrap();
    let g0 = min_norm_g0(
        &design.linearisation.a,
        &design.linearisation.b,
        &cost.q,
        &cost.r,
    )
    .unwrap();
    let mut c = cost;
    c.dtau = g0.dtau;
    let local = local_loop(&FlopController::new(plant, c).unwrap()).unwrap();
    assert!(!local.is_stable(), "eq 65-66's Δτ = {}: {local}", g0.dtau);
    // The swing-up potential's curvature at the top does not save eq 84 either.
    let local = local_loop(&FlopController::new(CartPole::default(), cost).unwrap()).unwrap();
    assert!(!local.is_stable(), "{local}");
    // Eq 97 with the thesis's S: stable, its slowest mode the cart's position.
    let weighted =
        local_loop(&FlopController::new(CartPole::default(), CartPole::default_cost()).unwrap())
            .unwrap();
    assert!(weighted.is_stable(), "{weighted}");
    let slowest = weighted.poles[0];
    assert!(slowest.time_constant() > 5.0, "{weighted}");
    let matched = local_loop(&FlopController::lqr_matched(plant, cost).unwrap()).unwrap();
    assert!(matched.is_stable(), "{matched}");
    println!("eq 97 at the top:\n{weighted}\nthe LQR-matched G:\n{matched}");
}
