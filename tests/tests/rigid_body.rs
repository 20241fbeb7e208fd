//! The 13-state rigid body of `common/rigid_body.rs` (the MRI robot's structure, eq
//! 138-147, with round data): every derivative against num-dual and finite differences,
//! and the re-linearised controller.

mod common;

use common::oracle::check_model;
use common::rigid_body::RigidBody13;
use flop_runtime::{FlopController, InputLinearisation, Plant, SVector};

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
    // rest, atan2(w, u) has no derivative (0/0) and the law reports the non-finite
    // entry of the Jacobian, named, rather than a NaN or a "singular system".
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
    let at_rest_error = flop.control(&at_rest).unwrap_err();
    assert!(
        matches!(
            at_rest_error,
            flop_runtime::FlopError::NonFiniteModel {
                quantity: "the Jacobian ∂f/∂x",
                ..
            }
        ),
        "{at_rest_error}"
    );
    println!("at rest: {at_rest_error}");
    flop.reset();
    let u = flop.control(&x).expect("a finite input");
    assert!(u.iter().all(|v| v.is_finite()));
    assert!(u[0] > 0.0, "pushes towards +x: {u:?}");
    // The input Jacobian of the re-linearisation is non-zero here: the body
    // turns the world force with its attitude.
    assert!(plant.input_jacobian(&x, &u).amax() > 0.0);
    assert!(
        !<RigidBody13 as Plant<13, 3>>::INPUT_ROWS[0],
        "no force acts on px directly"
    );
}
