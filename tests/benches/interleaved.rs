//! Interleaved timing of the control step's variants: A B C … A B C … in one process,
//! each pass over the same 1,024 pre-generated states, then medians and ratios. A host
//! that steals the CPU for a second slows every variant of the rounds it hits alike, so
//! the ratios hold where criterion's sequential runs drift.
//!
//! `cargo bench -p tests --bench interleaved [-- ROUNDS] [cartpole|scalar|car|rigid13|nmpc|guard|estimator|obstacles|laps|catamaran|rocket|microrobot|arm …]`
//! (default 400 rounds, every model; the NMPC section runs ROUNDS / 40 rounds, at least
//! 5, of passes that take about a second each).

#[path = "reference/cartpole.rs"]
mod reference;

#[path = "reference/car.rs"]
mod car_states;

#[path = "reference/fresh_step.rs"]
mod fresh_step;
use fresh_step::step_from_target;

/// The car's num-dual transcription from the test suite (`tests/tests/common`); it
/// names the oracle as `super::oracle`, which is the crate root here.
#[allow(dead_code)]
#[path = "../tests/common/car.rs"]
mod car_transcribed;
/// The catamaran's num-dual transcription, from the test suite.
#[allow(dead_code)]
#[path = "../tests/common/catamaran.rs"]
mod catamaran_transcribed;
/// The micro-robot's num-dual transcription, from the test suite (it names the
/// rocket's as `super::rocket`).
#[allow(dead_code)]
#[path = "../tests/common/microrobot.rs"]
mod microrobot_transcribed;
#[allow(dead_code)]
#[path = "../tests/common/oracle.rs"]
mod oracle;
/// The 13-state rigid body and its num-dual transcription, from the test suite.
#[allow(dead_code)]
#[path = "../tests/common/rigid_body.rs"]
mod rigid_body;
/// The rocket's num-dual transcription, from the test suite.
#[allow(dead_code)]
#[path = "../tests/common/rocket.rs"]
mod rocket_transcribed;
use rocket_transcribed as rocket;

use std::hint::black_box;
use std::time::Instant;

use flop_runtime::sim::{step, Integrator};
use flop_runtime::{linalg, lqr_design, Controller, FlopController, Plant, SVector, Shift};
use models::car::bike::Bike;
use models::car::cornering;
use models::car::cruise::{self, Limits};
use models::cartpole::{catch_cost, CartPole};
use models::scalar::ScalarTanh;
use num_dual::{first_derivative, gradient, jacobian, Dual64, DualNum, DualSVec64};
use oracle::Transcribed;
use reference::{
    eq84_cost, finite_differences, floor, hand_written, hand_written_generic_solve, num_dual,
    states, Shared,
};

const STATES: usize = 1024;

type Pass<'a> = Box<dyn FnMut() -> f64 + 'a>;

