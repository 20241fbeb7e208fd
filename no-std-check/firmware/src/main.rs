//! A freestanding executable that uses flop as firmware does: no `std`, no allocator,
//! no unwinding, its own entry point. It links `no-std-check`'s pendulum plant and its
//! FLOP controller (flop-runtime without `std`, the maths from the `libm` crate), runs
//! the closed loop for 30 s of simulated time and exits with 0 if the pendulum settled
//! at its target, non-zero otherwise.
//!
//! No bare-metal target is installed on our CI machine, so this is linked for the host
//! with the C runtime as its start-up code, as firmware is linked with its vendor's
//! start-up code. CI runs it and checks with `nm` that the image imports nothing but
//! that start-up (`__libc_start_main`) and `abort` (the panic handler): no allocator,
//! no `memcpy`, no maths library.

#![no_std]
#![no_main]

use no_std_check::{controller, step};

#[link(name = "c")]
extern "C" {
    /// C's `void abort(void)`.
    fn abort() -> !;
}

/// Panics end the program, as a firmware's fault handler would.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // SAFETY: `abort` is the C library's `void abort(void)`, declared with that
    // signature: it takes no arguments, has no preconditions and does not return.
    unsafe { abort() }
}

/// The pendulum's parameters, as the plant's defaults (`no_std_check::Pendulum`).
const GRAVITY_OVER_LENGTH: f64 = 9.81 / 0.4;
const DAMPING: f64 = 0.05;
/// The control and integration period, s, and the run's length in periods (30 s).
const PERIOD: f64 = 1e-3;
const STEPS: usize = 30_000;
/// The controller's target angle, rad (the plant's cost).
const TARGET: f64 = 0.5;

/// The program's entry, called by the C start-up code with C's `main` signature. Exit
/// codes: 0 settled at the target; 1 did not settle; 2 the controller could not be
/// built; 3 a control step failed.
#[no_mangle]
pub extern "C" fn main(_argc: i32, _argv: *const *const u8) -> i32 {
    let Ok(mut controller) = controller() else {
        return 2;
    };
    let (mut theta, mut omega) = (0.0f64, 0.0f64);
    for _ in 0..STEPS {
        let Ok(torque) = step(&mut controller, theta, omega) else {
            return 3;
        };
        // Semi-implicit Euler of the plant's own equations.
        omega += PERIOD
            * (-GRAVITY_OVER_LENGTH * libm::sin(theta) - DAMPING * libm::tanh(omega) + torque);
        theta += PERIOD * omega;
    }
    if libm::fabs(theta - TARGET) < 1e-3 && libm::fabs(omega) < 1e-3 {
        0
    } else {
        1
    }
}
