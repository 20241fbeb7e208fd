use flop_runtime::plant;

// The DSL's newer constructs misused, one invocation each, in one case (one build):
// an angle state used other than periodically, two plants of one name, a `shared`
// block named as a plant's generated item, a tuple `let` binding a name twice, and
// named penalty terms (one named twice, one reading an input).

plant! {
    Swing {
        state { theta: angle, omega }
        input { u }
        dynamics {
            der(theta) = omega;
            der(omega) = -9.81 * theta.sin() + theta * theta + u;
        }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

plant! {
    Twin {
        state { x }
        input { u }
        dynamics { der(x) = u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
    Twin {
        state { y }
        input { u }
        dynamics { der(y) = -y + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

plant! {
    shared OneParams { params { k: 1.0 } }
    One {
        state { x }
        input { u }
        dynamics { der(x) = -k * x + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

plant! {
    Pair {
        state { x }
        input { u }
        fn two(a) = (a, 2.0 * a);
        dynamics {
            let (a, a) = two(x);
            der(x) = a + u;
        }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

plant! {
    Penalised {
        params { w_obs: 1.0 }
        state { x }
        input { u }
        dynamics { der(x) = u; }
        cost {
            Q = diag(1.0);
            R = diag(1.0);
            dtau = 0.1;
            penalty wall = w_obs * (-(x - 1.0).powi(2)).exp();
            penalty wall = x * x;
            penalty effort = u * u;
        }
    }
}

fn main() {}
