//! Controllers that change while they run (issue 14): a new target, a moving
//! reference, new parameters, a new cost; each checked against a controller built
//! from scratch with the same data, each refused change leaving the controller exactly
//! as it was.

use crate::common;

use common::lever::{Lever, LeverParams};
use flop_runtime::{
    FlopController, FlopError, InputLinearisation, Plant, PlantParams, SMatrix, SVector,
};
use models::cartpole::CartPole;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn lever_states(count: usize) -> Vec<SVector<f64, 2>> {
    let mut rng = StdRng::seed_from_u64(14);
    (0..count)
        .map(|_| SVector::from([rng.gen_range(-3.0..3.0), rng.gen_range(-4.0..4.0)]))
        .collect()
}

/// Both controllers give the same input (bit for bit, or the same error) at every state.
fn same_inputs<P: Plant<2, 1>, Q: Plant<2, 1>>(
    a: &mut FlopController<P, 2, 1>,
    b: &mut FlopController<Q, 2, 1>,
) {
    for x in lever_states(300) {
        a.reset();
        b.reset();
        assert_eq!(a.control(&x), b.control(&x), "at {x:?}");
    }
}

#[test]
fn a_new_target_gives_the_controller_built_for_it() {
    let plant = Lever::default();
    let mut running = FlopController::new(plant, Lever::default_cost()).unwrap();
    let u_before = *running.target_input();
    let mut cost = Lever::default_cost();
    cost.target = SVector::from([-0.6, 0.0]);
    running.set_target(cost.target).unwrap();
    let mut fresh = FlopController::new(plant, cost).unwrap();
    assert_eq!(running.target_input(), fresh.target_input());
    assert_ne!(*running.target_input(), u_before);
    // u_T holds the new target: f(x_T, u_T) = 0.
    assert!(plant.dynamics(&cost.target, running.target_input()).amax() < 1e-12);
    assert_eq!(running.input_jacobian(), fresh.input_jacobian());
    same_inputs(&mut running, &mut fresh);
}

#[test]
fn a_refused_change_leaves_the_controller_as_it_was() {
    let plant = CartPole::default();
    let mut flop = FlopController::new(plant, CartPole::default_cost()).unwrap();
    let probe = SVector::from([0.1, 0.4, -0.3, 0.2]);
    let before = flop.control(&probe).unwrap();
    let (cost, u_t) = (*flop.cost(), *flop.target_input());
    let unchanged = |flop: &mut FlopController<CartPole, 4, 1>| {
        flop.reset();
        assert_eq!(flop.control(&probe).unwrap(), before);
        assert_eq!((*flop.cost(), *flop.target_input()), (cost, u_t));
    };
    // A pole held at 0.5 rad: no cart force holds it.
    assert!(matches!(
        flop.set_target(SVector::from([0.0, 0.5, 0.0, 0.0])),
        Err(FlopError::TargetNotEquilibrium { .. })
    ));
    unchanged(&mut flop);
    assert!(matches!(
        flop.set_target(SVector::from([f64::NAN, 0.0, 0.0, 0.0])),
        Err(FlopError::NonFiniteSetting { .. })
    ));
    unchanged(&mut flop);
    let mut indefinite = cost;
    indefinite.q[(0, 1)] = 100.0;
    indefinite.q[(1, 0)] = 100.0;
    assert!(matches!(
        flop.set_cost(indefinite),
        Err(FlopError::NotPositiveSemiDefinite { .. })
    ));
    unchanged(&mut flop);
    let mut params = *flop.params();
    params.l = f64::INFINITY;
    assert_eq!(
        flop.set_params(params),
        Err(FlopError::NonFiniteParameter {
            name: "l",
            value: f64::INFINITY
        })
    );
    unchanged(&mut flop);
    assert!(flop
        .set_reference(SVector::zeros(), SVector::from([f64::NAN; 4]))
        .is_err());
    unchanged(&mut flop);
}

#[test]
fn a_parameter_the_dynamics_read_refreshes_the_operating_point() {
    let plant = Lever::default();
    let mut running = FlopController::new(plant, Lever::default_cost()).unwrap();
    running.update_params(|p| p.m = 1.7).unwrap();
    let heavier = Lever::new(LeverParams {
        m: 1.7,
        ..LeverParams::default()
    });
    let mut fresh = FlopController::new(heavier, Lever::default_cost()).unwrap();
    assert_eq!(running.target_input(), fresh.target_input());
    assert_eq!(running.input_matrix(), fresh.input_matrix());
    same_inputs(&mut running, &mut fresh);
}

