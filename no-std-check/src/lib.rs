//! A `#![no_std]` crate that uses flop as firmware would: a plant of its own, its
//! controller built once, one control step per call. Building it (`cargo build -p
//! no-std-check`) checks that `flop-runtime` without `std` and the generated code
//! compile with `core` only: no `std`, no allocator.

#![no_std]

use flop_runtime::{plant, FlopController, FlopError, Plant, SVector};

plant! {
    /// A pendulum on a cart-free pivot with a torque motor: every function the
    /// generated code calls (sin, cos, exp, powi, tanh, sqrt) goes through `libm`.
    pub Pendulum {
        params { g: 9.81, l: 0.4, b: 0.05 }
        state { theta, omega }
        input { torque }
        dynamics {
            der(theta) = omega;
            der(omega) = -g / l * theta.sin() - b * omega.tanh() + torque;
        }
        cost {
            target { theta: 0.5, omega: 0.0 }
            Q = diag(100.0, 10.0);
            R = diag(1.0);
            penalty = 0.1 * (theta.cos().powi(2) + 1.0).sqrt() - (-(omega.powi(2))).exp();
            dtau = 0.1;
        }
    }
}

/// The controller of the check: built once.
pub fn controller() -> Result<FlopController<Pendulum, 2, 1>, FlopError> {
    FlopController::new(Pendulum::default(), Pendulum::default_cost())
}

/// One control step, as an interrupt handler would run it.
pub fn step(
    controller: &mut FlopController<Pendulum, 2, 1>,
    theta: f64,
    omega: f64,
) -> Result<f64, FlopError> {
    controller
        .control(&SVector::from([theta, omega]))
        .map(|u| u[0])
}
