use flop_runtime::{plant, Plant, PlantParams, SVector};

// After an error the stub has every item of a generated plant, so that code using the
// plant reports nothing but the real error: here an actuator `u`, whose rate would be
// the parameter `u_k`, beside a declared parameter `u_k`.
plant! {
    Motor {
        params { u_k: 2.0 }
        state { w }
        input { u: actuator(k = 10.0) }
        dynamics { der(w) = -w + u; }
        cost { Q = diag(1.0, 0.0); R = diag(1.0); dtau = 0.1; }
    }
}

// The named indices too, the actuator's among them; and where a name is a state twice
// (declared, and again as an actuator), its field is there once.
plant! {
    Cart {
        state { x, thrust }
        input { thrust: actuator(k = 5.0) }
        dynamics { der(x) = thrust; der(thrust) = -x; }
        cost { Q = diag(1.0, 1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

const INDICES: [usize; 5] = [
    Motor::STATE.w,
    Motor::STATE.u,
    Motor::INPUT.u_cmd,
    Cart::STATE.thrust,
    Cart::INPUT.thrust_cmd,
];

fn main() {
    let plant = Motor::new(MotorParams::default());
    let cost = Motor::default_cost();
    let f = plant.dynamics(&SVector::from([0.0, 0.0]), &SVector::from([1.0]));
    let names = <Motor as PlantParams>::PARAM_NAMES;
    let _ = (
        cost,
        f,
        names,
        <Motor as Plant<2, 1>>::ANGLE_STATES,
        INDICES,
    );
    let _ = (Cart::STATE, Cart::INPUT, <Cart as Plant<3, 1>>::STATE_NAMES);
}
