use flop_runtime::plant;

plant! {
    Bad {
        state { x }
        input { u }
        dynamics { der(x) = -x + u; }
    }
}

fn main() {}
