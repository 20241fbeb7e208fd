//! Every generated derivative of every model against num-dual (1e-12, relative with a
//! floor of 1) and against central finite differences (1e-6), at random points.

use crate::common;

use common::oracle::{check_model, uniform, Transcribed};
use flop_runtime::{plant, SVector};
use models::cartpole::{CartPole, CartPoleRod};
use models::scalar::ScalarTanh;
use num_dual::DualNum;
use rand::rngs::StdRng;

const POINTS: usize = 200;
const TOL_DUAL: f64 = 1e-12;
const TOL_FD: f64 = 1e-6;

impl Transcribed<1, 1> for ScalarTanh {
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 1>,
        u: &SVector<D, 1>,
    ) -> SVector<D, 1> {
        SVector::from([x[0] * x[0].tanh() + u[0]])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, _x: &SVector<D, 1>) -> D {
        D::from(0.0)
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, _u: &SVector<D, 1>) -> D {
        D::from(0.0)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 1>, SVector<f64, 1>) {
        (
            SVector::from([uniform(rng, -3.0, 3.0)]),
            SVector::from([uniform(rng, -5.0, 5.0)]),
        )
    }
}

impl Transcribed<4, 1> for CartPole {
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 4>,
        u: &SVector<D, 1>,
    ) -> SVector<D, 4> {
        let p = &self.params;
        let (s, c) = (x[1].sin(), x[1].cos());
        let den = s.powi(2) * p.m_pole + p.m_cart;
        let dv = (u[0] + s * p.m_pole * (x[3].powi(2) * p.l - c * p.g)) / den;
        let domega = (s * p.g - c * dv) / p.l;
        SVector::from([x[2], x[3], dv, domega])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, x: &SVector<D, 4>) -> D {
        let p = &self.params;
        let pi = std::f64::consts::PI;
        (x[1].powi(2) * -p.a1).exp() * -p.k1
            + ((x[1] + pi).powi(2) * -p.a2).exp() * p.k2
            + ((x[1] - pi).powi(2) * -p.a3).exp() * p.k3
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, _u: &SVector<D, 1>) -> D {
        D::from(0.0)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 4>, SVector<f64, 1>) {
        let x = SVector::from([
            uniform(rng, -2.0, 2.0),
            uniform(rng, -4.0, 4.0),
            uniform(rng, -3.0, 3.0),
            uniform(rng, -6.0, 6.0),
        ]);
        (x, SVector::from([uniform(rng, -10.0, 10.0)]))
    }
}

impl Transcribed<4, 1> for CartPoleRod {
    /// The uniform rod from its Lagrangian, solved as the 2×2 system of the mass matrix
    /// [[M + m, m d cos θ], [m d cos θ, J]] (d = l/2, J = m l²/3) by Cramer's rule: an
    /// independent form of the model's reduced rates.
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 4>,
        u: &SVector<D, 1>,
    ) -> SVector<D, 4> {
        let p = &self.params;
        let (s, c) = (x[1].sin(), x[1].cos());
        let d = p.l / 2.0;
        let j = p.m_pole * p.l * p.l / 3.0;
        let coupling = c * (p.m_pole * d);
        let rhs_x = u[0] + s * x[3].powi(2) * (p.m_pole * d);
        let rhs_theta = s * (p.m_pole * p.g * d);
        let det = -coupling * coupling + (p.m_cart + p.m_pole) * j;
        let dv = (rhs_x * j - coupling * rhs_theta) / det;
        let domega = (rhs_theta * (p.m_cart + p.m_pole) - coupling * rhs_x) / det;
        SVector::from([x[2], x[3], dv, domega])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, x: &SVector<D, 4>) -> D {
        let point = CartPole::new(models::cartpole::CartPoleParams {
            m_cart: self.params.m_cart,
            m_pole: self.params.m_pole,
            l: self.params.l,
            g: self.params.g,
            k1: self.params.k1,
            k2: self.params.k2,
            k3: self.params.k3,
            a1: self.params.a1,
            a2: self.params.a2,
            a3: self.params.a3,
        });
        Transcribed::<4, 1>::g(&point, x)
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, _u: &SVector<D, 1>) -> D {
        D::from(0.0)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 4>, SVector<f64, 1>) {
        Transcribed::<4, 1>::sample(&CartPole::default(), rng)
    }
}

