//! Runtime input tried as a demanding user would (issue 14, item 6): each case once
//! ended in a panic, unbounded memory, a NaN or a misleading error, and now ends in a
//! typed error or a result.

use faer::Mat;
use flop_runtime::controllability::controllability_rank;
use flop_runtime::lqr::{lqr, scalar_lqr_gain};
use flop_runtime::riccati::care;
use flop_runtime::{
    check_cost, plant, simulate, simulate_into, CostSpec, FlopController, FlopError, Perturbations,
    Plant, SMatrix, SVector, Sample, SimConfig, SimError,
};

plant! {
    /// ẋ = −x + u.
    pub Decay {
        state { x }
        input { u }
        dynamics { der(x) = -x + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; }
    }
}

plant! {
    /// ẋ = asin(x) + u: finite at x = 1, its derivative 1/√(1 − x²) is not.
    pub Arcsine {
        state { x }
        input { u }
        dynamics { der(x) = x.asin() + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; }
    }
}

#[test]
fn a_run_too_long_to_record_is_refused_before_anything_is_allocated() {
    let plant = Decay::default();
    let cost = Decay::default_cost();
    let mut flop = FlopController::new(plant, cost).unwrap();
    // 1e9 s at 1 ms: 1e12 samples.
    let e = simulate(
        &plant,
        &mut flop,
        SVector::from([1.0]),
        &cost,
        &SVector::zeros(),
        &SimConfig::new(1e9, 1e-3),
    )
    .unwrap_err();
    assert!(
        matches!(e.error, SimError::TooManySamples { samples, limit } if samples == 1_000_000_000_001 && limit == 10_000_000),
        "{e}"
    );
    assert!(
        e.to_string().contains("simulate_into"),
        "the message says what to do: {e}"
    );
    // A step of 1e-300: more steps than time can count.
    let e = simulate(
        &plant,
        &mut flop,
        SVector::from([1.0]),
        &cost,
        &SVector::zeros(),
        &SimConfig::new(30.0, 1e-300),
    )
    .unwrap_err();
    assert!(
        matches!(e.error, SimError::InvalidConfig(m) if m.contains("2^53")),
        "{e}"
    );
    // Refused before its first sample: nothing was simulated or recorded (a check of
    // what happened, not of how long it took: timings belong in the benches).
    assert!(e.partial.t.is_empty() && e.partial.x.capacity() == 0);
}

#[test]
fn a_long_run_can_be_streamed_on_purpose() {
    let plant = Decay::default();
    let cost = Decay::default_cost();
    let mut flop = FlopController::new(plant, cost).unwrap();
    // Recorded: refused past the limit.
    let config = SimConfig {
        max_samples: 1_000,
        ..SimConfig::new(20.0, 1e-3)
    };
    assert!(matches!(
        simulate(
            &plant,
            &mut flop,
            SVector::from([1.0]),
            &cost,
            &SVector::zeros(),
            &config
        )
        .map_err(|f| f.error),
        Err(SimError::TooManySamples {
            samples: 20_001,
            limit: 1_000
        })
    ));
    // Streamed: every sample seen, none kept, whatever the limit.
    let (mut count, mut last) = (0usize, 0.0);
    let mut stream = |s: &Sample<1, 1>| {
        count += 1;
        last = s.x[0];
    };
    simulate_into(
        &plant,
        &mut flop,
        SVector::from([1.0]),
        &cost,
        &SVector::zeros(),
        &config,
        &Perturbations::default(),
        &mut stream,
    )
    .unwrap();
    assert_eq!(count, 20_001);
    assert!(last.abs() < 1e-6);
}

#[test]
fn a_non_finite_jacobian_is_named_not_called_singular() {
    let mut flop = FlopController::new(Arcsine::default(), Arcsine::default_cost()).unwrap();
    let e = flop.control(&SVector::from([1.0])).unwrap_err();
    assert_eq!(
        e,
        FlopError::NonFiniteModel {
            quantity: "the Jacobian ∂f/∂x",
            row: "x",
            column: "x",
            value: f64::INFINITY,
        }
    );
    assert!(e.to_string().contains("[x, x]"), "{e}");
    // A finite state next to it is fine.
    assert!(flop.control(&SVector::from([0.5])).is_ok());
}

#[test]
fn a_dtau_whose_reciprocal_overflows_is_refused() {
    let cost = CostSpec {
        dtau: 1e-310,
        ..Decay::default_cost()
    };
    assert!(matches!(check_cost(&cost), Err(FlopError::InvalidDtau(v)) if v == 1e-310));
    assert!(FlopController::new(Decay::default(), cost).is_err());
    // The smallest normal Δτ is fine.
    assert!(check_cost(&CostSpec {
        dtau: f64::MIN_POSITIVE,
        ..Decay::default_cost()
    })
    .is_ok());
}

