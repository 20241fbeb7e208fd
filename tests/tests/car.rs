//! The car of thesis chapter 3: the closed normal loads of eq 106, the model at
//! standstill, cruise control inside its torque limits (§3.3), the 70 m corner, FLOP
//! against LQR at 40 m and 140 m (§3.5) and the two steering strategies (§3.4). The
//! figures asserted are those `cargo run --release -p models --bin car` prints, with
//! loose margins.

use flop_runtime::{simulate, Controller, FlopError, Plant, SVector, SimConfig};
use models::car::bike::Bike;
use models::car::cornering::{self, Strategy};
use models::car::cruise::{self, Limits};
use models::car::MagicFormula;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A random moving state of the bike and torques.
fn moving_state(rng: &mut StdRng) -> (SVector<f64, 9>, f64, f64) {
    let u = rng.gen_range(3.0..35.0);
    let r_w = Bike::default().params.r_w;
    let x = SVector::from([
        0.0,
        0.0,
        rng.gen_range(-3.0..3.0),
        u,
        rng.gen_range(-2.0..2.0),
        rng.gen_range(-0.5..0.5),
        u * (1.0 + rng.gen_range(-0.2..0.2)) / r_w,
        u * (1.0 + rng.gen_range(-0.2..0.2)) / r_w,
        rng.gen_range(-0.4..0.4),
    ]);
    (
        x,
        rng.gen_range(-1500.0..300.0),
        rng.gen_range(-1500.0..300.0),
    )
}

#[test]
fn normal_loads_close_the_pitch_balance_of_eq_106() {
    // L F_Nf = m g l_r − h (m a_x + F_aero) − I_w (ω̇_r + ω̇_f), with m a_x = m (u̇ − v ω)
    // from the plant's own rates: the closed form solves the loop it was derived from.
    let plant = Bike::default();
    let p = &plant.params;
    let mut rng = StdRng::seed_from_u64(1);
    for _ in 0..500 {
        let (x, c_r, c_f) = moving_state(&mut rng);
        let rates = plant.dynamics(&x, &SVector::from([x[8], c_r, c_f]));
        let forces = plant.tyre_forces(&x, c_r, c_f);
        let f_aero = 0.5 * p.rho * p.area * p.cd * x[3] * x[3].abs();
        let a_x = rates[3] - x[4] * x[5];
        let right =
            p.m * p.g * p.l_r - p.h_g * (p.m * a_x + f_aero) - p.i_w * (rates[6] + rates[7]);
        let left = p.wheelbase * forces.normal_front;
        assert!(
            (left - right).abs() < 1e-9 * p.m * p.g,
            "pitch balance off by {:e} N m at {x:?}",
            left - right
        );
        assert!((forces.normal_front + forces.normal_rear - p.m * p.g).abs() < 1e-9);
    }
}

#[test]
fn tyre_forces_reproduce_the_plants_rates() {
    // The plain-Rust forces the plots use against the generated rates (eq 100).
    let plant = Bike::default();
    let p = &plant.params;
    let mut rng = StdRng::seed_from_u64(2);
    for _ in 0..500 {
        let (x, c_r, c_f) = moving_state(&mut rng);
        let rates = plant.dynamics(&x, &SVector::from([x[8], c_r, c_f]));
        let f = plant.tyre_forces(&x, c_r, c_f);
        let (sn, cs) = x[8].sin_cos();
        let side = f.long_front * sn + f.lat_front * cs;
        let sway = (side + f.lat_rear) / p.m - x[3] * x[5];
        let yaw = (side * p.l_f - f.lat_rear * p.l_r) / p.i_z;
        assert!(
            (sway - rates[4]).abs() < 1e-9 * (1.0 + sway.abs()),
            "v̇ at {x:?}"
        );
        assert!(
            (yaw - rates[5]).abs() < 1e-9 * (1.0 + yaw.abs()),
            "ω̇ at {x:?}"
        );
    }
}

#[test]
fn the_bike_is_finite_at_standstill_reversing_and_launching() {
    let plant = Bike::default();
    let still = SVector::<f64, 9>::zeros();
    let reversing = SVector::from([0.0, 0.0, 0.3, -3.0, 0.2, -0.1, -10.0, -11.0, 0.2]);
    for x in [still, reversing] {
        let u = SVector::from([0.1, 200.0, -200.0]);
        assert!(
            plant.dynamics(&x, &u).iter().all(|v| v.is_finite()),
            "f at {x:?}"
        );
        let eval = plant.fused(&x);
        assert!(
            eval.phi_jacobian
                .iter()
                .chain(eval.input_matrix.iter())
                .all(|v| v.is_finite()),
            "Φ, h at {x:?}"
        );
        assert!(
            eval.penalty_gradient.iter().all(|v| v.is_finite()),
            "γ at {x:?}"
        );
    }
    // A launch from rest, open loop: 150 N m on each axle and a little steering, 5 s.
    struct Hold(SVector<f64, 3>);
    impl Controller<9, 3> for Hold {
        type Error = FlopError;

        fn control(&mut self, _t: f64, _x: &SVector<f64, 9>) -> Result<SVector<f64, 3>, FlopError> {
            Ok(self.0)
        }
    }
    let config = SimConfig::new(5.0, cornering::STEP);
    let cost = Bike::default_cost();
    let traj = simulate(
        &plant,
        &mut Hold(SVector::from([0.05, 150.0, 150.0])),
        still,
        &cost,
        &SVector::zeros(),
        &config,
    )
    .expect("the launch stays finite");
    let end = traj.x.last().unwrap();
    assert!(
        end[3] > 3.0 && end[5] > 0.0,
        "it moves off and turns left: {end:?}"
    );
}

