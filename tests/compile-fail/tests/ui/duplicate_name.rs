use flop_runtime::plant;

plant! {
    Bad {
        params { x: 1.0 }
        state { x, v }
        input { u }
        dynamics { der(x) = v; der(v) = u; }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