/// Runs `rounds` rounds of every variant in turn; returns ns per state (each pass covers
/// `per_pass` states), one Vec per variant.
fn interleave(variants: &mut [(&str, Pass)], rounds: usize, per_pass: usize) -> Vec<Vec<f64>> {
    let mut samples = vec![Vec::with_capacity(rounds); variants.len()];
    let mut sink = 0.0;
    for _ in 0..rounds {
        for (k, (_, pass)) in variants.iter_mut().enumerate() {
            let start = Instant::now();
            sink += pass();
            samples[k].push(start.elapsed().as_nanos() as f64 / per_pass as f64);
        }
    }
    black_box(sink);
    samples
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Prints median, 10 % and 90 % per variant, and its ratios to the variants at `base`
/// and `floor`. A ratio is the median over rounds of the two variants' times in that
/// round: the variants of one round ran within milliseconds of each other, under the
/// same host, so a round the host slowed down slows both sides of its ratio alike,
/// where a ratio of overall medians would mix slowed and quiet rounds.
fn report(
    title: &str,
    variants: &[(&str, Pass)],
    samples: &mut [Vec<f64>],
    base: usize,
    floor: usize,
) {
    let paired = |k: usize, to: usize| {
        let mut r: Vec<f64> = samples[k]
            .iter()
            .zip(&samples[to])
            .map(|(a, b)| a / b)
            .collect();
        quantile(&mut r, 0.5)
    };
    let ratios: Vec<(f64, f64)> = (0..variants.len())
        .map(|k| (paired(k, base), paired(k, floor)))
        .collect();
    println!("\n{title}");
    println!(
        "{:<44} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "variant", "median ns", "10 %", "90 %", "÷ base", "÷ floor"
    );
    for (k, (name, _)) in variants.iter().enumerate() {
        let median = quantile(&mut samples[k], 0.5);
        println!(
            "{:<44} {:>9.1} {:>9.1} {:>9.1} {:>9.2} {:>9.2}",
            name,
            median,
            quantile(&mut samples[k], 0.1),
            quantile(&mut samples[k], 0.9),
            ratios[k].0,
            ratios[k].1
        );
    }
}

fn cartpole(rounds: usize) {
    let plant = CartPole::default();
    let cost = eq84_cost();
    let shared = Shared::new(plant.params, &cost);
    let shift = Shift::new(shared.g);
    let xs = states(STATES);
    let mut eq84 = FlopController::new(plant, cost).expect("controller");
    let (mut retarget, mut moving, mut heavier, mut obstacle, mut recost) = (
        eq84.clone(),
        eq84.clone(),
        eq84.clone(),
        eq84.clone(),
        eq84.clone(),
    );
    let (mut redtau, mut recost_and_target) = (eq84.clone(), eq84.clone());
    let mut eq97 = FlopController::new(plant, CartPole::default_cost()).expect("controller");
    // The swing-up study's LQR (the energy method's catch): what a linear feedback costs.
    let mut lqr = lqr_design(&plant, &catch_cost())
        .expect("an LQR design")
        .controller;
    let sum = |f: &mut dyn FnMut(&SVector<f64, 4>) -> f64| {
        xs.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let u = SVector::from([1.0]);
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "(a) hand-written, structured solve",
            Box::new(|| sum(&mut |x| hand_written(&shared, x).unwrap_or(0.0))),
        ),
        (
            "(a') hand-written Jacobians, generic solve",
            Box::new(|| sum(&mut |x| hand_written_generic_solve(&shared, x).unwrap_or(0.0))),
        ),
        (
            "generated eq 84 step (FlopController)",
            Box::new(|| sum(&mut |x| eq84.control(x).map_or(0.0, |u| u[0]))),
        ),
        (
            "(b) num-dual at run time",
            Box::new(|| sum(&mut |x| num_dual(&shared, x).unwrap_or(0.0))),
        ),
        (
            "(c) central finite differences",
            Box::new(|| sum(&mut |x| finite_differences(&shared, &plant, x).unwrap_or(0.0))),
        ),
        (
            "(d) floor: φ and g alone",
            Box::new(|| sum(&mut |x| floor(&plant, x))),
        ),
        (
            "generated fused evaluation (φ, Φ, h, γ)",
            Box::new(|| sum(&mut |x| black_box(plant.fused(x)).phi_jacobian[(3, 1)])),
        ),
        (
            "generated eq 97 step (S-weighted)",
            Box::new(|| sum(&mut |x| eq97.control(x).map_or(0.0, |u| u[0]))),
        ),
        (
            "LQR step, u = u_T - K (x - x_T)",
            Box::new(|| sum(&mut |x| lqr.control(0.0, x).map_or(0.0, |u| u[0]))),
        ),
        (
            "generated math alone: fused + planned solve",
            Box::new(|| {
                sum(&mut |x| {
                    // What the controller adds to this is its checks: finite state,
                    // pivot ratio, finite output.
                    let e = plant.fused(x);
                    let rhs = SVector::from(shared.q).component_mul(x) + e.penalty_gradient;
                    let (l, _) = plant.solve_shifted_transpose(&e.phi_jacobian, shift, &rhs);
                    shared.r_inv * (shared.b2 * l[2] + shared.b3 * l[3])
                })
            }),
        ),
        (
            "simulation step, RK4",
            Box::new(|| sum(&mut |x| step(&plant, Integrator::Rk4, 1e-3, x, &u, &|_| 0.0).0[1])),
        ),
        // The changes while running, one per state, each between two values so that
        // every call does its work: what a moving target, a moving obstacle, a mass that
        // burns off or a new phase costs beside a step.
        (
            "set_target (u_T, B, 𝒜 re-made)",
            Box::new(|| {
                sum(&mut |x| {
                    retarget
                        .set_target(SVector::from([x[0], 0.0, 0.0, 0.0]))
                        .unwrap();
                    retarget.target_input()[0]
                })
            }),
        ),
        (
            "set_reference (moving target, feed-forward)",
            Box::new(|| {
                sum(&mut |x| {
                    moving
                        .set_reference(
                            SVector::from([x[0], 0.0, x[2], 0.0]),
                            SVector::from([x[2], 0.0, 0.0, 0.0]),
                        )
                        .unwrap()
                })
            }),
        ),
        (
            "set_params, m_cart (dynamics: re-made)",
            Box::new(|| {
                sum(&mut |x| {
                    heavier
                        .update_params(|p| p.m_cart = 1.0 + 0.1 * x[0].abs())
                        .unwrap();
                    heavier.target_input()[0]
                })
            }),
        ),
        (
            "set_params, k1 (penalty only: copied)",
            Box::new(|| {
                sum(&mut |x| {
                    obstacle.update_params(|p| p.k1 = 80.0 + x[0]).unwrap();
                    obstacle.params().k1
                })
            }),
        ),
        (
            "set_cost, Q (Q checked; R⁻¹, u_T, B, 𝒜 kept)",
            Box::new(|| {
                sum(&mut |x| {
                    let mut c = cost;
                    c.q[(0, 0)] = 10.0 + x[0].abs();
                    recost.set_cost(c).unwrap();
                    recost.g()[(0, 0)]
                })
            }),
        ),
        (
            "set_cost, Δτ (nothing re-checked but Δτ)",
            Box::new(|| {
                sum(&mut |x| {
                    let mut c = cost;
                    c.dtau = 0.2 + 0.01 * x[0].abs();
                    redtau.set_cost(c).unwrap();
                    redtau.g()[(0, 0)]
                })
            }),
        ),
        (
            "set_cost, Q and the target (u_T, B, 𝒜 re-made)",
            Box::new(|| {
                sum(&mut |x| {
                    let mut c = cost;
                    c.q[(0, 0)] = 10.0 + x[0].abs();
                    c.target[0] = x[0];
                    recost_and_target.set_cost(c).unwrap();
                    recost_and_target.g()[(0, 0)]
                })
            }),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!(
            "cart-pole, eq 84 step and neighbours: {rounds} interleaved rounds × {STATES} states"
        ),
        &variants,
        &mut samples,
        0,
        5,
    );
}

fn scalar(rounds: usize) {
    let plant = ScalarTanh::default();
    let cost = ScalarTanh::default_cost();
    let xs: Vec<SVector<f64, 1>> = (0..STATES)
        .map(|k| SVector::from([-3.0 + 6.0 * k as f64 / STATES as f64]))
        .collect();
    let mut flop = FlopController::new(plant, cost).expect("controller");
    let (q, r_inv, g, x_t) = (
        cost.q[(0, 0)],
        1.0 / cost.r[(0, 0)],
        -1.0 / cost.dtau,
        cost.target[0],
    );
    let u_t = flop.target_input()[0];
    let sum = |f: &mut dyn FnMut(&SVector<f64, 1>) -> f64| {
        xs.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    // num-dual: φ' at run time, then the same 1 × 1 "solve".
    let by_num_dual = |x: &SVector<f64, 1>| {
        let (_, d) = first_derivative(|y: Dual64| y * y.tanh(), x[0]);
        let (lambda, _) = linalg::solve(
            SVector::from([d + g]).transpose(),
            SVector::from([q * (x[0] - x_t)]),
        );
        u_t + r_inv * lambda[0]
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "generated eq 84 step (FlopController)",
            Box::new(|| sum(&mut |x| flop.control(x).map_or(0.0, |u| u[0]))),
        ),
        (
            "(b) num-dual at run time",
            Box::new(|| sum(&mut |x| by_num_dual(x))),
        ),
        (
            "(d) floor: φ alone",
            Box::new(|| sum(&mut |x| plant.drift(x)[0])),
        ),
        (
            "generated fused evaluation",
            Box::new(|| sum(&mut |x| plant.fused(x).phi_jacobian[(0, 0)])),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("scalar plant: {rounds} interleaved rounds × {STATES} states (ratios to the generated step)"),
        &variants,
        &mut samples,
        0,
        2,
    );
}

/// φ + C, Φ, h and γ by num-dual at run time from the hand transcription: what the
/// generated fused evaluation replaces. Returns one entry of each, so that none is
/// optimised away.
fn fused_by_num_dual<P: Transcribed<N, M>, const N: usize, const M: usize>(
    plant: &P,
    x: &SVector<f64, N>,
) -> f64 {
    let zero_u = SVector::<DualSVec64<N>, M>::from_element(DualSVec64::from_re(0.0));
    let (drift, phi) = jacobian(|xd: SVector<DualSVec64<N>, N>| plant.f(&xd, &zero_u), x);
    let x_const = x.map(DualSVec64::<M>::from_re);
    let (_, h) = jacobian(
        |ud: SVector<DualSVec64<M>, M>| plant.f(&x_const, &ud),
        &SVector::<f64, M>::zeros(),
    );
    let (_, gamma) = gradient(|xd: SVector<DualSVec64<N>, N>| plant.g(&xd), x);
    drift[N - 1] + phi[(N - 1, N - 1)] + h[(N - 1, M - 1)] + gamma[N - 1]
}

/// The car's plants: the generated fused evaluation against num-dual on the same
/// equations, against the floor (f(x, 0) and g(x) alone), and a control step.
fn car(rounds: usize) {
    let bike_states = car_states::bike_states(STATES);
    let cruise_states = car_states::cruise_states(STATES);
    let bike = Bike::default();
    let mut bike_flop = cornering::flop(bike, Bike::default_cost()).expect("controller");
    let cruiser = cruise::plant(Limits::Penalty);
    let cost = cruise::cruise_cost(&cruiser, 20.0).expect("an equilibrium");
    let mut cruise_flop = FlopController::new(cruiser, cost).expect("controller");
    // The closed loop's own sequence: the first 1,024 control instants (1 kHz) of the
    // scenario's acceleration, where the driving-limit penalty is active, each warm-started
    // from the previous input as in the loop.
    let scenario = cruise::run(Limits::Penalty).expect("the scenario runs");
    let per_period = (cruise::CONTROL_PERIOD / cruise::STEP).round() as usize;
    let along: Vec<SVector<f64, 3>> = scenario
        .x
        .iter()
        .step_by(per_period)
        .take(STATES)
        .copied()
        .collect();
    let high = cruise::cruise_cost(&cruiser, cruise::HIGH_SPEED).expect("an equilibrium");
    let mut cruise_loop = FlopController::new(cruiser, high).expect("controller");
    let over_bike = |f: &mut dyn FnMut(&SVector<f64, 9>) -> f64| {
        bike_states.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let over_cruise = |f: &mut dyn FnMut(&SVector<f64, 3>) -> f64| {
        cruise_states.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "bike: generated fused evaluation",
            Box::new(|| over_bike(&mut |x| black_box(bike.fused(x)).phi_jacobian[(5, 8)])),
        ),
        (
            "bike: num-dual φ, Φ, h, γ at run time",
            Box::new(|| over_bike(&mut |x| fused_by_num_dual(&bike, x))),
        ),
        (
            "bike: floor, f(x, 0) and g(x) alone",
            // black_box: every component counts, none may be optimised away.
            Box::new(|| {
                over_bike(&mut |x| black_box(bike.drift(x))[5] + black_box(bike.penalty(x)))
            }),
        ),
        (
            "bike: eq 84 step, re-linearised (cornering)",
            Box::new(|| over_bike(&mut |x| step_from_target(&mut bike_flop, x))),
        ),
        (
            "cruise: generated fused evaluation",
            Box::new(|| over_cruise(&mut |x| black_box(cruiser.fused(x)).phi_jacobian[(0, 1)])),
        ),
        (
            "cruise: num-dual φ, Φ, h, γ at run time",
            Box::new(|| over_cruise(&mut |x| fused_by_num_dual(&cruiser, x))),
        ),
        (
            "cruise: floor, f(x, 0) alone",
            Box::new(|| over_cruise(&mut |x| black_box(cruiser.drift(x))[0])),
        ),
        (
            "cruise: eq 110 step (Newton on g(u))",
            // Newton from u_T at every state; the next row has the warm starts of a
            // trajectory.
            Box::new(|| over_cruise(&mut |x| step_from_target(&mut cruise_flop, x))),
        ),
        (
            "cruise: eq 110 step along the scenario",
            Box::new(|| {
                cruise_loop.reset();
                along
                    .iter()
                    .map(|x| cruise_loop.control(black_box(x)).map_or(0.0, |u| u[0]))
                    .sum::<f64>()
            }),
        ),
    ];
    // Both plants in one interleaving; each reported against its own base and floor.
    let mut samples = interleave(&mut variants, rounds, STATES);
    let (bike_samples, cruise_samples) = samples.split_at_mut(4);
    report(
        &format!("bike (9 states): {rounds} interleaved rounds × {STATES} states (÷ base: the generated fused evaluation)"),
        &variants[..4],
        bike_samples,
        0,
        2,
    );
    report(
        &format!("cruise (3 states): {rounds} interleaved rounds × {STATES} states (÷ base: the generated fused evaluation)"),
        &variants[4..],
        cruise_samples,
        0,
        2,
    );
}

fn main() {
    // `cargo bench` passes `--bench`; a number is the round count.
    let rounds = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(400);
    // Any other word picks the models to run (`cartpole`, `scalar`, `car`); none runs all.
    let picked: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| {
            [
                "cartpole",
                "scalar",
                "car",
                "rigid13",
                "nmpc",
                "guard",
                "estimator",
                "obstacles",
                "laps",
                "catamaran",
                "rocket",
                "microrobot",
                "arm",
            ]
            .contains(&a.as_str())
        })
        .collect();
    let runs = |name: &str| picked.is_empty() || picked.iter().any(|p| p == name);
    if runs("cartpole") {
        cartpole(rounds);
    }
    if runs("scalar") {
        scalar(rounds);
    }
    if runs("car") {
        car(rounds);
    }
    if runs("rigid13") {
        rigid13(rounds);
    }
    if runs("nmpc") {
        nmpc(rounds);
    }
    if runs("guard") {
        guard(rounds);
    }
    if runs("estimator") {
        estimator(rounds);
    }
    if runs("obstacles") {
        obstacles(rounds);
    }
    if runs("laps") {
        laps(rounds);
    }
    if runs("catamaran") {
        catamaran(rounds);
    }
    if runs("rocket") {
        rocket(rounds);
    }
    if runs("microrobot") {
        microrobot(rounds);
    }
    if runs("arm") {
        arm(rounds);
    }
}

/// The micro-robot (13 states, the SSND robot with the direction penalty on): the
/// generated fused evaluation against num-dual on the hand transcription and the floor,
/// the eq 84 step re-linearised about the state and the last force (eq 149-150), and
/// the pilot's whole step (the reference sampled, the direction's target set, the
/// controller re-targeted, the step), over random states in the pool.
fn microrobot(rounds: usize) {
    use flop_runtime::InputLinearisation;
    use models::microrobot::paths::PathShape;
    use models::microrobot::pilot::{Pilot, Tuning};
    use models::microrobot::{MicroRobot, N};
    use oracle::Transcribed as _;
    use rand::SeedableRng;
    let robot = microrobot_transcribed::exercised();
    let mut rng = rand::rngs::StdRng::seed_from_u64(29);
    let xs: Vec<SVector<f64, N>> = (0..STATES).map(|_| robot.sample(&mut rng).0).collect();
    let mut flop = FlopController::with_input_reference(
        robot,
        MicroRobot::default_cost(),
        InputLinearisation::EveryStep,
        SVector::zeros(),
    )
    .expect("controller");
    let path = PathShape::Spatial.reference(0.0, 35.0).expect("path");
    let mut pilot = Pilot::new(robot, &Tuning::default(), path, true).expect("pilot");
    let over = |f: &mut dyn FnMut(&SVector<f64, N>) -> f64| {
        xs.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "microrobot: generated fused evaluation",
            Box::new(|| over(&mut |x| black_box(robot.fused(x)).phi_jacobian[(11, 3)])),
        ),
        (
            "microrobot: num-dual φ, Φ, h, γ at run time",
            Box::new(|| over(&mut |x| fused_by_num_dual(&robot, x))),
        ),
        (
            "microrobot: floor, f(x, 0) and g(x) alone",
            Box::new(|| over(&mut |x| black_box(robot.drift(x))[11] + black_box(robot.penalty(x)))),
        ),
        (
            "microrobot: eq 84 step, re-linearised",
            Box::new(|| over(&mut |x| step_from_target(&mut flop, x))),
        ),
        (
            "microrobot: the pilot's step (reference, direction target, step)",
            Box::new(|| {
                over(&mut |x| black_box(pilot.control(17.0, x).map_or(f64::NAN, |u| u[0])))
            }),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("microrobot (13 states): {rounds} interleaved rounds × {STATES} states (÷ base: the generated fused evaluation)"),
        &variants,
        &mut samples,
        0,
        2,
    );
}

/// The rocket (14 states with its three actuator states; three engines lit, a wind,
/// every penalty on): the generated fused evaluation against num-dual on the hand
/// transcription, the floor, the re-linearised eq 84 step, and the landing baseline's
/// step, over random states from the ground to 100 km.
fn rocket(rounds: usize) {
    use flop_runtime::InputLinearisation;
    use models::rocket::{Rocket, N};
    use oracle::Transcribed as _;
    use rand::SeedableRng;
    let stage = rocket_transcribed::exercised();
    let mut rng = rand::rngs::StdRng::seed_from_u64(23);
    let xs: Vec<SVector<f64, N>> = (0..STATES).map(|_| stage.sample(&mut rng).0).collect();
    let mut flop = FlopController::with_input_reference(
        stage,
        Rocket::default_cost(),
        InputLinearisation::EveryStep,
        SVector::zeros(),
    )
    .expect("controller");
    let landing = models::rocket::landing::Landing::nominal();
    let mut baseline = models::rocket::baseline::HoverslamPilot::new(
        models::rocket::baseline::Hoverslam::default(),
        models::rocket::landing::plant(&landing),
        landing.tuning.clone(),
    );
    let over = |f: &mut dyn FnMut(&SVector<f64, N>) -> f64| {
        xs.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "rocket: generated fused evaluation",
            Box::new(|| over(&mut |x| black_box(stage.fused(x)).phi_jacobian[(11, 3)])),
        ),
        (
            "rocket: num-dual φ, Φ, h, γ at run time",
            Box::new(|| over(&mut |x| fused_by_num_dual(&stage, x))),
        ),
        (
            "rocket: floor, f(x, 0) and g(x) alone",
            Box::new(|| over(&mut |x| black_box(stage.drift(x))[11] + black_box(stage.penalty(x)))),
        ),
        (
            "rocket: eq 84 step, re-linearised",
            Box::new(|| over(&mut |x| step_from_target(&mut flop, x))),
        ),
        (
            "rocket: baseline step (profile throttle, PD attitude)",
            Box::new(|| {
                over(&mut |x| black_box(baseline.control(0.0, x).map_or(f64::NAN, |u| u[0])))
            }),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("rocket (17 states): {rounds} interleaved rounds × {STATES} states (÷ base: the generated fused evaluation)"),
        &variants,
        &mut samples,
        0,
        2,
    );
}

/// The catamaran (12 states with its four actuator states, both ships' azimuth bumps
/// on): the generated fused evaluation against num-dual on the hand transcription, the
/// floor, and the re-linearised eq 84 step, over random states of the mission's range.
fn catamaran(rounds: usize) {
    use flop_runtime::InputLinearisation;
    use models::catamaran::Catamaran;
    use oracle::Transcribed as _;
    use rand::SeedableRng;
    let mut boat = Catamaran::default();
    boat.params.ship1_k = 1.0e4;
    boat.params.ship2_k = 1.0e4;
    let mut rng = rand::rngs::StdRng::seed_from_u64(17);
    let xs: Vec<SVector<f64, 12>> = (0..STATES).map(|_| boat.sample(&mut rng).0).collect();
    let mut flop = FlopController::with_input_reference(
        boat,
        Catamaran::default_cost(),
        InputLinearisation::EveryStep,
        SVector::zeros(),
    )
    .expect("controller");
    let over = |f: &mut dyn FnMut(&SVector<f64, 12>) -> f64| {
        xs.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "catamaran: generated fused evaluation",
            Box::new(|| over(&mut |x| black_box(boat.fused(x)).phi_jacobian[(5, 3)])),
        ),
        (
            "catamaran: num-dual φ, Φ, h, γ at run time",
            Box::new(|| over(&mut |x| fused_by_num_dual(&boat, x))),
        ),
        (
            "catamaran: floor, f(x, 0) and g(x) alone",
            Box::new(|| over(&mut |x| black_box(boat.drift(x))[5] + black_box(boat.penalty(x)))),
        ),
        (
            "catamaran: eq 84 step, re-linearised",
            Box::new(|| over(&mut |x| step_from_target(&mut flop, x))),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("catamaran (12 states): {rounds} interleaved rounds × {STATES} states (÷ base: the generated fused evaluation)"),
        &variants,
        &mut samples,
        0,
        2,
    );
}

/// The lap controller's whole step on Monza (locating the car and its preview point on
/// the centre line, choosing the manoeuvre, handing the penalty the road, the power
/// limit, then the eq 84 step) against the bike's fused evaluation and its bare step,
/// over the car states of the bench placed along the start straight and into the
/// Rettifilo.
fn laps(rounds: usize) {
    use flop_runtime::Controller;
    use models::car::laps::{
        LapController, LAP_TUNING, MONZA_RULE, MONZA_START_SPEED, TRACK_WIDTH,
    };
    let track = models::car::track::monza(TRACK_WIDTH).expect("Monza");
    let plan = MONZA_RULE
        .plan(&track, &LAP_TUNING, MONZA_START_SPEED)
        .expect("plan");
    let mut bike_states = car_states::bike_states(STATES);
    for (k, x) in bike_states.iter_mut().enumerate() {
        // 700-1,000 m from the line, up to 2 m off the centre line.
        x[0] = 700.0 + 300.0 * k as f64 / STATES as f64;
        x[1] = -2.0 + 4.0 * ((k * 37) % STATES) as f64 / STATES as f64;
    }
    let mut lap =
        LapController::new(track, plan, LAP_TUNING, &bike_states[0]).expect("lap controller");
    let bare = Bike::default();
    let mut bare_flop = cornering::flop(bare, Bike::default_cost()).expect("controller");
    let over = |f: &mut dyn FnMut(&SVector<f64, 9>) -> f64| {
        bike_states.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "bike: generated fused evaluation",
            Box::new(|| over(&mut |x| black_box(bare.fused(x)).penalty_gradient[0])),
        ),
        (
            "lap controller: supervisor and eq 84 step",
            Box::new(|| over(&mut |x| lap.control(0.0, x).map_or(f64::NAN, |u| u[0]))),
        ),
        (
            "bike: eq 84 step, re-linearised",
            Box::new(|| over(&mut |x| step_from_target(&mut bare_flop, x))),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("the lap controller on Monza (9 states): {rounds} interleaved rounds × {STATES} states (÷ base: the bike's fused evaluation; ÷ floor here: the bike's bare eq 84 step)"),
        &variants,
        &mut samples,
        0,
        2,
    );
}

/// The bike with the traffic terms of the obstacle scenarios on (lane, yaw damping, road
/// edges, cruise and both obstacle bumps), against the cornering bike whose traffic
/// terms are off (a comparison each), over the car states of the bench. What a term
/// costs does not depend on where the obstacles are.
fn obstacles(rounds: usize) {
    use models::car::obstacles::{frontal, plant};
    let bike_states = car_states::bike_states(STATES);
    let mut laden = plant(&frontal());
    let p = &mut laden.params;
    (p.w_obs1, p.obs1_x, p.obs1_y, p.obs1_psi, p.obs1_speed) = (1e6, 40.0, 2.0, 3.1, 15.0);
    (p.w_obs2, p.obs2_x, p.obs2_y, p.obs2_psi, p.obs2_speed) = (1e6, -20.0, -5.0, 1.0, 10.0);
    let bare = Bike::default();
    let mut laden_flop = cornering::flop(laden, Bike::default_cost()).expect("controller");
    let mut bare_flop = cornering::flop(bare, Bike::default_cost()).expect("controller");
    let over = |f: &mut dyn FnMut(&SVector<f64, 9>) -> f64| {
        bike_states.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "laden: generated fused evaluation",
            Box::new(|| over(&mut |x| black_box(laden.fused(x)).penalty_gradient[0])),
        ),
        (
            "bare: generated fused evaluation",
            Box::new(|| over(&mut |x| black_box(bare.fused(x)).penalty_gradient[0])),
        ),
        (
            "laden: floor, f(x, 0) and g(x) alone",
            Box::new(|| over(&mut |x| black_box(laden.drift(x))[5] + black_box(laden.penalty(x)))),
        ),
        (
            "laden: eq 84 step, re-linearised",
            Box::new(|| over(&mut |x| step_from_target(&mut laden_flop, x))),
        ),
        (
            "bare: eq 84 step, re-linearised",
            Box::new(|| over(&mut |x| step_from_target(&mut bare_flop, x))),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("bike with the traffic terms (9 states): {rounds} interleaved rounds × {STATES} states (÷ base: the laden fused evaluation)"),
        &variants,
        &mut samples,
        0,
        2,
    );
}

/// The extended Kalman filter of the 9-state bike: its prediction over 1 ms (one and
/// four Runge-Kutta steps) and its updates by a one-component (gyroscope) and a
/// two-component (GPS) reading, against the plant's fused evaluation, over the car
/// states of the bench.
fn estimator(rounds: usize) {
    use flop_runtime::{Ekf, SMatrix, StateMeasurement};
    let bike = Bike::default();
    let xs = car_states::bike_states(STATES);
    let u = SVector::from([0.05, 50.0, 50.0]);
    let p0 = SMatrix::<f64, 9, 9>::identity() * 0.01;
    let qc = SMatrix::<f64, 9, 9>::identity() * 1e-3;
    let filter = Ekf::new(bike, xs[0], p0, qc).expect("filter");
    let mut predict1 = filter.clone();
    let mut predict4 = filter.clone().with_substeps(4).expect("substeps");
    let (mut gyro_filter, mut gps_filter) = (filter.clone(), filter);
    let gyro = StateMeasurement::<9, 1>::new::<Bike, 3>([5], [0.005]).expect("sensor");
    let gps = StateMeasurement::<9, 2>::new::<Bike, 3>([0, 1], [0.3, 0.3]).expect("sensor");
    let over = |f: &mut dyn FnMut(&SVector<f64, 9>) -> f64| {
        xs.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    // Each pass starts every filter from the state at hand, so the passes repeat.
    let reset = |ekf: &mut Ekf<Bike, 9, 3>, x: &SVector<f64, 9>| {
        ekf.reset(*x, p0).expect("reset");
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "estimator: the bike's fused evaluation",
            Box::new(|| over(&mut |x| black_box(bike.fused(x)).phi_jacobian[(5, 4)])),
        ),
        (
            "estimator: predict 1 ms, one RK4 step",
            Box::new(|| {
                over(&mut |x| {
                    reset(&mut predict1, x);
                    predict1
                        .predict(&u, 1e-3)
                        .map_or(0.0, |_| predict1.estimate()[3])
                })
            }),
        ),
        (
            "estimator: predict 1 ms, four RK4 steps",
            Box::new(|| {
                over(&mut |x| {
                    reset(&mut predict4, x);
                    predict4
                        .predict(&u, 1e-3)
                        .map_or(0.0, |_| predict4.estimate()[3])
                })
            }),
        ),
        (
            "estimator: update, gyroscope (1 value)",
            Box::new(|| {
                over(&mut |x| {
                    reset(&mut gyro_filter, x);
                    gyro_filter
                        .update(&gyro, &SVector::from([x[5] + 1e-3]))
                        .map_or(0.0, |i| i.nis)
                })
            }),
        ),
        (
            "estimator: update, GPS (2 values)",
            Box::new(|| {
                over(&mut |x| {
                    reset(&mut gps_filter, x);
                    gps_filter
                        .update(&gps, &SVector::from([x[0] + 0.1, x[1] - 0.1]))
                        .map_or(0.0, |i| i.nis)
                })
            }),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("estimator (the bike, 9 states): {rounds} interleaved rounds × {STATES} states (÷ base: the fused evaluation)"),
        &variants,
        &mut samples,
        0,
        0,
    );
}

flop_runtime::plant! {
    /// The obstacle's data, shared by the three rovers below.
    shared obstacle_data {
        params { x_obs: 10.0, y_obs: 1.0, width: 2.0 }
        /// The obstacle's Gaussian hill, of height 1.
        fn hill(x, y, x_obs, y_obs, width) =
            (-((x - x_obs).powi(2) + (y - y_obs).powi(2)) / (2.0 * width.powi(2))).exp();
    }
    /// A point-mass rover with no obstacle term: the baseline.
    pub RoverBare {
        state { x, y, vx, vy }
        input { fx, fy }
        dynamics { der(x) = vx; der(y) = vy; der(vx) = fx; der(vy) = fy; }
        cost { target { x: 20.0 } Q = diag(4.0, 4.0, 4.0, 4.0); R = diag(1.0, 1.0); dtau = 0.5; }
    }
    /// The rover with the obstacle as a guarded term, skipped while `w_obs` = 0.
    pub RoverGuarded {
        params { w_obs: 0.0 }
        state { x, y, vx, vy }
        input { fx, fy }
        dynamics { der(x) = vx; der(y) = vy; der(vx) = fx; der(vy) = fy; }
        cost {
            target { x: 20.0 } Q = diag(4.0, 4.0, 4.0, 4.0); R = diag(1.0, 1.0); dtau = 0.5;
            penalty obstacle = w_obs * hill(x, y, x_obs, y_obs, width);
        }
    }
    /// The same term weighted by a parameter but unnamed, so never guarded: what a
    /// switched-off obstacle cost before guards.
    pub RoverWeighted {
        params { w_obs: 0.0 }
        state { x, y, vx, vy }
        input { fx, fy }
        dynamics { der(x) = vx; der(y) = vy; der(vx) = fx; der(vy) = fy; }
        cost {
            target { x: 20.0 } Q = diag(4.0, 4.0, 4.0, 4.0); R = diag(1.0, 1.0); dtau = 0.5;
            penalty = w_obs * hill(x, y, x_obs, y_obs, width);
        }
    }
}

/// A penalty term switched off by its weight: the eq 84 step of a rover with no
/// obstacle term, with a guarded term off and on, and with the same term unguarded and
/// weighted 0, over states around the obstacle.
/// Offset-free control on the two-link arm (6 states, 2 of them disturbances): the
/// fused evaluation, the eq 84 step where the disturbance estimate is the target's
/// (nothing to follow), the step where it moves every period (the operating point
/// re-made each step, as under an EKF), and `Integral`'s step (its target shifted each
/// step), over random states near the goal.
fn arm(rounds: usize) {
    use flop_runtime::Integral;
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(36);
    let model = arm::Arm::default();
    let cost = arm::weights_at(&model, [0.5, 1.1]);
    let moving: Vec<SVector<f64, 6>> = (0..STATES)
        .map(|_| {
            SVector::from([
                0.5 + rng.gen_range(-0.3..0.3),
                1.1 + rng.gen_range(-0.3..0.3),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-2.0..2.0),
                rng.gen_range(-0.5..0.5),
            ])
        })
        .collect();
    let fixed: Vec<SVector<f64, 6>> = moving
        .iter()
        .map(|x| SVector::from([x[0], x[1], x[2], x[3], -1.27, 0.02]))
        .collect();
    let mut still = FlopController::new(model, cost).expect("controller");
    let mut following = FlopController::new(model, cost).expect("controller");
    let mut integral = Integral::new(
        FlopController::new(model, cost).expect("controller"),
        [true, true, false, false, false, false],
        0.5,
    )
    .expect("integral");
    let mut t = 0.0;
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "arm: fused evaluation",
            Box::new(|| {
                moving
                    .iter()
                    .map(|x| black_box(model.fused(black_box(x))).drift[3])
                    .sum::<f64>()
            }),
        ),
        (
            "arm: eq 84 step, disturbance estimate still",
            Box::new(|| {
                fixed
                    .iter()
                    .map(|x| still.control(black_box(x)).map_or(0.0, |u| u[0]))
                    .sum::<f64>()
            }),
        ),
        (
            "arm: eq 84 step, disturbance estimate moving",
            Box::new(|| {
                moving
                    .iter()
                    .map(|x| following.control(black_box(x)).map_or(0.0, |u| u[0]))
                    .sum::<f64>()
            }),
        ),
        (
            "arm: Integral step (target shifted each step)",
            Box::new(|| {
                fixed
                    .iter()
                    .map(|x| {
                        t += 1e-3;
                        integral.control(t, black_box(x)).map_or(0.0, |u| u[0])
                    })
                    .sum::<f64>()
            }),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("arm (6 states, 2 disturbances): {rounds} interleaved rounds × {STATES} states (÷ base: the step with the estimate still; ÷ floor: the fused evaluation)"),
        &variants,
        &mut samples,
        1,
        0,
    );
}