#[test]
fn magic_formula_inverse_and_peak() {
    let tyre = MagicFormula {
        b: 10.0,
        c: 1.9,
        d: 1.0,
        e: 0.97,
    };
    let peak = tyre.peak_slip();
    let h = 1e-6;
    assert!(tyre.at(peak) > tyre.at(peak - 1e-3) && tyre.at(peak) > tyre.at(peak + 1e-3));
    assert!(((tyre.at(peak + h) - tyre.at(peak - h)) / (2.0 * h)).abs() < 1e-5);
    for s in [1e-4, 0.01, 0.05, 0.1] {
        let back = tyre.slip_for(tyre.at(s)).expect("below the peak");
        assert!((back - s).abs() < 1e-12, "slip {s} → {back}");
    }
    assert_eq!(tyre.slip_for(1.5), None);
}

#[test]
fn cruise_equilibria_hold_their_speed() {
    let plant = cruise::plant(Limits::Penalty);
    for speed in [cruise::LOW_SPEED, cruise::HIGH_SPEED] {
        let cost = cruise::cruise_cost(&plant, speed).expect("an equilibrium");
        let flop = flop_runtime::FlopController::new(plant, cost).expect("the target holds");
        let rates = plant.dynamics(&cost.target, flop.target_input());
        assert!(rates.amax() < 1e-9, "{speed} m/s: rates {rates:?}");
        assert!(flop
            .target_input()
            .iter()
            .all(|&c| c > 0.0 && c < plant.params.c_drive));
    }
}

#[test]
fn cruise_with_the_penalty_stays_inside_the_limits_and_reaches_both_speeds() {
    let plant = cruise::plant(Limits::Penalty);
    let traj = cruise::run(Limits::Penalty).expect("the run completes");
    let f = cruise::figures(&plant, &traj);
    let p = &plant.params;
    // Measured: 175.3 N m and −544.0 N m against 200 and −600.
    assert!(f.max_torque < p.c_drive, "{f:?}");
    assert!(f.min_torque > p.c_brake, "{f:?}");
    // Measured: 29.5 m/s after 23.8 s, 10.5 m/s 10.8 s after the switch, 10.000 at 70 s.
    assert!(f.up_time.is_some_and(|t| t < 30.0), "{f:?}");
    assert!(f.down_time.is_some_and(|t| t < 15.0), "{f:?}");
    assert!((f.final_speed - cruise::LOW_SPEED).abs() < 0.05, "{f:?}");
}

#[test]
fn cruise_without_the_penalty_the_same_tuning_crosses_both_limits() {
    let plant = cruise::plant(Limits::Ignored);
    let traj = cruise::run(Limits::Ignored).expect("the run completes");
    let f = cruise::figures(&plant, &traj);
    let p = &cruise::plant(Limits::Penalty).params;
    // Measured: 1106.8 N m and −987.6 N m.
    assert!(f.max_torque > 3.0 * p.c_drive, "{f:?}");
    assert!(f.min_torque < 1.3 * p.c_brake, "{f:?}");
}

#[test]
fn steady_turns_are_equilibria_of_the_body_rates() {
    let plant = cornering::plant_for(70.0);
    for speed in [10.0, 20.0, 23.0] {
        let (x, u) = cornering::steady_turn(&plant, 70.0, speed).expect("a steady turn");
        let rates = plant.dynamics(&x, &u);
        assert!(rates.rows(3, 6).amax() < 1e-8, "{speed} m/s: {rates:?}");
        assert!((cornering::speed(&x) - speed).abs() < 1e-9);
        assert!((cornering::turning_radius(&x) - 70.0).abs() < 1e-6);
    }
}

#[test]
fn the_70_m_corner_is_held_within_3_percent_near_the_grip_limit() {
    let plant = cornering::plant_for(70.0);
    let traj = cornering::corner(70.0).expect("the run completes");
    let s = cornering::settled(&traj, plant.params.g);
    // Measured: radius 72.07 m, spread 1e-5, 22.42 m/s; grip speed 24.86 m/s, highest
    // steady turn within the actuator limits 23.67 m/s.
    assert!((s.radius / 70.0 - 1.0).abs() < 0.03, "{s:?}");
    assert!(s.radius_spread < 1e-3, "{s:?}");
    let limit = cornering::steady_speed_limit(&plant, 70.0);
    assert!(
        s.speed > 0.9 * limit && s.speed < limit,
        "{s:?} against {limit}"
    );
    assert!(limit < cornering::grip_speed(&plant, 70.0));
}