#[test]
fn an_indefinite_q_is_refused_however_large_its_entries() {
    for scale in [1.0, 1e100, 1e154, 1e160, 1e300] {
        let q = SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0) * scale;
        let cost = CostSpec::<2, 1> {
            target: SVector::zeros(),
            q,
            s: SMatrix::zeros(),
            r: SMatrix::identity(),
            dtau: 1.0,
        };
        assert!(
            matches!(
                check_cost(&cost),
                Err(FlopError::NotPositiveSemiDefinite { matrix: "Q", .. })
            ),
            "scale {scale:e}: {:?}",
            check_cost(&cost)
        );
        let definite = CostSpec {
            q: SMatrix::<f64, 2, 2>::new(2.0, 1.0, 1.0, 2.0) * scale,
            ..cost
        };
        assert!(check_cost(&definite).is_ok(), "scale {scale:e}");
    }
}

#[test]
fn input_limits_must_hold_a_finite_input() {
    let mut flop = FlopController::new(Decay::default(), Decay::default_cost()).unwrap();
    let v = |a: f64| SVector::from([a]);
    for (lo, hi) in [
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
        (1.0, -1.0),
        (f64::NAN, 1.0),
    ] {
        assert!(
            matches!(
                flop.set_input_limits(v(lo), v(hi)),
                Err(FlopError::InvalidInputLimits { index: 0, .. })
            ),
            "[{lo}, {hi}]"
        );
    }
    flop.set_input_limits(v(f64::NEG_INFINITY), v(0.5)).unwrap();
    assert_eq!(flop.control(&v(-10.0)).unwrap(), v(0.5));
    flop.clear_input_limits();
    assert!(flop.control(&v(-10.0)).unwrap()[0] > 0.5);
}

#[test]
fn the_scalar_lqr_gain_is_finite_or_an_error() {
    // a² overflows: the gain is still right (≈ 2a/b).
    let k = scalar_lqr_gain(1e200, 1.0, 1.0, 1.0).unwrap();
    assert!((k / 2e200 - 1.0).abs() < 1e-12, "{k}");
    // A stable plant with no state weight needs no feedback.
    assert_eq!(scalar_lqr_gain(-1.0, 1.0, 0.0, 1.0).unwrap(), 0.0);
    // A gain past f64: an error, not inf.
    assert!(matches!(
        scalar_lqr_gain(1e300, 1e-300, 1.0, 1.0),
        Err(FlopError::NotStabilisable { .. })
    ));
    // Cancellation for a ≪ 0: the closed form's two spellings agree.
    let (a, b, q, r) = (-1e8, 1.0, 1.0, 1.0);
    let k = scalar_lqr_gain(a, b, q, r).unwrap();
    let p = k * r / b;
    assert!(
        (2.0 * a * p - p * p * b * b / r + q).abs() < 1e-12,
        "Riccati residual at k = {k:e}"
    );
}

#[test]
fn controllability_and_riccati_check_their_input() {
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0);
    let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    assert!(matches!(
        controllability_rank(&a, &b, f64::NAN),
        Err(FlopError::NonFiniteSetting { .. })
    ));
    assert!(matches!(
        controllability_rank(&a, &b, -1.0),
        Err(FlopError::SettingOutOfRange { value, .. }) if value == -1.0
    ));
    assert_eq!(controllability_rank(&a, &b, 1e-10).unwrap(), 2);
    assert_eq!(
        controllability_rank(
            &SMatrix::<f64, 0, 0>::zeros(),
            &SMatrix::<f64, 0, 1>::zeros(),
            1e-10
        )
        .unwrap(),
        0
    );
    // Mismatched shapes on the faer interface: typed, not a panic.
    let e = care(
        &Mat::identity(2, 2),
        &Mat::zeros(3, 1),
        &Mat::identity(2, 2),
        &Mat::identity(1, 1),
    )
    .unwrap_err();
    assert!(matches!(e, FlopError::InvalidShape { .. }), "{e}");
    let e = care(
        &Mat::identity(2, 2),
        &Mat::zeros(2, 1),
        &Mat::identity(3, 3),
        &Mat::identity(1, 1),
    )
    .unwrap_err();
    assert!(matches!(e, FlopError::InvalidShape { .. }), "{e}");
    // No state: P and K are empty.
    let empty = care(
        &Mat::zeros(0, 0),
        &Mat::zeros(0, 1),
        &Mat::zeros(0, 0),
        &Mat::identity(1, 1),
    )
    .unwrap();
    assert_eq!(
        (empty.p.nrows(), empty.k.nrows(), empty.k.ncols()),
        (0, 1, 0)
    );
    // On nalgebra's types, at a documented module: the double integrator's K = [1, √3].
    let design = lqr(&a, &b, &SMatrix::identity(), &SMatrix::identity()).unwrap();
    assert!((design.k - SMatrix::<f64, 1, 2>::new(1.0, 3f64.sqrt())).amax() < 1e-12);
}

