//! The closed-loop simulator: the integrators' orders of convergence, zero-order hold,
//! saturation, the running cost and the CSV export.

use flop_runtime::sim::step;
use flop_runtime::{
    plant, simulate, Controller, FlopError, Integrator, Plant, SVector, SimConfig, SimError,
};

plant! {
    /// ẍ = −x + u: with u = 0, x(t) = cos t from (1, 0).
    pub Oscillator {
        state { x, v }
        input { u }
        dynamics { der(x) = v; der(v) = -x + u; }
        cost { target { x: 0.0, v: 0.0 } Q = diag(1.0, 0.0); R = diag(1.0); dtau = 0.1; }
    }
}

plant! {
    /// ẋ = −x + u.
    pub Decay {
        state { x }
        input { u }
        dynamics { der(x) = -x + u; }
        cost { target { x: 0.0 } Q = diag(1.0); R = diag(2.0); dtau = 0.1; }
    }
}

/// A controller that applies a fixed input and records when it was asked.
struct Recorder {
    u: f64,
    times: Vec<f64>,
}

impl<const N: usize> Controller<N, 1> for Recorder {
    type Error = FlopError;

    fn control(&mut self, t: f64, _x: &SVector<f64, N>) -> Result<SVector<f64, 1>, FlopError> {
        self.times.push(t);
        Ok(SVector::from([self.u]))
    }
}

fn oscillator_error(integrator: Integrator, h: f64) -> f64 {
    let plant = Oscillator::default();
    let mut x = SVector::from([1.0, 0.0]);
    let steps = (1.0 / h).round() as usize;
    for _ in 0..steps {
        x = step(&plant, integrator, h, &x, &SVector::zeros(), &|_| 0.0).0;
    }
    ((x[0] - 1f64.cos()).powi(2) + (x[1] + 1f64.sin()).powi(2)).sqrt()
}

#[test]
fn rk4_converges_with_order_four_and_euler_with_order_one() {
    for (integrator, order) in [(Integrator::Rk4, 4.0), (Integrator::Euler, 1.0)] {
        let hs = [0.1, 0.05, 0.025, 0.0125];
        let errors: Vec<f64> = hs
            .iter()
            .map(|&h| oscillator_error(integrator, h))
            .collect();
        for w in errors.windows(2) {
            let observed = (w[0] / w[1]).log2();
            assert!(
                (observed - order).abs() < 0.15,
                "{integrator:?}: observed order {observed}, errors {errors:?}"
            );
        }
    }
}

