//! The extended Kalman filter built from the generated plant (issue 16, item 2): on a
//! linear plant against the closed-form discrete Kalman filter, step for step; its
//! consistency (normalised innovations against χ²); its typed errors, each leaving the
//! filter as it was; angle readings; and the car of chapter 3 estimated from a
//! gyroscope, wheel encoders, a steering sensor and GPS against the true state.

use flop_runtime::{
    plant, Ekf, EstimatorError, LinearMeasurement, Measurement, Plant, SMatrix, SVector,
    StateMeasurement,
};
use models::car::bike::Bike;
use models::car::cornering;
use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

plant! {
    /// A damped oscillator driven by a force: linear, so its Kalman filter has a
    /// closed form.
    pub Oscillator {
        params { k: 4.0, c: 0.6 }
        state { p, v }
        input { f }
        dynamics {
            der(p) = v;
            der(v) = -k * p - c * v + f;
        }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.5; }
    }
}

plant! {
    /// A wheel's angle and rate: the angle is compared modulo a turn.
    pub Wheel {
        state { theta: angle, omega }
        input { torque }
        dynamics { der(theta) = omega; der(omega) = torque - 0.1 * omega; }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.5; }
    }
}

fn dynamic<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

/// The oscillator's A, B and their exact discretisation over `dt` (nalgebra's Padé
/// exponential of the augmented matrix [[A, B], [0, 0]] dt).
fn discretised(dt: f64) -> (SMatrix<f64, 2, 2>, SMatrix<f64, 2, 2>, SVector<f64, 2>) {
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -4.0, -0.6);
    let mut aug = DMatrix::<f64>::zeros(3, 3);
    aug.view_mut((0, 0), (2, 2)).copy_from(&dynamic(&a));
    aug[(1, 2)] = 1.0;
    let e = (aug * dt).exp();
    let a_d = SMatrix::<f64, 2, 2>::from_fn(|i, j| e[(i, j)]);
    let b_d = SVector::<f64, 2>::from_fn(|i, _| e[(i, 2)]);
    (a, a_d, b_d)
}

/// Q_d = ∫₀^dt e^{As} Q_c e^{Aᵀs} ds exactly, by Van Loan's block exponential.
fn van_loan(a: &SMatrix<f64, 2, 2>, qc: &SMatrix<f64, 2, 2>, dt: f64) -> SMatrix<f64, 2, 2> {
    let mut m = DMatrix::<f64>::zeros(4, 4);
    m.view_mut((0, 0), (2, 2)).copy_from(&dynamic(&(-a)));
    m.view_mut((0, 2), (2, 2)).copy_from(&dynamic(qc));
    m.view_mut((2, 2), (2, 2))
        .copy_from(&dynamic(&a.transpose()));
    let e = (m * dt).exp();
    let f22 = SMatrix::<f64, 2, 2>::from_fn(|i, j| e[(2 + i, 2 + j)]);
    let f12 = SMatrix::<f64, 2, 2>::from_fn(|i, j| e[(i, 2 + j)]);
    f22.transpose() * f12
}