plant! {
    /// A test plant that uses every function of the DSL, `if`/`else`, `min`/`max`, a
    /// constant offset C, two inputs with a state-dependent h(x) and an input penalty.
    pub Zoo {
        params { k: 2.0, c0: -0.5, umax: 3.0, a: 4.0 }
        state { p, q, r }
        input { u1, u2 }
        dynamics {
            let w = p.sin() * q.cos() + (0.3 * r).tan();
            let rho = (1.0 + p.powi(2)).sqrt().ln() + (0.5 * q.tanh()).asin() - (0.4 * r.tanh()).acos();
            der(p) = w * rho.atan() + p.sinh() / q.cosh() + k * u1 + c0;
            der(q) = (-0.5 * q.powi(2)).exp() * r.abs() + p.atan2(1.0 + q.powi(2)) - p.hypot(r) * q.signum() * 0.1
                   + (1.5 + p.sin()).powf(0.7 + 0.1 * q.cos()) + p.exp() * u2 + der(p) * 0.01;
            der(r) = if p > q { p.max(r) * q } else { q.min(r) - p } + (2.0 + q.cos()) * u1 - r.cos() * u2 - 9.81;
        }
        cost {
            target { p: 0.0, q: 0.0, r: 0.0 }
            Q = [[1.0, 0.1, 0.0], [0.1, 2.0, 0.0], [0.0, 0.0, 3.0]];
            R = diag(1.0, 0.5);
            penalty = (p - 1.0).powi(2) * q.cos().powi(2) + (-(r * r)).exp() / (1.0 + p.powi(2));
            input_penalty = (-a * (u1 - umax).powi(2)).exp() + (-a * (u1 + umax).powi(2)).exp()
                          + 0.1 * u1.powi(2) * u2.powi(2) + u2.sin().powi(3);
            dtau = 0.1;
        }
    }
}

impl Transcribed<3, 2> for Zoo {
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 3>,
        u: &SVector<D, 2>,
    ) -> SVector<D, 3> {
        let pr = &self.params;
        let (p, q, r) = (x[0], x[1], x[2]);
        let one = D::from(1.0);
        let w = p.sin() * q.cos() + (r * 0.3).tan();
        let rho = (p.powi(2) + 1.0).sqrt().ln() + (q.tanh() * 0.5).asin() - (r.tanh() * 0.4).acos();
        let dp = w * rho.atan() + p.sinh() / q.cosh() + u[0] * pr.k + pr.c0;
        let abs = |v: D| if v.re() >= 0.0 { v } else { -v };
        let signum = |v: D| {
            D::from(if v.re() > 0.0 {
                1.0
            } else if v.re() < 0.0 {
                -1.0
            } else {
                0.0
            })
        };
        let hypot = (p.powi(2) + r.powi(2)).sqrt();
        let base = p.sin() + 1.5;
        let expo = q.cos() * 0.1 + 0.7;
        let dq = (q.powi(2) * -0.5).exp() * abs(r) + p.atan2(q.powi(2) + one)
            - hypot * signum(q) * 0.1
            + (base.ln() * expo).exp()
            + p.exp() * u[1]
            + dp * 0.01;
        let branch = if p.re() > q.re() {
            (if p.re() > r.re() { p } else { r }) * q
        } else {
            (if q.re() < r.re() { q } else { r }) - p
        };
        let dr = branch + (q.cos() + 2.0) * u[0] - r.cos() * u[1] - 9.81;
        SVector::from([dp, dq, dr])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, x: &SVector<D, 3>) -> D {
        let (p, q, r) = (x[0], x[1], x[2]);
        (p - 1.0).powi(2) * q.cos().powi(2) + (-(r * r)).exp() / (p.powi(2) + 1.0)
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, u: &SVector<D, 2>) -> D {
        let pr = &self.params;
        ((u[0] - pr.umax).powi(2) * -pr.a).exp()
            + ((u[0] + pr.umax).powi(2) * -pr.a).exp()
            + u[0].powi(2) * u[1].powi(2) * 0.1
            + u[1].sin().powi(3)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 3>, SVector<f64, 2>) {
        // Stay away from the kinks of abs, signum, min, max and the if (measure zero,
        // but finite differences straddle them within 1e-6).
        loop {
            let x = SVector::from([
                uniform(rng, -1.5, 1.5),
                uniform(rng, -1.5, 1.5),
                uniform(rng, -1.5, 1.5),
            ]);
            let gaps = [x[0] - x[1], x[0] - x[2], x[1] - x[2], x[1], x[2]];
            if gaps.iter().all(|g| g.abs() > 1e-3) {
                return (
                    x,
                    SVector::from([uniform(rng, -4.0, 4.0), uniform(rng, -2.0, 2.0)]),
                );
            }
        }
    }
}

