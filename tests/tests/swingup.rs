//! The cart-pole swing-up study of thesis §2.8 (issue 4): the four cases, FLOP against
//! the energy method, a 100-run campaign, and the pieces they stand on (the energy
//! baseline, the angle wrapping, the figures). The numbers asserted are the measured
//! ones of `docs/models/cartpole.md`, with a margin; where the thesis's figures do not
//! reproduce, the test asserts what we measured, not what the thesis printed.

use std::f64::consts::PI;

use flop_runtime::{Controller, FlopController, Plant, SMatrix, SVector};
use models::cartpole::{self, campaign_run, figures, CartPole, Case, EnergySwingUp, Law, Run};

fn run(run: Run) -> cartpole::Figures {
    match run.figures() {
        Ok((_, f)) => f,
        Err(e) => panic!("the run stopped: {e}"),
    }
}

#[test]
fn the_four_thesis_cases_swing_up_and_stay_up() {
    for case in [
        Case::Hanging,
        Case::Horizontal,
        Case::Perturbed(1),
        Case::Impulse,
    ] {
        let f = run(Run::case(Law::Flop, case));
        println!("{case:?}: {f:?}");
        let t = f.time_to_upright.expect("never upright");
        assert!(t < 15.0, "{case:?}: upright only at {t} s");
        assert!(f.up_at_end, "{case:?} does not stay up");
        // The force limit holds, so |ẍ| ≤ (5 N + the pendulum's reaction) / M.
        assert!(f.max_accel_g < 0.8, "{case:?}: {} g", f.max_accel_g);
    }
}

#[test]
fn case_3_really_runs_a_plant_the_controller_does_not_know() {
    let r = Run::case(Law::Flop, Case::Perturbed(1));
    let nominal = cartpole::CartPoleParams::default();
    for (a, b) in [
        (r.truth.m_cart, nominal.m_cart),
        (r.truth.m_pole, nominal.m_pole),
        (r.truth.l, nominal.l),
    ] {
        assert!(a != b && (a / b - 1.0).abs() <= 0.1, "{a} against {b}");
    }
}

#[test]
fn case_4_is_knocked_out_of_the_band_by_the_impulse_and_recovers() {
    let r = Run::case(Law::Flop, Case::Impulse);
    let (traj, f) = r.figures().expect("run");
    let before = f.time_to_upright.expect("upright before the impulse");
    assert!(before < cartpole::IMPULSE_TIME);
    let knocked = traj
        .t
        .iter()
        .zip(&traj.x)
        .any(|(&t, x)| t >= cartpole::IMPULSE_TIME && x[3].abs() > cartpole::UPRIGHT_RATE);
    assert!(knocked, "the impulse did not leave the upright band");
    assert!(f.up_at_end);
}

#[test]
fn flop_moves_the_cart_less_than_the_energy_method_from_hanging() {
    let flop = run(Run::from_angle(Law::Flop, PI));
    let energy = run(Run::from_angle(Law::Energy, PI));
    println!("FLOP {flop:?}\nenergy {energy:?}");
    assert!(flop.up_at_end && energy.up_at_end);
    // Measured: 1.23 m against 4.12 m (the thesis: about 0.5 m against about 2 m).
    assert!(
        flop.max_travel < 0.5 * energy.max_travel,
        "FLOP {} m, energy {} m",
        flop.max_travel,
        energy.max_travel
    );
    // The energy method is the faster: 3.7 s against 9.4 s.
    assert!(energy.time_to_upright < flop.time_to_upright);
}

#[test]
fn from_three_quarters_of_pi_the_energy_method_moves_the_cart_less() {
    // The thesis's Figure 12 shows FLOP moving less from 3π/4 too; we measure the
    // opposite (6.2 m against 3.7 m), and say so in docs/models/cartpole.md.
    let flop = run(Run::from_angle(Law::Flop, 0.75 * PI));
    let energy = run(Run::from_angle(Law::Energy, 0.75 * PI));
    assert!(flop.up_at_end && energy.up_at_end);
    assert!(flop.max_travel > energy.max_travel);
}

