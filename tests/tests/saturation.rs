//! One input-limit setting (the controller's, which the filter and the simulator read,
//! or refuse when theirs disagree), direction-preserving saturation, and the split of
//! a step's push (issue 36, item 3).

use flop_runtime::sensors::{Estimated, EstimatedError};
use flop_runtime::sim::SimError;
use flop_runtime::{
    plant, simulate, Controller, Ekf, FlopController, Plant, Rates, SMatrix, SVector, Saturation,
    SimConfig,
};

plant! {
    /// Two masses pushed along one line, and an obstacle term on the first.
    Pair {
        params { w_obs: 0.0, wall: 1.5 }
        state { p1, p2, v1, v2 }
        input { f1, f2 }
        dynamics { der(p1) = v1; der(p2) = v2; der(v1) = f1 - v1; der(v2) = f2 - v2; }
        cost {
            target { p1: 2.0, p2: 1.0, v1: 0.0, v2: 0.0 }
            Q = diag(4.0, 4.0, 1.0, 1.0);
            R = diag(1.0, 1.0);
            penalty wall = w_obs * (8.0 * (p1 - wall)).exp();
            dtau = 0.5;
        }
    }
}

fn limited(saturation: Saturation) -> FlopController<Pair, 4, 2> {
    let mut flop = FlopController::new(Pair::default(), Pair::default_cost()).unwrap();
    flop.set_input_limits(SVector::from([-1.0, -1.0]), SVector::from([1.0, 1.0]))
        .unwrap();
    flop.set_saturation(saturation);
    flop
}

#[test]
fn the_scaled_input_keeps_the_push_s_direction_and_the_clamp_does_not() {
    let x = SVector::from([0.0, 0.0, 0.0, 0.0]);
    let mut free = FlopController::new(Pair::default(), Pair::default_cost()).unwrap();
    let asked = free.control(&x).unwrap();
    assert!(asked[0] > 1.0 && asked[1] < 1.0, "{asked}");
    let mut clamp = limited(Saturation::Clamp);
    let clamped = clamp.control(&x).unwrap();
    assert_eq!(
        clamped,
        SVector::from([1.0, asked[1]]),
        "the clamp cuts the first input alone, and turns the push"
    );
    assert_eq!(clamp.last_clip(), Some(asked));
    let mut scale = limited(Saturation::Scale);
    let scaled = scale.control(&x).unwrap();
    // u_T = 0 here: the scaled input is the asked one shrunk, its direction kept.
    assert!((scaled[0] - 1.0).abs() < 1e-15, "{scaled}");
    assert!(
        (scaled[1] / scaled[0] - asked[1] / asked[0]).abs() < 1e-14,
        "{scaled} against {asked}"
    );
    // Within the box neither changes anything.
    let near = SVector::from([1.9, 0.95, 0.0, 0.0]);
    let (a, b) = (clamp.control(&near).unwrap(), scale.control(&near).unwrap());
    assert_eq!(a, b);
    assert_eq!((clamp.last_clip(), scale.last_clip()), (None, None));
    // Groups: each input its own group is the clamp again.
    let mut apart = limited(Saturation::Scale);
    apart.set_saturation_groups([0, 1]).unwrap();
    assert_eq!(apart.control(&x).unwrap(), clamped);
    assert!(
        apart.set_saturation_groups([0, 2]).is_err(),
        "a label below M"
    );
}

#[test]
fn the_split_push_sums_to_the_law_s_and_names_the_term_the_limits_cut() {
    let mut plant = Pair::default();
    plant.params.w_obs = 1.0;
    let mut flop = FlopController::new(plant, Pair::default_cost()).unwrap();
    flop.set_input_limits(SVector::from([-1.0, -1.0]), SVector::from([1.0, 1.0]))
        .unwrap();
    // Close to the wall on the first mass: the wall's push dominates, and is cut.
    let x = SVector::from([1.6, 0.9, 0.5, 0.0]);
    let push = flop.push_at(&x).unwrap();
    let total = push
        .parts
        .iter()
        .fold(SVector::<f64, 2>::zeros(), |s, (_, p)| s + p);
    assert!(
        (push.reference + total - push.asked).norm() < 1e-6 * push.asked.norm().max(1.0),
        "{push:?}"
    );
    assert_eq!(push.parts[0].0, "Q (x − x_T)");
    assert_eq!(push.parts[1].0, "wall");
    assert!(push.clipped());
    let (name, share) = push.most_clipped().unwrap();
    assert_eq!(name, "wall", "{push:?}");
    assert!(share > 0.5, "{share}");
    // What the step gives is what the split says it gives.
    let u = flop.control(&x).unwrap();
    assert_eq!(u, push.given);
    // Inside the box nothing is cut (no wall, near the target).
    let calm = limited(Saturation::Clamp)
        .push_at(&SVector::from([1.9, 0.95, 0.0, 0.0]))
        .unwrap();
    assert!(!calm.clipped() && calm.most_clipped().is_none());
}

