//! The typed errors and public functions no other test reached (issue 37, item 12):
//! each error is produced the way a user would meet it, and each leaves what it
//! refused as it was. The list of every public error variant and the test that
//! produces it is in the closing note.

use flop_runtime::estimator::Rates;
use flop_runtime::sensors::{Estimated, EstimatedError};
use flop_runtime::{
    plant, Controller, Ekf, EstimatorError, FlopController, FlopError, LinearMeasurement, Plant,
    SMatrix, SVector,
};

plant! {
    /// A rate that the input drives through 1/x: at x = 0 the input matrix is infinite.
    pub Inverse {
        state { x }
        input { u }
        dynamics { der(x) = u / x; }
        cost { target { x: 0.0 } Q = diag(1.0); R = diag(1.0); dtau = 0.5; }
    }
}

plant! {
    /// A cart: a position and a velocity under a force.
    pub Rail {
        state { p, v }
        input { f }
        dynamics { der(p) = v; der(v) = f; }
        cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.5; }
    }
}

#[test]
fn a_target_where_the_model_is_not_finite_is_non_finite_target() {
    let e = FlopController::new(Inverse::default(), Inverse::default_cost()).unwrap_err();
    assert_eq!(e, FlopError::NonFiniteTarget);
    let mut away = Inverse::default_cost();
    away.target = SVector::from([2.0]);
    let mut flop = FlopController::new(Inverse::default(), away).unwrap();
    assert_eq!(
        flop.set_target(SVector::zeros()),
        Err(FlopError::NonFiniteTarget)
    );
    assert_eq!(
        flop.cost().target,
        SVector::from([2.0]),
        "the old target is kept"
    );
}

#[test]
fn a_moving_reference_reports_its_rate_and_what_no_input_gives() {
    let mut flop = FlopController::new(Rail::default(), Rail::default_cost()).unwrap();
    assert_eq!(*flop.target_rate(), SVector::<f64, 2>::zeros());
    assert_eq!(flop.reference_residual(), 0.0);
    // Moving at 2 m/s while accelerating at 1 m/s²: the force gives the acceleration.
    let residual = flop
        .set_reference(SVector::from([1.0, 2.0]), SVector::from([2.0, 1.0]))
        .unwrap();
    assert_eq!(*flop.target_rate(), SVector::from([2.0, 1.0]));
    assert_eq!(residual, flop.reference_residual());
    assert!(residual < 1e-12, "{residual}");
    // A position rate other than the velocity: no force gives it, by 3 m/s.
    let residual = flop
        .set_reference(SVector::from([1.0, 2.0]), SVector::from([5.0, 0.0]))
        .unwrap();
    assert!((residual - 3.0).abs() < 1e-12, "{residual}");
}

fn filter() -> Ekf<Rail, 2, 1> {
    Ekf::new(
        Rail::default(),
        SVector::zeros(),
        SMatrix::identity() * 1e-2,
        SMatrix::identity() * 1e-3,
    )
    .unwrap()
}

#[test]
fn readings_the_filter_cannot_weigh_are_typed_errors_and_change_nothing() {
    // Two readings of the same state with a covariance of 2^996: S = H P Hᵀ + R is
    // exactly singular in f64 (2^996 + 1e-300 = 2^996, and the Cholesky pivot
    // 2^996 − (2^498)² is 0).
    let twice = LinearMeasurement::new(
        SMatrix::<f64, 2, 2>::new(1.0, 0.0, 1.0, 0.0),
        SMatrix::zeros(),
        SMatrix::identity() * 1e-300,
    )
    .unwrap();
    let mut ekf = filter();
    ekf.reset(SVector::zeros(), SMatrix::identity() * 2f64.powi(996))
        .unwrap();
    let before = (*ekf.estimate(), *ekf.covariance());
    assert_eq!(
        ekf.update(&twice, &SVector::from([1.0, 1.0])),
        Err(EstimatorError::InnovationNotPositiveDefinite)
    );
    assert_eq!((*ekf.estimate(), *ekf.covariance()), before);
    // A reading of 1e300 against an estimate of 0 (issue 37, item 8): its normalised
    // innovation overflows; it returned Ok with NIS = ∞ and an estimate of 1e299.
    let position = LinearMeasurement::new(
        SMatrix::<f64, 1, 2>::new(1.0, 0.0),
        SMatrix::zeros(),
        SMatrix::identity() * 1e-4,
    )
    .unwrap();
    let mut ekf = filter();
    let before = (*ekf.estimate(), *ekf.covariance());
    let e = ekf.update(&position, &SVector::from([1e300])).unwrap_err();
    assert_eq!(
        e,
        EstimatorError::InnovationOverflow {
            index: 0,
            residual: 1e300
        }
    );
    assert!(e.to_string().contains("units"), "{e}");
    assert_eq!((*ekf.estimate(), *ekf.covariance()), before);
    // A large but weighable reading is fused.
    assert!(ekf.update(&position, &SVector::from([1e3])).is_ok());
}

