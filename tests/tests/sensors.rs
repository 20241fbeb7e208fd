//! Emulated sensors (issue 16, item 1's machinery): rate, latency, bias, coloured noise
//! and quantisation, reproducible by seed; and the closed loop that sees the plant only
//! through its sensors and an estimator built from the generated plant.

use flop_runtime::estimator::Rates;
use flop_runtime::sensors::{Estimated, Sensor, SensorError, MAX_PENDING};
use flop_runtime::{
    simulate, Ekf, FlopController, Measurement, Plant, SMatrix, SVector, SimConfig,
    StateMeasurement,
};
use models::cartpole::CartPole;

fn no_rates() -> Rates<4> {
    Rates {
        f: SVector::zeros(),
        jacobian: SMatrix::zeros(),
    }
}

fn encoder(std_dev: f64) -> StateMeasurement<4, 1> {
    StateMeasurement::new::<CartPole, 1>([0], [std_dev]).unwrap()
}

#[test]
fn a_sensor_reads_at_its_rate_late_by_its_latency() {
    let x = SVector::from([0.25, 0.0, 0.0, 0.0]);
    let mut gps = Sensor::new(encoder(1e-9), 10.0, 1)
        .unwrap()
        .with_latency(0.05)
        .unwrap();
    let mut delivered = Vec::new();
    for k in 0..=1000 {
        let t = k as f64 * 1e-3;
        if let Some(r) = gps.poll(t, &x, &no_rates()) {
            delivered.push((t, r.taken_at));
        }
    }
    // Taken at 0, 0.1, .., 0.9 (1.0 is taken but due at 1.05): each delivered 50 ms late.
    assert_eq!(delivered.len(), 10, "{delivered:?}");
    for (k, (t, taken)) in delivered.iter().enumerate() {
        assert!((taken - k as f64 * 0.1).abs() < 1e-12);
        assert!((t - taken - 0.05).abs() < 1e-9, "{t} {taken}");
    }
}

#[test]
fn a_poll_costs_at_most_what_the_sensor_holds_whatever_its_time() {
    // A first poll at t = 1e9 took 10¹¹ readings; at t = ∞ it never returned (issue
    // 37, item 6). Now it takes the newest MAX_PENDING, and reads nothing at a time it
    // cannot count.
    let x = SVector::from([0.25, 0.0, 0.0, 0.0]);
    let make = || Sensor::new(encoder(1e-9), 100.0, 1).unwrap();
    let mut late = make();
    let r = late.poll(1e9, &x, &no_rates()).expect("the newest reading");
    assert!((r.taken_at - 1e9).abs() < 1e-6, "{}", r.taken_at);
    assert!((r.value[0] - 0.25).abs() < 1e-6);
    // It goes on at its rate from there.
    let next = late
        .poll(1e9 + 0.01, &x, &no_rates())
        .expect("one period on");
    assert!((next.taken_at - r.taken_at - 0.01).abs() < 1e-6);
    for t in [f64::INFINITY, f64::NAN, 1e300, f64::MAX] {
        assert!(make().poll(t, &x, &no_rates()).is_none(), "{t}");
    }
    // With a latency, the readings a late poll kept are delivered in order.
    let mut delayed = make().with_latency(0.05).unwrap();
    let first = delayed.poll(1e6, &x, &no_rates()).expect("due");
    assert!(
        (first.taken_at - (1e6 - 0.05)).abs() < 1e-6,
        "{}",
        first.taken_at
    );
    const { assert!(MAX_PENDING >= 6) };
}

