//! Phases (`flop_runtime::phases`): switching on time and on state, never back, a
//! phase passed through when its exit holds on arrival, a phase with an invalid cost
//! refused when the schedule is built, and the phase recorded with every sample.

use crate::common;

use common::lever::{Lever, LeverParams};
use flop_runtime::{
    plant, simulate, Controller, CostSpec, FlopController, FlopError, Phase, PhaseError, Plant,
    SVector, Schedule, SimConfig, Switch,
};

plant! {
    /// A cart on a rail: p̈ = f.
    pub Cart {
        params { drag: 0.0 }
        state { p, v }
        input { f }
        dynamics { der(p) = v; der(v) = f - drag * v; }
        cost { Q = diag(4.0, 1.0); R = diag(1.0); dtau = 0.5; }
    }
}

fn cart_cost(target: f64) -> CostSpec<2, 1> {
    let mut cost = Cart::default_cost();
    cost.target = SVector::from([target, 0.0]);
    cost
}

#[test]
fn a_schedule_switches_on_time() {
    let mut schedule = Schedule::new(
        Cart::default(),
        [
            Phase::new("out", cart_cost(1.0)).until(Switch::AtTime(2.0)),
            Phase::new("back", cart_cost(0.0)).until(Switch::AtTime(5.0)),
            Phase::new("far", cart_cost(3.0)),
        ],
    )
    .unwrap();
    let x = SVector::from([0.5, 0.0]);
    for (t, phase, target) in [
        (0.0, 0, 1.0),
        (1.99, 0, 1.0),
        (2.0, 1, 0.0),
        (4.9, 1, 0.0),
        (5.0, 2, 3.0),
        (1e3, 2, 3.0),
    ] {
        schedule.control(t, &x).unwrap();
        assert_eq!(schedule.phase(), phase, "at t = {t}");
        assert_eq!(schedule.controller().cost().target[0], target);
    }
    // Each phase's input is that of a controller built for its cost alone.
    let mut alone = FlopController::new(Cart::default(), cart_cost(3.0)).unwrap();
    assert_eq!(schedule.control(1e3, &x), alone.control(&x));
    assert_eq!(schedule.entered_at(), 5.0);
}

#[test]
fn a_schedule_switches_on_state_and_never_goes_back() {
    let mut schedule = Schedule::new(
        Cart::default(),
        [
            Phase::new("go", cart_cost(2.0)).until(Switch::StateAbove {
                state: 0,
                value: 1.5,
            }),
            Phase::new("return", cart_cost(-1.0)).until(Switch::StateBelow {
                state: 0,
                value: -0.5,
            }),
            Phase::new("home", cart_cost(0.0)),
        ],
    )
    .unwrap();
    let at = |p: f64| SVector::from([p, 0.0]);
    let mut seen = Vec::new();
    // The cart overshoots 1.5, comes back below it, goes on to -0.5, back up to 1.7:
    // the phase index only ever rises.
    for (k, p) in [0.0, 1.0, 1.6, 1.2, 0.0, -0.6, 1.7, 0.2]
        .into_iter()
        .enumerate()
    {
        schedule.control(k as f64, &at(p)).unwrap();
        seen.push(schedule.phase());
    }
    assert_eq!(seen, [0, 0, 1, 1, 1, 2, 2, 2]);
}

#[test]
fn a_phase_whose_exit_holds_on_arrival_is_passed_through() {
    let mut schedule = Schedule::new(
        Cart::default(),
        [
            Phase::new("a", cart_cost(1.0)).until(Switch::AtTime(1.0)),
            Phase::new("b", cart_cost(2.0)).until(Switch::Near {
                radius: 0.5,
                weights: SVector::from([1.0, 0.0]),
            }),
            Phase::new("c", cart_cost(5.0)),
        ],
    )
    .unwrap();
    // At t = 1 the cart is already within 0.5 of b's target: straight to c.
    schedule.control(1.0, &SVector::from([2.2, 3.0])).unwrap();
    assert_eq!(schedule.phase(), 2);
}

