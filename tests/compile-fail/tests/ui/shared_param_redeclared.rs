use flop_runtime::{plant, Plant};

plant! {
    shared car {
        params { m: 1000.0 }
    }
    pub Cruise {
        params { m: 1200.0, drag: 0.4 }
        state { v }
        input { f }
        dynamics { der(v) = (f - drag * v * v) / m; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
    pub Other {
        state { x }
        input { u }
        dynamics { der(x) = u / m; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {
    // The stub keeps the rest of the crate compiling: only the real error is shown.
    let _ = Cruise::default().params.m;
    let _ = Other::default_cost();
}