#[test]
fn the_controller_is_sampled_with_zero_order_hold() {
    let plant = Decay::default();
    let mut rec = Recorder {
        u: 1.0,
        times: Vec::new(),
    };
    let config = SimConfig {
        control_period: 0.1,
        ..SimConfig::new(1.0, 0.01)
    };
    let traj = simulate(
        &plant,
        &mut rec,
        SVector::from([0.0]),
        &Decay::default_cost(),
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    assert_eq!(rec.times.len(), 10);
    for (k, t) in rec.times.iter().enumerate() {
        assert!((t - 0.1 * k as f64).abs() < 1e-12);
    }
    assert_eq!(traj.t.len(), 101);
    // ẋ = −x + 1 from 0: x(1) = 1 − e^{−1}.
    let x1 = traj.x.last().unwrap()[0];
    assert!((x1 - (1.0 - (-1f64).exp())).abs() < 1e-9, "x(1) = {x1}");
}

#[test]
fn inputs_are_saturated() {
    let plant = Decay::default();
    let mut rec = Recorder {
        u: 10.0,
        times: Vec::new(),
    };
    let config = SimConfig {
        u_max: SVector::from([0.5]),
        u_min: SVector::from([-0.5]),
        ..SimConfig::new(1.0, 0.01)
    };
    let traj = simulate(
        &plant,
        &mut rec,
        SVector::from([0.0]),
        &Decay::default_cost(),
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    assert!(traj.u.iter().all(|u| u[0] == 0.5));
    assert_eq!(traj.peak_input()[0], 0.5);
    let x1 = traj.x.last().unwrap()[0];
    assert!((x1 - 0.5 * (1.0 - (-1f64).exp())).abs() < 1e-9);
}

#[test]
fn running_cost_matches_its_closed_form() {
    // ẋ = −x from 1 with u = 0, R irrelevant: J(T) = ∫ ½ e^{−2t} dt = ¼ (1 − e^{−2T}).
    let plant = Decay::default();
    let mut rec = Recorder {
        u: 0.0,
        times: Vec::new(),
    };
    let traj = simulate(
        &plant,
        &mut rec,
        SVector::from([1.0]),
        &Decay::default_cost(),
        &SVector::zeros(),
        &SimConfig::new(2.0, 0.01),
    )
    .unwrap();
    let exact = 0.25 * (1.0 - (-4f64).exp());
    assert!(
        (traj.final_cost() - exact).abs() < 1e-10,
        "J = {} vs {exact}",
        traj.final_cost()
    );
    // With a constant input u = 1 against u_T = 0: ½ R u² = 1 per second more.
    let mut rec = Recorder {
        u: 1.0,
        times: Vec::new(),
    };
    let traj = simulate(
        &plant,
        &mut rec,
        SVector::from([1.0]),
        &Decay::default_cost(),
        &SVector::zeros(),
        &SimConfig::new(2.0, 0.01),
    )
    .unwrap();
    // x ≡ 1 (equilibrium of ẋ = −x + 1): J = ½·1·2 + ½·2·1·2 = 3.
    assert!(
        (traj.final_cost() - 3.0).abs() < 1e-10,
        "J = {}",
        traj.final_cost()
    );
}

#[test]
fn settling_time_is_the_entry_into_the_band_for_good() {
    let plant = Decay::default();
    let mut rec = Recorder {
        u: 0.0,
        times: Vec::new(),
    };
    let traj = simulate(
        &plant,
        &mut rec,
        SVector::from([1.0]),
        &Decay::default_cost(),
        &SVector::zeros(),
        &SimConfig::new(5.0, 0.001),
    )
    .unwrap();
    // e^{−t} ≤ 0.02 from t = ln 50.
    let t = traj.settling_time(&SVector::from([0.0]), 0.02).unwrap();
    assert!((t - 50f64.ln()).abs() < 2e-3, "settling at {t}");
    assert_eq!(traj.settling_time(&SVector::from([0.0]), 1e-9), None);
}

#[test]
fn bad_settings_and_failures_are_typed_errors() {
    let plant = Decay::default();
    let cost = Decay::default_cost();
    let mut rec = Recorder {
        u: 0.0,
        times: Vec::new(),
    };
    let x0 = SVector::from([1.0]);
    let bad_period = SimConfig {
        control_period: 0.015,
        ..SimConfig::new(1.0, 0.01)
    };
    assert!(matches!(
        simulate(&plant, &mut rec, x0, &cost, &SVector::zeros(), &bad_period).map_err(|f| f.error),
        Err(SimError::InvalidConfig(_))
    ));
    // A step ≤ 0 is named as the step, not blamed on the start time (issue 37, item 8).
    for step in [0.0, -0.01, f64::NAN] {
        let bad_step = SimConfig::new(1.0, step);
        let e = simulate(&plant, &mut rec, x0, &cost, &SVector::zeros(), &bad_step)
            .map_err(|f| f.error)
            .expect_err("refused");
        assert!(
            matches!(&e, SimError::InvalidConfig(why) if why.contains("step") && !why.contains("start")),
            "{e}"
        );
    }
    let bad_limits = SimConfig {
        u_min: SVector::from([1.0]),
        u_max: SVector::from([-1.0]),
        ..SimConfig::new(1.0, 0.01)
    };
    assert!(matches!(
        simulate(&plant, &mut rec, x0, &cost, &SVector::zeros(), &bad_limits).map_err(|f| f.error),
        Err(SimError::InvalidConfig(_))
    ));
    // Limits that hold no finite input (issue 37, item 7): ±∞ is "no limit", but a
    // floor of +∞ or a ceiling of −∞ clamped every input to an infinity.
    for (lo, hi) in [
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    ] {
        let infinite = SimConfig {
            u_min: SVector::from([lo]),
            u_max: SVector::from([hi]),
            ..SimConfig::new(1.0, 0.01)
        };
        let e = simulate(&plant, &mut rec, x0, &cost, &SVector::zeros(), &infinite)
            .map_err(|f| f.error)
            .expect_err("refused");
        assert!(
            matches!(e, SimError::InvalidConfig(why) if why.contains("no finite input")),
            "{e}"
        );
    }
    // No limit at all (−∞, +∞) is still accepted.
    let unlimited = SimConfig {
        u_min: SVector::from([f64::NEG_INFINITY]),
        u_max: SVector::from([f64::INFINITY]),
        ..SimConfig::new(1.0, 0.01)
    };
    assert!(simulate(&plant, &mut rec, x0, &cost, &SVector::zeros(), &unlimited).is_ok());
    assert!(matches!(
        simulate(
            &plant,
            &mut rec,
            SVector::from([f64::NAN]),
            &cost,
            &SVector::zeros(),
            &SimConfig::new(1.0, 0.01)
        )
        .map_err(|f| f.error),
        Err(SimError::Diverged { .. })
    ));
    // A controller failure stops the run with its time and cause.
    let mut flop = flop_runtime::FlopController::new(plant, cost).unwrap();
    let mut failing = |t: f64, x: &SVector<f64, 1>| {
        if t > 0.5 {
            Err(FlopError::NonFiniteOutput)
        } else {
            Controller::control(&mut flop, t, x)
        }
    };
    type Law<'a> = &'a mut dyn FnMut(f64, &SVector<f64, 1>) -> Result<SVector<f64, 1>, FlopError>;
    struct Wrap<'a>(Law<'a>);
    impl Controller<1, 1> for Wrap<'_> {
        type Error = FlopError;

        fn control(&mut self, t: f64, x: &SVector<f64, 1>) -> Result<SVector<f64, 1>, FlopError> {
            (self.0)(t, x)
        }
    }
    let e = simulate(
        &plant,
        &mut Wrap(&mut failing),
        x0,
        &cost,
        &SVector::zeros(),
        &SimConfig::new(1.0, 0.01),
    )
    .unwrap_err();
    assert!(
        matches!(e.error, SimError::Controller { t, source: FlopError::NonFiniteOutput } if (t - 0.51).abs() < 1e-9),
        "{e:?}"
    );
    // What was simulated up to the failure comes with the error: every sample before
    // t = 0.51, the state still decaying.
    let partial = &e.partial;
    assert_eq!(partial.t.len(), 51, "samples at 0, 0.01, …, 0.50");
    assert!((partial.t[50] - 0.5).abs() < 1e-12);
    assert!(partial.x[50][0] < 1.0 && partial.x[50][0] > 0.0);
    assert!(e.to_string().contains("51 samples recorded before"), "{e}");
}