#[test]
fn campaign_runs_are_reproducible_and_inside_their_ranges() {
    let template = Run::case(Law::Flop, Case::Hanging);
    for i in 0..50 {
        let a = campaign_run(&template, 7, i);
        let b = campaign_run(&template, 7, i);
        assert_eq!(a.x0, b.x0);
        assert_eq!(a.truth, b.truth);
        for (k, &(lo, hi)) in cartpole::CAMPAIGN_RANGES.iter().enumerate() {
            assert!((lo..=hi).contains(&a.x0[k]));
        }
    }
    assert_ne!(
        campaign_run(&template, 7, 0).x0,
        campaign_run(&template, 7, 1).x0
    );
    assert_ne!(
        campaign_run(&template, 7, 0).x0,
        campaign_run(&template, 8, 0).x0
    );
}

#[test]
fn the_energy_pump_raises_the_energy_towards_upright_and_the_catch_takes_over() {
    let plant = CartPole::default();
    let mut e = EnergySwingUp::new(&plant).expect("design");
    // At rest upright E = E_r; hanging at rest E − E_r = −2 m g l.
    let p = plant.params;
    assert!(e.energy_error(&SVector::zeros()).abs() < 1e-15);
    let hanging = SVector::from([0.0, PI, 0.0, 0.0]);
    assert!((e.energy_error(&hanging) + 2.0 * p.m_pole * p.g * p.l).abs() < 1e-12);
    // dE/dt = −m l θ̇ ẍ cos θ: the pump's force must make it positive below E_r.
    for (theta, omega) in [
        (3.0, 1.0),
        (3.0, -1.0),
        (2.0, 2.0),
        (-2.5, 0.7),
        (1.2, -3.0),
    ] {
        let x = SVector::from([0.0, theta, 0.0, omega]);
        let u = e.control(0.0, &x).expect("control")[0];
        let accel =
            plant.dynamics(&x, &SVector::from([u]))[2] - plant.dynamics(&x, &SVector::zeros())[2];
        let de_dt = -p.m_pole * p.l * omega * accel * theta.cos();
        assert!(
            e.energy_error(&x) < 0.0 && de_dt > 0.0,
            "θ {theta}, θ̇ {omega}"
        );
        assert!(u.abs() <= cartpole::FORCE_LIMIT);
    }
    // Inside 30° the LQR catch acts, unsaturated.
    let near = SVector::from([0.1, 0.2, 0.0, 0.0]);
    let catch = e.catch.control(0.0, &near).expect("catch");
    // (the wrapped angle may differ from 0.2 in the last bit)
    assert!((e.control(0.0, &near).expect("control") - catch).norm() < 1e-12);
    // A state a turn away is the same state.
    let turned = SVector::from([0.1, 0.2 + 2.0 * PI, 0.0, 0.0]);
    assert!((e.control(0.0, &turned).expect("control") - catch).norm() < 1e-9);
}

#[test]
fn angles_wrap_into_one_turn() {
    for (theta, wrapped) in [
        (0.0, 0.0),
        (PI / 2.0, PI / 2.0),
        (2.0 * PI + 0.1, 0.1),
        (-2.0 * PI - 0.1, -0.1),
        (3.0 * PI / 2.0, -PI / 2.0),
    ] {
        assert!((cartpole::wrap_angle(theta) - wrapped).abs() < 1e-12);
    }
    assert!((cartpole::wrap_angle(PI).abs() - PI).abs() < 1e-12);
}

#[test]
fn the_figures_of_a_made_up_trajectory() {
    // Upright from t = 1 s on, a 3 s run at 1 ms; the cart reaches −0.7 m.
    let n = 3001;
    let mut traj = flop_runtime::Trajectory::<4, 1>::default();
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let theta = if t < 1.0 { 1.0 } else { 2.0 * PI + 0.01 };
        traj.t.push(t);
        traj.x
            .push(SVector::from([-0.7 * (t / 3.0), theta, 0.0, 0.0]));
        traj.u.push(SVector::zeros());
        traj.command.push(SVector::zeros());
        traj.cost.push(t);
    }
    let f = figures(&traj, &cartpole::CartPoleParams::default(), 1e-3);
    assert_eq!(f.time_to_upright, Some(1.0));
    assert!(f.up_at_end);
    assert!((f.max_travel - 0.7).abs() < 1e-12);
    assert_eq!(f.cost, 3.0);
}