#[test]
fn bias_noise_and_resolution_are_what_was_asked_and_reproducible() {
    let x = SVector::from([0.25, 0.0, 0.0, 0.0]);
    let make = |seed| {
        Sensor::new(encoder(0.01), 1000.0, seed)
            .unwrap()
            .with_bias(SVector::from([0.003]))
            .unwrap()
    };
    let mut sensor = make(7);
    let readings: Vec<f64> = (0..20_000)
        .filter_map(|k| sensor.poll(k as f64 * 1e-3, &x, &no_rates()))
        .map(|r| r.value[0])
        .collect();
    let mean = readings.iter().sum::<f64>() / readings.len() as f64;
    let sd =
        (readings.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / readings.len() as f64).sqrt();
    assert_eq!(readings.len(), 20_000);
    assert!(
        (mean - 0.253).abs() < 3.0 * 0.01 / (20_000f64).sqrt() * 2.0,
        "{mean}"
    );
    assert!((sd - 0.01).abs() < 2e-4, "{sd}");
    // The same seed gives the same readings; another seed others.
    let mut again = make(7);
    let mut other = make(8);
    let first = again.poll(0.0, &x, &no_rates()).unwrap().value[0];
    assert_eq!(first, readings[0]);
    assert_ne!(other.poll(0.0, &x, &no_rates()).unwrap().value[0], first);
    // An encoder of 1 mm counts.
    let mut counts = Sensor::new(encoder(1e-6), 100.0, 3)
        .unwrap()
        .with_resolution(SVector::from([1e-3]))
        .unwrap();
    let r = counts
        .poll(0.0, &SVector::from([0.12345, 0.0, 0.0, 0.0]), &no_rates())
        .unwrap();
    assert!((r.value[0] - 0.123).abs() < 1e-12, "{r:?}");
}

#[test]
fn bad_sensor_settings_are_typed_errors() {
    for rate in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-320] {
        assert!(
            matches!(
                Sensor::new(encoder(0.1), rate, 0),
                Err(SensorError::BadRate(_))
            ),
            "{rate}"
        );
    }
    let s = Sensor::new(encoder(0.1), 10.0, 0).unwrap();
    assert!(matches!(
        s.clone().with_latency(-0.1),
        Err(SensorError::BadLatency { .. })
    ));
    let too_late = MAX_PENDING as f64 * 0.1;
    assert!(matches!(
        s.clone().with_latency(too_late),
        Err(SensorError::BadLatency { .. })
    ));
    assert!(s.clone().with_latency(f64::NAN).is_err());
    // At a rate so slow that 63 periods overflow, the bound is infinite: the latency
    // must still be finite (issue 37, item 7).
    let glacial = Sensor::new(encoder(0.1), 1e-307, 0).unwrap();
    assert!(matches!(
        glacial.with_latency(f64::INFINITY),
        Err(SensorError::BadLatency { .. })
    ));
    assert!(matches!(
        s.clone().with_bias(SVector::from([f64::NAN])),
        Err(SensorError::BadSetting { what: "bias", .. })
    ));
    assert!(s.clone().with_resolution(SVector::from([-1.0])).is_err());
    // A sensor whose own noise model is not positive definite.
    struct Broken(SMatrix<f64, 1, 1>);
    impl Measurement<4, 1> for Broken {
        fn expected(
            &self,
            x: &SVector<f64, 4>,
            _: &Rates<4>,
        ) -> (SVector<f64, 1>, SMatrix<f64, 1, 4>) {
            (SVector::from([x[0]]), SMatrix::zeros())
        }
        fn noise(&self) -> &SMatrix<f64, 1, 1> {
            &self.0
        }
    }
    assert!(matches!(
        Sensor::new(Broken(SMatrix::<f64, 1, 1>::new(-1.0)), 10.0, 0),
        Err(SensorError::BadNoise)
    ));
}

