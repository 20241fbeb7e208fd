//! References in task space (issue 36, item 2): the output solve against the arm's
//! closed-form inverse kinematics, the paths' rates against their points' differences,
//! the output path's joint rates against the tip's, and the refusals.

use arm::Arm;
use flop_runtime::{
    solve_output, BezierChain, CubicBezier, FlopError, MinimumJerk, OutputPath, OutputWaypoints,
    Outputs, Path, Reference, SVector, StatePath,
};

/// The closed form the solve replaces: the joint angles (elbow up, q2 > 0) that put
/// the tip at (x, y).
fn closed_form(arm: &Arm, x: f64, y: f64) -> [f64; 2] {
    let p = &arm.params;
    let cos_q2 = (x * x + y * y - p.l1 * p.l1 - p.l2 * p.l2) / (2.0 * p.l1 * p.l2);
    let q2 = cos_q2.acos();
    let q1 = y.atan2(x) - (p.l2 * q2.sin()).atan2(p.l1 + p.l2 * q2.cos());
    [q1, q2]
}

fn rest(q1: f64, q2: f64) -> SVector<f64, 6> {
    SVector::from([q1, q2, 0.0, 0.0, 0.0, 0.0])
}

#[test]
fn the_output_solve_finds_the_closed_form_joints_on_the_guess_side_of_the_elbow() {
    let arm = Arm::default();
    let wrapped = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    // Goals over the reachable annulus (0.1 m < r < 0.9 m), each solved from the
    // elbow-up joints of a goal a little way off (0.2 rad round the shoulder, or 0.1 m
    // out), as a route solves each goal from the one before.
    let mut worst: f64 = 0.0;
    for i in 0..40 {
        let angle = -1.0 + 0.08 * i as f64;
        for r in [0.15, 0.3, 0.5, 0.7, 0.85] {
            let goal = SVector::from([r * angle.cos(), r * angle.sin()]);
            let [q1, q2] = closed_form(&arm, goal[0], goal[1]);
            for (da, dr) in [(0.2, 0.0), (-0.2, 0.0), (0.0, 0.04)] {
                let (a, rr) = (angle + da, (r + dr).min(0.89));
                let [g1, g2] = closed_form(&arm, rr * a.cos(), rr * a.sin());
                let x = solve_output(&arm, &goal, &rest(g1, g2), &Arm::OUTPUT_STATES).unwrap();
                assert!((arm.output(&x) - goal).norm() <= 1e-10 * (1.0 + goal.amax()));
                worst = worst
                    .max(wrapped(x[0] - q1).abs())
                    .max(wrapped(x[1] - q2).abs());
                // Only the states the outputs read moved.
                assert_eq!([x[2], x[3], x[4], x[5]], [0.0; 4]);
            }
        }
    }
    assert!(worst < 1e-8, "{worst}");
    // From an elbow-down guess, the elbow-down solution: q2 of the other sign.
    let goal = SVector::from([0.6, 0.3]);
    let down = solve_output(&arm, &goal, &rest(0.9, -1.2), &Arm::OUTPUT_STATES).unwrap();
    let [_, q2] = closed_form(&arm, goal[0], goal[1]);
    assert!((down[1] + q2).abs() < 1e-8, "{} vs {}", down[1], -q2);
}

#[test]
fn a_goal_out_of_reach_or_not_finite_is_refused() {
    let arm = Arm::default();
    let guess = rest(0.3, 1.2);
    let far = solve_output(
        &arm,
        &SVector::from([1.2, 0.0]),
        &guess,
        &Arm::OUTPUT_STATES,
    );
    match far {
        // The least miss: the stretched arm's 0.9 m from 1.2 m.
        Err(FlopError::SettingOutOfRange { value, .. }) => assert!((value - 0.3).abs() < 1e-6),
        other => panic!("{other:?}"),
    }
    // Too close to the shoulder (|l1 − l2| = 0.1 m).
    let near = solve_output(
        &arm,
        &SVector::from([0.02, 0.0]),
        &guess,
        &Arm::OUTPUT_STATES,
    );
    assert!(
        matches!(near, Err(FlopError::SettingOutOfRange { .. })),
        "{near:?}"
    );
    let nan = solve_output(
        &arm,
        &SVector::from([f64::NAN, 0.0]),
        &guess,
        &Arm::OUTPUT_STATES,
    );
    assert!(
        matches!(nan, Err(FlopError::NonFiniteSetting { .. })),
        "{nan:?}"
    );
    // Nothing free to move: the goal is out of reach unless the guess is on it.
    let fixed = solve_output(&arm, &SVector::from([0.6, 0.3]), &guess, &[false; 6]);
    assert!(
        matches!(fixed, Err(FlopError::SettingOutOfRange { .. })),
        "{fixed:?}"
    );
    let route = OutputWaypoints::new(
        arm,
        guess,
        [SVector::from([0.6, 0.3]), SVector::from([2.0, 0.0])],
        0.001,
    );
    assert!(
        matches!(route, Err(FlopError::SettingOutOfRange { .. })),
        "{route:?}"
    );
}

