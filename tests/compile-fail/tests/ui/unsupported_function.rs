use flop_runtime::plant;

plant! {
    Bad {
        state { x }
        input { u }
        dynamics { der(x) = x.log(10.0) + x.cbrt() + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