#[test]
fn a_parameter_only_the_penalty_reads_changes_the_next_step_and_nothing_cached() {
    const {
        assert!(!<Lever as PlantParams>::PARAM_IN_DYNAMICS[5]);
        assert!(!<Lever as PlantParams>::PARAM_IN_DYNAMICS[6]);
        assert!(<Lever as PlantParams>::PARAM_IN_DYNAMICS[0]);
    }
    assert_eq!(<Lever as PlantParams>::PARAM_NAMES[5], "theta_obs");
    let plant = Lever::default();
    let mut running = FlopController::new(plant, Lever::default_cost()).unwrap();
    let (u_t, b, a) = (
        *running.target_input(),
        *running.input_matrix(),
        *running.input_jacobian(),
    );
    running
        .update_params(|p| {
            p.w_obs = 50.0;
            p.theta_obs = 1.4;
        })
        .unwrap();
    // Nothing the dynamics determine moved ...
    assert_eq!(
        (
            *running.target_input(),
            *running.input_matrix(),
            *running.input_jacobian()
        ),
        (u_t, b, a)
    );
    // ... and the obstacle acts from the next step: the controller of a plant built
    // with it gives the same inputs.
    let with_obstacle = Lever::new(LeverParams {
        w_obs: 50.0,
        theta_obs: 1.4,
        ..LeverParams::default()
    });
    let mut fresh = FlopController::new(with_obstacle, Lever::default_cost()).unwrap();
    same_inputs(&mut running, &mut fresh);
    let mut without = FlopController::new(plant, Lever::default_cost()).unwrap();
    let x = SVector::from([1.3, 0.0]);
    assert_ne!(running.control(&x), without.control(&x));
}

#[test]
fn a_new_cost_gives_the_controller_built_for_it_and_changes_the_law_with_s() {
    let plant = CartPole::default();
    let mut plain = CartPole::default_cost();
    plain.s = SMatrix::zeros();
    let mut running = FlopController::new(plant, plain).unwrap();
    for cost in [CartPole::default_cost(), plain] {
        let mut tuned = cost;
        tuned.dtau = 0.27;
        tuned.r = SMatrix::from([[2.0]]);
        running.set_cost(tuned).unwrap();
        let mut fresh = FlopController::new(plant, tuned).unwrap();
        let mut rng = StdRng::seed_from_u64(5);
        for _ in 0..300 {
            let x = SVector::from_fn(|_, _| rng.gen_range(-1.0..1.0));
            assert_eq!(running.control(&x), fresh.control(&x), "at {x:?}");
        }
        assert_eq!(running.g(), fresh.g());
    }
    // A G set by hand is replaced by −I/Δτ of the new cost.
    running.set_g(SMatrix::identity() * -2.0).unwrap();
    running.set_cost(plain).unwrap();
    assert_eq!(*running.g(), -SMatrix::<f64, 4, 4>::identity() / plain.dtau);
}

/// `set_cost` re-makes only what a change reaches (the weights that changed are checked,
/// R⁻¹ kept with R, u_T, B and 𝒜 kept with the target): after each change of one
/// thing, and of several, the controller is the one built for the new cost, to the
/// bit; and a refused change, found on the shorter path, leaves it as it was.
#[test]
fn each_kind_of_cost_change_gives_the_controller_built_for_it() {
    let plant = CartPole::default();
    let base = CartPole::default_cost();
    let mut running = FlopController::new(plant, base).unwrap();
    let mut rng = StdRng::seed_from_u64(9);
    let states: Vec<SVector<f64, 4>> = (0..100)
        .map(|_| SVector::from_fn(|_, _| rng.gen_range(-1.0..1.0)))
        .collect();
    let mut cost = base;
    type Change = fn(&mut flop_runtime::CostSpec<4, 1>);
    let changes: [(&str, Change); 7] = [
        ("Q", |c| c.q[(0, 0)] *= 3.0),
        ("dtau", |c| c.dtau *= 0.7),
        ("R", |c| c.r[(0, 0)] *= 2.0),
        ("S", |c| c.s[(3, 3)] += 0.5),
        ("S off", |c| c.s = SMatrix::zeros()),
        ("the target", |c| c.target[0] = 0.4),
        ("Q, R and the target", |c| {
            c.q[(1, 1)] += 1.0;
            c.r[(0, 0)] *= 0.5;
            c.target[0] = -0.2;
        }),
    ];
    for (what, change) in changes {
        change(&mut cost);
        running.set_cost(cost).unwrap();
        let mut fresh = FlopController::new(plant, cost).unwrap();
        for x in &states {
            assert_eq!(
                running.control(x),
                fresh.control(x),
                "after {what}, at {x:?}"
            );
        }
        assert_eq!(
            (running.g(), running.target_input(), running.cost()),
            (fresh.g(), fresh.target_input(), fresh.cost()),
            "after {what}"
        );
    }
    // Refusals on the diagonal paths: Q with a negative entry, R with a zero, each with
    // the error a full check gives, the controller as it was.
    let probe = states[0];
    let before = running.control(&probe).unwrap();
    running.reset();
    let mut negative = cost;
    negative.q[(2, 2)] = -1.0;
    assert_eq!(
        running.set_cost(negative),
        Err(FlopError::NotPositiveSemiDefinite {
            matrix: "Q",
            min_eigenvalue: -1.0
        })
    );
    let mut singular = cost;
    singular.r[(0, 0)] = 0.0;
    assert_eq!(
        running.set_cost(singular),
        Err(FlopError::NotPositiveDefinite)
    );
    let mut nan = cost;
    nan.dtau = f64::NAN;
    assert!(matches!(
        running.set_cost(nan),
        Err(FlopError::InvalidDtau(_))
    ));
    assert_eq!(running.control(&probe).unwrap(), before);
    assert_eq!(*running.cost(), cost);
}

