//! Offset-free control (issue 36, item 1; `docs/theory.md` §26): disturbance states
//! (`d: disturbance`) estimated by the EKF of the same plant, and followed by the
//! controller's target, remove the steady-state error a constant model error leaves.

use flop_runtime::sensors::{Estimated, Sensor};
use flop_runtime::{
    plant, simulate, Controller, Ekf, FlopController, Plant, Rates, SMatrix, SVector, SimConfig,
    StateMeasurement,
};

plant! {
    /// ẋ = a x + b u + d, with d a constant the model does not know.
    Drifting {
        params { a: -0.5, b: 2.0 }
        state { x, d: disturbance }
        input { u }
        dynamics { der(x) = a * x + b * u + d; }
        cost { target { x: 1.0, d: 0.0 } Q = diag(4.0, 0.0); R = diag(1.0); dtau = 0.2; }
    }
}

/// The true disturbance.
const W: f64 = 0.7;

/// The scalar law in closed form: u = u_T(d) + k (x − x_T), with u_T(d) = −(a x_T + d)/b
/// the input that holds x_T under d and k = (b/r) q / (a − 1/Δτ) (λ = q e / (a − 1/Δτ)).
fn closed_form(x: f64, d: f64) -> f64 {
    let (a, b, q, r, dtau, x_t) = (-0.5, 2.0, 4.0, 1.0, 0.2, 1.0);
    let k = b / r * q / (a - 1.0 / dtau);
    -(a * x_t + d) / b + k * (x - x_t)
}

#[test]
fn the_law_holds_the_target_under_the_disturbance_it_is_given() {
    let mut flop = FlopController::new(Drifting::default(), Drifting::default_cost()).unwrap();
    for (x, d) in [(1.0, 0.0), (1.3, 0.7), (-2.0, -3.0), (1.0, 0.7), (0.4, 1e3)] {
        let u = flop.control(&SVector::from([x, d])).unwrap()[0];
        let expected = closed_form(x, d);
        assert!(
            (u - expected).abs() < 1e-12 * (1.0 + expected.abs()),
            "x {x}, d {d}: {u} against {expected}"
        );
        // The target followed the disturbance, and keeps it.
        assert_eq!(flop.cost().target[1], d);
    }
    // A non-finite disturbance is the state's error, and changes nothing.
    let before = flop.cost().target;
    assert!(flop.control(&SVector::from([1.0, f64::NAN])).is_err());
    assert_eq!(flop.cost().target, before);
}