/// A standard normal sample (Box-Muller).
fn normal(rng: &mut StdRng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>();
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[test]
fn on_a_linear_plant_the_filter_is_the_closed_form_kalman_filter() {
    let dt = 0.01;
    let (a, a_d, b_d) = discretised(dt);
    let qc = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from([0.01, 0.2]));
    // The filter's process noise is the third-order expansion of Van Loan's integral;
    // the closed form below uses the same Q_d, and the expansion's error is checked
    // against the exact integral.
    let aq = a * qc;
    let aaq = a * aq;
    let q_d = qc * dt
        + (aq + aq.transpose()) * (dt * dt / 2.0)
        + (aaq + aaq.transpose() + aq * a.transpose() * 2.0) * (dt.powi(3) / 6.0);
    let exact = van_loan(&a, &qc, dt);
    let expansion_error = (q_d - exact).amax() / exact.amax();
    assert!(expansion_error < 2e-6, "{expansion_error:e}");

    let position = StateMeasurement::<2, 1>::new::<Oscillator, 1>([0], [0.05]).unwrap();
    // An accelerometer, z = v̇: C = 0, D = [0, 1], read through the plant's f.
    let accel = LinearMeasurement::<2, 1>::new(
        SMatrix::zeros(),
        SMatrix::<f64, 1, 2>::new(0.0, 1.0),
        SMatrix::<f64, 1, 1>::new(0.3f64.powi(2)),
    )
    .unwrap();
    let x0 = SVector::from([0.5, -0.2]);
    let p0 = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from([0.3, 0.4]));
    // Four Runge-Kutta steps per prediction: the mean's error against the exact
    // discretisation, O((A dt/4)⁵) a step, falls below the comparison's bound.
    let mut ekf = Ekf::new(Oscillator::default(), x0, p0, qc)
        .unwrap()
        .with_substeps(4)
        .unwrap();
    let (mut x, mut p) = (x0, p0);
    let mut truth = SVector::from([1.0, 0.0]);
    let mut rng = StdRng::seed_from_u64(16);
    let (mut worst_x, mut worst_p) = (0.0f64, 0.0f64);
    for k in 0..2000 {
        let u = SVector::from([(k as f64 * dt).sin()]);
        truth = a_d * truth + b_d * u[0];
        // The closed form: x⁻ = A_d x + B_d u, P⁻ = A_d P A_dᵀ + Q_d.
        x = a_d * x + b_d * u[0];
        p = a_d * p * a_d.transpose() + q_d;
        ekf.predict(&u, dt).unwrap();
        // Position every step, acceleration every fifth: (H, z, R, the prediction's
        // input feedthrough) of each reading, for the closed form.
        let mut readings = Vec::new();
        let z = SVector::from([truth[0] + 0.05 * normal(&mut rng)]);
        ekf.update(&position, &z).unwrap();
        readings.push((SMatrix::<f64, 1, 2>::new(1.0, 0.0), z, 0.05f64.powi(2), 0.0));
        if k % 5 == 0 {
            // v̇ = −k p − c v + f: H = D A, and the prediction adds D B u = u.
            let h_a = SMatrix::<f64, 1, 2>::new(-4.0, -0.6);
            let z_a = h_a * truth + SVector::from([u[0] + 0.3 * normal(&mut rng)]);
            ekf.update(&accel, &z_a).unwrap();
            readings.push((h_a, z_a, 0.3f64.powi(2), u[0]));
        }
        // The closed-form updates, in the same order.
        for (h, z, r, feedthrough) in readings {
            let predicted = h * x + SVector::from([feedthrough]);
            let s = (h * p * h.transpose())[(0, 0)] + r;
            let gain = p * h.transpose() / s;
            x += gain * (z - predicted);
            let i_kh = SMatrix::<f64, 2, 2>::identity() - gain * h;
            p = i_kh * p * i_kh.transpose() + gain * gain.transpose() * r;
        }
        worst_x = worst_x.max((ekf.estimate() - x).amax());
        worst_p = worst_p.max((ekf.covariance() - p).amax() / p.amax());
    }
    // The differences are the mean's Runge-Kutta step against the exact discretisation
    // (O((A dt)⁵)) and the two exponentials.
    assert!(worst_x < 1e-11, "estimate {worst_x:e}");
    assert!(worst_p < 1e-11, "covariance {worst_p:e}");
    println!("linear plant: estimate within {worst_x:.1e}, covariance within {worst_p:.1e} (relative); Q_d expansion {expansion_error:.1e}");
}

#[test]
fn the_filter_is_consistent_its_innovations_are_chi_squared() {
    // Truth with the process noise the filter assumes, readings with the noise it
    // assumes: the normalised innovations squared average K = 1, and the estimate's
    // error lies within 2σ about 95 % of the time.
    let dt = 0.01;
    let (a, a_d, b_d) = discretised(dt);
    let qc = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from([0.01, 0.2]));
    let chol = van_loan(&a, &qc, dt).cholesky().unwrap().l();
    let position = StateMeasurement::<2, 1>::new::<Oscillator, 1>([0], [0.05]).unwrap();
    let mut ekf = Ekf::new(
        Oscillator::default(),
        SVector::zeros(),
        SMatrix::identity(),
        qc,
    )
    .unwrap();
    let mut rng = StdRng::seed_from_u64(17);
    let mut truth = SVector::from([0.8, 0.0]);
    let (mut nis, mut inside, mut count) = (0.0, 0, 0);
    for k in 0..20_000 {
        let u = SVector::from([0.5 * (k as f64 * 0.003).cos()]);
        let w = chol * SVector::from([normal(&mut rng), normal(&mut rng)]);
        truth = a_d * truth + b_d * u[0] + w;
        ekf.predict(&u, dt).unwrap();
        let z = SVector::from([truth[0] + 0.05 * normal(&mut rng)]);
        let innovation = ekf.update(&position, &z).unwrap();
        if k >= 500 {
            nis += innovation.nis;
            let sigma = ekf.covariance()[(1, 1)].sqrt();
            inside += usize::from((ekf.estimate()[1] - truth[1]).abs() < 2.0 * sigma);
            count += 1;
        }
    }
    let mean_nis = nis / count as f64;
    let coverage = inside as f64 / count as f64;
    println!(
        "consistency: mean NIS {mean_nis:.3} (χ² with 1 dof: 1), 2σ coverage of v {coverage:.3}"
    );
    assert!((mean_nis - 1.0).abs() < 0.05, "{mean_nis}");
    assert!((coverage - 0.954).abs() < 0.02, "{coverage}");
}

