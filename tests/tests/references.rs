//! References that move (`flop_runtime::reference`): the feed-forward of a moving
//! target against the closed form on a linear plant, the quasi-static u_T beside it,
//! waypoints taken on arrival, and a cubic Bézier the plant can follow.

use flop_runtime::{
    plant, simulate, CostSpec, CubicBezier, FlopController, InputLinearisation, Plant, Reference,
    SVector, SimConfig, Supervised, Tracking, Waypoints,
};
use nalgebra::{Complex, Matrix2, Vector2};

plant! {
    /// The double integrator p̈ = f.
    pub Cart {
        state { p, v }
        input { f }
        dynamics { der(p) = v; der(v) = f; }
        // K = (4, 4): p̈ + 4ṗ + 4p = 0, critically damped at 2 rad/s.
        cost { Q = diag(16.0, 8.0); R = diag(1.0); dtau = 0.5; }
    }
}

/// x_T(t) = (sin t, cos t): a reference the double integrator can follow, with
/// ẋ_T = (cos t, −sin t) and feed-forward f = −sin t.
fn sine(t: f64) -> (SVector<f64, 2>, SVector<f64, 2>) {
    (
        SVector::from([t.sin(), t.cos()]),
        SVector::from([t.cos(), -t.sin()]),
    )
}

/// The linear law's gain: u = u_T − K e with K = −R⁻¹Bᵀ(Aᵀ + G)⁻¹Q (eq 84 on a linear
/// plant), and A − BK.
fn closed_loop(cost: &CostSpec<2, 1>) -> Matrix2<f64> {
    let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
    let b = Vector2::new(0.0, 1.0);
    let g = -Matrix2::identity() / cost.dtau;
    let k = -(b.transpose() * (a.transpose() + g).try_inverse().unwrap() * cost.q) / cost.r[(0, 0)];
    a - b * k
}

/// The tracking error x(t) − x_T(t) of `sine` from `x0` over 8 s, controlled every
/// 0.1 ms, with the feed-forward or with the quasi-static u_T.
type Errors = Vec<(f64, SVector<f64, 2>)>;

/// Tracks `sine` (see [`Errors`]); also returns the largest error over the last 4 s.
fn track(feed_forward: bool, x0: SVector<f64, 2>) -> (f64, Errors) {
    let cost = Cart::default_cost();
    let flop = FlopController::with_input_reference(
        Cart::default(),
        cost,
        InputLinearisation::AtTarget,
        SVector::zeros(),
    )
    .unwrap();
    let mut law = Supervised::new(flop, |t, _, flop| {
        let (target, rate) = sine(t);
        if feed_forward {
            let residual = flop.set_reference(target, rate)?;
            assert!(
                residual < 1e-12,
                "the sine is a reference the plant can follow"
            );
            Ok(())
        } else {
            // Quasi-static: the target with its least-squares input, its rate
            // ignored (here 0: no input cancels A x_T = (cos t, 0)).
            flop.set_target_and_input(target, SVector::zeros())
        }
    });
    let config = SimConfig::new(8.0, 1e-4);
    let traj = simulate(
        &Cart::default(),
        &mut law,
        x0,
        &cost,
        &SVector::zeros(),
        &config,
    )
    .unwrap();
    let errors: Errors = traj
        .t
        .iter()
        .zip(&traj.x)
        .map(|(t, x)| (*t, x - sine(*t).0))
        .collect();
    let late = errors
        .iter()
        .filter(|(t, _)| *t > 4.0)
        .map(|(_, e)| e.amax())
        .fold(0.0, f64::max);
    (late, errors)
}

#[test]
fn the_feed_forward_follows_a_moving_target_as_the_closed_form_says() {
    // With u = u_ff − K e, ė = (A − BK) e exactly: e(t) = exp((A − BK) t) e(0).
    let cost = Cart::default_cost();
    let a_cl = closed_loop(&cost);
    let x0 = SVector::from([0.5, 0.0]);
    let (late, errors) = track(true, x0);
    let e0 = Vector2::new(x0[0], x0[1] - 1.0);
    let mut worst = 0.0f64;
    for (t, e) in errors.iter().step_by(100) {
        let exact = (a_cl * *t).exp() * e0;
        worst = worst.max((Vector2::new(e[0], e[1]) - exact).amax());
    }
    println!("feed-forward: largest |e − e_closed form| {worst:e}, late |e| {late:e}");
    // The zero-order hold of 0.1 ms is the only difference.
    assert!(worst < 2e-4, "{worst:e}");
    assert!(late < 1e-3, "the error decays: {late:e}");
}

