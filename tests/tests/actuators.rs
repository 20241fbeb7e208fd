//! Actuator declarations (thesis eq 85-89): an input that enters nonlinearly becomes a
//! state driven by a new command input.

use crate::common;

use common::oracle::{check_model, uniform, Transcribed};
use flop_runtime::{plant, simulate, FlopController, Plant, SVector, SimConfig};
use num_dual::DualNum;
use rand::rngs::StdRng;

plant! {
    /// ẍ = −x + 0.5 sin(thrust): the thrust enters nonlinearly, so it is an actuator.
    pub Actuated {
        state { x, v }
        input { thrust: actuator(k = 8.0) }
        dynamics {
            der(x) = v;
            der(v) = -x - 0.2 * v + 0.5 * thrust.sin();
        }
        cost {
            target { x: 0.0, v: 0.0 }
            Q = diag(4.0, 1.0);
            R = diag(0.5);
            dtau = 0.5;
        }
    }
}

impl Transcribed<3, 1> for Actuated {
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 3>,
        u: &SVector<D, 1>,
    ) -> SVector<D, 3> {
        let k = self.params.thrust_k;
        SVector::from([
            x[1],
            -x[0] - x[1] * 0.2 + x[2].sin() * 0.5,
            (u[0] - x[2]) * k,
        ])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, _x: &SVector<D, 3>) -> D {
        D::from(0.0)
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, _u: &SVector<D, 1>) -> D {
        D::from(0.0)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 3>, SVector<f64, 1>) {
        let x = SVector::from([
            uniform(rng, -2.0, 2.0),
            uniform(rng, -2.0, 2.0),
            uniform(rng, -3.0, 3.0),
        ]);
        (x, SVector::from([uniform(rng, -3.0, 3.0)]))
    }
}

#[test]
fn an_actuator_adds_a_state_a_command_input_and_a_rate_parameter() {
    assert_eq!(Actuated::STATE_NAMES, ["x", "v", "thrust"]);
    assert_eq!(Actuated::INPUT_NAMES, ["thrust_cmd"]);
    let plant = Actuated::default();
    assert_eq!(plant.params.thrust_k, 8.0);
    // der(thrust) = k (thrust_cmd − thrust).
    let f = plant.dynamics(&SVector::from([0.0, 0.0, 0.5]), &SVector::from([2.0]));
    assert!((f[2] - 8.0 * 1.5).abs() < 1e-15);
    // Q was given for the declared states: the actuator state has weight 0.
    let cost = Actuated::default_cost();
    assert_eq!(cost.q[(2, 2)], 0.0);
    assert_eq!(cost.q[(0, 0)], 4.0);
}

#[test]
fn actuated_plant_derivatives() {
    let w = check_model(&Actuated::default(), 200, 8, 1e-12, 1e-6);
    println!("Actuated worst: {w:?}");
}

#[test]
fn flop_regulates_the_actuated_plant() {
    // G = −I/Δτ: a slow but steady regulation of this lightly damped plant (measured:
    // |x(20 s)| ≈ 0.04 from 1).
    let plant = Actuated::default();
    let cost = Actuated::default_cost();
    let mut flop = FlopController::new(plant, cost).unwrap();
    let u_t = *flop.target_input();
    let traj = simulate(
        &plant,
        &mut flop,
        SVector::from([1.0, 0.0, 0.0]),
        &cost,
        &u_t,
        &SimConfig::new(20.0, 0.005),
    )
    .unwrap();
    let end = traj.x.last().unwrap().amax();
    assert!(end < 0.05, "|x(T)| = {end}");
    // The LQR-matched G (it needs Q ≻ 0, so the actuator state gets a small weight).
    let mut cost = cost;
    cost.q[(2, 2)] = 0.1;
    let mut matched = FlopController::lqr_matched(plant, cost).unwrap();
    let traj = simulate(
        &plant,
        &mut matched,
        SVector::from([1.0, 0.0, 0.0]),
        &cost,
        &u_t,
        &SimConfig::new(20.0, 0.005),
    )
    .unwrap();
    let end_matched = traj.x.last().unwrap().amax();
    println!("|x(20 s)|: FLOP Δτ = 0.5 {end:.2e}, LQR-matched G {end_matched:.2e}");
    assert!(end_matched < 1e-3, "|x(T)| = {end_matched}");
}