fn guard(rounds: usize) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(15);
    let xs: Vec<SVector<f64, 4>> = (0..STATES)
        .map(|_| {
            SVector::from([
                rng.gen_range(0.0..20.0),
                rng.gen_range(-3.0..3.0),
                rng.gen_range(-2.0..2.0),
                rng.gen_range(-2.0..2.0),
            ])
        })
        .collect();
    let bare = RoverBare::default();
    let mut bare = FlopController::new(bare, RoverBare::default_cost()).expect("controller");
    let mut guarded_off =
        FlopController::new(RoverGuarded::default(), RoverGuarded::default_cost())
            .expect("controller");
    let mut on = RoverGuarded::default();
    on.params.w_obs = 600.0;
    let mut guarded_on = FlopController::new(on, RoverGuarded::default_cost()).expect("controller");
    let mut weighted_off =
        FlopController::new(RoverWeighted::default(), RoverWeighted::default_cost())
            .expect("controller");
    let over = |f: &mut dyn FnMut(&SVector<f64, 4>) -> f64| {
        xs.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "guard: eq 84 step, no obstacle term",
            Box::new(|| over(&mut |x| step_from_target(&mut bare, x))),
        ),
        (
            "guard: guarded term, off (w = 0)",
            Box::new(|| over(&mut |x| step_from_target(&mut guarded_off, x))),
        ),
        (
            "guard: guarded term, on (w = 600)",
            Box::new(|| over(&mut |x| step_from_target(&mut guarded_on, x))),
        ),
        (
            "guard: unguarded term weighted 0",
            Box::new(|| over(&mut |x| step_from_target(&mut weighted_off, x))),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("guard (a rover, 4 states): {rounds} interleaved rounds × {STATES} states (÷ base: no obstacle term)"),
        &variants,
        &mut samples,
        0,
        0,
    );
}