#[test]
fn trajectories_export_to_csv() {
    let plant = Oscillator::default();
    let mut rec = Recorder {
        u: 0.0,
        times: Vec::new(),
    };
    let traj = simulate(
        &plant,
        &mut rec,
        SVector::from([1.0, 0.0]),
        &Oscillator::default_cost(),
        &SVector::zeros(),
        &SimConfig::new(0.1, 0.05),
    )
    .unwrap();
    let mut out = Vec::new();
    traj.write_csv(&mut out, &Oscillator::STATE_NAMES, &Oscillator::INPUT_NAMES)
        .unwrap();
    let text = String::from_utf8(out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,x,v,u,J,phase");
    assert_eq!(lines.len(), 4);
    assert!(lines[1].starts_with("0,1,0,0,0,0"));
    let last: Vec<f64> = lines[3].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(last.len(), 6);
    assert!((last[0] - 0.1).abs() < 1e-12 && (last[1] - 0.1f64.cos()).abs() < 1e-6);
}

mod perturbations {
    use super::*;
    use flop_runtime::{
        simulate_with, Disturbance, DisturbanceKind, FlopController, Perturbations, SensorNoise,
    };
    use std::sync::Arc;

    plant! {
        /// ẋ = u.
        pub Integrator1 {
            state { x }
            input { u }
            dynamics { der(x) = u; }
            cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; }
        }
    }

    plant! {
        /// ẋ = −x + b u.
        pub Gain {
            params { b: 1.0 }
            state { x }
            input { u }
            dynamics { der(x) = -x + b * u; }
            cost { target { x: 1.0 } Q = diag(1.0); R = diag(0.1); dtau = 0.5; }
        }
    }

    fn run<P: Plant<1, 1>>(
        plant: &P,
        u: f64,
        x0: f64,
        horizon: f64,
        step: f64,
        extras: &Perturbations<1, 1>,
    ) -> flop_runtime::Trajectory<1, 1> {
        let mut rec = Recorder {
            u,
            times: Vec::new(),
        };
        simulate_with(
            plant,
            &mut rec,
            SVector::from([x0]),
            &P::default_cost(),
            &SVector::zeros(),
            &SimConfig::new(horizon, step),
            extras,
        )
        .unwrap()
    }

    #[test]
    fn actuator_lag_is_first_order() {
        // ẋ = u_a, u̇_a = (1 − u_a)/τ from 0: x(t) = t − τ (1 − e^{−t/τ}).
        let tau = 0.5;
        let extras = Perturbations {
            actuator_lag: SVector::from([tau]),
            ..Perturbations::default()
        };
        let traj = run(&Integrator1::default(), 1.0, 0.0, 2.0, 0.01, &extras);
        let exact = 2.0 - tau * (1.0 - (-2.0f64 / tau).exp());
        assert!(
            (traj.x.last().unwrap()[0] - exact).abs() < 1e-8,
            "{} vs {exact}",
            traj.x.last().unwrap()[0]
        );
        let applied = traj.u[100][0];
        assert!(
            (applied - (1.0 - (-1.0f64 / tau).exp())).abs() < 1e-8,
            "u_a(1) = {applied}"
        );
        assert_eq!(traj.command[100][0], 1.0);
    }

    #[test]
    fn a_lag_shorter_than_the_step_is_exact_not_unstable() {
        // ẋ = u_a under τ from 0.001 h to 10 h, from 0 toward a command of 1:
        // x(t) = t − τ (1 − e^{−t/τ}) and
        // u_a(t) = 1 − e^{−t/τ}. Integrated with x by RK4, a lag below about 0.36 h
        // diverged ("state diverged", issue 37, item 4); in closed form it is exact.
        let step = 0.01;
        for tau in [1e-5, 1e-3, 0.003, 0.0035, 0.004, 0.01, 0.1] {
            let extras = Perturbations {
                actuator_lag: SVector::from([tau]),
                ..Perturbations::default()
            };
            let traj = run(&Integrator1::default(), 1.0, 0.0, 1.0, step, &extras);
            let exact = 1.0 - tau * (1.0 - (-1.0 / tau).exp());
            // x itself is RK4's (Simpson's rule over each step of u_a): off by at most
            // the first step's h/6 where the lag is far shorter than h, and by
            // RK4's O((h/τ)⁴) where it is not.
            let x = traj.x.last().unwrap()[0];
            let within = if tau >= 0.1 { 1e-8 } else { step / 6.0 };
            assert!((x - exact).abs() < within, "τ = {tau}: {x} vs {exact}");
            for (t, u) in traj.t.iter().zip(&traj.u).skip(1) {
                let want = 1.0 - (-t / tau).exp();
                assert!((u[0] - want).abs() < 1e-12, "τ = {tau}, t = {t}: {}", u[0]);
            }
        }
    }

    #[test]
    fn step_impulse_and_signal_disturbances() {
        let plant = Decay::default();
        // Step of 2 on ẋ from t = 0.5: x(2) = 2 (1 − e^{−1.5}).
        let step = Perturbations {
            disturbances: vec![Disturbance {
                state: 0,
                kind: DisturbanceKind::Step {
                    time: 0.5,
                    magnitude: 2.0,
                },
            }],
            ..Perturbations::default()
        };
        let x = run(&plant, 0.0, 0.0, 2.0, 0.125, &step).x.last().unwrap()[0];
        assert!(
            (x - 2.0 * (1.0 - (-1.5f64).exp())).abs() < 1e-4,
            "step: {x}"
        );
        // Impulse: x jumps by 1 at t = 1, then decays: x(2) = e^{−1}.
        let impulse = Perturbations {
            disturbances: vec![Disturbance {
                state: 0,
                kind: DisturbanceKind::Impulse {
                    time: 1.0,
                    magnitude: 1.0,
                },
            }],
            ..Perturbations::default()
        };
        let traj = run(&plant, 0.0, 0.0, 2.0, 0.125, &impulse);
        assert_eq!(traj.x[7][0], 0.0);
        assert_eq!(traj.x[8][0], 1.0);
        assert!((traj.x.last().unwrap()[0] - (-1f64).exp()).abs() < 1e-5);
        // Signal sin t from x(0) = 0: x(t) = (sin t − cos t + e^{−t}) / 2.
        let signal = Perturbations {
            disturbances: vec![Disturbance {
                state: 0,
                kind: DisturbanceKind::Signal(Arc::new(f64::sin)),
            }],
            ..Perturbations::default()
        };
        let x = run(&plant, 0.0, 0.0, 3.0, 0.01, &signal).x.last().unwrap()[0];
        let exact = (3f64.sin() - 3f64.cos() + (-3f64).exp()) / 2.0;
        assert!((x - exact).abs() < 1e-9, "signal: {x} vs {exact}");
        // A disturbance on a state that does not exist is a typed error.
        let bad = Perturbations {
            disturbances: vec![Disturbance {
                state: 3,
                kind: DisturbanceKind::Step {
                    time: 0.0,
                    magnitude: 1.0,
                },
            }],
            ..Perturbations::default()
        };
        let mut rec = Recorder {
            u: 0.0,
            times: Vec::new(),
        };
        let e = simulate_with(
            &plant,
            &mut rec,
            SVector::from([0.0]),
            &Decay::default_cost(),
            &SVector::zeros(),
            &SimConfig::new(1.0, 0.1),
            &bad,
        )
        .map_err(|f| f.error);
        assert!(matches!(e, Err(SimError::InvalidConfig(_))));
    }

    #[test]
    fn the_plant_may_differ_from_the_controllers() {
        // The controller believes b = 1; the plant has b = 0.5. u_T = 1 holds x = 1 only
        // for b = 1, so the perturbed plant settles elsewhere.
        let nominal = Gain::default();
        let perturbed = Gain {
            params: GainParams { b: 0.5 },
        };
        let cost = Gain::default_cost();
        let sim = |plant: &Gain| {
            let mut flop = FlopController::new(nominal, cost).unwrap();
            let u_t = *flop.target_input();
            simulate(
                plant,
                &mut flop,
                SVector::from([0.0]),
                &cost,
                &u_t,
                &SimConfig::new(10.0, 0.01),
            )
            .unwrap()
        };
        let (a, b) = (sim(&nominal), sim(&perturbed));
        let (xa, xb) = (a.x.last().unwrap()[0], b.x.last().unwrap()[0]);
        assert!(
            (xa - 1.0).abs() < 1e-6,
            "nominal settles on the target: {xa}"
        );
        // Perturbed equilibrium: −x + 0.5 (1 + k (1 − x)) = 0 with the law's gain k at
        // the target, k = −R⁻¹ b (Φᵀ + G)⁻¹ q = 10/(1 + 2) = 10/3.
        let k = 10.0 / 3.0;
        let expected = 0.5 * (1.0 + k) / (1.0 + 0.5 * k);
        assert!(
            (xb - expected).abs() < 1e-6,
            "perturbed settles at {xb}, expected {expected}"
        );
    }

    #[test]
    fn sensor_noise_is_seeded_and_reproducible() {
        /// Records what the controller is shown.
        struct Seen(Vec<f64>);
        impl Controller<1, 1> for Seen {
            type Error = FlopError;

            fn control(
                &mut self,
                _t: f64,
                x: &SVector<f64, 1>,
            ) -> Result<SVector<f64, 1>, FlopError> {
                self.0.push(x[0]);
                Ok(SVector::zeros())
            }
        }
        let plant = Integrator1::default();
        let noisy = |seed| {
            let extras = Perturbations {
                noise: Some(SensorNoise {
                    std_dev: SVector::from([0.1]),
                    seed,
                }),
                ..Perturbations::default()
            };
            let mut seen = Seen(Vec::new());
            simulate_with(
                &plant,
                &mut seen,
                SVector::from([0.0]),
                &Integrator1::default_cost(),
                &SVector::zeros(),
                &SimConfig::new(100.0, 0.01),
                &extras,
            )
            .unwrap();
            seen.0
        };
        let (a, b, c) = (noisy(7), noisy(7), noisy(8));
        assert_eq!(a, b, "same seed, same run, bit for bit");
        assert_ne!(a, c);
        let n = a.len() as f64;
        let mean = a.iter().sum::<f64>() / n;
        let std = (a.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!(
            mean.abs() < 0.005 && (std - 0.1).abs() < 0.003,
            "mean {mean}, std {std} over {n} samples"
        );
    }
}

/// A run resumed at `start` from where another ended continues it on the same clock:
/// the controller is asked at the same times, and the samples are those of one run
/// (to rounding: the integrator's time arguments differ by the sum of the steps).
#[test]
fn a_resumed_run_continues_the_first_on_its_clock() {
    let plant = Decay::default();
    let config = SimConfig {
        control_period: 0.1,
        ..SimConfig::new(1.0, 0.01)
    };
    let run = |config: &SimConfig<1>, x0: f64, rec: &mut Recorder| {
        simulate(
            &plant,
            rec,
            SVector::from([x0]),
            &Decay::default_cost(),
            &SVector::zeros(),
            config,
        )
        .unwrap()
    };
    let mut whole = Recorder {
        u: 0.3,
        times: Vec::new(),
    };
    let one = run(&config, 1.0, &mut whole);
    let half = SimConfig {
        horizon: 0.5,
        ..config
    };
    let mut first = Recorder {
        u: 0.3,
        times: Vec::new(),
    };
    let a = run(&half, 1.0, &mut first);
    let resumed = SimConfig { start: 0.5, ..half };
    let mut second = Recorder {
        u: 0.3,
        times: Vec::new(),
    };
    let b = run(&resumed, a.x.last().unwrap()[0], &mut second);
    assert!((b.t[0] - 0.5).abs() < 1e-12 && (b.t.last().unwrap() - 1.0).abs() < 1e-12);
    let asked: Vec<f64> = first.times.iter().chain(&second.times).copied().collect();
    assert_eq!(asked.len(), whole.times.len());
    for (x, y) in asked.iter().zip(&whole.times) {
        assert!((x - y).abs() < 1e-12, "{x} {y}");
    }
    let end = (b.x.last().unwrap()[0] - one.x.last().unwrap()[0]).abs();
    assert!(end < 1e-12, "{end}");
    let refused = SimConfig {
        start: f64::NAN,
        ..config
    };
    assert!(matches!(
        simulate(
            &plant,
            &mut whole,
            SVector::from([1.0]),
            &Decay::default_cost(),
            &SVector::zeros(),
            &refused,
        )
        .map_err(|f| f.error),
        Err(SimError::InvalidConfig(_))
    ));
}
