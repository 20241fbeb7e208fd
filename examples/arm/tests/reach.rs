//! The arm's reach with a payload the model does not know (issue 36, item 1): the tip
//! error with the disturbance states followed, against the plain law's droop.
//!
//! The weights and the filter's drift were chosen on seed 7 (`cargo run -p arm`); the
//! tests fly seeds 1-4.

use arm::{reach, tip, Arm, Compensation, TORQUE_LIMITS};

const START: [f64; 2] = [0.2, 0.8];
const GOAL_JOINTS: [f64; 2] = [0.5, 1.1];

fn heavier() -> Arm {
    let mut truth = Arm::default();
    truth.params.m2 += 0.3;
    truth
}

fn goal() -> [f64; 2] {
    tip(&Arm::default(), GOAL_JOINTS[0], GOAL_JOINTS[1])
}

/// The torques the extra 0.3 kg at the goal adds to gravity's, at rest: the
/// disturbance the filter should find (with its sign: it acts against the motors).
fn extra_gravity() -> [f64; 2] {
    let p = Arm::default().params;
    let (q1, q2) = (GOAL_JOINTS[0], GOAL_JOINTS[1]);
    let (dm, c2) = (0.3, p.l2 / 2.0);
    let elbow = dm * c2 * p.g * (q1 + q2).cos();
    let shoulder = dm * p.l1 * p.g * q1.cos() + elbow;
    // The truth's tip is where the controller puts the joints; the model's d is
    // −Δg, and the extra inertia contributes nothing at rest.
    [-shoulder, -elbow]
}

#[test]
fn a_heavier_payload_ends_within_a_millimetre_with_the_disturbance_followed() {
    for seed in 1..=4 {
        let run = reach(
            &heavier(),
            START,
            goal(),
            4.0,
            Compensation::Disturbance,
            seed,
        )
        .unwrap();
        assert!(
            run.tip_error < 0.2e-3,
            "seed {seed}: the tip {:.3} mm from its target",
            run.tip_error * 1e3
        );
        // The estimate wanders with the filter's drift (0.5 N m/√s): on seeds 1-4 it
        // ends within 0.1 N m of the torques the payload adds, 8 % of the shoulder's.
        let expected = extra_gravity();
        assert!(
            (run.disturbance[0] - expected[0]).abs() < 0.15,
            "seed {seed}: shoulder {:?} against {expected:?}",
            run.disturbance
        );
        assert!(
            (run.disturbance[1] - expected[1]).abs() < 0.1,
            "seed {seed}: elbow {:?} against {expected:?}",
            run.disturbance
        );
        // Settled, the motors hold the arm well inside their limits.
        let last = run.trajectory.u.iter().rev().take(1000);
        for u in last {
            for j in 0..2 {
                assert!(u[j].abs() < 0.5 * TORQUE_LIMITS[j], "seed {seed}: {u}");
            }
        }
    }
}

/// The time after which the tip stays within 1 mm of its goal.
fn within_a_millimetre(run: &arm::Reach, truth: &Arm) -> f64 {
    let goal = goal();
    let outside = run
        .trajectory
        .t
        .iter()
        .zip(&run.trajectory.x)
        .rev()
        .find(|(_, x)| {
            let [x, y] = tip(truth, x[0], x[1]);
            (x - goal[0]).hypot(y - goal[1]) > 1e-3
        });
    outside.map_or(0.0, |(t, _)| *t)
}

#[test]
fn integral_action_also_ends_within_a_millimetre_but_later() {
    // T_i = 0.5 s was chosen on seed 7; below 0.2 s the integral and the loop
    // oscillate (0.1 s: 19 mm off after 4 s, 0.05 s: 0.3 m).
    for seed in 1..=4 {
        let truth = heavier();
        let integral = reach(
            &truth,
            START,
            goal(),
            4.0,
            Compensation::Integral(0.5),
            seed,
        )
        .unwrap();
        let estimated = reach(&truth, START, goal(), 4.0, Compensation::Disturbance, seed).unwrap();
        assert!(
            integral.tip_error < 0.5e-3,
            "seed {seed}: {:.3} mm",
            integral.tip_error * 1e3
        );
        let (slow, fast) = (
            within_a_millimetre(&integral, &truth),
            within_a_millimetre(&estimated, &truth),
        );
        assert!(
            fast < 1.5 && slow > fast,
            "seed {seed}: integral {slow} s, disturbance {fast} s"
        );
    }
}

#[test]
fn without_the_disturbance_the_tip_droops_by_centimetres() {
    let run = reach(&heavier(), START, goal(), 4.0, Compensation::None, 1).unwrap();
    assert!(
        run.tip_error > 0.02,
        "plain law: the tip {:.3} mm from its target",
        run.tip_error * 1e3
    );
    assert_eq!(run.disturbance, [0.0, 0.0]);
}

#[test]
fn an_exact_model_loses_nothing_to_the_disturbance_states() {
    for compensation in [Compensation::None, Compensation::Disturbance] {
        let run = reach(&Arm::default(), START, goal(), 4.0, compensation, 2).unwrap();
        assert!(
            run.tip_error < 0.5e-3,
            "{compensation:?}: {:.3} mm",
            run.tip_error * 1e3
        );
        assert!(
            run.disturbance.iter().all(|d| d.abs() < 0.1),
            "{:?}",
            run.disturbance
        );
    }
}

#[test]
fn a_goal_out_of_reach_is_an_error() {
    let far = reach(
        &Arm::default(),
        START,
        [2.0, 0.0],
        1.0,
        Compensation::None,
        1,
    );
    assert!(far.is_err());
}
