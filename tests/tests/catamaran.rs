//! The rescue catamaran of thesis chapter 4 (issue 17, items 1-2): its generated
//! derivatives against num-dual and central differences, what its data make of it (top
//! speed, bollard thrust, the turn's sense), a smooth standstill, and eq 125's sign.

use crate::common;

use common::oracle::check_model;
use flop_runtime::{Plant, SVector};
use models::catamaran::Catamaran;

/// Every generated derivative (f, Φ, h, ∂(h u)/∂x, γ, the Hessian of g) at 200 random
/// states and inputs, with both ships' azimuth and hull terms on and a current and a
/// wind, against the hand transcription in
/// `common/catamaran.rs`: num-dual to 1e-12, central differences to 1e-5 (g reaches
/// 1e5, so differences at h = 1e-6 carry rounding near 1e-16 · 1e5 / 1e-6).
#[test]
fn catamaran_derivatives() {
    let mut plant = Catamaran::default();
    plant.params.ship1_k = 5.0e4;
    plant.params.ship2_k = 3.0e4;
    plant.params.ship1_hull_k = 2.0e4;
    plant.params.ship2_hull_k = 1.0e4;
    plant.params.ship1_psi = 1.2;
    // A current and a wind, across each other, so that every term of both is live.
    (plant.params.current_n, plant.params.current_e) = (0.3, -0.4);
    (plant.params.wind_n, plant.params.wind_e) = (-6.0, 8.0);
    let w = check_model(&plant, 200, 17, 1e-12, 1e-5);
    println!("Catamaran worst: {w:?}");
}