#[test]
fn a_quasi_static_target_lags_by_the_closed_forms_steady_state() {
    // With u_T = 0, ė = (A − BK) e + (0, sin t): the periodic solution is
    // e_ss(t) = Im[(iI − (A − BK))⁻¹ (0, 1) e^{it}].
    let cost = Cart::default_cost();
    let a_cl = closed_loop(&cost);
    let i = Complex::new(0.0, 1.0);
    let m = (Matrix2::identity().map(|v: f64| Complex::new(v, 0.0)) * i
        - a_cl.map(|v| Complex::new(v, 0.0)))
    .try_inverse()
    .unwrap()
        * Vector2::new(Complex::new(0.0, 0.0), Complex::new(1.0, 0.0));
    let steady = |t: f64| {
        let phase = Complex::new(t.cos(), t.sin());
        Vector2::new((m[0] * phase).im, (m[1] * phase).im)
    };
    let (late, errors) = track(false, SVector::from([0.0, 1.0]));
    let mut worst = 0.0f64;
    for (t, e) in errors.iter().filter(|(t, _)| *t > 6.0).step_by(100) {
        worst = worst.max((Vector2::new(e[0], e[1]) - steady(*t)).amax());
    }
    let amplitude = m.iter().map(|c| c.norm()).fold(0.0, f64::max);
    println!("quasi-static: lag amplitude {amplitude:.4}, largest |e − e_ss| {worst:e}");
    assert!(amplitude > 0.05, "a visible lag");
    assert!(late > 0.5 * amplitude, "the lag is there: {late}");
    assert!(worst < 1e-3 * amplitude.max(1.0), "{worst:e}");
    // And the feed-forward removes it.
    let (with_ff, _) = track(true, SVector::from([0.0, 1.0]));
    assert!(with_ff < 1e-2 * late, "{with_ff:e} against {late:e}");
}

#[test]
fn waypoints_are_taken_on_arrival_and_never_again() {
    let points = [
        SVector::from([1.0, 0.0]),
        SVector::from([3.0, 0.0]),
        SVector::from([-2.0, 0.0]),
    ];
    let mut waypoints =
        Waypoints::new(points, 0.1, SVector::from([1.0, 0.0]), Cart::ANGLE_STATES).unwrap();
    let mut at = |p: f64| {
        let (target, rate) = waypoints.sample(0.0, &SVector::from([p, 5.0]));
        assert_eq!(rate, SVector::<f64, 2>::zeros());
        (target[0], waypoints.index())
    };
    assert_eq!(at(0.0), (1.0, 0));
    assert_eq!(at(0.95), (3.0, 1), "arrived at the first (speed left out)");
    assert_eq!(at(1.0), (3.0, 1), "never back");
    assert!(!waypoints.on_last());
    let mut at = |p: f64| {
        let (target, _) = waypoints.sample(0.0, &SVector::from([p, 5.0]));
        (target[0], waypoints.index())
    };
    assert_eq!(at(3.05), (-2.0, 2));
    assert_eq!(at(-2.0), (-2.0, 2), "the last is held");
    assert!(waypoints.on_last());
    assert!(Waypoints::new(points, -1.0, SVector::zeros(), [false; 2]).is_err());
    assert!(Waypoints::<2, 0>::new([], 1.0, SVector::zeros(), [false; 2]).is_err());
}

#[test]
fn a_bezier_reference_is_consistent_and_followed() {
    // P₁ = P₀ and P₂ = P₃: it starts and ends at rest, so the velocity target has no
    // jump the plant could not follow.
    let control = [
        SVector::from([0.0]),
        SVector::from([0.0]),
        SVector::from([3.0]),
        SVector::from([3.0]),
    ];
    // A state named twice is refused, with the index (issue 37, item 7): the later
    // target overwrote the earlier without a word.
    for (positions, velocities, twice) in [
        ([0, 0], None, 0.0),
        ([0, 1], Some([2, 1]), 1.0),
        ([0, 1], Some([2, 2]), 2.0),
    ] {
        let e = CubicBezier::<3, 2>::new(
            [SVector::zeros(); 4],
            0.0,
            1.0,
            SVector::zeros(),
            positions,
            velocities,
        )
        .expect_err("refused");
        assert!(
            matches!(e, flop_runtime::FlopError::SettingOutOfRange { value, .. } if value == twice),
            "{e}"
        );
    }
    let mut curve = CubicBezier::new(control, 1.0, 4.0, SVector::zeros(), [0], Some([1])).unwrap();
    // Its rates are the derivatives of its values (central differences).
    for t in [1.2, 2.0, 3.3, 4.7] {
        let (x, rate) = curve.sample(t, &SVector::<f64, 2>::zeros());
        let h = 1e-5;
        let (ahead, _) = curve.sample(t + h, &SVector::zeros());
        let (behind, _) = curve.sample(t - h, &SVector::zeros());
        let numeric = (ahead - behind) / (2.0 * h);
        assert!(
            (numeric - rate).amax() < 1e-8,
            "at {t}: {numeric} against {rate}"
        );
        // The velocity target is the position's rate: the plant can follow it exactly.
        assert!((x[1] - rate[0]).abs() < 1e-15);
    }
    // Held at the ends, at rest.
    assert_eq!(
        curve.sample(0.0, &SVector::zeros()),
        (SVector::zeros(), SVector::zeros())
    );
    assert_eq!(
        curve.sample(9.0, &SVector::zeros()),
        (SVector::from([3.0, 0.0]), SVector::zeros())
    );
    // Followed in closed loop from rest at its start: the feed-forward keeps the error
    // small all along, and the controller's residual is 0.
    let flop = FlopController::new(Cart::default(), Cart::default_cost()).unwrap();
    let mut tracking = Tracking::new(flop, curve);
    let traj = simulate(
        &Cart::default(),
        &mut tracking,
        SVector::zeros(),
        &Cart::default_cost(),
        &SVector::zeros(),
        &SimConfig::new(7.0, 1e-3),
    )
    .unwrap();
    let mut reference = curve;
    let worst = traj
        .t
        .iter()
        .zip(&traj.x)
        .map(|(t, x)| (x - reference.sample(*t, x).0).amax())
        .fold(0.0, f64::max);
    println!("Bézier tracking: largest error {worst:e}");
    assert!(worst < 5e-3, "{worst:e}");
    assert!(tracking.last_residual < 1e-12);
    assert!((traj.x.last().unwrap()[0] - 3.0).abs() < 1e-3);
}