/// The cart-pole caught from 0.2 rad, with the state or through two encoders: the run,
/// and the estimator's final error (0 with the state).
fn catch(estimated: bool) -> (flop_runtime::Trajectory<4, 1>, f64) {
    let plant = CartPole::default();
    let cost = CartPole::default_cost();
    let x0 = SVector::from([0.0, 0.2, 0.0, 0.0]);
    let mut config = SimConfig::new(8.0, 1e-3);
    config.control_period = 1e-3;
    config.u_min = SVector::repeat(-20.0);
    config.u_max = SVector::repeat(20.0);
    let flop = FlopController::new(plant, cost).unwrap();
    if !estimated {
        let mut flop = flop;
        let traj = simulate(&plant, &mut flop, x0, &cost, &SVector::zeros(), &config).unwrap();
        return (traj, 0.0);
    }
    // Encoders: the cart's position in 0.1 mm counts, the angle in 2π/4096 counts, at
    // 1 kHz; no velocity is measured. The filter starts from the encoders' first values
    // with the velocities unknown.
    let cart = StateMeasurement::<4, 1>::new::<CartPole, 1>([0], [1e-4]).unwrap();
    let angle = StateMeasurement::<4, 1>::new::<CartPole, 1>([1], [1.5e-3]).unwrap();
    let mut cart_encoder = Sensor::new(cart, 1000.0, 11)
        .unwrap()
        .with_resolution(SVector::from([1e-4]))
        .unwrap();
    let mut angle_encoder = Sensor::new(angle, 1000.0, 12)
        .unwrap()
        .with_resolution(SVector::from([std::f64::consts::TAU / 4096.0]))
        .unwrap();
    let p0 = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::from([1e-6, 1e-5, 1.0, 1.0]));
    let qc = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::from([1e-6, 1e-6, 1e-2, 1e-2]));
    let ekf = Ekf::new(plant, SVector::from([0.0, 0.2, 0.0, 0.0]), p0, qc).unwrap();
    let mut controller = Estimated::new(
        flop,
        ekf,
        |t, x: &SVector<f64, 4>, rates: &Rates<4>, ekf: &mut Ekf<CartPole, 4, 1>| {
            if let Some(r) = cart_encoder.poll(t, x, rates) {
                ekf.update(cart_encoder.model(), &r.value)?;
            }
            if let Some(r) = angle_encoder.poll(t, x, rates) {
                ekf.update(angle_encoder.model(), &r.value)?;
            }
            Ok(())
        },
    )
    .with_input_limits(config.u_min, config.u_max);
    let traj = simulate(
        &plant,
        &mut controller,
        x0,
        &cost,
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    let error = (controller.estimator().estimate() - traj.x.last().unwrap()).amax();
    (traj, error)
}

