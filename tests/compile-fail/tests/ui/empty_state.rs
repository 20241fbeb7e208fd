use flop_runtime::plant;

plant! {
    Bad {
        state { }
        input { u }
        dynamics { }
        cost { Q = diag(); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
