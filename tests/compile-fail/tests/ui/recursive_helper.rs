use flop_runtime::plant;

plant! {
    Bad {
        state { x }
        input { u }
        fn wind(a) = unwind(a) + 1.0;
        fn unwind(a) = 0.5 * wind(a);
        dynamics { der(x) = wind(x) + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