/// The largest real part of the closed-loop eigenvalues at the upright under the
/// S-weighted law with cost `cost` (central differences, no actuator lag).
fn upright_growth_rate(cost: flop_runtime::CostSpec<4, 1>) -> f64 {
    let plant = CartPole::default();
    let mut c = FlopController::new(plant, cost).expect("controller");
    let h = 1e-6;
    let mut j = SMatrix::<f64, 4, 4>::zeros();
    for k in 0..4 {
        let mut dx = SVector::<f64, 4>::zeros();
        dx[k] = h;
        let mut f = |x: SVector<f64, 4>| plant.dynamics(&x, &c.control(&x).expect("control"));
        let col = (f(dx) - f(-dx)) / (2.0 * h);
        j.set_column(k, &col);
    }
    j.complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn the_weight_on_theta_ddot_is_what_makes_the_upright_stable() {
    // With the chosen S₄₄ = 5 the linearised loop at the upright is stable; with the
    // S₄₄ = 0 that a literal reading of Table 3 gives it is unstable for every Δτ tried.
    let cost = CartPole::default_cost();
    let rate = upright_growth_rate(cost);
    assert!(rate < 0.0, "S44 = 5: growth rate {rate}");
    for k in 0..30 {
        let mut c = cost;
        c.s[(3, 3)] = 0.0;
        c.dtau = 0.02 * (50.0f64).powf(k as f64 / 29.0);
        let rate = upright_growth_rate(c);
        assert!(rate > 0.0, "S44 = 0, dtau {}: growth rate {rate}", c.dtau);
    }
}

#[test]
fn the_rods_energy_pump_raises_its_energy() {
    use models::cartpole::{CartPoleParams, CartPoleRod, Pendulum};
    let p = CartPoleParams::default();
    let e = EnergySwingUp::for_plant(&p, Pendulum::Rod, cartpole::FORCE_LIMIT).expect("design");
    // E = ½ (m l²/3) θ̇² + m g (l/2) cos θ; hanging at rest E − E_r = −m g l.
    let hanging = SVector::from([0.0, PI, 0.0, 0.0]);
    assert!((e.energy_error(&hanging) + p.m_pole * p.g * p.l).abs() < 1e-12);
    let spinning = SVector::from([0.0, 0.0, 3.0, 2.0]);
    let kinetic = 0.5 * p.m_pole * p.l * p.l / 3.0 * 4.0;
    assert!((e.energy_error(&spinning) - kinetic).abs() < 1e-12);
    // μ = u_max / (0.2 m g d) with d = l/2: twice the point mass's.
    let point = EnergySwingUp::new(&CartPole::default()).expect("design");
    assert!((e.gain / point.gain - 2.0).abs() < 1e-12);
    // dE/dt = −m d θ̇ ẍ cos θ > 0 under the pump.
    let plant = CartPoleRod::default();
    let mut e = e;
    for (theta, omega) in [(3.0, 1.0), (3.0, -1.0), (2.0, 2.0), (-2.5, 0.7)] {
        let x = SVector::from([0.0, theta, 0.0, omega]);
        let u = e.control(0.0, &x).expect("control")[0];
        let accel =
            plant.dynamics(&x, &SVector::from([u]))[2] - plant.dynamics(&x, &SVector::zeros())[2];
        let de_dt = -p.m_pole * 0.5 * p.l * omega * accel * theta.cos();
        assert!(de_dt > 0.0, "θ {theta}, θ̇ {omega}");
    }
}

#[test]
fn a_rod_on_the_default_cart_swings_up_under_flop() {
    use models::cartpole::{CartPoleParams, Pendulum};
    // The scan's rod, M = 1 kg, l = 0.5 m, 5 N, with the Δτ of its rule (0.25 s):
    // measured upright at 6.32 s from hanging, 3.50 m of travel (docs/models/cartpole.md).
    let mut r = Run::case_on(
        Law::Flop,
        Case::Hanging,
        CartPoleParams::default(),
        Pendulum::Rod,
    );
    r.cost.dtau = 0.25;
    let (traj, f) = r.figures().expect("run");
    assert!(f.up_at_end, "{f:?}");
    let t = f.time_to_upright.expect("upright");
    assert!((6.0..7.0).contains(&t), "upright at {t} s");
    let phases = cartpole::phase_figures(&traj, &r.truth, Pendulum::Rod);
    // The travel is the catch's, as on the point mass.
    assert!(
        phases.pump_travel < 0.4 && phases.catch_travel > 3.0,
        "{phases:?}"
    );
}

#[test]
fn case_3_perturbs_the_scenarios_plant_not_the_default() {
    use models::cartpole::{CartPoleParams, Pendulum};
    let model = CartPoleParams {
        m_cart: 2.0,
        l: 1.0,
        ..CartPoleParams::default()
    };
    let r = Run::case_on(Law::Flop, Case::Perturbed(1), model, Pendulum::Rod);
    assert_eq!((r.model, r.pendulum), (model, Pendulum::Rod));
    for (a, b) in [
        (r.truth.m_cart, 2.0),
        (r.truth.l, 1.0),
        (r.truth.m_pole, 0.1),
    ] {
        assert!(a != b && (a / b - 1.0).abs() <= 0.1, "{a} against {b}");
    }
    let c = campaign_run(&r, 0, 3);
    assert!((c.truth.m_cart / 2.0 - 1.0).abs() <= 0.1);
}

#[test]
fn the_phases_of_a_made_up_swing_up() {
    use models::cartpole::Pendulum;
    // Hanging until t = 1 s with the cart at 0.1 m, then upright with the cart at
    // −0.7 m: the split is at 1 s (the first |θ| < 30°).
    let mut traj = flop_runtime::Trajectory::<4, 1>::default();
    for k in 0..2001 {
        let t = k as f64 * 1e-3;
        let (x, theta) = if t < 1.0 { (0.1, PI) } else { (-0.7, 0.2) };
        traj.t.push(t);
        traj.x.push(SVector::from([x, theta, 0.0, 0.0]));
        traj.u.push(SVector::zeros());
        traj.command.push(SVector::zeros());
        traj.cost.push(0.0);
    }
    let p = cartpole::CartPoleParams::default();
    let f = cartpole::phase_figures(&traj, &p, Pendulum::PointMass);
    assert_eq!(f.catch_start, Some(1.0));
    assert_eq!((f.pump_travel, f.catch_travel), (0.1, 0.7));
    // At θ = π at rest with no force the cart does not accelerate (but for sin π ≠ 0 in
    // floating point); at 0.2 rad it does.
    assert!(f.pump_accel_g < 1e-12, "{}", f.pump_accel_g);
    assert!(f.catch_accel_g > 0.0);
    // Never near upright: all of it is pumping.
    traj.x.iter_mut().for_each(|x| x[1] = PI);
    let f = cartpole::phase_figures(&traj, &p, Pendulum::PointMass);
    assert_eq!((f.catch_start, f.catch_travel), (None, 0.0));
    assert_eq!(f.pump_travel, 0.7);
}

#[test]
fn the_default_dtau_is_the_middle_of_the_stable_range_with_the_lag() {
    use models::cartpole::{upright_growth_rate, CartPoleParams, Pendulum, FLOP_LAG};
    // With the 0.1 s actuator lag in the loop the upright is stable for Δτ in
    // [0.23, 0.30] s (0.01 s grid), and the default 0.26 s is its middle rounded down:
    // the rule of the plant scan (models/examples/cartpole_plants.rs).
    let p = CartPoleParams::default();
    let rate = |dtau: f64| {
        let cost = flop_runtime::CostSpec {
            dtau,
            ..CartPole::default_cost()
        };
        upright_growth_rate(&p, Pendulum::PointMass, &cost, FLOP_LAG).expect("rate")
    };
    for dtau in [0.23, 0.26, 0.30] {
        assert!(rate(dtau) < 0.0, "Δτ {dtau}: {}", rate(dtau));
    }
    for dtau in [0.22, 0.31] {
        assert!(rate(dtau) > 0.0, "Δτ {dtau}: {}", rate(dtau));
    }
    // Its slowest mode is slow: the catch brings the cart back over many seconds.
    assert!(rate(0.26) > -0.2, "{}", rate(0.26));
}