#[test]
fn bad_steps_and_readings_are_typed_errors_that_change_nothing() {
    let qc = SMatrix::<f64, 2, 2>::identity() * 0.01;
    let mut ekf = Ekf::new(
        Oscillator::default(),
        SVector::from([0.1, 0.0]),
        SMatrix::identity(),
        qc,
    )
    .unwrap()
    .with_gate(Some(9.0));
    let position = StateMeasurement::<2, 1>::new::<Oscillator, 1>([0], [0.1]).unwrap();
    let before = (*ekf.estimate(), *ekf.covariance());
    let same =
        |ekf: &Ekf<Oscillator, 2, 1>| assert_eq!((*ekf.estimate(), *ekf.covariance()), before);
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            ekf.predict(&SVector::zeros(), dt),
            Err(EstimatorError::BadStep(_))
        ));
        same(&ekf);
    }
    assert_eq!(
        ekf.predict(&SVector::from([f64::NAN]), 0.01),
        Err(EstimatorError::NonFiniteInput(0))
    );
    same(&ekf);
    assert_eq!(
        ekf.update(&position, &SVector::from([f64::INFINITY]))
            .unwrap_err(),
        EstimatorError::NonFiniteReading(0)
    );
    same(&ekf);
    // An outlier 40σ away is gated.
    assert!(matches!(
        ekf.update(&position, &SVector::from([4.0])),
        Err(EstimatorError::Gated { .. })
    ));
    same(&ekf);
    // A step whose transition overflows: F dt with ‖F‖ ~ 1e3 and dt = 1e3.
    let mut stiff = Oscillator::default();
    stiff.params.k = 1e6;
    let mut fast = Ekf::new(stiff, SVector::from([1.0, 0.0]), SMatrix::identity(), qc).unwrap();
    stiff.params.c = -1e3;
    *fast.plant_mut() = stiff;
    assert!(matches!(
        fast.predict(&SVector::zeros(), 1e3),
        Err(EstimatorError::NonFinitePrediction { .. })
    ));
    assert_eq!(*fast.estimate(), SVector::from([1.0, 0.0]));
    // Bad set-ups.
    let indefinite = SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0);
    assert!(matches!(
        Ekf::new(Oscillator::default(), SVector::zeros(), indefinite, qc),
        Err(EstimatorError::BadCovariance { .. })
    ));
    assert!(matches!(
        Ekf::new(
            Oscillator::default(),
            SVector::from([f64::NAN, 0.0]),
            SMatrix::identity(),
            qc
        ),
        Err(EstimatorError::BadCovariance { .. })
    ));
    assert!(matches!(
        StateMeasurement::<2, 1>::new::<Oscillator, 1>([2], [0.1]),
        Err(EstimatorError::BadIndex {
            index: 2,
            states: 2
        })
    ));
    assert!(StateMeasurement::<2, 1>::new::<Oscillator, 1>([0], [0.0]).is_err());
    assert!(StateMeasurement::<2, 1>::new::<Oscillator, 1>([0], [1e300]).is_err());
    assert!(LinearMeasurement::<2, 1>::new(
        SMatrix::zeros(),
        SMatrix::zeros(),
        SMatrix::<f64, 1, 1>::new(0.0)
    )
    .is_err());
    assert!(matches!(
        Ekf::new(
            Oscillator::default(),
            SVector::zeros(),
            SMatrix::identity(),
            qc
        )
        .unwrap()
        .with_substeps(0),
        Err(EstimatorError::NoSubsteps)
    ));
    // usize::MAX steps per prediction never returned (issue 37, item 6).
    for substeps in [flop_runtime::estimator::MAX_SUBSTEPS + 1, usize::MAX] {
        let ekf = Ekf::new(
            Oscillator::default(),
            SVector::zeros(),
            SMatrix::identity(),
            qc,
        );
        assert!(matches!(
            ekf.unwrap().with_substeps(substeps),
            Err(EstimatorError::TooManySubsteps(n)) if n == substeps
        ));
    }
}