impl Transcribed<6, 2> for arm::Arm {
    /// The two-link arm from its kinetic energy, T = ½ q̇ᵀ M(q) q̇ with M's constants
    /// α = I₁ + I₂ + m₁c₁² + m₂(l₁² + c₂²), β = m₂ l₁ c₂, δ = I₂ + m₂c₂²
    /// (M = [[α + 2β cos q₂, δ + β cos q₂], [δ + β cos q₂, δ]]), the potential from the
    /// centres of mass' heights, and q̈ = M⁻¹(τ + d − C q̇ − ∂V/∂q − b q̇) by Cramer.
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 6>,
        u: &SVector<D, 2>,
    ) -> SVector<D, 6> {
        let p = &self.params;
        let (c1, c2) = (p.l1 / 2.0, p.l2 / 2.0);
        let (i1, i2) = (p.m1 * p.l1 * p.l1 / 12.0, p.m2 * p.l2 * p.l2 / 12.0);
        let alpha = i1 + i2 + p.m1 * c1 * c1 + p.m2 * (p.l1 * p.l1 + c2 * c2);
        let beta = p.m2 * p.l1 * c2;
        let delta = i2 + p.m2 * c2 * c2;
        let (q1, q2, w1, w2) = (x[0], x[1], x[2], x[3]);
        let m11 = q2.cos() * (2.0 * beta) + alpha;
        let m12 = q2.cos() * beta + delta;
        let m22 = D::from(delta);
        // Christoffel terms: the derivative of M along q₂ is −β sin q₂ [[2, 1], [1, 0]].
        let s = q2.sin() * beta;
        let coriolis1 = -s * (w1 * w2 * 2.0 + w2 * w2);
        let coriolis2 = s * w1 * w1;
        // V = g (m₁ c₁ sin q₁ + m₂ (l₁ sin q₁ + c₂ sin(q₁ + q₂))).
        let v2 = (q1 + q2).cos() * (p.m2 * c2 * p.g);
        let v1 = q1.cos() * ((p.m1 * c1 + p.m2 * p.l1) * p.g) + v2;
        let r1 = u[0] + x[4] - coriolis1 - v1 - w1 * p.friction;
        let r2 = u[1] + x[5] - coriolis2 - v2 - w2 * p.friction;
        let det = m11 * m22 - m12 * m12;
        SVector::from([
            w1,
            w2,
            (r1 * m22 - r2 * m12) / det,
            (r2 * m11 - r1 * m12) / det,
            D::from(0.0),
            D::from(0.0),
        ])
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, _x: &SVector<D, 6>) -> D {
        D::from(0.0)
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, _u: &SVector<D, 2>) -> D {
        D::from(0.0)
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 6>, SVector<f64, 2>) {
        let x = SVector::from([
            uniform(rng, -3.0, 3.0),
            uniform(rng, -3.0, 3.0),
            uniform(rng, -8.0, 8.0),
            uniform(rng, -8.0, 8.0),
            uniform(rng, -5.0, 5.0),
            uniform(rng, -5.0, 5.0),
        ]);
        (
            x,
            SVector::from([uniform(rng, -30.0, 30.0), uniform(rng, -15.0, 15.0)]),
        )
    }
}

/// The arm with its torque limits in the cost: `Arm`'s dynamics (from its shared
/// helper, transcribed above) and the input penalty w (τ₁/30)⁸ + w (τ₂/15)⁸.
impl Transcribed<6, 2> for arm::ArmSoftLimits {
    fn f<D: DualNum<Primitive = f64> + Copy>(
        &self,
        x: &SVector<D, 6>,
        u: &SVector<D, 2>,
    ) -> SVector<D, 6> {
        let hard = self.hard();
        hard.f(x, u)
    }
    fn g<D: DualNum<Primitive = f64> + Copy>(&self, _x: &SVector<D, 6>) -> D {
        D::from(0.0)
    }
    fn gu<D: DualNum<Primitive = f64> + Copy>(&self, u: &SVector<D, 2>) -> D {
        ((u[0] / 30.0).powi(8) + (u[1] / 15.0).powi(8)) * self.params.w_lim
    }
    fn sample(&self, rng: &mut StdRng) -> (SVector<f64, 6>, SVector<f64, 2>) {
        arm::Arm::default().sample(rng)
    }
}

#[test]
fn arm_derivatives_with_its_disturbance_states() {
    let w = check_model(&arm::Arm::default(), POINTS, 17, TOL_DUAL, TOL_FD);
    println!("Arm worst: {w:?}");
    let mut heavier = arm::Arm::default();
    heavier.params.m2 += 0.3;
    heavier.params.friction = 0.2;
    check_model(&heavier, POINTS, 18, TOL_DUAL, TOL_FD);
    let soft = arm::soft_limits(&arm::Arm::default(), 1000.0);
    check_model(&soft, POINTS, 20, TOL_DUAL, TOL_FD);
}

#[test]
fn scalar_tanh_derivatives() {
    let w = check_model(&ScalarTanh::default(), POINTS, 1, TOL_DUAL, TOL_FD);
    println!("ScalarTanh worst: {w:?}");
}

