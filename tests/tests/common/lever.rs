//! A lever driven by a motor whose torque gain depends on the angle, held against
//! gravity: at a target off the bottom u_T ≠ 0, and h depends on the state, so
//! 𝒜 = ∂(h u_T)/∂x ≠ 0 (the linearisations `AtTarget` and `Constant` differ). The
//! obstacle parameters are read by the penalty alone.

use flop_runtime::plant;

plant! {
    /// θ̈ = (−m g l sin θ + (k0 + k1 cos θ) τ) / (m l²), θ an angle.
    pub Lever {
        params {
            m: 1.0, l: 0.8, g: 9.81,
            k0: 2.0, k1: 0.5,
            theta_obs: 2.0,   // an obstacle on the circle [rad]
            w_obs: 0.0,       // its weight: off by default
        }
        state { theta: angle, omega }
        input { torque }
        dynamics {
            der(theta) = omega;
            der(omega) = (-m * g * l * theta.sin() + (k0 + k1 * theta.cos()) * torque) / (m * l * l);
        }
        cost {
            target { theta: 1.0 }
            Q = diag(10.0, 1.0);
            R = diag(0.5);
            dtau = 0.3;
            penalty = w_obs * (-4.0 * (theta - theta_obs).powi(2)).exp();
        }
    }
}
