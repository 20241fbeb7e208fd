use flop_runtime::plant;

// A misspelt state kind says which kinds exist.
plant! {
    Pendulum {
        state { theta: angel, omega }
        input { torque }
        dynamics { der(theta) = omega; der(omega) = -theta.sin() + torque; }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
