use flop_runtime::plant;

plant! {
    Bad {
        params { b: 10.0 }
        state { x, y }
        input { u }
        fn scaled(s) = b * s;
        fn magic(s, b, c) = (c * (b * s).atan()).sin();
        fn pair(a) = (a, 2.0 * a);
        dynamics {
            let (p, q, r) = pair(x);
            der(x) = magic(x, b) + scaled(y) + u;
            der(y) = pair(y) + p + q + r;
        }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

fn main() {}
