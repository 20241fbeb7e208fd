use flop_runtime::plant;

plant! {
    Bad {
        state { x, v }
        input { u }
        dynamics { der(x) = v; der(v) = u; }
        cost { Q = diag(1.0, 2.0, 3.0); R = [[1.0, 0.0], [0.0, 1.0]]; dtau = 0.1; }
    }
}

fn main() {}