#[test]
fn an_angle_reading_is_compared_modulo_a_turn() {
    let qc = SMatrix::<f64, 2, 2>::identity() * 1e-4;
    let angle = StateMeasurement::<2, 1>::new::<Wheel, 1>([0], [0.01]).unwrap();
    assert_eq!(Measurement::<2, 1>::angles(&angle), [true]);
    // The estimate just below π, the reading just above −π: 0.02 rad apart, not 2π.
    let start = SVector::from([std::f64::consts::PI - 0.01, 0.0]);
    let mut ekf = Ekf::new(Wheel::default(), start, SMatrix::identity() * 0.01, qc).unwrap();
    let innovation = ekf
        .update(&angle, &SVector::from([-std::f64::consts::PI + 0.01]))
        .unwrap();
    assert!(
        (innovation.residual[0] - 0.02).abs() < 1e-12,
        "{innovation:?}"
    );
    assert!(innovation.nis < 5.0);
    assert!((ekf.estimate()[0] - start[0]).abs() < 0.021);
}

/// The RMS error per state over the samples `from..`, of the estimates against the
/// truth.
fn rms(errors: &[SVector<f64, 9>]) -> [f64; 9] {
    let mut out = [0.0; 9];
    for e in errors {
        for (o, v) in out.iter_mut().zip(e.iter()) {
            *o += v * v;
        }
    }
    out.map(|s| (s / errors.len() as f64).sqrt())
}