#[test]
fn reset_and_input_and_a_bad_process_noise() {
    let mut ekf = filter();
    assert_eq!(*ekf.input(), SVector::<f64, 1>::zeros());
    ekf.predict(&SVector::from([0.5]), 0.1).unwrap();
    assert_eq!(
        *ekf.input(),
        SVector::from([0.5]),
        "the input of the last prediction"
    );
    ekf.reset(SVector::from([1.0, -1.0]), SMatrix::identity())
        .unwrap();
    assert_eq!(*ekf.estimate(), SVector::from([1.0, -1.0]));
    assert_eq!(*ekf.covariance(), SMatrix::<f64, 2, 2>::identity());
    // A reset to a non-finite estimate or an indefinite covariance is refused, and
    // changes nothing.
    let before = (*ekf.estimate(), *ekf.covariance());
    assert!(matches!(
        ekf.reset(SVector::from([f64::NAN, 0.0]), SMatrix::identity()),
        Err(EstimatorError::BadCovariance {
            matrix: "the estimate",
            ..
        })
    ));
    assert!(matches!(
        ekf.reset(
            SVector::zeros(),
            SMatrix::from_diagonal(&SVector::from([1.0, -1.0]))
        ),
        Err(EstimatorError::BadCovariance {
            reason: FlopError::NotPositiveSemiDefinite { .. },
            ..
        })
    ));
    assert_eq!((*ekf.estimate(), *ekf.covariance()), before);
    // A process noise that is not positive semi-definite names itself.
    let e = Ekf::new(
        Rail::default(),
        SVector::zeros(),
        SMatrix::identity(),
        SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            EstimatorError::BadCovariance {
                matrix: "the process noise Q_c",
                reason: FlopError::NotPositiveSemiDefinite { .. }
            }
        ),
        "{e}"
    );
}

/// A controller that always fails, as an inner law whose solve breaks would.
struct Failing;

impl Controller<2, 1> for Failing {
    type Error = FlopError;
    fn control(&mut self, _t: f64, _x: &SVector<f64, 2>) -> Result<SVector<f64, 1>, FlopError> {
        Err(FlopError::NonFiniteOutput)
    }
}

#[test]
fn an_estimated_controller_says_whether_the_filter_or_the_law_failed() {
    let x = SVector::from([0.3, 0.0]);
    // A reading of NaN: the filter's error, wrapped.
    let position = LinearMeasurement::new(
        SMatrix::<f64, 1, 2>::new(1.0, 0.0),
        SMatrix::zeros(),
        SMatrix::identity() * 1e-4,
    )
    .unwrap();
    let flop = FlopController::new(Rail::default(), Rail::default_cost()).unwrap();
    let mut blind = Estimated::new(
        flop,
        filter(),
        move |_, _: &SVector<f64, 2>, _: &Rates<2>, ekf: &mut Ekf<Rail, 2, 1>| {
            ekf.update(&position, &SVector::from([f64::NAN]))
                .map(|_| ())
        },
    );
    let e = blind.control(0.0, &x).unwrap_err();
    assert!(
        matches!(
            e,
            EstimatedError::Estimator(EstimatorError::NonFiniteReading(0))
        ),
        "{e}"
    );
    // The law's error, wrapped.
    let mut broken = Estimated::new(
        Failing,
        filter(),
        |_, _: &SVector<f64, 2>, _: &Rates<2>, _: &mut Ekf<Rail, 2, 1>| Ok(()),
    );
    let e = broken.control(0.0, &x).unwrap_err();
    assert!(
        matches!(e, EstimatedError::Controller(FlopError::NonFiniteOutput)),
        "{e}"
    );
}

/// Two unstable modes 1e-4 apart driven by one input: controllable, but so nearly not
/// that the Riccati solution's residual stays near 5e-8 after the refinement, and the
/// solution is refused rather than returned inaccurate. (Should a better solver reach
/// 1e-9 here, this pair is to be replaced by a worse-conditioned one, not dropped.)
#[test]
fn a_riccati_solution_that_stays_inaccurate_is_refused_with_its_residual() {
    let a = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, 1.0 + 1e-4);
    let b = SMatrix::<f64, 2, 1>::new(1.0, 1.0);
    let (q, r) = (SMatrix::identity(), SMatrix::identity());
    match flop_runtime::lqr::lqr(&a, &b, &q, &r) {
        Err(FlopError::RiccatiInaccurate { relative_residual }) => {
            assert!(
                relative_residual > 1e-9 && relative_residual < 1e-3,
                "{relative_residual:e}"
            );
        }
        other => panic!("expected RiccatiInaccurate, got {other:?}"),
    }
    // 1e-2 apart the same pair is solved to the bound.
    let a = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, 1.01);
    let solved = flop_runtime::lqr::lqr(&a, &b, &q, &r).unwrap();
    assert!(
        solved.relative_residual <= 1e-9,
        "{}",
        solved.relative_residual
    );
}

plant! {
    /// An unstable rate with a heavy weight: at a state of 1e300 the costate overflows.
    pub Heavy {
        state { x }
        input { u }
        dynamics { der(x) = x + u; }
        cost { Q = diag(1e10); R = diag(1.0); dtau = 0.5; }
    }
}

#[test]
fn a_law_whose_input_overflows_is_non_finite_output() {
    let mut flop = FlopController::new(Heavy::default(), Heavy::default_cost()).unwrap();
    let before = *flop.last_input();
    assert_eq!(
        flop.control(&SVector::from([1e300])),
        Err(FlopError::NonFiniteOutput)
    );
    assert_eq!(
        *flop.last_input(),
        before,
        "the overflowed input is not kept"
    );
    assert!(flop.control(&SVector::from([1.0])).is_ok());
}