/// The 13-state rigid body (the MRI robot's structure): the generated fused evaluation
/// against num-dual on the same equations, the floor, and the step re-linearised every
/// step (h(x) is the quaternion's rotation), over states drawn as the derivative tests
/// draw them.
fn rigid13(rounds: usize) {
    use flop_runtime::InputLinearisation;
    use oracle::Transcribed as _;
    use rand::SeedableRng;
    let body = rigid_body::RigidBody13::default();
    let mut rng = rand::rngs::StdRng::seed_from_u64(13);
    let xs: Vec<SVector<f64, 13>> = (0..STATES).map(|_| body.sample(&mut rng).0).collect();
    let mut flop = FlopController::with_linearisation(
        body,
        rigid_body::RigidBody13::default_cost(),
        InputLinearisation::EveryStep,
    )
    .expect("controller");
    let over = |f: &mut dyn FnMut(&SVector<f64, 13>) -> f64| {
        xs.iter().map(|x| f(black_box(x))).sum::<f64>()
    };
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "rigid13: generated fused evaluation",
            Box::new(|| over(&mut |x| black_box(body.fused(x)).phi_jacobian[(8, 4)])),
        ),
        (
            "rigid13: num-dual φ, Φ, h, γ at run time",
            Box::new(|| over(&mut |x| fused_by_num_dual(&body, x))),
        ),
        (
            "rigid13: floor, f(x, 0) and g(x) alone",
            Box::new(|| over(&mut |x| black_box(body.drift(x))[8] + black_box(body.penalty(x)))),
        ),
        (
            "rigid13: eq 84 step, re-linearised",
            Box::new(|| over(&mut |x| step_from_target(&mut flop, x))),
        ),
    ];
    let mut samples = interleave(&mut variants, rounds, STATES);
    report(
        &format!("rigid13 (13 states): {rounds} interleaved rounds × {STATES} states (÷ base: the generated fused evaluation)"),
        &variants,
        &mut samples,
        0,
        2,
    );
}

