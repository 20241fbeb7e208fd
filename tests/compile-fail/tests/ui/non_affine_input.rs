use flop_runtime::plant;

plant! {
    Bad {
        state { x, v }
        input { thrust }
        dynamics {
            der(x) = v;
            der(v) = -x + 0.5 * thrust.sin();
        }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
