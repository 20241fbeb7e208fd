use flop_runtime::plant;

// A disturbance state is constant in the model: its equation is the engine's.
plant! {
    Cart {
        state { x, v, push: disturbance }
        input { force }
        dynamics { der(x) = v; der(v) = force + push; der(push) = 0.0; }
        cost { Q = diag(1.0, 1.0, 0.0); R = diag(1.0); dtau = 0.1; }
    }
}

// And it must act somewhere, or no measurement finds it and no input cancels it.
plant! {
    Sled {
        state { x, v, drag: disturbance }
        input { force }
        dynamics { der(x) = v; der(v) = force; }
        cost { Q = diag(1.0, 1.0, 0.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
