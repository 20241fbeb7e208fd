//! A freestanding executable that uses flop as firmware does: no `std`, no allocator,
//! no unwinding, its own entry point. It links `no-std-check`'s pendulum plant and its
//! FLOP controller (flop-runtime without `std`, the maths from the `libm` crate), runs
//! the closed loop for 30 s of simulated time and exits with 0 if the pendulum settled
//! at its target, non-zero otherwise.
//!
//! No bare-metal target is installed on our CI machine, so this is linked for the host
//! with the C runtime as its start-up code, as firmware is linked with its vendor's
//! start-up code. CI runs it and checks with `nm` that the image imports nothing but
//! that start-up (`__libc_start_main`) and, if a panic is reachable, `abort` (the panic
//! handler): no allocator, no `memcpy`, no maths library.

#![no_std]
#![no_main]

use flop_runtime::{Plant, SVector};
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

/// The control and integration period, s, and the run's length in periods (30 s).
const PERIOD: f64 = 1e-3;
const STEPS: usize = 30_000;

/// The program's entry, called by the C start-up code with C's `main` signature. Exit
/// codes: 0 settled at the target; 1 did not settle; 2 the controller could not be
/// built; 3 a control step failed.
#[no_mangle]
pub extern "C" fn main(_argc: i32, _argv: *const *const u8) -> i32 {
    let Ok(mut controller) = controller() else {
        return 2;
    };
    let plant = *controller.plant();
    let target = controller.cost().target;
    let mut x = SVector::from([0.0, 0.0]);
    for _ in 0..STEPS {
        let Ok(torque) = step(&mut controller, x[0], x[1]) else {
            return 3;
        };
        // Semi-implicit Euler of the plant's own generated equations, ẋ = φ(x) + h(x) u:
        // the rate ω first, then the angle with the new ω.
        let rate = plant.drift(&x) + plant.input_matrix(&x) * SVector::from([torque]);
        x[1] += PERIOD * rate[1];
        x[0] += PERIOD * x[1];
    }
    if libm::fabs(x[0] - target[0]) < 1e-3 && libm::fabs(x[1]) < 1e-3 {
        0
    } else {
        1
    }
}