#[test]
fn cartpole_derivatives() {
    let w = check_model(&CartPole::default(), POINTS, 2, TOL_DUAL, TOL_FD);
    println!("CartPole worst: {w:?}");
}

#[test]
fn cartpole_derivatives_with_other_parameters() {
    let mut plant = CartPole::default();
    plant.params.m_cart = 2.3;
    plant.params.l = 0.8;
    plant.params.a1 = 0.7;
    let w = check_model(&plant, POINTS, 3, TOL_DUAL, TOL_FD);
    println!("CartPole (perturbed) worst: {w:?}");
}

#[test]
fn cartpole_rod_derivatives() {
    let w = check_model(&CartPoleRod::default(), POINTS, 5, TOL_DUAL, TOL_FD);
    println!("CartPoleRod worst: {w:?}");
    let mut plant = CartPoleRod::default();
    plant.params.m_cart = 2.3;
    plant.params.m_pole = 0.4;
    plant.params.l = 0.8;
    let w = check_model(&plant, POINTS, 6, TOL_DUAL, TOL_FD);
    println!("CartPoleRod (other parameters) worst: {w:?}");
}

#[test]
fn tilted_the_rod_falls_faster_than_the_point_mass() {
    use flop_runtime::Plant;
    // Upright at rest with no force both are at rest; tilted, the rod (inertia m l²/3
    // about the hinge, centre of mass at l/2) falls faster than the point mass: with
    // the cart held, θ̈ = 3 g sin θ / (2 l) against g sin θ / l.
    let (point, rod) = (CartPole::default(), CartPoleRod::default());
    let rest = SVector::from([0.0, 0.0, 0.0, 0.0]);
    let u = SVector::from([0.0]);
    assert_eq!(point.dynamics(&rest, &u), SVector::<f64, 4>::zeros());
    assert_eq!(rod.dynamics(&rest, &u), SVector::<f64, 4>::zeros());
    let tilted = SVector::from([0.0, 0.3, 0.0, 0.0]);
    let (fp, fr) = (point.dynamics(&tilted, &u), rod.dynamics(&tilted, &u));
    assert!(fr[3] > fp[3] && fp[3] > 0.0, "{fp} {fr}");
}

#[test]
fn zoo_derivatives() {
    let w = check_model(&Zoo::default(), POINTS, 4, TOL_DUAL, TOL_FD);
    println!("Zoo worst: {w:?}");
}

#[test]
fn zoo_offset_is_the_constant_part() {
    use flop_runtime::Plant;
    let z = Zoo::default();
    let c = z.offset();
    assert_eq!(c, SVector::from([-0.5, 0.0, -9.81]));
    const { assert!(<Zoo as Plant<3, 2>>::HAS_INPUT_PENALTY) };
    const { assert!(!<CartPole as Plant<4, 1>>::HAS_INPUT_PENALTY) };
}

/// The arm's outputs (its tip) and their generated Jacobian against the tip written by
/// hand, differentiated by num-dual, and against central differences.
#[test]
fn arm_output_jacobian() {
    use flop_runtime::Outputs;
    use num_dual::{jacobian, DualSVec64};
    use rand::SeedableRng;
    fn tip<D: DualNum<Primitive = f64> + Copy>(
        p: &arm::ArmParams,
        x: &SVector<D, 6>,
    ) -> SVector<D, 2> {
        let (q1, q12) = (x[0], x[0] + x[1]);
        SVector::from([
            q1.cos() * p.l1 + q12.cos() * p.l2,
            q1.sin() * p.l1 + q12.sin() * p.l2,
        ])
    }
    let model = arm::Arm::default();
    assert_eq!(arm::Arm::OUTPUT_NAMES, ["tip_x", "tip_y"]);
    assert_eq!(
        arm::Arm::OUTPUT_STATES,
        [true, true, false, false, false, false]
    );
    let mut rng = rand::rngs::StdRng::seed_from_u64(19);
    for _ in 0..POINTS {
        let (x, _) = model.sample(&mut rng);
        let y = model.output(&x);
        let by_hand = tip(&model.params, &x);
        assert!((y - by_hand).amax() <= 1e-15, "{y} vs {by_hand}");
        let (_, dual) = jacobian(|xd: SVector<DualSVec64<6>, 6>| tip(&model.params, &xd), &x);
        let generated = model.output_jacobian(&x);
        let fd = common::oracle::central(&x, |xx| model.output(xx));
        for (g, (d, f)) in generated.iter().zip(dual.iter().zip(fd.iter())) {
            assert!(
                common::oracle::rel(*g, *d) <= TOL_DUAL,
                "{generated} vs {dual}"
            );
            assert!(common::oracle::rel(*g, *f) <= TOL_FD, "{generated} vs {fd}");
        }
    }
}
