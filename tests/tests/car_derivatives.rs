//! The car's generated derivatives (cruise model and bike model) against num-dual
//! (1e-12, relative with a floor of 1) and central finite differences (1e-6), at random
//! points, from the independent transcription in `common/car.rs`.

use crate::common;

use common::oracle::check_model;
use models::car::bike::Bike;
use models::car::cruise::{self, Limits};

const POINTS: usize = 200;
const TOL_DUAL: f64 = 1e-12;
const TOL_FD: f64 = 1e-6;
/// The bike's g(x) reaches ~1e5 (k_r t_ref² (1 − t_ref κ)² with t_ref κ up to 10 at the
/// sampled low speeds): central differences at h = 1e-6 then carry a rounding error near
/// 1e-16 · 1e5 / 1e-6 = 1e-5 absolute, so they are held to 1e-5 here; num-dual, exact,
/// stays at 1e-12.
const TOL_FD_BIKE: f64 = 1e-5;

#[test]
fn cruise_derivatives() {
    let w = check_model(
        &cruise::plant(Limits::Penalty),
        POINTS,
        11,
        TOL_DUAL,
        TOL_FD,
    );
    println!("Cruise worst: {w:?}");
}

#[test]
fn bike_derivatives_turning_radius_strategy() {
    let w = check_model(&Bike::default(), POINTS, 12, TOL_DUAL, TOL_FD_BIKE);
    println!("Bike worst: {w:?}");
}

#[test]
fn bike_derivatives_with_the_track_potential() {
    let plant =
        models::car::cornering::strategy_plant(models::car::cornering::Strategy::TrackAndRadius);
    let w = check_model(&plant, POINTS, 13, TOL_DUAL, TOL_FD_BIKE);
    println!("Bike (track) worst: {w:?}");
}

/// The traffic terms (`models::car::obstacles`): every weight on, a bend to the right,
/// two obstacles, one moving, and bumps wide enough to matter over the sampled box.
#[test]
fn bike_derivatives_with_the_traffic_terms() {
    let mut plant = Bike::default();
    let p = &mut plant.params;
    p.k_r = 0.0;
    p.road_x = 3.0;
    p.road_y = -2.0;
    p.road_psi = 0.3;
    p.road_kappa = -1.0 / 120.0;
    p.w_lane = 10.0;
    p.w_yaw = 5.0;
    p.w_edge = 2.0;
    p.s_edge = 5.0;
    p.w_cruise = 0.5;
    p.w_obs1 = 100.0;
    p.obs1_x = 20.0;
    p.obs1_y = -10.0;
    p.obs1_psi = 2.0;
    p.obs1_speed = 8.0;
    p.w_obs2 = 50.0;
    p.obs2_x = -30.0;
    p.obs2_y = 40.0;
    p.sigma_ahead = 60.0;
    p.sigma_beside = 40.0;
    let w = check_model(&plant, POINTS, 14, TOL_DUAL, TOL_FD_BIKE);
    println!("Bike (traffic) worst: {w:?}");
}

/// The accelerometers' reading (`sensing::Accelerometer`: u̇ − v r, v̇ + u r from the
/// plant's f) and its Jacobian (from the plant's generated ∂f/∂x) against central
/// differences of the reading, at states about a steady turn; and in the steady turn
/// itself (u̇ = v̇ = 0) the reading is the centripetal acceleration, (−v r, u r) in the
/// body frame.
#[test]
fn the_accelerometers_read_the_body_acceleration_with_the_plants_jacobian() {
    use flop_runtime::estimator::{Measurement, Rates};
    use flop_runtime::{Plant, SVector};
    use models::car::cornering::steady_turn;
    use models::car::sensing::Accelerometer;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    let plant = Bike::default();
    let accel = Accelerometer::new(0.1).unwrap();
    let (turn, u_turn) = steady_turn(&plant, 60.0, 15.0).unwrap();
    let rates = |x: &SVector<f64, 9>| Rates {
        f: plant.dynamics(x, &u_turn),
        jacobian: plant.fused_relinearised(x, &u_turn).phi_jacobian,
    };
    let (reading, _) = accel.expected(&turn, &rates(&turn));
    let (u, v, r) = (turn[3], turn[4], turn[5]);
    assert!((reading[0] + v * r).abs() < 1e-6 && (reading[1] - u * r).abs() < 1e-6);

    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..50 {
        let mut x = turn;
        for i in 2..9 {
            x[i] *= 1.0 + rng.gen_range(-0.05..0.05);
        }
        let (_, jacobian) = accel.expected(&x, &rates(&x));
        for j in 0..9 {
            let h = 1e-6 * x[j].abs().max(1.0);
            let (mut up, mut down) = (x, x);
            up[j] += h;
            down[j] -= h;
            let fd = (accel.expected(&up, &rates(&up)).0 - accel.expected(&down, &rates(&down)).0)
                / (2.0 * h);
            for i in 0..2 {
                let scale = jacobian[(i, j)].abs().max(1.0);
                assert!(
                    (jacobian[(i, j)] - fd[i]).abs() < 1e-5 * scale,
                    "∂h{i}/∂x{j}: {} against {}",
                    jacobian[(i, j)],
                    fd[i]
                );
            }
        }
    }
}