#[test]
fn the_simulator_and_the_filter_read_the_controller_s_limits_or_refuse_theirs() {
    let plant = Pair::default();
    let cost = Pair::default_cost();
    let x0 = SVector::zeros();
    let mut config = SimConfig::new(2.0, 1e-3);
    config.control_period = 1e-2;
    // Unset (±∞) in the simulator: the controller's limits are the run's.
    let mut scale = limited(Saturation::Scale);
    let traj = simulate(&plant, &mut scale, x0, &cost, &SVector::zeros(), &config).unwrap();
    assert!(traj.u.iter().all(|u| u.amax() <= 1.0));
    // The simulator's own, wider: the controller's tighter box stands.
    config.u_min = SVector::from([-2.0, -2.0]);
    config.u_max = SVector::from([2.0, 2.0]);
    let mut clamp = limited(Saturation::Clamp);
    assert!(simulate(&plant, &mut clamp, x0, &cost, &SVector::zeros(), &config).is_ok());
    // Narrower than the controller's: refused, naming the input.
    config.u_max = SVector::from([2.0, 0.5]);
    let failure = simulate(&plant, &mut clamp, x0, &cost, &SVector::zeros(), &config).unwrap_err();
    assert!(
        matches!(
            failure.error,
            SimError::InputLimitsDisagree { index: 1, upper, .. } if upper == 0.5
        ),
        "{failure}"
    );
    assert!(failure.to_string().contains("set the limits once"));

    // The filter: it predicts with the controller's limits when its own are unset.
    let ekf = Ekf::new(plant, x0, SMatrix::identity(), SMatrix::identity() * 1e-3).unwrap();
    let quiet = |_: f64, _: &SVector<f64, 4>, _: &Rates<4>, _: &mut Ekf<Pair, 4, 2>| Ok(());
    let mut estimated = Estimated::new(limited(Saturation::Clamp), ekf.clone(), quiet);
    assert_eq!(
        estimated.input_limits(),
        Some((SVector::from([-1.0, -1.0]), SVector::from([1.0, 1.0])))
    );
    let given = estimated.control(0.0, &x0).unwrap();
    estimated.control(0.1, &x0).unwrap();
    // Its prediction used the clamped input, not the law's larger one.
    assert_eq!(given[0], 1.0);
    let mut by_hand = ekf.clone();
    by_hand.predict(&given, 0.1).unwrap();
    assert_eq!(estimated.estimator().estimate(), by_hand.estimate());
    // Its own limits narrower than the controller's: refused before the filter moves.
    let mut disagree = Estimated::new(limited(Saturation::Clamp), ekf, quiet)
        .with_input_limits(SVector::from([-0.5, -1.0]), SVector::from([1.0, 1.0]));
    let before = *disagree.estimator().estimate();
    assert!(matches!(
        disagree.control(0.0, &x0),
        Err(EstimatedError::InputLimitsDisagree { index: 0, .. })
    ));
    assert_eq!(*disagree.estimator().estimate(), before);
}

#[test]
fn the_split_is_refused_for_a_law_that_is_not_linear_in_its_right_hand_side() {
    use models::cartpole::CartPole;
    let flop = FlopController::new(CartPole::default(), CartPole::default_cost()).unwrap();
    assert!(matches!(
        flop.push_at(&SVector::from([0.0, 0.3, 0.0, 0.0])),
        Err(flop_runtime::FlopError::UnsupportedCost { .. })
    ));
}
