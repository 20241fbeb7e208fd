//! The generated code's names cannot collide with the user's: a `const`, a unit
//! struct or a prelude variant named like a state, a parameter or a `let`.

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
        plant.dynamics(&SVector::from([2.0]), &SVector::from([1.0]))[0],
        -1.0
    );
}
