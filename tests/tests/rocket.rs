//! The rocket of thesis chapter 5 (issue 18, item 1; `models::rocket`): its generated
//! derivatives against num-dual and central differences, the atmosphere against the
//! 1976 standard's tables, what its data make of it (hover throttle, terminal speed
//! engines first, the Merlin's flow and sea-level impulse), the gimbal's and the
//! cold-gas thrusters' senses, the quaternion's norm over a tumbling flight, the
//! attitude error's indifference to the quaternion's sign; the landing burn, calm and
//! in wind.

use crate::common;

use common::oracle::check_model;
use flop_runtime::{Plant, SVector};
use models::rocket::baseline::Hoverslam;
use models::rocket::campaign::{campaign, drawn};
use models::rocket::flight::{run, run_with, Pilot};
use models::rocket::landing::{Landing, LandingError, LIMITS, MIN_THROTTLE};
use models::rocket::{pitched, rigid_body, Rocket, N};

/// Every generated derivative (f, Φ, h, ∂(h u)/∂x, γ, the Hessian of g) at 300 random
/// states and inputs (the ground to 100 km, any attitude, three engines lit, a wind, every
/// penalty on), against the hand transcription of `common/rocket.rs`: num-dual to 1e-11,
/// central differences to 1e-5.
#[test]
fn rocket_derivatives() {
    let w = check_model(&common::rocket::exercised(), 300, 23, 1e-11, 1e-5);
    println!("Rocket worst: {w:?}");
}

/// The atmosphere against the tables of the U.S. Standard Atmosphere 1976 (NASA
/// TM-X-74335, by geometric altitude): densities at 0, 11, 20, 30, 50 and 80 km to
/// 0.05 %, the pressure at 20 km; at 100 km, where we hold the last layer's
/// temperature, 3.5 % above the table.
#[test]
fn the_atmosphere_is_the_1976_standard() {
    let table = [
        (0.0, 1.2250),
        (11000.0, 0.36480),
        (20000.0, 0.088910),
        (30000.0, 0.018410),
        (50000.0, 1.0269e-3),
        (80000.0, 1.8458e-5),
    ];
    for (z, rho) in table {
        let (ours, _) = rigid_body::atmosphere(z);
        assert!(
            (ours / rho - 1.0).abs() < 5e-4,
            "{z} m: {ours} against {rho}"
        );
    }
    let (_, p20) = rigid_body::atmosphere(20000.0);
    assert!(
        (p20 * 101325.0 / 5529.3 - 1.0).abs() < 1e-4,
        "{}",
        p20 * 101325.0
    );
    let (rho100, _) = rigid_body::atmosphere(100000.0);
    assert!((rho100 / 5.604e-7 - 1.0 - 0.035).abs() < 0.01, "{rho100}");
    // Continuous across every layer's base (to the table's rounding).
    for base in [
        11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0,
    ] {
        let z = base * 6356766.0 / (6356766.0 - base);
        let (below, _) = rigid_body::atmosphere(z - 1e-6);
        let (above, _) = rigid_body::atmosphere(z + 1e-6);
        assert!(
            (below / above - 1.0).abs() < 1e-5,
            "{base}: {below} {above}"
        );
    }
}

/// The state of the empty stage standing upright at sea level, at rest, with `fuel`
/// kg of propellant and the throttle at `throttle`.
fn upright(fuel: f64, throttle: f64) -> SVector<f64, N> {
    let q = pitched(std::f64::consts::FRAC_PI_2);
    let mut x = SVector::<f64, N>::zeros();
    (x[3], x[4], x[5], x[6]) = (q[0], q[1], q[2], q[3]);
    x[13] = fuel;
    x[14] = throttle;
    x
}

/// Upright at sea level, one Merlin at the throttle m g / 845 kN holds the stage (with
/// 5 t of propellant, 0.36: below the Merlin's 40-57 % minimum, which is why a Falcon 9
/// cannot hover and lands by a timed burn); the propellant flows at 299.7 kg/s per
/// engine at full throttle, which at sea level is an impulse of 287.5 s (quoted: 282 s).
#[test]
fn one_engine_holds_the_stage_at_the_throttle_m_g_over_its_thrust() {
    let plant = Rocket::default();
    let p = plant.params;
    let mass = p.m_dry + 5000.0;
    let throttle = mass * p.g0 / p.thrust_sl;
    assert!((throttle - 0.355).abs() < 1e-3, "{throttle}");
    let f = plant.dynamics(&upright(5000.0, throttle), &SVector::zeros());
    assert!(
        f[7].abs() < 1e-9 && f[8].abs() < 1e-9 && f[9].abs() < 1e-9,
        "{f}"
    );
    let flow = -plant.dynamics(&upright(5000.0, 1.0), &SVector::zeros())[13];
    assert!((flow - 299.69).abs() < 0.01, "{flow}");
    let isp_sl = p.thrust_sl / (flow * p.g0);
    assert!((isp_sl - 287.5).abs() < 0.1, "{isp_sl}");
}

