use flop_runtime::plant;

plant! {
    Bad {
        params { k: 1.0 }
        state { x }
        input { u }
        dynamics { der(x) = -k * y + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
