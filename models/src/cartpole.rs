//! The cart-pole of thesis §2.8 (eq 90-92), as sketched in the DSL target. Its
//! swing-up scenario, with the S-weighted law, comes with the laws that need it.

use flop_runtime::plant;

plant! {
    /// Cart-pole on a rail (thesis section 2.8, eq 90-92); θ = 0 is upright.
    pub CartPole {
        params {
            m_cart: 1.0,          // cart mass [kg]
            m_pole: 0.1,          // pole mass [kg]
            l: 0.5,               // pole length [m]
            g: 9.81,
            k1: 80.0, k2: 4.0, k3: 4.0,
            a1: 0.125, a2: 50.0, a3: 50.0,
        }
        state { x, theta, v, omega }
        input { force }
        dynamics {
            let s = theta.sin();
            let c = theta.cos();
            let den = m_cart + m_pole * s.powi(2);
            der(x) = v;
            der(theta) = omega;
            der(v) = (force + m_pole * s * (l * omega.powi(2) - g * c)) / den;
            der(omega) = (g * s - c * der(v)) / l;
        }
        cost {
            target { x: 0.0, theta: 0.0, v: 0.0, omega: 0.0 }
            Q = diag(10.0, 0.0, 8.0, 0.0);
            S = diag(24.0, 100.0, 22.0, 0.0);
            R = diag(1.0);
            penalty = -k1 * (-a1 * theta.powi(2)).exp()
                    + k2 * (-a2 * (theta + PI).powi(2)).exp()
                    + k3 * (-a3 * (theta - PI).powi(2)).exp();
            dtau = 0.05;
        }
    }
}
