use flop_runtime::plant;

plant! {
    Bad {
        params { m: 2.0 }
        state { x }
        input { u }
        dynamics { der(x) = -m * x ^ 2 + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