#[test]
fn an_input_reference_is_kept_by_a_new_target() {
    // Eq 111's controllers keep their given u_T when re-targeted.
    let plant = Lever::default();
    let u_ref = SVector::from([0.25]);
    let mut flop = FlopController::with_input_reference(
        plant,
        Lever::default_cost(),
        InputLinearisation::AtTarget,
        u_ref,
    )
    .unwrap();
    flop.set_target(SVector::from([2.5, 0.3])).unwrap();
    assert_eq!(*flop.target_input(), u_ref);
    // And a target with its input, for a user who knows it.
    flop.set_target_and_input(SVector::from([0.0, 0.0]), SVector::from([1.0]))
        .unwrap();
    assert_eq!(*flop.target_input(), SVector::from([1.0]));
}

#[test]
fn angle_states_are_measured_modulo_a_turn_by_the_law() {
    let plant = Lever::default();
    let mut flop = FlopController::new(plant, Lever::default_cost()).unwrap();
    for x in lever_states(100) {
        let turned = SVector::from([x[0] + 2.0 * std::f64::consts::TAU, x[1]]);
        let (a, b) = (flop.control(&x).unwrap(), flop.control(&turned).unwrap());
        assert!(
            (a - b).amax() <= 1e-12 * a.amax().max(1.0),
            "{a} against {b}"
        );
    }
}

/// The branches that roll back (issue 37, item 11): a parameter change that the target
/// cannot survive (`set_params` applies the parameters, then fails to re-make the
/// operating point), and a schedule whose next phase cannot be entered at the
/// parameters now (`Schedule::advance` and `enter`). Each leaves the controller bit
/// for bit as it was: its `Debug` text prints every f64 exactly, so equal texts are
/// equal controllers.
#[test]
fn the_rollbacks_leave_the_controller_bit_identical() {
    use flop_runtime::phases::{Phase, PhaseError, Schedule, Switch};
    use flop_runtime::Controller;
    // k0 = −k1 cos θ: no torque acts at the angle θ, and gravity pulls there.
    let no_torque_at = |theta: f64| move |p: &mut LeverParams| p.k0 = -(p.k1 * f64::cos(theta));
    let x = SVector::from([0.4, -0.2]);
    let mut flop = FlopController::new(Lever::default(), Lever::default_cost()).unwrap();
    let before_input = flop.control(&x).unwrap();
    let before = format!("{flop:?}");
    let e = flop.update_params(no_torque_at(1.0)).unwrap_err();
    assert!(matches!(e, FlopError::TargetNotEquilibrium { .. }), "{e}");
    assert_eq!(format!("{flop:?}"), before);
    assert_eq!(flop.control(&x).unwrap(), before_input);

    // A schedule from rest (θ = 0, held with no torque) to θ = 1 after 1 s.
    let mut rest = Lever::default_cost();
    rest.target = SVector::zeros();
    let phases = || {
        [
            Phase::new("rest", rest).until(Switch::AtTime(1.0)),
            Phase::new("hold", Lever::default_cost()),
        ]
    };
    let mut schedule = Schedule::new(Lever::default(), phases()).unwrap();
    schedule.control(0.0, &x).unwrap();
    // At rest the change is harmless (θ = 0 needs no torque); at θ = 1 it is not.
    schedule
        .controller_mut()
        .update_params(no_torque_at(1.0))
        .unwrap();
    let before = format!("{schedule:?}");
    let e = schedule.control(1.5, &x).unwrap_err();
    assert!(matches!(e, FlopError::TargetNotEquilibrium { .. }), "{e}");
    assert_eq!(schedule.current(), 0);
    assert_eq!(format!("{schedule:?}"), before);
    // Set right again, the schedule goes on into the next phase.
    schedule
        .controller_mut()
        .update_params(|p| *p = LeverParams::default())
        .unwrap();
    schedule.control(1.5, &x).unwrap();
    assert_eq!(schedule.current(), 1);

    // A phase whose own parameters cannot hold its target is refused when the schedule
    // is built, with its index (`enter` restores the parameters it had applied).
    let mut bad = LeverParams::default();
    no_torque_at(1.0)(&mut bad);
    let [first, second] = phases();
    let e = Schedule::new(Lever::default(), [first, second.with_params(bad)]).unwrap_err();
    assert!(
        matches!(
            e,
            PhaseError::Invalid {
                index: 1,
                name: "hold",
                source: FlopError::TargetNotEquilibrium { .. }
            }
        ),
        "{e}"
    );
    // And a schedule of no phase is `Empty`.
    let none: [Phase<Lever, 2, 1>; 0] = [];
    assert_eq!(
        Schedule::new(Lever::default(), none).err(),
        Some(PhaseError::Empty)
    );
}