/// Falling engines first at sea level with the engines off, the empty stage is at its
/// terminal speed where the axial force on the base (C_A = 1.0 on 10.52 m²) carries its
/// weight: √(2 m g / (ρ S C_A)) = 197.4 m/s.
#[test]
fn the_empty_stage_falls_engines_first_at_197_m_per_s() {
    let plant = Rocket::default();
    let p = plant.params;
    let area = 0.25 * std::f64::consts::PI * p.diameter * p.diameter;
    let terminal = (2.0 * p.m_dry * p.g0 / (1.225 * area * p.c_axial_base)).sqrt();
    assert!((terminal - 197.4).abs() < 0.1, "{terminal}");
    let mut x = upright(0.0, 0.0);
    x[7] = -terminal; // along −x, the base first
    let f = plant.dynamics(&x, &SVector::zeros());
    // The smoothings (|u| lifted by 1e-2 m²/s², the coefficients' tanh blend) leave
    // less than 1e-4 of g.
    assert!(f[7].abs() < 1e-3, "{}", f[7]);
    // Twice as fast, the base's force is four times the weight: 3 g of deceleration.
    x[7] = -2.0 * terminal;
    let f = plant.dynamics(&x, &SVector::zeros());
    assert!((f[7] / p.g0 - 3.0).abs() < 1e-3, "{}", f[7] / p.g0);
}

/// The gimbal tilted to +z (gimbal_p > 0) pushes the base to +z and so pitches the nose
/// to −z (q̇ > 0 is nose up about +y: the nose goes from x towards −z); a cold-gas torque
/// about x rolls the stage at τ / I_x, and its pitch and yaw torques add to the gimbal's.
#[test]
fn the_gimbal_and_the_cold_gas_thrusters_turn_the_stage_their_way() {
    let plant = Rocket::default();
    let p = plant.params;
    // With 1 t of propellant: the centre of gravity and the inertia about it.
    let fuel = 1000.0;
    let x_cg = (p.m_dry * p.x_dry + fuel * p.x_fuel) / (p.m_dry + fuel);
    let i_t = p.i_dry_t + p.m_dry * (p.x_dry - x_cg).powi(2) + fuel * (p.x_fuel - x_cg).powi(2);
    let mut x = upright(fuel, 1.0);
    x[15] = 0.05;
    let f = plant.dynamics(&x, &SVector::zeros());
    // The moment −a F_z with a = x_engine − x_cg = −17.2 m: positive.
    let arm = p.x_engine - x_cg;
    assert!((arm + 17.197).abs() < 1e-3, "{arm}");
    let expected = -arm * p.thrust_sl * 0.05f64.sin() / i_t;
    assert!(
        (f[11] - expected).abs() < 1e-9 * expected.abs(),
        "{} {expected}",
        f[11]
    );
    let torque = SVector::from([0.0, 0.0, 0.0, 1.0e3, 2.0e4, -3.0e4, 0.0, 0.0]);
    let g = plant.dynamics(&upright(0.0, 0.0), &torque);
    assert!((g[10] - 1.0e3 / p.i_dry_x).abs() < 1e-12);
    assert!((g[11] - 2.0e4 / p.i_dry_t).abs() < 1e-12);
    assert!((g[12] + 3.0e4 / p.i_dry_t).abs() < 1e-12);
}