#[test]
fn a_nan_state_is_named() {
    let mut flop = FlopController::new(Decay::default(), Decay::default_cost()).unwrap();
    assert!(matches!(
        flop.control(&SVector::from([f64::NAN])),
        Err(FlopError::NonFiniteState { index: 0, .. })
    ));
}

#[test]
fn a_recorder_that_has_seen_enough_ends_the_run_at_once() {
    // ẋ = −x + u from 1, streamed to a recorder that is done once x falls below 0.5;
    // the horizon is 1e6 s, so a run that went on would take minutes.
    struct UntilHalf {
        samples: usize,
        last: f64,
        at: f64,
    }
    impl flop_runtime::Recorder<1, 1> for UntilHalf {
        fn record(&mut self, sample: &Sample<'_, 1, 1>) {
            self.samples += 1;
            self.last = sample.x[0];
            self.at = sample.t;
        }
        fn finished(&self) -> bool {
            self.last < 0.5
        }
    }
    let plant = Decay::default();
    let cost = Decay::default_cost();
    let mut flop = FlopController::new(plant, cost).unwrap();
    let config = SimConfig::new(1.0e6, 1e-3);
    let mut until = UntilHalf {
        samples: 0,
        last: 1.0,
        at: 0.0,
    };
    simulate_into(
        &plant,
        &mut flop,
        SVector::from([1.0]),
        &cost,
        &SVector::zeros(),
        &config,
        &Perturbations::default(),
        &mut until,
    )
    .unwrap();
    // It stopped at the first sample below 0.5, and no later.
    assert!(until.last < 0.5 && until.last > 0.49, "{}", until.last);
    assert_eq!(until.samples, (until.at / 1e-3).round() as usize + 1);
    assert!(until.at < 1.0, "stopped at {} s", until.at);
}

plant! {
    /// ẋ = −x + u with a weight at the top of f64's range, written in the DSL.
    pub Heaviest {
        state { x }
        input { u }
        dynamics { der(x) = -x + u; }
        cost { Q = diag(1e308); R = diag(1.0); dtau = 0.5; }
    }
}

/// Ends, as every entry point below does: each once searched for the power of two
/// above a weight of 2^1023 or more, doubled to infinity and halved it for ever
/// (issue 37, item 1). What each returns is a result or a typed error.
#[test]
fn weights_up_to_the_largest_f64_end_in_a_result_or_a_typed_error() {
    use flop_runtime::estimator::{Ekf, LinearMeasurement};
    use flop_runtime::{Nmpc, NmpcSettings, Phase, Schedule};
    for huge in [1e308, f64::MAX] {
        let cost = CostSpec::<1, 1> {
            q: SMatrix::from([[huge]]),
            ..Decay::default_cost()
        };
        assert!(check_cost(&cost).is_ok(), "{huge:e}");
        let mut flop = FlopController::new(Decay::default(), cost).expect("a definite Q");
        let s_huge = CostSpec {
            s: SMatrix::from([[huge]]),
            ..cost
        };
        // Whatever set_cost says of a Q and an S that large, it says it.
        let _ = flop.set_cost(s_huge);
        let _ = Schedule::new(Decay::default(), [Phase::new("only", s_huge)]);
        let _ = Nmpc::new(Decay::default(), cost, NmpcSettings::new(10, 0.1, &cost));
        let big = SMatrix::<f64, 1, 1>::from([[huge]]);
        let mut ekf = Ekf::new(Decay::default(), SVector::zeros(), big, big).expect("finite");
        ekf.reset(SVector::zeros(), big).expect("finite");
        LinearMeasurement::<1, 1>::new(SMatrix::identity(), SMatrix::zeros(), big)
            .expect("a definite noise");
    }
    let cost = Heaviest::default_cost();
    assert_eq!(cost.q[(0, 0)], 1e308);
    assert!(FlopController::new(Heaviest::default(), cost).is_ok());
}
