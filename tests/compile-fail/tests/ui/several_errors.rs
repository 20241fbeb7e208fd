use flop_runtime::plant;

// Every mistake is reported at once, and the stub keeps `Bad` and `BadParams` usable.
plant! {
    Bad {
        params { k: 1.0 }
        state { x }
        input { u }
        dynamics { der(x) = -k * z + u * u; }
        cost { Q = diag(1.0); R = diag(-1.0); dtau = 0.0; }
    }
}

fn main() {
    let _plant = Bad { params: BadParams::default() };
}