#[test]
fn the_car_is_estimated_from_its_sensors_against_the_true_state() {
    // The 70 m corner under FLOP for 10 s: the truth, with its inputs.
    let plant = cornering::plant_for(70.0);
    let x0 = cornering::straight(&plant, cornering::START_SPEED).unwrap();
    let truth = cornering::run_flop(plant, Bike::default_cost(), x0, 10.0).unwrap();
    // Sensors: a gyroscope on ω, encoders on both axles, the steering angle at 1 kHz;
    // GPS position at 10 Hz.
    let gyro = StateMeasurement::<9, 1>::new::<Bike, 3>([5], [0.005]).unwrap();
    let encoders = StateMeasurement::<9, 2>::new::<Bike, 3>([6, 7], [0.05, 0.05]).unwrap();
    let steering = StateMeasurement::<9, 1>::new::<Bike, 3>([8], [0.002]).unwrap();
    let gps = StateMeasurement::<9, 2>::new::<Bike, 3>([0, 1], [0.3, 0.3]).unwrap();
    // A wrong start: 2 m and 1 m off, 0.05 rad of heading, 0.5 m/s of speed.
    let mut start = truth.x[0];
    start[0] += 2.0;
    start[1] -= 1.0;
    start[2] += 0.05;
    start[3] -= 0.5;
    let p0 = SMatrix::<f64, 9, 9>::from_diagonal(&SVector::from([
        4.0, 4.0, 0.01, 1.0, 0.25, 0.01, 1.0, 1.0, 1e-3,
    ]));
    let qc = SMatrix::<f64, 9, 9>::from_diagonal(&SVector::from([
        1e-4, 1e-4, 1e-6, 1e-2, 1e-2, 1e-2, 1.0, 1.0, 1e-4,
    ]));
    let mut ekf = Ekf::new(plant, start, p0, qc)
        .unwrap()
        .with_substeps(4)
        .unwrap();
    let mut rng = StdRng::seed_from_u64(18);
    let noisy = |rng: &mut StdRng, x: &SVector<f64, 9>, idx: &[usize], sd: &[f64]| {
        SVector::<f64, 2>::from_fn(|k, _| idx.get(k).map_or(0.0, |&i| x[i] + sd[k] * normal(rng)))
    };
    let every = (cornering::CONTROL_PERIOD / cornering::STEP).round() as usize;
    let mut errors = Vec::new();
    let mut gps_nis = (0.0, 0);
    for k in (0..truth.t.len() - every).step_by(every) {
        let dt = truth.t[k + every] - truth.t[k];
        ekf.predict(&truth.u[k], dt).unwrap();
        let x = &truth.x[k + every];
        let z = noisy(&mut rng, x, &[5], &[0.005]);
        ekf.update(&gyro, &SVector::from([z[0]])).unwrap();
        ekf.update(&encoders, &noisy(&mut rng, x, &[6, 7], &[0.05, 0.05]))
            .unwrap();
        let z = noisy(&mut rng, x, &[8], &[0.002]);
        ekf.update(&steering, &SVector::from([z[0]])).unwrap();
        if (k / every) % 100 == 99 {
            let innovation = ekf
                .update(&gps, &noisy(&mut rng, x, &[0, 1], &[0.3, 0.3]))
                .unwrap();
            if truth.t[k] > 5.0 {
                gps_nis.0 += innovation.nis;
                gps_nis.1 += 1;
            }
        }
        if truth.t[k] > 5.0 {
            errors.push(ekf.estimate() - x);
        }
    }
    let rms = rms(&errors);
    let names = Bike::STATE_NAMES;
    let table: Vec<String> = names
        .iter()
        .zip(rms)
        .map(|(n, e)| format!("{n} {e:.2e}"))
        .collect();
    let mean_gps_nis = gps_nis.0 / gps_nis.1 as f64;
    println!(
        "car, RMS error over the last 5 s: {}; GPS mean NIS {mean_gps_nis:.2}",
        table.join(", ")
    );
    // Bounds at about twice what was measured (the figures are printed above and in
    // the closing note): position to 0.2 m, heading to 5 mrad, speeds to 0.05 m/s.
    assert!(rms[0] < 0.2 && rms[1] < 0.2, "{table:?}");
    assert!(rms[2] < 5e-3, "{table:?}");
    assert!(rms[3] < 0.05 && rms[4] < 0.05, "{table:?}");
    // The yaw rate and the steering angle are read directly: the filter must do better
    // than the reading alone (σ = 5e-3 and 2e-3; issue 37, item 14: the bounds were the
    // raw noise, which echoing the reading meets). Measured 0.55 and 0.27 of it.
    assert!(rms[5] < 0.8 * 5e-3, "{table:?}");
    assert!(rms[8] < 0.5 * 2e-3, "{table:?}");
    // A consistent filter's GPS NIS is χ² with 2 degrees of freedom: mean 2, and the
    // mean of ~50 readings within ±3.5 σ (σ = 2/√50 ≈ 0.28) of it, from both sides (an
    // over-cautious filter's NIS is small). Measured 1.99.
    assert!(gps_nis.1 >= 40, "{} GPS readings", gps_nis.1);
    assert!(
        (1.0..3.0).contains(&mean_gps_nis),
        "mean GPS NIS {mean_gps_nis}"
    );
}

plant! {
    /// A damped pendulum under a torque: nonlinear in its angle.
    pub Pendulum {
        params { g: 9.81, l: 0.5, c: 0.3 }
        state { theta: angle, omega }
        input { tau }
        dynamics {
            der(theta) = omega;
            der(omega) = -g / l * theta.sin() - c * omega + tau;
        }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.5; }
    }
}

/// The pendulum's f, written out here over any dual number (not the engine's).
fn pendulum_f<D: num_dual::DualNum<Primitive = f64> + Copy>(x: [D; 2], tau: f64) -> [D; 2] {
    let (g, l, c) = (9.81, 0.5, 0.3);
    [
        x[1],
        x[0].sin() * D::from(-g / l) - x[1] * D::from(c) + D::from(tau),
    ]
}

