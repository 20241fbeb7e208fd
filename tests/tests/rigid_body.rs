//! The 13-state rigid body of `common/rigid_body.rs` (the MRI robot's structure, eq
//! 138-147, with round data): every derivative against num-dual and finite differences,
//! and the re-linearised controller.

use crate::common;

use common::oracle::check_model;
use common::rigid_body::RigidBody13;
use flop_runtime::{FlopController, InputLinearisation, Plant, SMatrix, SVector};

#[test]
fn every_derivative_of_the_13_state_rigid_body_matches_num_dual() {
    // Measured: 1.7e-13 against num-dual, 5.8e-8 against central differences.
    let worst = check_model(&RigidBody13::default(), 200, 13, 1e-12, 1e-6);
    println!("RigidBody13 worst: {worst:?}");
}

#[test]
fn the_re_linearised_controller_steps_the_13_state_body() {
    // h(x) is the quaternion's rotation: re-linearised every step (eq 148-150), from a
    // state off the target, the law returns finite forces that push towards it. At
    // rest, atan2(w, u) has no derivative (0/0), but the fluid forces it enters,
    // ∝ v² f(α), have the derivative 0: atan2's partials at the origin are taken as 0
    // (docs/dsl.md, "Kinks"), so the Jacobian at rest is finite and true, and the law
    // steps.
    let plant = RigidBody13::default();
    let mut flop = FlopController::with_linearisation(
        plant,
        RigidBody13::default_cost(),
        InputLinearisation::EveryStep,
    )
    .expect("controller");
    let mut x = SVector::<f64, 13>::zeros();
    x[3] = 1.0;
    x[0] = -0.01; // 1 cm behind the target on the world x axis,
    x[7] = 0.01; // moving forward at 1 cm/s (at rest the angles of attack are 0/0)
    let mut at_rest = x;
    at_rest[7] = 0.0;
    // Central differences of drag ∝ −u|u| (the drag opposes the motion) are off by
    // O(h) where the true derivative is 0 (316 h for the pitch torque's: 3e-4 at the
    // usual h = 1e-6): with h = 1e-9 that is 3e-7, and rounding (entries up to 147,
    // 147 ε / h) adds up to 3e-5; measured 3.1e-6.
    let phi = plant.drift_jacobian(&at_rest);
    let h = 1e-9;
    let fd = SMatrix::<f64, 13, 13>::from_fn(|i, k| {
        let (mut p, mut m) = (at_rest, at_rest);
        p[k] += h;
        m[k] -= h;
        (plant.drift(&p)[i] - plant.drift(&m)[i]) / (2.0 * h)
    });
    assert!(
        (phi - fd).amax() < 3e-5,
        "{}\n{phi}\n{fd}",
        (phi - fd).amax()
    );
    let u_rest = flop.control(&at_rest).expect("a finite input at rest");
    assert!(u_rest.iter().all(|v| v.is_finite()));
    // At rest 1 cm behind the target it pushes towards it, and not sideways: nothing
    // is off the x-z plane (issue 37, item 14: this was checked for finiteness only).
    assert!(u_rest[0] > 0.0, "pushes towards +x at rest: {u_rest:?}");
    assert!(
        u_rest[1].abs() <= 1e-9 * u_rest.amax(),
        "no sideways push at rest: {u_rest:?}"
    );
    flop.reset();
    let u = flop.control(&x).expect("a finite input");
    assert!(u.iter().all(|v| v.is_finite()));
    assert!(u[0] > 0.0, "pushes towards +x: {u:?}");
    // Already moving towards the target, it pushes less than at rest (the velocity's
    // weight damps the approach).
    assert!(u[0] < u_rest[0], "{u:?} moving against {u_rest:?} at rest");
    // The input Jacobian of the re-linearisation is non-zero here: the body
    // turns the world force with its attitude.
    assert!(plant.input_jacobian(&x, &u).amax() > 0.0);
    assert!(
        !<RigidBody13 as Plant<13, 3>>::INPUT_ROWS[0],
        "no force acts on px directly"
    );
}