/// The largest difference between a path's velocity and acceleration and the central
/// differences of its point and velocity, over its length, relative to their size.
fn rate_consistency<Pa: Path<K>, const K: usize>(path: &Pa) -> f64 {
    let (start, end) = (path.start(), path.end());
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for i in 1..400 {
        let t = start + (end - start) * i as f64 / 400.0;
        let [_, v, a] = path.at(t);
        let ([p1, v1, _], [p0, v0, _]) = (path.at(t + h), path.at(t - h));
        let scale = 1.0 + v.amax() + a.amax();
        worst = worst
            .max(((p1 - p0) / (2.0 * h) - v).amax() / scale)
            .max(((v1 - v0) / (2.0 * h) - a).amax() / scale);
    }
    worst
}

#[test]
fn the_minimum_jerk_segment_rests_at_both_ends_and_its_rates_are_its_derivatives() {
    let (from, to) = (SVector::from([0.1, -0.2]), SVector::from([0.5, 0.4]));
    let line = MinimumJerk::new(from, to, 1.0, 2.0).unwrap();
    assert_eq!(line.at(0.0), [from, SVector::zeros(), SVector::zeros()]);
    assert_eq!(line.at(3.5), [to, SVector::zeros(), SVector::zeros()]);
    let [mid, speed, accel] = line.at(2.0);
    assert!((mid - (from + to) / 2.0).amax() < 1e-15);
    // The peak speed, 15/8 of the mean, at mid-way, where the acceleration is zero.
    let mean = (to - from).norm() / 2.0;
    assert!((speed.norm() - 1.875 * mean).abs() < 1e-12);
    assert!(accel.amax() < 1e-12);
    assert!(
        rate_consistency(&line) < 1e-6,
        "{}",
        rate_consistency(&line)
    );
    assert!(MinimumJerk::new(from, to, 0.0, 0.0).is_err());
    assert!(MinimumJerk::new(from, SVector::from([f64::NAN, 0.0]), 0.0, 1.0).is_err());
}

#[test]
fn a_bezier_chain_through_points_passes_them_with_a_continuous_velocity() {
    let first = SVector::from([0.0, 0.0]);
    let points = [
        SVector::from([1.0, 0.5]),
        SVector::from([2.0, -0.5]),
        SVector::from([2.5, 1.0]),
    ];
    let durations = [1.0, 0.5, 2.0];
    let chain = BezierChain::through(first, points, 10.0, durations).unwrap();
    assert_eq!((chain.start(), chain.end()), (10.0, 13.5));
    let joints = [11.0, 11.5];
    for (k, &t) in joints.iter().enumerate() {
        let [p, _, _] = chain.at(t);
        assert!((p - points[k]).amax() < 1e-12, "{p} at {t}");
        // The velocity from both sides of the joint.
        let ([_, before, _], [_, after, _]) = (chain.at(t - 1e-9), chain.at(t + 1e-9));
        assert!((before - after).amax() < 1e-6, "{before} vs {after}");
        assert_eq!(chain.segment(t + 1e-9), k + 1);
    }
    // At rest at both ends, the last point held.
    assert_eq!(chain.at(13.5)[0], points[2]);
    assert_eq!(chain.at(10.0)[1], SVector::<f64, 2>::zeros());
    assert!(chain.at(13.5 - 1e-9)[1].amax() < 1e-6);
    assert!(
        rate_consistency(&chain) < 1e-5,
        "{}",
        rate_consistency(&chain)
    );

    // A chain given by its control points must join, with one velocity.
    let seg = |a: f64, b: f64, c: f64, d: f64| [a, b, c, d].map(|v| SVector::<f64, 1>::from([v]));
    assert!(BezierChain::new(
        [seg(0.0, 1.0, 2.0, 3.0), seg(3.0, 4.0, 5.0, 6.0)],
        0.0,
        [1.0, 1.0]
    )
    .is_ok());
    let gap = BezierChain::new(
        [seg(0.0, 1.0, 2.0, 3.0), seg(3.5, 4.0, 5.0, 6.0)],
        0.0,
        [1.0, 1.0],
    );
    assert!(
        matches!(gap, Err(FlopError::SettingOutOfRange { .. })),
        "{gap:?}"
    );
    let kink = BezierChain::new(
        [seg(0.0, 1.0, 2.0, 3.0), seg(3.0, 3.5, 5.0, 6.0)],
        0.0,
        [1.0, 1.0],
    );
    assert!(
        matches!(kink, Err(FlopError::SettingOutOfRange { .. })),
        "{kink:?}"
    );
    // The same control points joined at twice the speed in a half-length segment.
    assert!(BezierChain::new(
        [seg(0.0, 1.0, 2.0, 3.0), seg(3.0, 3.5, 4.0, 4.5)],
        0.0,
        [1.0, 0.5]
    )
    .is_ok());
    assert!(BezierChain::new([seg(0.0, 1.0, 2.0, 3.0)], 0.0, [0.0]).is_err());
    assert!(BezierChain::<1, 0>::new([], 0.0, []).is_err());
}

