//! What a closed loop records by itself (issue 36, item 5): the controller's estimate
//! and its standard deviations, the phase, the penalty terms, and what the limits cut,
//! without a logging wrapper that could forget a column.

use flop_runtime::sensors::{Estimated, Sensor};
use flop_runtime::sim::{simulate_into, Perturbations, Sample};
use flop_runtime::{
    plant, simulate, Controller, Ekf, FlopController, Plant, Rates, SMatrix, SVector, SimConfig,
    StateMeasurement,
};

plant! {
    /// A damped mass.
    Mass {
        state { x, v }
        input { u }
        dynamics { der(x) = v; der(v) = u - 0.5 * v; }
        cost { target { x: 1.0, v: 0.0 } Q = diag(4.0, 1.0); R = diag(1.0); dtau = 0.5; }
    }
}

fn estimated() -> impl Controller<2, 1> {
    let plant = Mass::default();
    let flop = FlopController::new(plant, Mass::default_cost()).unwrap();
    let reading = StateMeasurement::<2, 1>::new::<Mass, 1>([0], [1e-3]).unwrap();
    let mut sensor = Sensor::new(reading, 100.0, 5).unwrap();
    let p0 = SMatrix::from_diagonal(&SVector::from([1e-2, 1.0]));
    let ekf = Ekf::new(plant, SVector::zeros(), p0, SMatrix::identity() * 1e-4).unwrap();
    Estimated::new(
        flop,
        ekf,
        move |t, x: &SVector<f64, 2>, rates: &Rates<2>, ekf: &mut Ekf<Mass, 2, 1>| {
            if let Some(r) = sensor.poll(t, x, rates) {
                ekf.update(sensor.model(), &r.value)?;
            }
            Ok(())
        },
    )
}

#[test]
fn an_estimated_loop_records_its_estimate_and_a_plain_one_does_not() {
    let plant = Mass::default();
    let cost = Mass::default_cost();
    let mut config = SimConfig::new(3.0, 1e-3);
    config.control_period = 0.01;
    let mut controller = estimated();
    let traj = simulate(
        &plant,
        &mut controller,
        SVector::zeros(),
        &cost,
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    assert!(traj.estimated());
    let last = traj.estimate.last().unwrap();
    assert_eq!(
        Some(*last),
        controller.estimate(),
        "the last sample holds the last estimate"
    );
    // The velocity is not measured: after the first reading of x, which P₀ leaves
    // uncorrelated with v, its standard deviation is still P₀'s 1; it falls, and stays
    // above the position's.
    assert_eq!(traj.estimate[0].std_dev[1], 1.0);
    assert!(last.std_dev[1] < 0.5 && last.std_dev[1] > last.std_dev[0]);
    assert!((last.mean - traj.x.last().unwrap()).amax() < 0.05);
    let mut csv = Vec::new();
    traj.write_csv(&mut csv, &Mass::STATE_NAMES, &Mass::INPUT_NAMES)
        .unwrap();
    let header = String::from_utf8(csv)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(header, "t,x,v,u,J,phase,x_est,v_est,x_sd,v_sd");

    // Given the state, and never limited: the columns are the plain ones.
    let mut flop = FlopController::new(plant, cost).unwrap();
    let traj = simulate(
        &plant,
        &mut flop,
        SVector::zeros(),
        &cost,
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    assert!(!traj.estimated() && !traj.limited() && traj.estimate.is_empty());
    let mut csv = Vec::new();
    traj.write_csv(&mut csv, &Mass::STATE_NAMES, &Mass::INPUT_NAMES)
        .unwrap();
    assert!(String::from_utf8(csv)
        .unwrap()
        .starts_with("t,x,v,u,J,phase\n"));
}

#[test]
fn a_recorder_logs_what_a_wrapper_would_have_had_to_forward() {
    // The simulator's own limits cut the input: `asked` keeps what the law wanted.
    let plant = Mass::default();
    let cost = Mass::default_cost();
    let mut config = SimConfig::new(1.0, 1e-3);
    config.control_period = 0.01;
    config.u_min = SVector::from([-0.5]);
    config.u_max = SVector::from([0.5]);
    let mut controller = estimated();
    let mut log: Vec<(f64, f64, f64, f64)> = Vec::new();
    let mut recorder = |s: &Sample<'_, 2, 1>| {
        let e = s.estimate.expect("the estimate reaches the recorder");
        log.push((s.t, e.mean[0], s.asked[0], s.command[0]));
    };
    simulate_into(
        &plant,
        &mut controller,
        SVector::zeros(),
        &cost,
        &SVector::zeros(),
        &config,
        &Perturbations::default(),
        &mut recorder,
    )
    .unwrap();
    assert_eq!(log.len(), 1001);
    let (_, _, asked, command) = log[0];
    assert!(asked > 0.5 && command == 0.5, "{asked} {command}");
}

/// The simulator times each of the controller's steps: one time per control period,
/// on the samples where the controller was called and no others, kept out of the CSV.
#[test]
fn each_controller_step_is_timed_and_summarised() {
    let plant = Mass::default();
    let mut flop = FlopController::new(plant, Mass::default_cost()).unwrap();
    let config = SimConfig {
        control_period: 0.01,
        ..SimConfig::new(2.0, 0.001)
    };
    let traj = simulate(
        &plant,
        &mut flop,
        SVector::zeros(),
        &Mass::default_cost(),
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    assert_eq!(traj.step_times.len(), 200);
    assert!(traj.step_times.iter().all(|&t| t >= 0.0 && t.is_finite()));
    let summary = traj.step_time_summary().unwrap();
    assert_eq!(summary.steps, 200);
    assert!(summary.median <= summary.p99 && summary.p99 <= summary.max);
    assert!(summary.max > 0.0);
    let text = summary.to_string();
    assert!(
        text.starts_with("median ") && text.ends_with(" over 200 steps"),
        "{text}"
    );
    let mut csv = Vec::new();
    traj.write_csv(&mut csv, &Mass::STATE_NAMES, &Mass::INPUT_NAMES)
        .unwrap();
    let csv = String::from_utf8(csv).unwrap();
    assert_eq!(csv.lines().next(), Some("t,x,v,u,J,phase"));
    // A recorder sees a step time on the samples of a control period only.
    let mut timed = Vec::new();
    let mut recorder = |s: &Sample<'_, 2, 1>| timed.push(s.step_time.is_some());
    simulate_into(
        &plant,
        &mut flop,
        SVector::zeros(),
        &Mass::default_cost(),
        &SVector::zeros(),
        &config,
        &Perturbations::default(),
        &mut recorder,
    )
    .unwrap();
    let expected: Vec<bool> = (0..timed.len()).map(|k| k % 10 == 0 && k < 2000).collect();
    assert_eq!(timed, expected);
    // Quantiles by nearest rank, of the finite times only.
    let made = flop_runtime::Trajectory::<2, 1> {
        step_times: vec![3.0, 1.0, f64::NAN, 2.0],
        ..Default::default()
    };
    let s = made.step_time_summary().unwrap();
    assert_eq!((s.steps, s.median, s.p99, s.max), (3, 2.0, 3.0, 3.0));
    assert!(flop_runtime::Trajectory::<2, 1>::default()
        .step_time_summary()
        .is_none());
}
