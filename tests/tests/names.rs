//! The generated code's names cannot collide with the user's: a `const`, a unit
//! struct or a prelude variant named like a state, a parameter or a `let`; and the
//! named indices of the states and inputs (`Name::STATE.theta`) are their positions in
//! `STATE_NAMES` and `INPUT_NAMES`, wherever the plant is declared.

#![allow(non_upper_case_globals, non_camel_case_types, dead_code)]

use flop_runtime::{plant, Plant, PlantParams, SVector};

// Items of the module around the plant, named like its states, parameter and `let`.
const x: f64 = 5.0;
const k: f64 = 7.0;
const s: f64 = 11.0;
struct v;

plant! {
    /// States named like the module's items and like `None`, a value of the prelude.
    pub Clash {
        params { k: 2.0 }
        state { x, v, None }
        input { u }
        dynamics {
            let s = x.sin();
            der(x) = v;
            der(v) = -k * s + u;
            der(None) = None * x;
        }
        cost { Q = diag(1.0, 1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

#[test]
fn names_like_the_surrounding_items_are_the_plant_s_own() {
    let plant = Clash::default();
    let state = SVector::from([0.5, -1.0, 3.0]);
    let f = plant.dynamics(&state, &SVector::from([0.25]));
    assert_eq!(f, SVector::from([-1.0, -2.0 * 0.5f64.sin() + 0.25, 1.5]));
    assert_eq!(<Clash as PlantParams>::PARAM_NAMES, ["k"]);
    // The module's items are untouched.
    assert_eq!((x, k, s), (5.0, 7.0, 11.0));
    // The indices are named as in the DSL, `None` and the names of the module's items
    // too.
    assert_eq!(
        (
            Clash::STATE.x,
            Clash::STATE.v,
            Clash::STATE.None,
            Clash::INPUT.u
        ),
        (0, 1, 2, 0)
    );
}

plant! {
    /// A cart with a pendulum, pushed directly and through a motor: the actuator's
    /// state comes after the declared ones, its command takes the input's place.
    pub(crate) MotorCart {
        params { m: 2.0 }
        state { x, theta: angle, v }
        input { force, thrust: actuator(k = 5.0) }
        dynamics {
            der(x) = v;
            der(theta) = v * theta.cos();
            der(v) = (force + thrust.sin()) / m;
        }
        cost { Q = diag(1.0, 1.0, 1.0); R = diag(1.0, 1.0); dtau = 0.1; }
    }
}

// The indices are constants: usable in a const context.
const THETA: usize = MotorCart::STATE.theta;
const THRUST: usize = MotorCart::STATE.thrust;
const THRUST_CMD: usize = MotorCart::INPUT.thrust_cmd;
const WEIGHTS: [f64; 4] = {
    let mut w = [0.0; 4];
    w[MotorCart::STATE.theta] = 10.0;
    w
};

#[test]
fn the_named_indices_are_the_positions_of_the_names() {
    type P = MotorCart;
    let states = P::STATE;
    let by_name = [
        ("x", states.x),
        ("theta", states.theta),
        ("v", states.v),
        ("thrust", states.thrust),
    ];
    let names = <P as Plant<4, 2>>::STATE_NAMES;
    assert_eq!(by_name.len(), names.len());
    for (name, index) in by_name {
        assert_eq!(names[index], name);
    }
    let inputs = P::INPUT;
    let by_name = [("force", inputs.force), ("thrust_cmd", inputs.thrust_cmd)];
    let names = <P as Plant<4, 2>>::INPUT_NAMES;
    assert_eq!(by_name.len(), names.len());
    for (name, index) in by_name {
        assert_eq!(names[index], name);
    }
    assert_eq!((THETA, THRUST, THRUST_CMD), (1, 3, 1));
    assert_eq!(WEIGHTS, [0.0, 10.0, 0.0, 0.0]);
    // Plain values: copied, compared, printed.
    let copy: MotorCartStates = states;
    assert_eq!(copy, P::STATE);
    assert_eq!(
        P::INPUT,
        MotorCartInputs {
            force: 0,
            thrust_cmd: 1
        }
    );
    assert!(format!("{:?}", P::INPUT).contains("thrust_cmd: 1"));
    // Indexing the vectors the plant takes.
    let plant = P::default();
    let mut state = SVector::<f64, 4>::zeros();
    state[P::STATE.thrust] = 0.5;
    let mut input = SVector::<f64, 2>::zeros();
    input[P::INPUT.thrust_cmd] = 1.0;
    let f = plant.dynamics(&state, &input);
    assert_eq!(f[P::STATE.thrust], 5.0 * (1.0 - 0.5));
    assert_eq!(f[P::STATE.v], 0.5f64.sin() / 2.0);
}

#[test]
fn a_plant_declared_inside_a_function_works() {
    plant! {
        Local {
            state { y }
            input { w }
            dynamics { der(y) = -y + w; }
            cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
        }
    }
    let plant = Local::new(LocalParams::default());
    assert_eq!(
        plant.dynamics(&SVector::from([2.0]), &SVector::from([1.0]))[Local::STATE.y],
        -1.0
    );
    assert_eq!(
        (Local::STATE, Local::INPUT),
        (LocalStates { y: 0 }, LocalInputs { w: 0 })
    );
}
