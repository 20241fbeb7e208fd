use flop_runtime::plant;

// An actuator's equation is generated; writing one is an error.
plant! {
    Bad {
        state { x }
        input { thrust: actuator(k = 0.0) }
        dynamics {
            der(x) = -x + thrust.sin();
            der(thrust) = 1.0;
        }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
