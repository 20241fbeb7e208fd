//! Criterion benchmarks of every model: the fused evaluation, one control step of each
//! law the model uses, and one simulation step (RK4), each over the same 1,024
//! pre-generated states so that branch prediction does not flatter the numbers.
//! Criterion's runs are sequential; for ratios on a shared machine prefer
//! `cargo bench -p tests --bench interleaved` (docs/performance.md).

#[path = "reference/cartpole.rs"]
mod reference;

#[path = "reference/car.rs"]
mod car_states;

#[path = "reference/fresh_step.rs"]
mod fresh_step;
use fresh_step::step_from_target;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use flop_runtime::sim::{step, Integrator};
use flop_runtime::{lqr_design, Controller, FlopController, LinearFeedback, Plant, SVector};
use models::car::bike::Bike;
use models::car::cornering;
use models::car::cruise::{self, Limits};
use models::cartpole::{catch_cost, CartPole, EnergySwingUp};
use models::scalar::{self as scalar_model, ScalarTanh};

const STATES: usize = 1024;

/// A control step over one state, returning the first input (errors count as 0).
type Law<'a, const N: usize> = (&'a str, Box<dyn FnMut(&SVector<f64, N>) -> f64 + 'a>);

/// One model's group: the fused evaluation, each law's control step, and one RK4 step of
/// `dt` under the constant input `u`, each over all of `xs`.
fn model_group<P: Plant<N, M>, const N: usize, const M: usize>(
    c: &mut Criterion,
    name: &str,
    plant: &P,
    xs: &[SVector<f64, N>],
    laws: Vec<Law<'_, N>>,
    (u, dt): (SVector<f64, M>, f64),
) {
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(xs.len() as u64));
    group.bench_function("fused", |b| {
        b.iter(|| {
            xs.iter()
                .map(|x| black_box(plant.fused(x)).drift[N - 1])
                .sum::<f64>()
        })
    });
    for (label, mut law) in laws {
        group.bench_function(label, |b| {
            b.iter(|| xs.iter().map(|x| law(black_box(x))).sum::<f64>())
        });
    }
    group.bench_function("sim step rk4", |b| {
        b.iter(|| {
            xs.iter()
                .map(|x| step(plant, Integrator::Rk4, dt, black_box(x), &u, &|_| 0.0).0[0])
                .sum::<f64>()
        })
    });
    group.finish();
}

fn scalar(c: &mut Criterion) {
    let plant = ScalarTanh::default();
    let xs: Vec<SVector<f64, 1>> = (0..STATES)
        .map(|k| SVector::from([-3.0 + 6.0 * k as f64 / STATES as f64]))
        .collect();
    let cost = ScalarTanh::default_cost();
    let mut flop = FlopController::new(plant, cost).expect("controller");
    // The LQR baseline of the scalar study (`models::scalar::run_lqr`).
    let mut lqr = LinearFeedback {
        gain: SVector::from([scalar_model::lqr_gain().expect("an LQR gain")]).transpose(),
        x_target: cost.target,
        u_target: *flop.target_input(),
    };
    let laws: Vec<Law<1>> = vec![
        (
            "control eq84",
            Box::new(|x| flop.control(x).map_or(0.0, |u| u[0])),
        ),
        (
            "control lqr",
            Box::new(|x| lqr.control(0.0, x).map_or(0.0, |u| u[0])),
        ),
    ];
    model_group(c, "scalar", &plant, &xs, laws, (SVector::from([0.5]), 1e-3));
}

fn cartpole(c: &mut Criterion) {
    let plant = CartPole::default();
    let xs = reference::states(STATES);
    let mut eq84 = FlopController::new(plant, reference::eq84_cost()).expect("controller");
    let mut eq97 = FlopController::new(plant, CartPole::default_cost()).expect("controller");
    // The baselines of the swing-up study: the energy method with its LQR catch, and
    // that LQR alone.
    let mut energy = EnergySwingUp::new(&plant).expect("the energy baseline");
    let mut lqr = lqr_design(&plant, &catch_cost())
        .expect("an LQR design")
        .controller;
    let laws: Vec<Law<4>> = vec![
        (
            "control eq84",
            Box::new(|x| eq84.control(x).map_or(0.0, |u| u[0])),
        ),
        (
            "control eq97",
            Box::new(|x| eq97.control(x).map_or(0.0, |u| u[0])),
        ),
        (
            "control energy+lqr",
            Box::new(|x| energy.control(0.0, x).map_or(0.0, |u| u[0])),
        ),
        (
            "control lqr",
            Box::new(|x| lqr.control(0.0, x).map_or(0.0, |u| u[0])),
        ),
    ];
    model_group(
        c,
        "cartpole",
        &plant,
        &xs,
        laws,
        (SVector::from([1.0]), 1e-3),
    );
}

fn cruise_group(c: &mut Criterion) {
    let plant = cruise::plant(Limits::Penalty);
    let xs = car_states::cruise_states(STATES);
    let cost = cruise::cruise_cost(&plant, 20.0).expect("an equilibrium");
    let mut eq110 = FlopController::new(plant, cost).expect("controller");
    let laws: Vec<Law<3>> = vec![(
        "control eq110",
        Box::new(|x| step_from_target(&mut eq110, x)),
    )];
    let u = SVector::from([100.0, 100.0]);
    model_group(c, "cruise", &plant, &xs, laws, (u, cruise::STEP));
}

fn bike_group(c: &mut Criterion) {
    let plant = Bike::default();
    let xs = car_states::bike_states(STATES);
    let mut flop = cornering::flop(plant, Bike::default_cost()).expect("controller");
    // The LQR baseline of the cornering study, at a steady 50 m turn at 15 m/s.
    let mut lqr = cornering::lqr(&plant, 50.0, 15.0).expect("an LQR design");
    let laws: Vec<Law<9>> = vec![
        (
            "control eq84 every step",
            Box::new(|x| step_from_target(&mut flop, x)),
        ),
        (
            "control lqr",
            Box::new(|x| lqr.control(0.0, x).map_or(0.0, |u| u[0])),
        ),
    ];
    let u = SVector::from([0.05, 100.0, 100.0]);
    model_group(c, "bike", &plant, &xs, laws, (u, cornering::STEP));
}

criterion_group!(benches, scalar, cartpole, cruise_group, bike_group);
criterion_main!(benches);