/// The grid fins (eq 133 mended): falling engines first at 250 m/s at sea level, upright,
/// the pitch pair deflected 0.2 rad pushes the top along z by ρ A c_N u² δ (a pair of
/// fins of 1.8 m² with a slope of 2.5 /rad: 68.9 kN) at the arm x_fin − x_cg and so
/// pitches the stage; the four lattices' drag ½ ρ 4 A c_A u² slows the fall. Stowed,
/// they do nothing; deflected, the yaw pair turns it the other way about z.
#[test]
fn the_grid_fins_turn_the_falling_stage() {
    let mut plant = Rocket::default();
    plant.params.fins = 1.0;
    let p = plant.params;
    let fuel = 1000.0;
    let x_cg = (p.m_dry * p.x_dry + fuel * p.x_fuel) / (p.m_dry + fuel);
    let i_t = p.i_dry_t + p.m_dry * (p.x_dry - x_cg).powi(2) + fuel * (p.x_fuel - x_cg).powi(2);
    let mass = p.m_dry + fuel;
    let mut x = upright(fuel, 0.0);
    // Falling at 250 m/s: upright, the body's x is up, so u = −250.
    x[7] = -250.0;
    let rho = rigid_body::atmosphere(0.0).0;
    let input =
        |fin_p: f64, fin_y: f64| SVector::from([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, fin_p, fin_y]);
    let centred = plant.dynamics(&x, &input(0.0, 0.0));
    let pitched_fins = plant.dynamics(&x, &input(0.2, 0.0));
    let yawed_fins = plant.dynamics(&x, &input(0.0, 0.2));
    let through = (250.0f64 * 250.0 + 1e-2).sqrt();
    let force = rho * p.fin_area * p.fin_slope * through * (0.2 * -250.0);
    assert!((force.abs() - 68.9e3).abs() < 0.1e3, "{force}");
    let arm = p.x_fin - x_cg;
    let pitch = -arm * force / i_t;
    assert!(
        (pitched_fins[11] - pitch).abs() < 1e-9 * pitch.abs(),
        "{} {pitch}",
        pitched_fins[11]
    );
    assert!((pitched_fins[9] - centred[9] - force / mass).abs() < 1e-9);
    let yaw = arm * force / i_t;
    assert!(
        (yawed_fins[12] - yaw).abs() < 1e-9 * yaw.abs(),
        "{} {yaw}",
        yawed_fins[12]
    );
    // The lattices' drag: 2 ρ A c_A u |u| more than the stowed stage's deceleration.
    let stowed = Rocket::default().dynamics(&x, &input(0.2, 0.0));
    let drag = 2.0 * rho * p.fin_area * p.fin_axial * 250.0 * through / mass;
    assert!(
        (centred[7] - stowed[7] - drag).abs() < 1e-9,
        "{} {drag}",
        centred[7] - stowed[7]
    );
    assert_eq!(stowed[11], 0.0);
    assert_eq!(stowed[12], 0.0);

    // A weathervane: with the fins centred, a cross-flow w = 10 m/s is opposed at the
    // fins by ρ A c_N |u_a| w, and the moment of that force about the centre of gravity
    // turns the top into the flow, which, engines first, aligns the stage with it.
    let mut sideways = x;
    sideways[9] = 10.0;
    let deployed = plant.dynamics(&sideways, &input(0.0, 0.0));
    let bare = Rocket::default().dynamics(&sideways, &input(0.0, 0.0));
    let opposed = -rho * p.fin_area * p.fin_slope * through * 10.0;
    assert!(((deployed[9] - bare[9]) - opposed / mass).abs() < 1e-9);
    assert!(((deployed[11] - bare[11]) - (-arm * opposed / i_t)).abs() < 1e-9);
    // q̇ > 0 turns the nose (up, the body's x) towards −z, so the base, leading, moves
    // towards +z: into a flow that comes with w > 0 from +z. It weathervanes.
    assert!(deployed[11] - bare[11] > 0.0);
}

/// |q| − 1 after a 600 s tumble (rates 0.1, 0.3, −0.2 rad/s, the engines off, falling
/// from 2,000 km, in vacuum all the way) at 10 ms steps, with the pull k (1 − |q|²) q
/// (k = 1 /s) and without it. RK4, the simulator's integrator, keeps the norm within
/// 1e-10 either way (measured: −1.5e-11 with the pull, −2.0e-14 without); explicit Euler
/// grows it by (ω h / 2)² a step, by 0.11 without the pull, and the pull holds it to
/// 9.2e-5. The attitude is the same with the pull and without.
#[test]
fn the_quaternion_stays_on_the_unit_sphere() {
    let run = |k_norm: f64, rk4: bool| {
        let mut plant = Rocket::default();
        plant.params.k_norm = k_norm;
        let mut x = upright(0.0, 0.0);
        x[2] = -2.0e6;
        (x[10], x[11], x[12]) = (0.1, 0.3, -0.2);
        let u = SVector::zeros();
        let h = 0.01;
        for _ in 0..60_000 {
            let f = |x: &SVector<f64, N>| plant.dynamics(x, &u);
            let k1 = f(&x);
            if rk4 {
                let k2 = f(&(x + k1 * (h / 2.0)));
                let k3 = f(&(x + k2 * (h / 2.0)));
                let k4 = f(&(x + k3 * h));
                x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            } else {
                x += k1 * h;
            }
        }
        let norm = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]).sqrt();
        (
            norm - 1.0,
            [x[3] / norm, x[4] / norm, x[5] / norm, x[6] / norm],
        )
    };
    let (held, q_held) = run(1.0, true);
    let (free, q_free) = run(0.0, true);
    let (euler_held, _) = run(1.0, false);
    let (euler_free, _) = run(0.0, false);
    println!(
        "|q| - 1 after 600 s: RK4 {held:e} with the pull, {free:e} without; \
         Euler {euler_held:e} with, {euler_free:e} without"
    );
    assert!(held.abs() < 1e-10 && free.abs() < 1e-10, "{held} {free}");
    assert!(euler_free > 0.05, "{euler_free}");
    assert!(euler_held.abs() < 1e-4, "{euler_held}");
    let same = q_held
        .iter()
        .zip(&q_free)
        .map(|(a, b)| a * b)
        .sum::<f64>()
        .abs();
    assert!((same - 1.0).abs() < 1e-9, "{same}");
}