/// Runs the plant open loop for `seconds` from rest, both jets ahead, with the currents
/// `current` (A) and both nozzles at `nozzle` (rad), by RK4 at 1 ms.
fn open_loop(current: f64, nozzle: f64, seconds: f64) -> SVector<f64, 12> {
    let plant = Catamaran::default();
    let mut x = SVector::<f64, 12>::zeros();
    x[10] = 1.0;
    x[11] = 1.0;
    x[8] = nozzle;
    x[9] = nozzle;
    let u = SVector::from([current, current, nozzle, nozzle, 1.0, 1.0]);
    let h = 1e-3;
    for _ in 0..(seconds / h).round() as usize {
        let f = |x: &SVector<f64, 12>| plant.dynamics(x, &u);
        let k1 = f(&x);
        let k2 = f(&(x + k1 * (h / 2.0)));
        let k3 = f(&(x + k2 * (h / 2.0)));
        let k4 = f(&(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

/// At the ME1709's 6 kW continuous (160 A at 263 rad/s, 0.143 N m/A) per jet, the craft
/// tops out at 9.05 m/s (17.6 kn) in calm air, where the sized data put it (9.5 m/s:
/// thrust equal to the hulls' resistance, `docs/models/catamaran.md`, less the air's
/// drag on the windage: 47 N at 9 m/s); the shaft power is the motor's 6 kW.
#[test]
fn at_the_motors_continuous_power_the_craft_tops_out_near_9_m_per_s() {
    let x = open_loop(160.0, 0.0, 60.0);
    assert!((x[3] - 9.05).abs() < 0.02, "{}", x[3]);
    let power = 0.143 * 160.0 * x[6];
    assert!((power - 6.0e3).abs() < 100.0, "{power} W");
    assert!(x[1].abs() < 1e-9 && x[4].abs() < 1e-9 && x[5].abs() < 1e-9);
}

/// Tied to the jetty (u = 0) at 300 rad/s a jet gives 1,248 N and takes 34.3 N m: the
/// sizing's figures (`docs/models/catamaran.md`), from the plant's own acceleration.
#[test]
fn bollard_thrust_and_pump_torque_match_the_sizing() {
    let plant = Catamaran::default();
    let mut x = SVector::<f64, 12>::zeros();
    x[6] = 300.0;
    x[10] = 1.0;
    let f = plant.dynamics(&x, &SVector::zeros());
    let thrust = f[3] * plant.params.m;
    let torque = -f[6] * plant.params.i_eng;
    assert!((thrust - 1248.0).abs() < 5.0, "{thrust} N");
    assert!((torque - 34.3).abs() < 0.2, "{torque} N m");
    // From the port hull, b = 1.1 m off the centre line: it turns the bow to starboard.
    assert!(f[5] > 0.0);
}

/// Nozzles to starboard (θ > 0) push the stern to starboard and turn the bow to port: a
/// steady turn to port (r < 0) at 0.65 rad/s and 6.9 m/s with both at 0.3 rad.
#[test]
fn nozzles_to_starboard_turn_the_craft_to_port() {
    let x = open_loop(160.0, 0.3, 30.0);
    assert!(x[5] < -0.6 && x[5] > -0.7, "{}", x[5]);
    assert!(x[3] > 6.5 && x[3] < 7.5, "{}", x[3]);
}

/// At standstill with the impellers stopped every derivative is finite: the jet's root
/// is lifted by s_jet, and the drag's sign is tanh(20 s).
#[test]
fn the_model_is_smooth_at_standstill() {
    let plant = Catamaran::default();
    let x = SVector::<f64, 12>::zeros();
    let u = SVector::<f64, 6>::zeros();
    let fused = plant.fused_relinearised(&x, &u);
    assert!(fused.phi_jacobian.iter().all(|v| v.is_finite()));
    assert!(plant.input_matrix(&x).iter().all(|v| v.is_finite()));
    assert!(plant.dynamics(&x, &u).iter().all(|v| v.is_finite()));
}

/// Eq 125 as printed, K e^{−(−0.5 (Δ/σ)²)} = K e^{+0.5 (Δ/σ)²}, grows without bound as
/// the heading turns away from the ship: at Δ = 3σ it is e^{4.5} = 90 times its value
/// pointing at it, so the penalty would pull the heading *onto* the ship. The mended
/// sign gives the bump of chapter 3's obstacles: largest pointing at the ship, 1 % of
/// that at 3σ. The plant's term is the mended one.
#[test]
fn eq_125_as_printed_attracts_and_the_mended_sign_repels() {
    let (k, sigma) = (1.0, 0.2);
    let printed = |d: f64| k * (-(-0.5 * (d / sigma).powi(2))).exp();
    let mended = |d: f64| k * (-0.5 * (d / sigma).powi(2)).exp();
    assert!((printed(3.0 * sigma) / printed(0.0) - 4.5f64.exp()).abs() < 1e-9);
    assert!((mended(3.0 * sigma) / mended(0.0) - (-4.5f64).exp()).abs() < 1e-12);
    // The gradient in the heading: the printed term's pushes the heading towards Δ = 0
    // (it decreases there), the mended one's away.
    let slope = |g: &dyn Fn(f64) -> f64, d: f64| (g(d + 1e-6) - g(d - 1e-6)) / 2e-6;
    assert!(slope(&printed, 0.1) > 0.0 && slope(&mended, 0.1) < 0.0);

    // The plant: a ship 100 m due north; heading at it is the term's peak.
    let mut plant = Catamaran::default();
    plant.params.ship1_x = 100.0;
    plant.params.ship1_y = 0.0;
    plant.params.ship1_k = 1.0;
    plant.params.ship1_sigma = sigma;
    plant.params.w_bearing = 0.0;
    plant.params.w_cruise = 0.0;
    let at = |psi: f64| {
        let mut x = SVector::<f64, 12>::zeros();
        x[2] = psi;
        plant.penalty(&x)
    };
    assert!((at(0.0) - 1.0).abs() < 1e-12);
    assert!((at(3.0 * sigma) - (-4.5f64).exp()).abs() < 1e-12);
    // Wrapped: a heading a full turn on is the same heading.
    assert!((at(2.0 * std::f64::consts::PI + 0.1) - at(0.1)).abs() < 1e-12);
}

/// The environment: at rest in a current the craft drifts with the water (its speeds
/// u, v are through the water); a beam wind of 10 m/s pushes it with Fossen's
/// ½ ρ_a c_y A_L V² = 120 N and no yaw moment, a wind on the bow (45°) yaws it with
/// ½ ρ_a c_n A_L L_oa V² sin 90° = 54.9 N m, bow away from the wind, and a head wind
/// holds it back with ½ ρ_a c_x A_F V² = 58.2 N.
#[test]
fn the_current_carries_the_craft_and_the_wind_pushes_it() {
    let mut plant = Catamaran::default();
    (plant.params.current_n, plant.params.current_e) = (0.3, -0.4);
    let rest = SVector::<f64, 12>::zeros();
    let input = SVector::<f64, 6>::zeros();
    let f = plant.dynamics(&rest, &input);
    assert!(
        (f[0] - 0.3).abs() < 1e-12 && (f[1] + 0.4).abs() < 1e-12,
        "{f}"
    );
    let p = Catamaran::default().params;
    let q = 0.5 * p.rho_air * 100.0;
    let wind = |n: f64, e: f64| {
        let mut plant = Catamaran::default();
        (plant.params.wind_n, plant.params.wind_e) = (n, e);
        plant.dynamics(&rest, &input)
    };
    // From the west (blowing east, to starboard of a craft heading north).
    let beam = wind(0.0, 10.0);
    assert!(
        (beam[4] * p.m - q * p.c_wy * p.a_side).abs() < 0.01,
        "{}",
        beam[4] * p.m
    );
    assert!((q * p.c_wy * p.a_side - 120.0).abs() < 0.1);
    assert!(beam[5].abs() < 1e-12 && beam[3].abs() < 1e-12);
    // From the north-west, on the port bow: the bow yaws to starboard, downwind.
    let s = 10.0 / 2f64.sqrt();
    let bow = wind(-s, s);
    let moment = bow[5] * p.iz;
    assert!(
        (moment - q * p.c_wn * p.a_side * p.l_oa).abs() < 0.01,
        "{moment}"
    );
    assert!((moment - 54.88).abs() < 0.01, "{moment}");
    // From ahead.
    let head = wind(-10.0, 0.0);
    assert!(
        (head[3] * p.m + q * p.c_wx * p.a_front).abs() < 0.01,
        "{}",
        head[3] * p.m
    );
    assert!((q * p.c_wx * p.a_front - 58.19).abs() < 0.01);
}