#[test]
fn a_schedule_with_an_invalid_phase_is_refused_when_built() {
    let mut bad = cart_cost(1.0);
    bad.dtau = -1.0;
    let refused = Schedule::new(
        Cart::default(),
        [
            Phase::new("fine", cart_cost(1.0)).until(Switch::AtTime(1.0)),
            Phase::new("broken", bad),
        ],
    )
    .unwrap_err();
    assert_eq!(
        refused,
        PhaseError::Invalid {
            index: 1,
            name: "broken",
            source: FlopError::InvalidDtau(-1.0)
        }
    );
    assert!(
        refused.to_string().contains("phase 1 (`broken`)"),
        "{refused}"
    );
    // A switch that names a state the plant does not have.
    let refused = Schedule::new(
        Cart::default(),
        [Phase::new("a", cart_cost(1.0)).until(Switch::StateAbove {
            state: 7,
            value: 0.0,
        })],
    )
    .unwrap_err();
    assert!(
        matches!(refused, PhaseError::InvalidSwitch { index: 0, .. }),
        "{refused}"
    );
    // A target no input holds, where the phase asks for the input that holds it; the
    // same target with a given input is accepted.
    let mut moving = cart_cost(1.0);
    moving.target = SVector::from([0.0, 2.0]);
    assert!(matches!(
        Schedule::new(Cart::default(), [Phase::new("m", moving)]),
        Err(PhaseError::Invalid {
            source: FlopError::TargetNotEquilibrium { .. },
            ..
        })
    ));
    assert!(Schedule::new(
        Cart::default(),
        [Phase::new("m", moving).with_input(SVector::from([0.0]))]
    )
    .is_ok());
}

#[test]
fn phases_set_their_parameters_on_entry() {
    let light = LeverParams::default();
    let heavy = LeverParams { m: 2.0, ..light };
    let mut schedule = Schedule::new(
        Lever::default(),
        [
            Phase::new("light", Lever::default_cost()).until(Switch::AtTime(1.0)),
            Phase::new("heavy", Lever::default_cost()).with_params(heavy),
        ],
    )
    .unwrap();
    let x = SVector::from([0.3, 0.0]);
    let mut fresh_light = FlopController::new(Lever::new(light), Lever::default_cost()).unwrap();
    let mut fresh_heavy = FlopController::new(Lever::new(heavy), Lever::default_cost()).unwrap();
    assert_eq!(schedule.control(0.0, &x), fresh_light.control(&x));
    assert_eq!(schedule.control(1.0, &x), fresh_heavy.control(&x));
    assert_eq!(schedule.controller().params().m, 2.0);
}

#[test]
fn the_trajectory_records_the_phase_and_the_csv_carries_it() {
    let mut schedule = Schedule::new(
        Cart::default(),
        [
            Phase::new("out", cart_cost(1.0)).until(Switch::StateAbove {
                state: 0,
                value: 0.9,
            }),
            Phase::new("back", cart_cost(0.0)),
        ],
    )
    .unwrap();
    let cost = cart_cost(0.0);
    let traj = simulate(
        &Cart::default(),
        &mut schedule,
        SVector::zeros(),
        &cost,
        &SVector::zeros(),
        &SimConfig {
            control_period: 0.01,
            ..SimConfig::new(40.0, 0.01)
        },
    )
    .unwrap();
    let switch = traj.phase.iter().position(|&p| p == 1).expect("switched");
    assert!(traj.phase[..switch].iter().all(|&p| p == 0));
    assert!(traj.phase[switch..].iter().all(|&p| p == 1));
    // It switched at the first sample past 0.9 (the sample records the phase the
    // controller was in after its step at that time).
    assert!(traj.x[switch][0] >= 0.9 && traj.x[switch - 1][0] < 0.9);
    assert!(traj.x.last().unwrap()[0].abs() < 0.05, "back home");
    let mut csv = Vec::new();
    traj.write_csv(&mut csv, &Cart::STATE_NAMES, &Cart::INPUT_NAMES)
        .unwrap();
    let csv = String::from_utf8(csv).unwrap();
    assert!(csv.starts_with("t,p,v,f,J,phase\n"));
    assert!(csv.lines().last().unwrap().ends_with(",1"));
}

#[test]
fn a_phase_can_end_on_a_condition_of_its_own() {
    // Past the mid-point with less than 0.5 m/s: a condition on the state and the time.
    fn slow_past_half(t: f64, x: &SVector<f64, 2>, _: &CartParams) -> bool {
        t > 0.5 && x[0] > 0.5 && x[1].abs() < 0.5
    }
    let mut schedule = Schedule::new(
        Cart::default(),
        [
            Phase::new("go", cart_cost(1.0)).until(Switch::When(slow_past_half)),
            Phase::new("back", cart_cost(0.0)),
        ],
    )
    .unwrap();
    for (t, p, v, phase) in [
        (0.0, 0.6, 0.1, 0),
        (1.0, 0.6, 0.9, 0),
        (1.1, 0.4, 0.1, 0),
        (1.2, 0.7, 0.2, 1),
    ] {
        schedule.control(t, &SVector::from([p, v])).unwrap();
        assert_eq!(schedule.phase(), phase, "at t = {t}");
    }
}