/// The attitude error 1 − ⟨q, q_T⟩² is 0 at q_T and at −q_T (the same attitude), and
/// sin²(θ/2) at an attitude θ away: 1 at a half turn.
#[test]
fn the_attitude_error_treats_q_and_minus_q_alike() {
    let mut plant = Rocket::default();
    let target = pitched(1.0);
    let p = &mut plant.params;
    (p.qt0, p.qt1, p.qt2, p.qt3) = (target[0], target[1], target[2], target[3]);
    p.w_att = 1.0;
    let at = |q: [f64; 4]| {
        let mut x = upright(0.0, 0.0);
        (x[3], x[4], x[5], x[6]) = (q[0], q[1], q[2], q[3]);
        plant.penalty_terms(&x)[0]
    };
    assert!(at(target).abs() < 1e-15);
    assert!(at(target.map(|c| -c)).abs() < 1e-15);
    let off = at(pitched(1.0 + 0.4));
    assert!((off - 0.2f64.sin().powi(2)).abs() < 1e-12, "{off}");
    assert!((at(pitched(1.0 + std::f64::consts::PI)) - 1.0).abs() < 1e-12);
}

/// The landing burn under FLOP with the guided attitude (`models::rocket::landing`):
/// from ignition at 1,905 m and 230 m/s, upright over the pad with 7 t of propellant,
/// the stage touches down at 1.46 m/s in 16.2 s, upright, on the pad, burning 3.6 t; the
/// schedule's deceleration of 14 m/s² with the air's drag keeps the throttle between its
/// 57 % floor and 1 (measured).
#[test]
fn the_stage_lands_upright_on_the_pad() {
    let landing = Landing::nominal();
    assert!(
        (landing.altitude - 1905.0).abs() < 1.0,
        "{}",
        landing.altitude
    );
    let t = run(&landing).unwrap().expect("touches down");
    println!(
        "{:?}",
        (
            t.time,
            t.vertical_speed,
            t.horizontal_speed,
            t.tilt,
            t.miss,
            t.fuel_used
        )
    );
    assert!(t.within(&LIMITS), "{t:?}");
    assert!(
        (t.vertical_speed - 1.46).abs() < 0.1,
        "{}",
        t.vertical_speed
    );
    assert!((t.time - 16.2).abs() < 0.2, "{}", t.time);
    assert!(t.horizontal_speed < 0.01 && t.tilt < 1e-3 && t.miss < 0.1);
    assert!((t.fuel_used - 3632.0).abs() < 20.0, "{}", t.fuel_used);
    let throttle = t.trajectory.u.iter().map(|u| u[0]);
    assert!(throttle.clone().all(|c| (MIN_THROTTLE..=1.0).contains(&c)));
    assert!(throttle.clone().any(|c| c > 0.8));
}

/// Wind across the landing (the thesis, ~l. 2098: 50-70 km/h is handled "even though
/// some misalignment of the final landing spot is observed", more fails): at 50 km/h
/// the stage lands within the limits 15 m off the pad's centre, at 70 km/h 36 m off
/// (measured 15.3 m and 35.7 m), and at 90 km/h it touches down 78 m off at 1.8 m/s
/// across: outside the limits.
#[test]
fn it_lands_in_50_and_70_km_per_h_of_wind_off_the_spot_and_not_in_90() {
    let in_wind = |kmh: f64| {
        let mut landing = Landing::nominal();
        landing.wind = (kmh / 3.6, 0.0);
        run(&landing).unwrap().expect("touches down")
    };
    let fifty = in_wind(50.0);
    assert!(fifty.within(&LIMITS), "{fifty:?}");
    assert!((fifty.miss - 15.3).abs() < 1.0, "{}", fifty.miss);
    let seventy = in_wind(70.0);
    assert!(seventy.within(&LIMITS), "{seventy:?}");
    assert!((seventy.miss - 35.7).abs() < 1.0, "{}", seventy.miss);
    let ninety = in_wind(90.0);
    assert!(!ninety.within(&LIMITS) && ninety.miss > 70.0, "{ninety:?}");
}

