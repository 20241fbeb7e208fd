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