/// The largest |θ| after `from` seconds.
fn largest_angle_after(traj: &flop_runtime::Trajectory<4, 1>, from: f64) -> f64 {
    traj.t
        .iter()
        .zip(&traj.x)
        .filter(|(t, _)| **t >= from)
        .map(|(_, x)| x[1].abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_cart_pole_is_caught_through_two_encoders_and_an_estimator() {
    let (with_state, _) = catch(false);
    let (through_encoders, error) = catch(true);
    let (j_state, j_estimated) = (with_state.final_cost(), through_encoders.final_cost());
    let (theta_state, theta_estimated) = (
        largest_angle_after(&with_state, 3.0),
        largest_angle_after(&through_encoders, 3.0),
    );
    let apart = with_state
        .x
        .iter()
        .zip(&through_encoders.x)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    println!(
        "catch from 0.2 rad: J {j_state:.3} with the state, {j_estimated:.3} through the encoders; |θ| after 3 s {theta_state:.2e} and {theta_estimated:.2e} rad; runs at most {apart:.3} apart; final estimate error {error:.2e}"
    );
    // Both hold the pendulum up; the run through the encoders stays close to the one
    // with the state.
    assert!(
        theta_state < 0.05 && theta_estimated < 0.05,
        "{theta_state} {theta_estimated}"
    );
    assert!(
        (j_estimated - j_state).abs() < 0.05 * j_state.abs(),
        "{j_state} {j_estimated}"
    );
    assert!(apart < 0.2, "{apart}");
    assert!(error < 0.05, "{error}");
}

/// Limits that hold no input, and a gate that would reject every reading, are typed
/// errors at the first step or reading, not silently no limits or every reading lost
/// (issue 37, item 7).
#[test]
fn limits_that_hold_no_input_and_a_gate_below_zero_are_named() {
    use flop_runtime::sensors::{Estimated, EstimatedError};
    use flop_runtime::{Controller, EstimatorError};
    let plant = CartPole::default();
    let x = SVector::from([0.0, 0.2, 0.0, 0.0]);
    let ekf = || Ekf::new(plant, x, SMatrix::identity(), SMatrix::identity() * 1e-3).unwrap();
    let flop = FlopController::new(plant, CartPole::default_cost()).unwrap();
    for (lower, upper) in [
        (f64::NAN, f64::NAN),
        (1.0, -1.0),
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    ] {
        let mut c = Estimated::new(
            flop.clone(),
            ekf(),
            |_, _: &SVector<f64, 4>, _: &Rates<4>, _: &mut Ekf<CartPole, 4, 1>| Ok(()),
        )
        .with_input_limits(SVector::from([lower]), SVector::from([upper]));
        let before = *c.estimator().estimate();
        assert!(
            matches!(
                c.control(0.0, &x),
                Err(EstimatedError::InvalidInputLimits { index: 0, .. })
            ),
            "[{lower}, {upper}]"
        );
        assert_eq!(
            *c.estimator().estimate(),
            before,
            "a refused step moves nothing"
        );
    }
    let mut unbounded = Estimated::new(
        flop.clone(),
        ekf(),
        |_, _: &SVector<f64, 4>, _: &Rates<4>, _: &mut Ekf<CartPole, 4, 1>| Ok(()),
    )
    .with_input_limits(
        SVector::from([f64::NEG_INFINITY]),
        SVector::from([f64::INFINITY]),
    );
    assert!(unbounded.control(0.0, &x).is_ok(), "±∞ is no limit");
    let reading = encoder(0.01);
    for gate in [f64::NAN, -1.0] {
        let mut filter = ekf().with_gate(Some(gate));
        let before = (*filter.estimate(), *filter.covariance());
        assert!(
            matches!(filter.update(&reading, &SVector::from([0.0])), Err(EstimatorError::BadGate(g)) if g.is_nan() || g == gate),
            "{gate}"
        );
        assert_eq!((*filter.estimate(), *filter.covariance()), before);
    }
    let mut open = ekf().with_gate(Some(0.0));
    assert!(matches!(
        open.update(&reading, &SVector::from([1.0])),
        Err(EstimatorError::Gated { .. })
    ));
}

/// A two-component reading with correlated noise (ρ = −0.6): over 20,000 readings the
/// sample covariance is R, entry by entry within 5 standard errors, and the two
/// components' correlation is ρ (issue 37, item 13: the colouring by R's Cholesky
/// factor was seen only through one-component sensors).
#[test]
fn correlated_noise_has_the_covariance_asked_for() {
    use flop_runtime::LinearMeasurement;
    let (s1, s2, rho) = (0.3, 0.05, -0.6);
    let r = SMatrix::<f64, 2, 2>::new(s1 * s1, rho * s1 * s2, rho * s1 * s2, s2 * s2);
    let mut c = SMatrix::<f64, 2, 4>::zeros();
    c[(0, 0)] = 1.0;
    c[(1, 1)] = 1.0;
    let model = LinearMeasurement::new(c, SMatrix::zeros(), r).unwrap();
    let rate = 100.0;
    let mut sensor = Sensor::new(model, rate, 5).unwrap();
    let x = SVector::from([2.0, -1.0, 0.0, 0.0]);
    let rates = Rates {
        f: SVector::zeros(),
        jacobian: SMatrix::zeros(),
    };
    let count = 20_000;
    let mut samples = Vec::with_capacity(count);
    for k in 0..count {
        let reading = sensor
            .poll(k as f64 / rate, &x, &rates)
            .expect("a reading each period");
        samples.push(reading.value - SVector::from([x[0], x[1]]));
    }
    let n = count as f64;
    let mean: SVector<f64, 2> = samples.iter().sum::<SVector<f64, 2>>() / n;
    let cov = samples
        .iter()
        .map(|e| (e - mean) * (e - mean).transpose())
        .sum::<SMatrix<f64, 2, 2>>()
        / (n - 1.0);
    for i in 0..2 {
        // The standard error of a sample covariance entry: √((Rii Rjj + Rij²) / n).
        for j in 0..2 {
            let se = ((r[(i, i)] * r[(j, j)] + r[(i, j)].powi(2)) / n).sqrt();
            assert!(
                (cov[(i, j)] - r[(i, j)]).abs() < 5.0 * se,
                "({i}, {j}): {} against {}",
                cov[(i, j)],
                r[(i, j)]
            );
        }
        assert!(mean[i].abs() < 5.0 * (r[(i, i)] / n).sqrt(), "mean {mean}");
    }
    let correlation = cov[(0, 1)] / (cov[(0, 0)] * cov[(1, 1)]).sqrt();
    assert!((correlation - rho).abs() < 0.02, "{correlation}");
}