/// An independent extended Kalman filter for the pendulum, written in the test (issue
/// 37, item 13): F from num-dual on `pendulum_f`, the transition by nalgebra's matrix
/// exponential, the process noise by Van Loan's method (the exact integral for a
/// frozen F: the exponential of [[−F, Q_c], [0, Fᵀ]] dt), the mean by its own RK4, and
/// the textbook update P ← (I − K H) P; run for 4 s with an encoder reading every
/// 0.05 s. Returns the largest differences from the library's filter over the run (the
/// estimate's, and the covariance's relative to its size) and the filter's final error
/// against the truth over its own σ.
fn against_an_independent_filter(dt: f64) -> (f64, f64, f64) {
    use num_dual::{jacobian, DualVec64};
    type M2 = SMatrix<f64, 2, 2>;
    let qc = M2::from_diagonal(&SVector::from([1e-4, 1e-2]));
    let sigma = 0.02;
    let encoder = StateMeasurement::<2, 1>::new::<Pendulum, 1>([0], [sigma]).unwrap();
    let start = SVector::from([0.9, 0.0]);
    let p0 = M2::from_diagonal(&SVector::from([0.05, 0.2]));
    let mut ekf = Ekf::new(Pendulum::default(), start, p0, qc).unwrap();
    let (mut x, mut p) = (start, p0);
    // The truth, for the readings.
    let mut truth = SVector::from([1.0, 0.3]);
    let mut rng = StdRng::seed_from_u64(37);
    let rk4 = |x: SVector<f64, 2>, tau: f64| {
        let f = |x: SVector<f64, 2>| SVector::from(pendulum_f([x[0], x[1]], tau));
        let k1 = f(x);
        let k2 = f(x + k1 * (dt / 2.0));
        let k3 = f(x + k2 * (dt / 2.0));
        let k4 = f(x + k3 * dt);
        x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
    };
    let steps = (4.0 / dt).round() as usize;
    let every = (0.05 / dt).round() as usize;
    let (mut worst_x, mut worst_p) = (0.0f64, 0.0f64);
    for k in 0..steps {
        let tau = 0.5 * (k as f64 * dt).sin();
        ekf.predict(&SVector::from([tau]), dt).unwrap();
        let (_, f_jac) = jacobian(
            |v: SVector<DualVec64<nalgebra::Const<2>>, 2>| {
                SVector::from(pendulum_f([v[0], v[1]], tau))
            },
            &x,
        );
        let transition = (f_jac * dt).exp();
        let mut van_loan = SMatrix::<f64, 4, 4>::zeros();
        van_loan
            .fixed_view_mut::<2, 2>(0, 0)
            .copy_from(&(-f_jac * dt));
        van_loan.fixed_view_mut::<2, 2>(0, 2).copy_from(&(qc * dt));
        van_loan
            .fixed_view_mut::<2, 2>(2, 2)
            .copy_from(&(f_jac.transpose() * dt));
        let e = van_loan.exp();
        let q_d = e.fixed_view::<2, 2>(2, 2).transpose() * e.fixed_view::<2, 2>(0, 2);
        x = rk4(x, tau);
        p = transition * p * transition.transpose() + q_d;
        truth = rk4(truth, tau);
        if k % every == every - 1 {
            let z = SVector::from([truth[0] + sigma * normal(&mut rng)]);
            ekf.update(&encoder, &z).unwrap();
            let h = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
            let s = (h * p * h.transpose())[(0, 0)] + sigma * sigma;
            let gain = p * h.transpose() / s;
            x += gain * (z[0] - x[0]);
            p = (M2::identity() - gain * h) * p;
        }
        worst_x = worst_x.max((ekf.estimate() - x).amax());
        worst_p = worst_p.max((ekf.covariance() - p).amax() / p.amax());
    }
    let error = ekf.estimate() - truth;
    let sigmas = (0..2)
        .map(|i| error[i].abs() / ekf.covariance()[(i, i)].sqrt())
        .fold(0.0, f64::max);
    (worst_x, worst_p, sigmas)
}

/// The library's filter follows the independent one within the truncation of its
/// process noise's series (third order in F dt, here |F| dt ≈ 0.2 at dt = 0.01), and
/// the difference is that truncation: a step 4 times shorter makes it at least 16
/// times smaller (it is O(dt³) per unit of time).
#[test]
fn the_nonlinear_filter_follows_an_independent_one_step_for_step() {
    let (x_coarse, p_coarse, sigmas) = against_an_independent_filter(0.01);
    let (x_fine, p_fine, _) = against_an_independent_filter(0.0025);
    println!(
        "against the independent filter: estimate {x_coarse:e} then {x_fine:e}, covariance {p_coarse:e} then {p_fine:e} (relative)"
    );
    assert!(
        x_coarse < 1e-6 && p_coarse < 1e-4,
        "{x_coarse:e} {p_coarse:e}"
    );
    assert!(p_fine < p_coarse / 16.0, "{p_coarse:e} then {p_fine:e}");
    assert!(x_fine < x_coarse / 16.0, "{x_coarse:e} then {x_fine:e}");
    // And it estimates: the truth within 3 of the filter's own σ at the end.
    assert!(sigmas < 3.0, "{sigmas}");
}