#[test]
fn a_state_path_of_one_segment_is_the_cubic_bezier_reference() {
    let control = [0.0, 0.2, 0.9, 1.0].map(|v| SVector::<f64, 1>::from([v]));
    let base = SVector::from([0.0, 0.0, 0.3]);
    let mut old = CubicBezier::new(control, 1.0, 2.0, base, [0], Some([1])).unwrap();
    let chain = BezierChain::new([control], 1.0, [2.0]).unwrap();
    let mut new = StatePath::new(chain, base, [0], Some([1])).unwrap();
    let x = SVector::zeros();
    for i in 0..=40 {
        let t = 0.5 + 0.0775 * i as f64;
        let (a, b) = (old.sample(t, &x), new.sample(t, &x));
        assert!(
            (a.0 - b.0).amax() < 1e-12 && (a.1 - b.1).amax() < 1e-12,
            "{t}: {a:?} vs {b:?}"
        );
    }
    assert!(StatePath::new(chain, base, [0], Some([0])).is_err());
    assert!(StatePath::new(chain, base, [3], None).is_err());
}

#[test]
fn an_output_path_gives_joint_targets_and_rates_that_move_the_tip_along_it() {
    let arm = Arm::default();
    let start = rest(0.2, 0.8);
    let from = arm.output(&start);
    let chain = BezierChain::through(
        from,
        [
            SVector::from([0.62, 0.60]),
            SVector::from([0.40, 0.58]),
            SVector::from([0.35, 0.35]),
        ],
        0.0,
        [1.0, 1.0, 1.0],
    )
    .unwrap();
    let (q, w) = (
        [Arm::STATE.q1, Arm::STATE.q2],
        [Arm::STATE.w1, Arm::STATE.w2],
    );
    let mut path = OutputPath::new(arm, chain, start, q, Some(w)).unwrap();
    // Differences over ±1 ms: the targets are solved to 1e-10 m, so a shorter step
    // differences the solve's rounding.
    let h = 1e-3;
    let mut worst_rate: f64 = 0.0;
    for i in 1..300 {
        let t = 0.01 * i as f64 + 0.005;
        let (target, rate) = path.sample(t, &start);
        let [point, speed, _] = chain.at(t);
        // The target's tip is on the path; its joint velocities move the tip at the
        // path's speed (J q̇ = ẏ).
        assert!((arm.output(&target) - point).norm() < 1e-9, "{t}");
        let jacobian = arm.output_jacobian(&target);
        let tip_speed = jacobian.fixed_columns::<2>(0) * SVector::from([target[2], target[3]]);
        assert!(
            (tip_speed - speed).norm() < 1e-9,
            "{t}: {tip_speed} vs {speed}"
        );
        // The rates are the targets' time derivatives: q̇ for the angles, q̈ for the
        // velocities (differences of the targets sampled around t).
        let mut ahead = path;
        let mut behind = path;
        let (a, _) = ahead.sample(t + h, &start);
        let (b, _) = behind.sample(t - h, &start);
        let diff = (a - b) / (2.0 * h);
        let scale = 1.0 + rate.amax();
        worst_rate = worst_rate.max((diff - rate).amax() / scale);
        assert_eq!(path.index(), chain.segment(t));
        assert!(path.last_miss() < 1e-9);
    }
    assert!(worst_rate < 1e-5, "{worst_rate}");
    // A path that leaves the arm's reach is refused when built.
    let far = BezierChain::through(from, [SVector::from([0.0, 0.95])], 0.0, [1.0]).unwrap();
    let refused = OutputPath::new(arm, far, start, q, Some(w));
    assert!(
        matches!(refused, Err(FlopError::SettingOutOfRange { .. })),
        "{refused:?}"
    );
    assert!(OutputPath::new(arm, chain, start, [0, 0], None).is_err());
}

#[test]
fn output_waypoints_are_solved_when_built_and_taken_on_arrival() {
    let arm = Arm::default();
    let start = rest(0.2, 0.8);
    let goals = [SVector::from([0.62, 0.60]), SVector::from([0.40, 0.58])];
    let mut route = OutputWaypoints::new(arm, start, goals, 0.002).unwrap();
    for (target, goal) in route.targets().iter().zip(&goals) {
        assert!((arm.output(target) - goal).norm() < 1e-9);
        assert!(target[1] > 0.0, "the elbow stays up: {target}");
    }
    let (first, rate) = route.sample(0.0, &start);
    assert_eq!((first, rate), (route.targets()[0], SVector::zeros()));
    assert_eq!(route.index(), 0);
    // Within 2 mm of the first goal: the second is the target.
    let mut near = route.targets()[0];
    near[0] += 0.001;
    let (second, _) = route.sample(1.0, &near);
    assert_eq!((second, route.index()), (route.targets()[1], 1));
    assert!(route.on_last());
}
