use flop_runtime::plant;

plant! {
    Bad {
        params { k: 2.0 }
        state { x }
        input { u }
        dynamics { der(x) = u; der(k) = 1.0; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
