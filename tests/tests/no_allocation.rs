//! The control step and the simulation step allocate nothing: a counting global
//! allocator watches them.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use flop_runtime::sim::step;
use flop_runtime::{
    Controller, FlopController, Integrator, Phase, Plant, SMatrix, SVector, Schedule, Switch,
};
use models::cartpole::CartPole;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

// SAFETY: every call is forwarded unchanged to the system allocator, which upholds
// `GlobalAlloc`'s contract; the counter is a thread-local `Cell` that itself never
// allocates (const-initialised).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        // SAFETY: same layout, forwarded to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn the_counter_sees_allocations() {
    let n = allocations_during(|| {
        let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
        assert_eq!(v.len(), 3);
    });
    assert!(n >= 1);
}

#[test]
fn control_and_simulation_steps_do_not_allocate() {
    let plant = CartPole::default();
    let mut cost = CartPole::default_cost();
    cost.s = SMatrix::zeros();
    let mut flop = FlopController::new(plant, cost).unwrap();
    // The S-weighted law (eq 97) with the model's own S.
    let mut flop_s = FlopController::new(plant, CartPole::default_cost()).unwrap();
    let states: Vec<SVector<f64, 4>> = (0..100)
        .map(|k| SVector::from([0.01 * k as f64, 0.5 - 0.01 * k as f64, 0.1, -0.2]))
        .collect();
    let mut sink = 0.0;
    let n = allocations_during(|| {
        for x in &states {
            let u = flop.control(x).unwrap();
            let u_s = flop_s.control(x).unwrap();
            sink += u_s[0];
            let fused = plant.fused(x);
            let (next, dj) = step(&plant, Integrator::Rk4, 1e-3, x, &u, &|s| plant.penalty(s));
            sink += u[0] + fused.drift[2] + next[1] + dj;
        }
    });
    assert!(sink.is_finite());
    assert_eq!(
        n, 0,
        "{n} allocations in 100 steps of each law and of the simulation"
    );
}

#[test]
fn changes_while_running_do_not_allocate() {
    // A new target, a moving reference, new parameters (read by the dynamics, and by
    // the penalty alone), a new cost, a phase switch: none allocates.
    let plant = CartPole::default();
    let mut flop = FlopController::new(plant, CartPole::default_cost()).unwrap();
    let mut plain = CartPole::default_cost();
    plain.s = SMatrix::zeros();
    let mut schedule = Schedule::new(
        plant,
        [
            Phase::new("weighted", CartPole::default_cost()).until(Switch::AtTime(0.5)),
            Phase::new("plain", plain),
        ],
    )
    .unwrap();
    let x = SVector::from([0.1, 0.2, 0.0, -0.1]);
    let mut sink = 0.0;
    let n = allocations_during(|| {
        for k in 0..50 {
            let shift = 0.01 * k as f64;
            flop.set_target(SVector::from([shift, 0.0, 0.0, 0.0]))
                .unwrap();
            sink += flop
                .set_reference(
                    SVector::from([shift, 0.0, 0.1, 0.0]),
                    SVector::from([0.1, 0.0, 0.0, 0.0]),
                )
                .unwrap();
            flop.update_params(|p| p.m_cart = 1.0 + shift).unwrap();
            flop.update_params(|p| p.k1 = 80.0 + shift).unwrap();
            flop.set_cost(if k % 2 == 0 {
                plain
            } else {
                CartPole::default_cost()
            })
            .unwrap();
            sink += flop.control(&x).unwrap()[0];
            sink += schedule.control(shift * 20.0, &x).unwrap()[0];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(schedule.phase(), 1);
    assert_eq!(n, 0, "{n} allocations in 50 rounds of changes");
}

#[test]
fn the_estimators_predict_and_update_do_not_allocate() {
    use flop_runtime::{Ekf, LinearMeasurement, StateMeasurement};
    let plant = CartPole::default();
    let mut ekf = Ekf::new(
        plant,
        SVector::from([0.0, 0.1, 0.0, 0.0]),
        SMatrix::identity() * 0.1,
        SMatrix::identity() * 1e-3,
    )
    .expect("filter")
    .with_substeps(2)
    .expect("substeps");
    let encoders =
        StateMeasurement::<4, 2>::new::<CartPole, 1>([0, 1], [1e-3, 1e-3]).expect("sensor");
    let accel = LinearMeasurement::<4, 1>::new(
        SMatrix::zeros(),
        SMatrix::<f64, 1, 4>::new(0.0, 0.0, 1.0, 0.0),
        SMatrix::<f64, 1, 1>::new(0.01),
    )
    .expect("sensor");
    let n = allocations_during(|| {
        for k in 0..200 {
            let u = SVector::from([(k as f64 * 0.01).sin()]);
            ekf.predict(&u, 1e-3).expect("predict");
            ekf.update(&encoders, &SVector::from([0.0, 0.1]))
                .expect("update");
            ekf.update(&accel, &SVector::from([0.0])).expect("update");
        }
    });
    assert_eq!(n, 0);
}

#[test]
fn the_lap_controller_s_step_does_not_allocate() {
    // Locating the car and its preview point on the track, choosing the manoeuvre,
    // setting the penalty's parameters and the power limit, and the FLOP step.
    use models::car::laps::{
        LapController, LAP_TUNING, MONZA_RULE, MONZA_START_SPEED, TRACK_WIDTH,
    };
    let track = models::car::track::monza(TRACK_WIDTH).unwrap();
    let plan = MONZA_RULE
        .plan(&track, &LAP_TUNING, MONZA_START_SPEED)
        .unwrap();
    let plant = models::car::bike::Bike::default();
    let mut x = models::car::cornering::straight(&plant, 30.0).unwrap();
    let mut lap = LapController::new(track, plan, LAP_TUNING, &x).unwrap();
    let mut sink = 0.0;
    let n = allocations_during(|| {
        for k in 0..200 {
            // Along the start straight and into the first corner.
            x[0] = 860.0 + k as f64;
            sink += lap.control(0.0, &x).unwrap()[0];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{n} allocations in 200 lap steps");
}

#[test]
fn offset_free_steps_and_integral_action_do_not_allocate() {
    use flop_runtime::Integral;
    // The arm's target follows its two disturbance states at every step; the integral
    // shifts its target at every step.
    let model = arm::Arm::default();
    let cost = arm::weights_at(&model, [0.5, 1.1]);
    let mut flop = FlopController::new(model, cost).unwrap();
    let mut integral = Integral::new(
        FlopController::new(model, cost).unwrap(),
        [true, true, false, false, false, false],
        0.5,
    )
    .unwrap();
    let mut sink = 0.0;
    let n = allocations_during(|| {
        for k in 0..100 {
            let s = 0.01 * k as f64;
            let x = SVector::from([0.4 + s, 1.0, 0.1, -0.1, -1.2 + s, 0.1 - s]);
            sink += flop.control(&x).unwrap()[0];
            sink += integral.control(s, &x).unwrap()[1];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{n} allocations in 100 steps of each");
}