/// The curve's interior against de Casteljau's construction (repeated linear
/// interpolation of the control points, an independent evaluation: issue 37, item 13),
/// in three coordinates: its points, and its velocity and acceleration targets from the
/// same construction on the differences of the control points (the hodographs).
#[test]
fn bezier_points_and_rates_match_de_casteljau() {
    type P = SVector<f64, 3>;
    fn casteljau(points: &[P], s: f64) -> P {
        let mut level: Vec<P> = points.to_vec();
        while level.len() > 1 {
            level = level
                .windows(2)
                .map(|w| w[0] * (1.0 - s) + w[1] * s)
                .collect();
        }
        level[0]
    }
    let control = [
        P::new(0.0, 1.0, -2.0),
        P::new(4.0, -3.0, 0.5),
        P::new(-1.0, 2.5, 3.0),
        P::new(2.0, 0.0, -1.0),
    ];
    let (start, duration) = (0.5, 2.5);
    let first: Vec<P> = control.windows(2).map(|w| (w[1] - w[0]) * 3.0).collect();
    let second: Vec<P> = first.windows(2).map(|w| (w[1] - w[0]) * 2.0).collect();
    // States: 3 positions (0, 1, 2) and their 3 velocities (3, 4, 5).
    let mut curve = CubicBezier::<6, 3>::new(
        control,
        start,
        duration,
        SVector::zeros(),
        [0, 1, 2],
        Some([3, 4, 5]),
    )
    .unwrap();
    for k in 1..40 {
        let s = k as f64 / 40.0;
        let (target, rate) = curve.sample(start + s * duration, &SVector::zeros());
        let point = casteljau(&control, s);
        let velocity = casteljau(&first, s) / duration;
        let acceleration = casteljau(&second, s) / (duration * duration);
        for i in 0..3 {
            assert!(
                (target[i] - point[i]).abs() < 1e-13,
                "s = {s}: {target} against {point}"
            );
            assert!((target[3 + i] - velocity[i]).abs() < 1e-13, "s = {s}");
            assert!((rate[i] - velocity[i]).abs() < 1e-13, "s = {s}");
            assert!((rate[3 + i] - acceleration[i]).abs() < 1e-13, "s = {s}");
        }
    }
}

/// Arrival at a waypoint and `Switch::Near` on an angle state are measured modulo a
/// turn, across the seam at ±π, and only for angle states (issue 37, item 13): the
/// distance is checked against the wrapped difference written out here.
#[test]
fn arrival_on_an_angle_state_is_measured_across_the_seam() {
    use crate::common::lever::{Lever, LeverParams};
    use flop_runtime::phases::Switch;
    use std::f64::consts::PI;
    let target = SVector::from([PI - 0.05, 0.0]);
    // 0.08 rad past the seam from the target, the other way round: 2π − 0.08 apart
    // as numbers.
    let x = SVector::from([-PI + 0.03, 0.0]);
    let wrapped = (x[0] - target[0] + PI).rem_euclid(2.0 * PI) - PI;
    assert!((wrapped - 0.08).abs() < 1e-12, "{wrapped}");
    let weights = SVector::from([1.0, 0.0]);
    for (radius, arrives) in [(0.1, true), (0.07, false)] {
        let near = Switch::<Lever, 2>::Near { radius, weights };
        let params = LeverParams::default();
        assert_eq!(
            near.holds(0.0, &x, &target, &params, &Lever::ANGLE_STATES),
            arrives,
            "radius {radius}"
        );
        // Not an angle: the numbers are 2π − 0.08 apart.
        assert!(!near.holds(0.0, &x, &target, &params, &[false, false]));
        let mut waypoints = Waypoints::new(
            [target, SVector::zeros()],
            radius,
            weights,
            Lever::ANGLE_STATES,
        )
        .unwrap();
        waypoints.sample(0.0, &x);
        assert_eq!(waypoints.index(), usize::from(arrives), "radius {radius}");
        let mut plain =
            Waypoints::new([target, SVector::zeros()], radius, weights, [false; 2]).unwrap();
        plain.sample(0.0, &x);
        assert_eq!(plain.index(), 0);
    }
}