/// The closed loop under the true disturbance W, the filter reading x with noise of
/// 10⁻³ at 100 Hz. With `follow` the filter estimates d (a random walk); without it d
/// is held at 0 (no initial uncertainty, no drift), which is the plain law.
fn fly(follow: bool) -> (f64, f64) {
    let plant = Drifting::default();
    let cost = Drifting::default_cost();
    let flop = FlopController::new(plant, cost).unwrap();
    let reading = StateMeasurement::<2, 1>::new::<Drifting, 1>([0], [1e-3]).unwrap();
    let mut sensor = Sensor::new(reading, 100.0, 3).unwrap();
    let (p_d, q_d) = if follow { (1.0, 0.05) } else { (0.0, 0.0) };
    let p0 = SMatrix::from_diagonal(&SVector::from([1e-6, p_d]));
    let qc = SMatrix::from_diagonal(&SVector::from([1e-6, q_d]));
    let ekf = Ekf::new(plant, SVector::zeros(), p0, qc).unwrap();
    let mut controller = Estimated::new(
        flop,
        ekf,
        move |t, x: &SVector<f64, 2>, rates: &Rates<2>, ekf: &mut Ekf<Drifting, 2, 1>| {
            if let Some(r) = sensor.poll(t, x, rates) {
                ekf.update(sensor.model(), &r.value)?;
            }
            Ok(())
        },
    );
    let mut config = SimConfig::new(30.0, 1e-3);
    config.control_period = 0.01;
    let x0 = SVector::from([0.0, W]);
    let traj = simulate(
        &plant,
        &mut controller,
        x0,
        &cost,
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    // The mean error over the last 5 s, and the final estimate of d.
    let tail: Vec<f64> = traj
        .t
        .iter()
        .zip(&traj.x)
        .filter(|(t, _)| **t >= 25.0)
        .map(|(_, x)| x[0] - 1.0)
        .collect();
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    (mean, controller.estimator().estimate()[1])
}

/// The plain law with the true x and d taken as 0: what a controller without the
/// disturbance state does.
struct Blind(FlopController<Drifting, 2, 1>);

impl Controller<2, 1> for Blind {
    type Error = flop_runtime::FlopError;
    fn control(&mut self, _: f64, x: &SVector<f64, 2>) -> Result<SVector<f64, 1>, Self::Error> {
        self.0.control(&SVector::from([x[0], 0.0]))
    }
}

#[test]
fn a_constant_disturbance_leaves_the_closed_form_offset_without_and_none_with_its_state() {
    // Without: a e + b k e + W = 0 at rest, e = −W / (a + b k).
    let (a, b, q, r, dtau) = (-0.5, 2.0, 4.0, 1.0, 0.2);
    let k = b / r * q / (a - 1.0 / dtau);
    let offset = -W / (a + b * k);
    let plant = Drifting::default();
    let cost = Drifting::default_cost();
    let mut blind = Blind(FlopController::new(plant, cost).unwrap());
    let mut config = SimConfig::new(30.0, 1e-3);
    config.control_period = 0.01;
    let x0 = SVector::from([0.0, W]);
    let traj = simulate(&plant, &mut blind, x0, &cost, &SVector::zeros(), &config).unwrap();
    let plain = traj.x.last().unwrap()[0] - 1.0;
    assert!(
        (plain - offset).abs() < 1e-9,
        "plain: {plain} against the closed form {offset}"
    );
    // Through a filter that holds d at 0 the error is larger still: the filter's
    // model, missing d, biases the estimate of x too.
    let (filtered, held) = fly(false);
    assert_eq!(
        held, 0.0,
        "a disturbance the filter may not move stays at 0"
    );
    assert!(filtered > offset, "{filtered} {offset}");
    let (followed, estimate) = fly(true);
    assert!(
        followed.abs() < 2e-4,
        "offset-free: {followed} (plain {plain})"
    );
    // The estimate of d wanders: its steady-state standard deviation is about
    // √2 Q_d^¾ R_c^¼ ≈ 0.04 (Q_d = 0.05, R_c = σ²/rate = 10⁻⁸), so 0.1 is 2.5 σ.
    assert!((estimate - W).abs() < 0.1, "d estimated as {estimate}");
}

plant! {
    /// The thesis's cart-pole (`models::cartpole::CartPole`: eq 90-92, its cost with S)
    /// with a force on the cart the model does not know: a slope, a cable's pull.
    CartPoleOnSlope {
        params { m_cart: 1.0, m_pole: 0.1, l: 0.5, g: 9.81 }
        state { x, theta: angle, v, omega, push: disturbance }
        input { force }
        dynamics {
            let s = theta.sin();
            let c = theta.cos();
            let den = m_cart + m_pole * s.powi(2);
            der(x) = v;
            der(theta) = omega;
            der(v) = (force + push + m_pole * s * (l * omega.powi(2) - g * c)) / den;
            der(omega) = (g * s - c * der(v)) / l;
        }
        cost {
            target { x: 0.0, theta: 0.0, v: 0.0, omega: 0.0, push: 0.0 }
            Q = diag(10.0, 20.0, 8.0, 0.0, 0.0);
            S = diag(24.0, 100.0, 22.0, 5.0, 0.0);
            R = diag(1.0);
            dtau = 0.26;
        }
    }
}

/// How long the cart-pole is held, s: the thesis's weights make the cart's position
/// the loop's slowest mode (a time constant near 9 s).
const HOLD: f64 = 100.0;

/// The cart-pole caught from 0.2 rad and held for [`HOLD`], the true pole 50 % heavier
/// than the model's and pushed by 0.5 N along the rail, seen through the cart's and
/// the pole's encoders (0.1 mm and 2π/4096 counts at 1 kHz). Returns the true
/// trajectory and the final estimate of the push.
fn catch_on_slope(follow: bool) -> (flop_runtime::Trajectory<5, 1>, f64) {
    let model = CartPoleOnSlope::default();
    let mut truth = model;
    truth.params.m_pole = 0.15;
    let cost = CartPoleOnSlope::default_cost();
    let flop = FlopController::new(model, cost).unwrap();
    let cart = StateMeasurement::<5, 1>::new::<CartPoleOnSlope, 1>([0], [1e-4]).unwrap();
    let angle = StateMeasurement::<5, 1>::new::<CartPoleOnSlope, 1>([1], [1.5e-3]).unwrap();
    let mut cart_encoder = Sensor::new(cart, 1000.0, 21)
        .unwrap()
        .with_resolution(SVector::from([1e-4]))
        .unwrap();
    let mut angle_encoder = Sensor::new(angle, 1000.0, 22)
        .unwrap()
        .with_resolution(SVector::from([std::f64::consts::TAU / 4096.0]))
        .unwrap();
    let (p_push, q_push) = if follow { (1.0, 0.001) } else { (0.0, 0.0) };
    let p0 = SMatrix::from_diagonal(&SVector::from([1e-6, 1e-5, 1.0, 1.0, p_push]));
    let qc = SMatrix::from_diagonal(&SVector::from([1e-6, 1e-6, 1e-2, 1e-2, q_push]));
    let start = SVector::from([0.0, 0.2, 0.0, 0.0, 0.0]);
    let ekf = Ekf::new(model, start, p0, qc).unwrap();
    let mut controller = Estimated::new(
        flop,
        ekf,
        move |t, x: &SVector<f64, 5>, rates: &Rates<5>, ekf: &mut Ekf<CartPoleOnSlope, 5, 1>| {
            if let Some(r) = cart_encoder.poll(t, x, rates) {
                ekf.update(cart_encoder.model(), &r.value)?;
            }
            if let Some(r) = angle_encoder.poll(t, x, rates) {
                ekf.update(angle_encoder.model(), &r.value)?;
            }
            Ok(())
        },
    );
    let mut config = SimConfig::new(HOLD, 1e-3);
    config.control_period = 1e-3;
    let x0 = SVector::from([0.0, 0.2, 0.0, 0.0, 0.5]);
    let traj = simulate(
        &truth,
        &mut controller,
        x0,
        &cost,
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    (traj, controller.estimator().estimate()[4])
}

/// The mean of x and the largest |θ| over the last 40 s: the cart wanders by ±7 mm
/// about its mean, the pole encoder's noise through the soft position loop.
fn settled(traj: &flop_runtime::Trajectory<5, 1>) -> (f64, f64) {
    let (sum, count, theta) = traj
        .t
        .iter()
        .zip(&traj.x)
        .filter(|(t, _)| **t >= HOLD - 40.0)
        .fold((0.0, 0usize, 0.0f64), |(sum, count, th), (_, s)| {
            (sum + s[0], count + 1, th.max(s[1].abs()))
        });
    (sum / count as f64, theta)
}

#[test]
fn the_cart_pole_with_a_heavier_pole_on_a_slope_holds_its_cart_at_the_target() {
    let (plain, _) = catch_on_slope(false);
    let (plain_x, plain_theta) = settled(&plain);
    let (followed, push) = catch_on_slope(true);
    let (x, theta) = settled(&followed);
    // The upright equilibrium does not depend on the pole's mass; the push does move
    // it: the plain law parks the cart where its position error pays for the push.
    assert!(
        plain_x.abs() > 1.0,
        "plain: the cart {plain_x} m from its target"
    );
    assert!(plain_theta < 0.01, "{plain_theta}");
    // Over seeds 1-5 of both encoders the mean is 0.5-6.6 mm: a 40 s mean of the
    // soft loop's wander (its time constant near 9 s) is a handful of samples.
    assert!(
        x.abs() < 1e-2,
        "offset-free: the cart {x} m from its target on average (plain {plain_x})"
    );
    assert!(theta < 5e-3, "{theta}");
    assert!((push - 0.5).abs() < 0.05, "the push estimated as {push} N");
}

plant! {
    /// ẋ = a x + b u + w, with w a parameter: the controller's model has w = 0, the
    /// truth does not.
    Pushed {
        params { a: -0.5, b: 2.0, w: 0.0 }
        state { x }
        input { u }
        dynamics { der(x) = a * x + b * u + w; }
        cost { target { x: 1.0 } Q = diag(4.0); R = diag(1.0); dtau = 0.2; }
    }
}

#[test]
fn integral_action_removes_the_offset_and_does_not_wind_up_at_a_limit() {
    use flop_runtime::Integral;
    let model = Pushed::default();
    let mut truth = model;
    truth.params.w = W;
    let cost = Pushed::default_cost();
    let mut config = SimConfig::new(30.0, 1e-3);
    config.control_period = 0.01;
    let flop = FlopController::new(model, cost).unwrap();
    // The loop's pole is a + b k ≈ −3.4 /s: T_i = 1 s is well slower.
    let mut integral = Integral::new(flop.clone(), [true], 1.0).unwrap();
    let x0 = SVector::from([0.0]);
    let traj = simulate(&truth, &mut integral, x0, &cost, &SVector::zeros(), &config).unwrap();
    let error = traj.x.last().unwrap()[0] - 1.0;
    assert!(error.abs() < 1e-4, "{error}");
    // At rest at x_T the controller aims at x_T + z: u = −a (x_T + z)/b − k z, and
    // a x_T + b u + W = 0 gives z = W / (a + b k), the plain law's offset.
    let (a, b) = (-0.5, 2.0);
    let k = b / 1.0 * 4.0 / (a - 1.0 / 0.2);
    let expected = W / (a + b * k);
    assert!(
        (integral.shift()[0] - expected).abs() < 1e-4,
        "{} {expected}",
        integral.shift()[0]
    );
    // Its cost, for a run scored by the controller's own, is the user's target, not
    // the shifted one the law aims at.
    let (reported, _) = flop_runtime::Controller::current_cost(&integral).unwrap();
    assert_eq!(reported.target[0], 1.0);
    assert!(integral.shift()[0] != 0.0);

    // An input limit that cannot hold the disturbance: the shift does not grow while
    // the input sits at the limit.
    let mut limited = flop.clone();
    limited
        .set_input_limits(SVector::from([-0.1]), SVector::from([0.1]))
        .unwrap();
    let mut integral = Integral::new(limited, [true], 1.0).unwrap();
    let mut truth = model;
    truth.params.w = 5.0;
    let traj = simulate(&truth, &mut integral, x0, &cost, &SVector::zeros(), &config).unwrap();
    let saturated = traj.u.iter().filter(|u| u[0] == -0.1).count();
    assert!(
        saturated > traj.u.len() * 9 / 10,
        "{saturated} of {}",
        traj.u.len()
    );
    assert!(
        integral.shift()[0].abs() < 0.05,
        "wound up to {}",
        integral.shift()[0]
    );
}

#[test]
fn integral_action_refuses_bad_settings_and_a_refused_step_changes_nothing() {
    use flop_runtime::{FlopError, Integral};
    let flop = FlopController::new(Pushed::default(), Pushed::default_cost()).unwrap();
    for bad in [0.0, -1.0, 1e-320] {
        assert!(
            matches!(
                Integral::new(flop.clone(), [true], bad),
                Err(FlopError::SettingOutOfRange { .. })
            ),
            "{bad}"
        );
    }
    assert!(matches!(
        Integral::new(flop.clone(), [true], f64::NAN),
        Err(FlopError::NonFiniteSetting { .. })
    ));
    let disturbed = FlopController::new(Drifting::default(), Drifting::default_cost()).unwrap();
    assert!(
        Integral::new(disturbed, [false, true], 1.0).is_err(),
        "a disturbance state is followed, not integrated"
    );
    let mut integral = Integral::new(flop, [true], 1.0).unwrap();
    integral.control(0.0, &SVector::from([0.0])).unwrap();
    integral.control(0.5, &SVector::from([0.5])).unwrap();
    let before = (*integral.shift(), integral.inner().cost().target);
    assert!(matches!(
        integral.control(1.0, &SVector::from([f64::NAN])),
        Err(FlopError::NonFiniteState { index: 0, .. })
    ));
    assert_eq!((*integral.shift(), integral.inner().cost().target), before);
    integral.set_target(SVector::from([2.0])).unwrap();
    assert_eq!(integral.target()[0], 2.0);
    assert_eq!(
        integral.inner().cost().target[0],
        2.0 + integral.shift()[0],
        "the shift is kept"
    );
    integral.reset().unwrap();
    assert_eq!(integral.shift()[0], 0.0);
}