#[test]
fn flop_against_lqr_at_40_m_and_140_m() {
    // Measured (best LQR operating point found by `car`'s sweep in 0.5 m/s steps):
    // 140 m: FLOP 31.56 m/s, LQR holds 27.0 m/s and not 27.5; 40 m: FLOP 16.49 m/s,
    // LQR holds 17.5 m/s. FLOP is faster on the wide corner and slower on the tight one.
    let g = Bike::default().params.g;
    let lqr_holds = |radius: f64, speed: f64| {
        cornering::run_lqr(radius, speed)
            .ok()
            .is_some_and(|t| cornering::holds(&cornering::settled(&t, g), radius, Some(speed)))
    };
    let flop = |radius: f64| {
        let s = cornering::settled(&cornering::corner(radius).expect("FLOP runs"), g);
        assert!(
            cornering::holds(&s, radius, None),
            "FLOP on {radius} m: {s:?}"
        );
        s.speed
    };
    assert!(lqr_holds(140.0, 27.0) && !lqr_holds(140.0, 28.0));
    assert!(flop(140.0) > 30.0);
    assert!(lqr_holds(40.0, 17.5));
    let at_40 = flop(40.0);
    assert!(at_40 > 15.5 && at_40 < 17.5, "FLOP at 40 m: {at_40}");
    // The sweep that finds the best LQR stops at the steady limit (17.97 m/s) there.
    let (best, settled) = cornering::best_lqr(40.0).expect("LQR holds the turn at 15 m/s");
    assert_eq!(best, 17.5);
    assert!((settled.radius - 40.0).abs() < 0.01, "{settled:?}");
}

#[test]
fn the_track_potential_alone_loses_the_ring_and_helps_the_radius_strategy() {
    let plant = Bike::default();
    let (centre, radius) = ((plant.params.x_c, plant.params.y_c), plant.params.rho_ref);
    let ring = |strategy| {
        cornering::ring_error(
            &cornering::run_strategy(strategy).expect("runs"),
            centre,
            radius,
        )
        .0
    };
    // Measured: 8.32 m (radius), 911 m (track alone), 6.41 m (both).
    let radius_only = ring(Strategy::TurningRadius);
    let both = ring(Strategy::TrackAndRadius);
    assert!(
        both < radius_only && radius_only < 10.0,
        "{both} vs {radius_only}"
    );
    assert!(ring(Strategy::Track) > 100.0);
}

/// The late GNSS reading's model, z = p − L ṗ, against the position the receiver really
/// reports, p(t − L), read off a cornering run (issue 37, item 13: the compensation was
/// checked only through the filter's figures). Its error is the second-order remainder
/// ½ L² |p̈|, which the model adds to its noise at 0.8 g (0.039 m; measured 0.034 m);
/// uncompensated, the lag alone is up to 2.3 m here.
#[test]
fn the_late_gnss_model_is_the_position_the_receiver_reports() {
    use flop_runtime::estimator::{Measurement, Rates};
    use models::car::sensing::{CarSensors, GNSS_LATENCY};
    let plant = cornering::plant_for(70.0);
    let x0 = cornering::straight(&plant, cornering::START_SPEED).unwrap();
    let truth = cornering::run_flop(plant, Bike::default_cost(), x0, 6.0).unwrap();
    let model = *CarSensors::new(1).unwrap().gnss_model();
    let step = truth.t[1] - truth.t[0];
    let lag = (GNSS_LATENCY / step).round() as usize;
    let (mut worst, mut uncompensated) = (0.0f64, 0.0f64);
    for k in lag..truth.t.len() {
        let (x, u) = (&truth.x[k], &truth.u[k]);
        let rates = Rates {
            f: plant.dynamics(x, u),
            jacobian: plant.fused_relinearised(x, u).phi_jacobian,
        };
        let (expected, _) = model.expected(x, &rates);
        let reported = SVector::from([truth.x[k - lag][0], truth.x[k - lag][1]]);
        worst = worst.max((expected - reported).amax());
        uncompensated = uncompensated.max((SVector::from([x[0], x[1]]) - reported).amax());
    }
    println!("late GNSS: compensated error {worst:.4} m, uncompensated {uncompensated:.3} m");
    let bound = 0.5 * GNSS_LATENCY.powi(2) * 0.8 * 9.81;
    assert!(worst <= bound, "{worst} m against the remainder {bound} m");
    assert!(
        uncompensated > 10.0 * worst,
        "{uncompensated} against {worst}"
    );
}