/// The cart-pole swing-up: NMPC against FLOP, over the states an NMPC closed loop
/// visits from hanging (its first 10 s at the control instants: the swing-up, the catch
/// and the hold), in order, so that each NMPC pass repeats the warm starts of that loop.
fn nmpc(rounds: usize) {
    use flop_runtime::Nmpc;
    use models::cartpole::{nmpc_settings, wrap_angle, Case, Law, Run, CONTROL_PERIOD, STEP};
    let run = Run::case(Law::Nmpc, Case::Hanging);
    let (traj, _) = run.figures().expect("the NMPC swing-up runs");
    let every = (CONTROL_PERIOD / STEP).round() as usize;
    let xs: Vec<SVector<f64, 4>> = traj
        .x
        .iter()
        .step_by(every)
        .take(1000)
        .map(|x| SVector::from([x[0], wrap_angle(x[1]), x[2], x[3]]))
        .collect();
    let (plant, cost) = (CartPole::default(), CartPole::default_cost());
    let settings = nmpc_settings(&cost);
    let mut rti = settings;
    rti.max_iterations = 10;
    let mut full = Nmpc::new(plant, cost, settings).expect("nmpc");
    let mut short = Nmpc::new(plant, cost, rti).expect("nmpc");
    let probe = Nmpc::new(plant, cost, settings).expect("nmpc");
    let mut eq97 = FlopController::new(plant, cost).expect("controller");
    let mut eq84_cost = cost;
    eq84_cost.s = flop_runtime::SMatrix::zeros();
    let mut eq84 = FlopController::new(plant, eq84_cost).expect("controller");
    let plan = vec![0.1; settings.intervals];
    let evaluations = std::cell::Cell::new((0usize, 0usize, 0u64));
    let mut variants: Vec<(&str, Pass)> = vec![
        (
            "FLOP eq 97 step (the swing-up law)",
            Box::new(|| {
                xs.iter()
                    .map(|x| eq97.control(black_box(x)).map_or(0.0, |u| u[0]))
                    .sum()
            }),
        ),
        (
            "FLOP eq 84 step",
            Box::new(|| {
                xs.iter()
                    .map(|x| eq84.control(black_box(x)).map_or(0.0, |u| u[0]))
                    .sum()
            }),
        ),
        (
            "NMPC step: 1 s, ≤ 50 L-BFGS iterations",
            Box::new(|| {
                full.reset();
                let mut sum = 0.0;
                let (mut c, mut g, mut it) = (0, 0, 0);
                for x in &xs {
                    sum += full.control(black_box(x)).map_or(0.0, |u| u[0]);
                    if let Some(r) = full.last_report() {
                        (c, g, it) = (
                            c + r.cost_evaluations,
                            g + r.gradient_evaluations,
                            it + r.iterations,
                        );
                    }
                }
                evaluations.set((c, g, it));
                sum
            }),
        ),
        (
            "NMPC step: 1 s, ≤ 10 iterations",
            Box::new(|| {
                short.reset();
                xs.iter()
                    .map(|x| short.control(black_box(x)).map_or(0.0, |u| u[0]))
                    .sum()
            }),
        ),
        (
            "NMPC floor: one J and ∂J/∂u (prediction + adjoint)",
            Box::new(|| {
                xs.iter()
                    .map(|x| probe.objective(black_box(x), &plan).0)
                    .sum()
            }),
        ),
    ];
    let rounds = (rounds / 40).max(5);
    let mut samples = interleave(&mut variants, rounds, xs.len());
    report(
        &format!(
            "cart-pole swing-up, NMPC against FLOP: {rounds} interleaved rounds × {} states of the NMPC's closed loop (÷ base: FLOP eq 97)",
            xs.len()
        ),
        &variants,
        &mut samples,
        0,
        4,
    );
    let (c, g, it) = evaluations.get();
    let n = xs.len() as f64;
    println!(
        "NMPC (≤ 50 iterations) per step, mean over the loop: {:.1} iterations, {:.1} evaluations of J, {:.1} of ∂J/∂u",
        it as f64 / n,
        c as f64 / n,
        g as f64 / n
    );
}