/// A condition of one's own reads the controller's parameters as they are now: those
/// the phase set on entry, and any changed while it runs.
#[test]
fn a_condition_of_its_own_reads_the_parameters_now() {
    // Ends when the cart passes its drag coefficient, read as a distance.
    fn past_the_drag(_t: f64, x: &SVector<f64, 2>, p: &CartParams) -> bool {
        x[0] >= p.drag
    }
    let mut schedule = Schedule::new(
        Cart::default(),
        [
            Phase::new("go", cart_cost(1.0))
                .with_params(CartParams { drag: 0.5 })
                .until(Switch::When(past_the_drag)),
            Phase::new("stop", cart_cost(0.0)),
        ],
    )
    .unwrap();
    schedule.control(0.0, &SVector::from([0.4, 0.0])).unwrap();
    assert_eq!(schedule.current(), 0);
    schedule
        .controller_mut()
        .update_params(|p| p.drag = 0.3)
        .unwrap();
    schedule.control(0.1, &SVector::from([0.4, 0.0])).unwrap();
    assert_eq!(schedule.current(), 1);
}

/// A switch's condition may be a closure that holds what it compares with: one closure
/// type for the schedule, made once per phase by a function that returns it.
#[test]
fn a_condition_of_its_own_may_be_a_closure_that_captures_a_waypoint() {
    let past = |mark: f64| move |_t: f64, x: &SVector<f64, 2>, _: &CartParams| x[0] >= mark;
    let marks = [0.3, 0.6, 0.9];
    let mut schedule = Schedule::new(
        Cart::default(),
        [
            Phase::ending("to 0.3", cart_cost(1.0), Switch::when(past(marks[0]))),
            Phase::ending("to 0.6", cart_cost(1.0), Switch::when(past(marks[1]))),
            Phase::ending("to 0.9", cart_cost(1.0), Switch::when(past(marks[2]))),
            Phase::ending("home", cart_cost(0.0), Switch::AtTime(100.0)),
        ],
    )
    .unwrap();
    for (p, phase) in [(0.0, 0), (0.31, 1), (0.5, 1), (0.95, 3)] {
        schedule.control(0.0, &SVector::from([p, 0.0])).unwrap();
        assert_eq!(schedule.phase(), phase, "at p = {p}");
    }
    // A type of one's own implementing `Condition` serves as well, and is Debug-printed
    // without needing Debug itself.
    struct Beyond(f64);
    impl flop_runtime::phases::Condition<Cart, 2> for Beyond {
        fn holds(&self, _t: f64, x: &SVector<f64, 2>, _: &CartParams) -> bool {
            x[0] > self.0
        }
    }
    let phases = [
        Phase::ending("go", cart_cost(1.0), Switch::When(Beyond(0.5))),
        Phase::ending("back", cart_cost(0.0), Switch::Never),
    ];
    assert_eq!(format!("{:?}", phases[0].until), "When(..)");
    let mut schedule = Schedule::new(Cart::default(), phases).unwrap();
    schedule.control(0.0, &SVector::from([0.6, 0.0])).unwrap();
    assert_eq!(schedule.phase(), 1);
}

/// J scored by the controller's own cost as its phases change it: while the first
/// phase holds the cart where it is, nothing accrues; by the given cost (the last
/// phase's target) the same run pays ½ Q₁₁ · 1² per second from the start.
#[test]
fn the_run_may_score_j_by_the_controllers_own_cost_as_it_changes() {
    use flop_runtime::CostSource;
    let schedule = || {
        Schedule::new(
            Cart::default(),
            [
                Phase::new("hold", cart_cost(0.0)).until(Switch::AtTime(1.0)),
                Phase::new("go", cart_cost(1.0)),
            ],
        )
        .unwrap()
    };
    let fly = |source| {
        let config = SimConfig {
            control_period: 0.01,
            cost_source: source,
            ..SimConfig::new(6.0, 0.01)
        };
        simulate(
            &Cart::default(),
            &mut schedule(),
            SVector::zeros(),
            &cart_cost(1.0),
            &SVector::zeros(),
            &config,
        )
        .unwrap()
    };
    let (given, own) = (fly(CostSource::Given), fly(CostSource::Controller));
    assert_eq!(given.x, own.x, "the scoring changes no state");
    let at_one = given.t.iter().position(|&t| t >= 1.0 - 1e-9).unwrap();
    // ½ · Q₁₁ · (0 − 1)² = 2 per second while the cart is held at 0.
    assert!(
        (given.cost[at_one] - 2.0).abs() < 1e-9,
        "{}",
        given.cost[at_one]
    );
    assert_eq!(own.cost[at_one], 0.0);
    // From then on both score the same target.
    let end = given.cost.len() - 1;
    let gap = given.cost[end] - own.cost[end];
    assert!((gap - 2.0).abs() < 1e-9, "{gap}");
}