/// Lit 5° off upright, the stage still lands within the limits (measured 0.12 m/s
/// across, 0.1 m off).
#[test]
fn it_lands_when_lit_five_degrees_off_upright() {
    let mut landing = Landing::nominal();
    landing.tilt = 5f64.to_radians();
    let t = run(&landing).unwrap().expect("touches down");
    assert!(t.within(&LIMITS), "{t:?}");
}

/// A campaign's landings are drawn from the seed and the run's index alone (its figures,
/// on held-out seeds, are the slow tier's: `models/tests/campaigns.rs`).
#[test]
fn a_campaign_s_landings_are_seeded() {
    assert_eq!(drawn(0, 5), drawn(0, 5));
    assert_ne!(drawn(0, 5), drawn(0, 6));
    assert_ne!(drawn(0, 5), drawn(1, 5));
}

/// Bad landings are refused before anything runs, with the setting named by its key.
#[test]
fn bad_landings_are_refused() {
    let refused = |change: &dyn Fn(&mut Landing), key: &str| {
        let mut landing = Landing::nominal();
        change(&mut landing);
        match run(&landing).unwrap_err() {
            LandingError::Setting(b) => assert_eq!(b.key, key, "{b}"),
            other => panic!("{key}: {other}"),
        }
    };
    refused(&|l| l.altitude = 1e9, "altitude");
    refused(&|l| l.descent_speed = f64::NAN, "descent_speed");
    refused(&|l| l.tilt = 1.0, "tilt");
    refused(&|l| l.fuel = -1.0, "fuel");
    refused(&|l| l.wind = (50.0, 0.0), "wind");
    refused(&|l| l.horizon = 1e9, "horizon");
    refused(&|l| l.tuning.dtau = 0.0, "tuning.dtau");
    refused(&|l| l.tuning.attitude = -1.0, "tuning.attitude");
    refused(&|l| l.uncertainty.axial = 3.0, "uncertainty.axial");
}

/// The baseline (a profile-tracking throttle and a PD attitude loop on the same
/// guidance): calm it lands at 1.48 m/s in 16.4 s burning 3,660 kg (FLOP: 1.46 m/s,
/// 3,632 kg), in 70 km/h of wind within the limits 39.5 m off (FLOP: 35.7 m); at 90 km/h
/// neither lands. Its first 24 campaign landings: 13 within the limits (measured; FLOP
/// 23). Where the model is wrong (drag ±20 %, thrust ±3 %, mass ±5 %) it brakes early
/// onto the throttle's floor, stops above the pad and climbs away, or runs short.
#[test]
fn the_baseline_lands_where_flop_does() {
    let baseline = Pilot::Hoverslam(Hoverslam::default());
    let calm = run_with(&Landing::nominal(), &baseline)
        .unwrap()
        .expect("touches down");
    assert!(calm.within(&LIMITS), "{calm:?}");
    assert!(
        (calm.vertical_speed - 1.48).abs() < 0.1,
        "{}",
        calm.vertical_speed
    );
    assert!((calm.fuel_used - 3660.0).abs() < 20.0, "{}", calm.fuel_used);
    let mut windy = Landing::nominal();
    windy.wind = (70.0 / 3.6, 0.0);
    let seventy = run_with(&windy, &baseline).unwrap().expect("touches down");
    assert!(seventy.within(&LIMITS), "{seventy:?}");
    assert!((seventy.miss - 39.5).abs() < 1.0, "{}", seventy.miss);
    windy.wind = (90.0 / 3.6, 0.0);
    let ninety = run_with(&windy, &baseline).unwrap().expect("touches down");
    assert!(!ninety.within(&LIMITS), "{ninety:?}");
    let c = campaign(0, 24, &baseline);
    println!("{c:?}");
    assert_eq!(c.landed, BASELINE_24, "{c:?}");
    // Bad settings are refused by name.
    let bad = Pilot::Hoverslam(Hoverslam {
        speed_gain: 0.0,
        ..Hoverslam::default()
    });
    let e = run_with(&Landing::nominal(), &bad).unwrap_err().to_string();
    assert!(e.contains("gain"), "{e}");
}

/// What the baseline's first 24 campaign landings measured.
const BASELINE_24: usize = 13;
