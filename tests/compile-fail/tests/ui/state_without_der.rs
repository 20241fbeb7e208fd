use flop_runtime::plant;

plant! {
    Bad {
        state { x, v }
        input { u }
        dynamics { der(x) = v + u; }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
