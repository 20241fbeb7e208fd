//! Derivatives at the kinks of hypot, sqrt, powf, atan2 and abs (`docs/dsl.md`,
//! "Kinks"): against num-dual away from them, and at them against the limits derived
//! by hand, where a product is smooth although a factor is not.

use crate::common;

use common::oracle::{check_model, uniform, Transcribed};
use flop_runtime::{plant, Plant, SMatrix, SVector};
use num_dual::DualNum;
use rand::rngs::StdRng;

plant! {
    /// A planar quadrotor with quadratic drag, `cd · tanh(v) · |(vy, vz)|`: at hover the
    /// speed's hypot has a 0/0 derivative, the drag a derivative 0.
    pub Quad {
        params { cd: 0.3, m: 1.2, g: 9.81 }
        state { y, z, vy, vz }
        input { fy, fz }
        dynamics {
            let speed = vy.hypot(vz);
            der(y) = vy;
            der(z) = vz;
            der(vy) = (fy - cd * vy.tanh() * speed) / m;
            der(vz) = (fz - cd * vz.tanh() * speed) / m - g;
        }
        cost { Q = diag(1.0, 1.0, 1.0, 1.0); R = diag(1.0, 1.0); dtau = 0.1; }
    }
}

plant! {
    /// One kink per equation, each inside a product that is smooth there.
    pub Kinks {
        state { a, b, c, d }
        input { u }
        dynamics {
            der(a) = (a * a + b * b).sqrt() * b.tanh() + u;
            der(b) = c.powf(1.5 + 0.1 * d.sin());
            der(c) = (a * a + b * b) * b.atan2(a);
            der(d) = d * d.abs() + a.hypot(b) * a.sin();
        }
        cost { Q = diag(1.0, 1.0, 1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

plant! {
    /// sqrt's kinks written with powf and an exponent below 1: the rule must be sqrt's
    /// (issue 37, item 9: `powf(·, 0.5)` gave a NaN where sqrt gives 0).
    pub HalfPowers {
        state { a, b, c, d }
        input { u }
        dynamics {
            der(a) = (a * a + b * b).powf(0.5) * b.tanh() + u;
            der(b) = c.powf(0.5 + 0.1 * d.sin());
            der(c) = (a * a + b * b).sqrt() * b.tanh();
            der(d) = c.powf(0.5);
        }
        cost { Q = diag(1.0, 1.0, 1.0, 1.0); R = diag(1.0); dtau = 0.1; }
    }
}

plant! {
    /// sqrt alone: at 0 its derivative is the one-sided +∞, not a finite number.
    pub Root {
        state { x }
        input { u }
        dynamics { der(x) = x.sqrt() + u; }
        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }
}

impl Transcribed<4, 2> for Quad {
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 4>,
        u: &SVector<D, 2>,
    ) -> SVector<D, 4> {
        let p = &self.params;
        let speed = (x[2] * x[2] + x[3] * x[3]).sqrt();
        SVector::from([
            x[2],
            x[3],
            (u[0] - x[2].tanh() * speed * p.cd) / p.m,
            (u[1] - x[3].tanh() * speed * p.cd) / p.m - p.g,
        ])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, _x: &SVector<D, 4>) -> D {
        D::from(0.0)
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, _u: &SVector<D, 2>) -> D {
        D::from(0.0)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 4>, SVector<f64, 2>) {
        let x = SVector::from_fn(|_, _| uniform(rng, -3.0, 3.0));
        (x, SVector::from_fn(|_, _| uniform(rng, -5.0, 5.0)))
    }
}

impl Transcribed<4, 1> for Kinks {
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 4>,
        u: &SVector<D, 1>,
    ) -> SVector<D, 4> {
        let (a, b, c, d) = (x[0], x[1], x[2], x[3]);
        let norm = (a * a + b * b).sqrt();
        let abs = if d.re() < 0.0 { -d } else { d };
        SVector::from([
            norm * b.tanh() + u[0],
            c.powd(d.sin() * 0.1 + 1.5),
            (a * a + b * b) * b.atan2(a),
            d * abs + norm * a.sin(),
        ])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, _x: &SVector<D, 4>) -> D {
        D::from(0.0)
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, _u: &SVector<D, 1>) -> D {
        D::from(0.0)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 4>, SVector<f64, 1>) {
        // Away from the kinks: c > 0 (powf's domain), d away from 0, (a, b) off the
        // origin and off atan2's branch cut (a < 0, b ≈ 0).
        let x = SVector::from([
            uniform(rng, 0.2, 2.0),
            uniform(rng, -2.0, 2.0),
            uniform(rng, 0.1, 2.0),
            uniform(rng, 0.1, 2.0) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 },
        ]);
        (x, SVector::from([uniform(rng, -3.0, 3.0)]))
    }
}

use rand::Rng;

#[test]
fn away_from_the_kinks_the_rules_are_num_dual_s() {
    let w = check_model(&Quad::default(), 200, 11, 1e-12, 1e-6);
    println!("Quad worst: {w:?}");
    let w = check_model(&Kinks::default(), 200, 12, 1e-12, 1e-6);
    println!("Kinks worst: {w:?}");
}

#[test]
fn the_quadrotor_at_hover_has_its_true_finite_jacobian() {
    let quad = Quad::default();
    let hover = SVector::<f64, 4>::from([0.3, -1.0, 0.0, 0.0]);
    // By hand: the drag cd tanh(vy) |v| is o(|v|) at v = 0, so its derivative is 0, and
    // Φ is the kinematics alone.
    let mut expect = SMatrix::<f64, 4, 4>::zeros();
    expect[(0, 2)] = 1.0;
    expect[(1, 3)] = 1.0;
    assert_eq!(quad.drift_jacobian(&hover), expect);
    assert_eq!(quad.fused(&hover).phi_jacobian, expect);
    let u = SVector::from([0.0, quad.params.m * quad.params.g]);
    assert_eq!(quad.fused_relinearised(&hover, &u).phi_jacobian, expect);
    // Arbitrarily close to hover the Jacobian tends to it: no jump at the kink.
    let near = SVector::<f64, 4>::from([0.3, -1.0, 1e-9, -2e-9]);
    assert!((quad.drift_jacobian(&near) - expect).amax() < 1e-8);
}

#[test]
fn at_the_kinks_each_product_gets_its_limit() {
    let kinks = Kinks::default();
    // (a, b) at the origin, c = 0, d = 0: every product vanishes to second order or
    // has a factor with a finite one-sided derivative, so Φ = 0 here: sqrt's norm and
    // hypot take partials 0 at the origin, powf's b c^(b−1) = 0 at c = 0 for b = 1.5,
    // atan2's partials are 0 at the origin, and d·|d| has derivative 2|d| = 0.
    let x = SVector::<f64, 4>::from([0.0, 0.0, 0.0, 0.0]);
    assert_eq!(kinks.drift_jacobian(&x), SMatrix::<f64, 4, 4>::zeros());
    assert_eq!(kinks.fused(&x).phi_jacobian, SMatrix::<f64, 4, 4>::zeros());
    // powf with a varying exponent at c = 0, d ≠ 0: ∂/∂c = b c^(b−1) = 0 and
    // ∂/∂d = c^b ln c · 0.1 cos d → 0.
    let x = SVector::<f64, 4>::from([0.5, 0.2, 0.0, 0.7]);
    let phi = kinks.drift_jacobian(&x);
    assert_eq!((phi[(1, 2)], phi[(1, 3)]), (0.0, 0.0));
    assert!(phi.iter().all(|v| v.is_finite()), "{phi}");
}

#[test]
fn sqrt_alone_keeps_its_infinite_one_sided_derivative() {
    let root = Root::default();
    let phi = root.drift_jacobian(&SVector::from([0.0]));
    assert_eq!(phi[(0, 0)], f64::INFINITY);
    assert_eq!(
        Root::default().dynamics(&SVector::from([4.0]), &SVector::zeros())[0],
        2.0
    );
}

#[test]
fn powf_below_one_takes_sqrts_rule_at_zero() {
    let plant = HalfPowers::default();
    // At the origin the norm's partials are 0, written with powf(0.5) as with sqrt.
    let x = SVector::<f64, 4>::from([0.0, 0.0, 0.0, 0.7]);
    let phi = plant.drift_jacobian(&x);
    assert_eq!(phi.row(0), phi.row(2), "{phi}");
    assert_eq!((phi[(0, 0)], phi[(0, 1)]), (0.0, 0.0), "{phi}");
    // c^(0.5 + 0.1 sin d) at c = 0: ∂/∂c is the one-sided +∞, ∂/∂d (da = 0 there) is 0,
    // not ∞ · 0 = NaN.
    assert_eq!(phi[(1, 2)], f64::INFINITY, "{phi}");
    assert_eq!(phi[(1, 3)], 0.0, "{phi}");
    // c^0.5 alone keeps sqrt's one-sided +∞ at 0, and its other partials are 0.
    assert_eq!(phi[(3, 2)], f64::INFINITY, "{phi}");
    assert_eq!(
        (phi[(3, 0)], phi[(3, 1)], phi[(3, 3)]),
        (0.0, 0.0, 0.0),
        "{phi}"
    );
    assert_eq!(plant.fused(&x).phi_jacobian, phi);
    // Away from the kinks the rule is the classical one (against sqrt's, and c^0.5's
    // derivative 0.5 / sqrt c).
    let x = SVector::<f64, 4>::from([0.3, -0.4, 0.25, 0.0]);
    let phi = plant.drift_jacobian(&x);
    assert!((phi.row(0) - phi.row(2)).amax() < 1e-15, "{phi}");
    assert!((phi[(3, 2)] - 1.0).abs() < 1e-15, "{phi}");
}
