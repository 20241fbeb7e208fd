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

/// A long reach, from below the horizontal to the goal, past a disc beside the path.
const FAR_START: [f64; 2] = [-0.4, 0.9];
const DISC: arm::Obstacle = arm::Obstacle {
    centre: [0.66, 0.57],
    radius: 0.04,
    weight: 1000.0,
};

/// The largest distance of the shoulder from its goal angle over the run, rad.
fn widest_swing(run: &arm::Reach) -> f64 {
    run.trajectory
        .x
        .iter()
        .map(|x| (x[0] - GOAL_JOINTS[0]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_long_reach_past_a_disc_keeps_its_direction_when_scaled_and_whirls_when_clamped() {
    use flop_runtime::Saturation;
    // The disc, its weight and the start were chosen on seed 7; seeds 1-3 here.
    for seed in 1..=3 {
        let model = Arm::default();
        let go = |saturation| {
            arm::reach_past(
                &model,
                FAR_START,
                goal(),
                4.0,
                Compensation::Disturbance,
                seed,
                Some(DISC),
                saturation,
            )
            .unwrap()
        };
        let scaled = go(Saturation::Scale);
        assert!(
            scaled.clearance > 0.02,
            "seed {seed}: scaled, {:.3} m from the disc",
            scaled.clearance
        );
        assert!(scaled.tip_error < 1e-3, "seed {seed}: {}", scaled.tip_error);
        assert!(
            widest_swing(&scaled) < 1.0,
            "seed {seed}: {}",
            widest_swing(&scaled)
        );
        // The clamp cuts each torque on its own: the push turns, the arm swings round
        // its shoulder more than half a turn before it comes back.
        let clamped = go(Saturation::Clamp);
        assert!(
            widest_swing(&clamped) > std::f64::consts::PI,
            "seed {seed}: {}",
            widest_swing(&clamped)
        );
    }
}

/// The share of the samples at which the law asked for a torque beyond a motor's
/// limit.
fn asked_beyond(run: &arm::Reach) -> f64 {
    let beyond = run
        .trajectory
        .asked
        .iter()
        .filter(|u| u[0].abs() > TORQUE_LIMITS[0] || u[1].abs() > TORQUE_LIMITS[1])
        .count();
    beyond as f64 / run.trajectory.asked.len() as f64
}

#[test]
fn with_the_limits_in_its_cost_the_long_reach_asks_for_no_torque_beyond_them() {
    use flop_runtime::Saturation;
    // The weight (1000) was chosen on seed 7; seeds 1-3 here. The clamp of the same
    // reach whirls and, on these seeds, cuts into the disc.
    for seed in 1..=3 {
        let model = Arm::default();
        let soft =
            arm::reach_with_soft_limits(&model, FAR_START, goal(), 4.0, seed, Some(DISC), 1000.0)
                .unwrap();
        assert_eq!(asked_beyond(&soft), 0.0, "seed {seed}");
        assert!(soft.clearance > 0.02, "seed {seed}: {}", soft.clearance);
        assert!(soft.tip_error < 1e-3, "seed {seed}: {}", soft.tip_error);
        assert!(
            widest_swing(&soft) < 1.0,
            "seed {seed}: {}",
            widest_swing(&soft)
        );
        let clamped = arm::reach_past(
            &model,
            FAR_START,
            goal(),
            4.0,
            Compensation::Disturbance,
            seed,
            Some(DISC),
            Saturation::Clamp,
        )
        .unwrap();
        assert!(
            clamped.clearance < 0.0,
            "seed {seed}: {}",
            clamped.clearance
        );
        assert!(
            asked_beyond(&clamped) > 0.25,
            "seed {seed}: {}",
            asked_beyond(&clamped)
        );
    }
}

#[test]
fn the_trajectory_records_the_estimate_and_what_the_limits_cut() {
    let run = reach(&heavier(), START, goal(), 2.0, Compensation::Disturbance, 1).unwrap();
    let traj = &run.trajectory;
    assert!(traj.estimated());
    let last = traj.estimate.last().unwrap();
    assert_eq!([last.mean[4], last.mean[5]], run.disturbance);
    // The disturbances' uncertainty falls from the filter's first guess (5 N m).
    assert_eq!(traj.estimate[0].std_dev[4], 5.0);
    assert!(last.std_dev[4] < 0.5, "{}", last.std_dev[4]);
    // The first step asks for more shoulder torque than the motor has.
    assert!(traj.limited());
    assert!(traj.asked[0][0] > TORQUE_LIMITS[0] && traj.command[0][0] == TORQUE_LIMITS[0]);
    let mut csv = Vec::new();
    traj.write_csv(
        &mut csv,
        &<Arm as flop_runtime::Plant<6, 2>>::STATE_NAMES,
        &["tau1", "tau2"],
    )
    .unwrap();
    let text = String::from_utf8(csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.ends_with(",q1_est,q2_est,w1_est,w2_est,d1_est,d2_est,q1_sd,q2_sd,w1_sd,w2_sd,d1_sd,d2_sd,tau1_asked,tau2_asked"),
        "{header}"
    );
    let row: Vec<&str> = text.lines().last().unwrap().split(',').collect();
    assert_eq!(row.len(), header.split(',').count());
    assert_eq!(
        row[row.len() - 2 - 12 + 4].parse::<f64>().unwrap(),
        run.disturbance[0]
    );
}
