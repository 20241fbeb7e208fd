//! The scalar nonlinear plant of thesis §2.5: ẋ = x·tanh(x) + u, regulated to x_T = 1.
//!
//! The thesis's Table 1 lost its initial state; we start at x0 = −1 so that the
//! trajectory crosses the origin, where the linearisation at x_T is poorest.

use flop_runtime::plant;

plant! {
    /// ẋ = x·tanh(x) + u (thesis §2.5), with q = 1, r = 0.1 and target x_T = 1.
    pub ScalarTanh {
        state { x }
        input { u }
        dynamics {
            der(x) = x * x.tanh() + u;
        }
        cost {
            target { x: 1.0 }
            Q = diag(1.0);
            R = diag(0.1);
            // Δτ = −1/g0 with g0 = −sqrt(a² + b²q/r) at the target (eq 45); the
            // scenario recomputes it from the plant, this is its value to 6 digits.
            dtau = 0.296225;
        }
    }
}

/// The initial state of the §2.5 scenario (chosen: Table 1 lost it).
pub const X0: f64 = -1.0;
/// The horizon of the §2.5 scenario [s].
pub const HORIZON: f64 = 5.0;
/// The integration and control step of the scenario [s].
pub const STEP: f64 = 1e-3;
