//! The cart-pole's eq 84 control step written three other ways, as the yardsticks of the
//! generated controller (issue 7): by hand with hand-derived Jacobians and a solve that
//! uses the sparsity of Φᵀ + G; with the same equations differentiated at run time by
//! num-dual; with central finite differences of the generated φ and g. And the floor:
//! φ and g evaluated alone. `tests/tests/reference_controllers.rs` checks that every
//! variant returns the generated controller's input.
//!
//! Shared by the benches and that test through `#[path]`, so not every item is used
//! by every includer.
// `!(a > b)` is the deliberate spelling of "not above b": true for NaN too.
#![allow(dead_code, clippy::neg_cmp_op_on_partial_ord)]

use std::f64::consts::PI;

use flop_runtime::{linalg, CostSpec, Plant, SMatrix, SVector};
use models::cartpole::{CartPole, CartPoleParams};
use num_dual::{gradient, jacobian, DualNum, DualSVec64};

/// The eq 84 cost of the benchmarks: the model's cost with S = 0 (the DSL sketch's
/// plant and cost, under the plain law).
pub fn eq84_cost() -> CostSpec<4, 1> {
    let mut cost = CartPole::default_cost();
    cost.s = SMatrix::zeros();
    cost
}

/// The settings every variant shares: Q's diagonal, 1/R, g = −1/Δτ, B = h(x_T).
#[derive(Clone, Copy, Debug)]
pub struct Shared {
    pub params: CartPoleParams,
    pub q: [f64; 4],
    pub r_inv: f64,
    pub g: f64,
    /// 1/g and 1/l, computed once: the step multiplies by them.
    pub inv_g: f64,
    pub inv_l: f64,
    /// The non-zero entries of B = h(0): [0, 0, 1/M, −1/(M l)].
    pub b2: f64,
    pub b3: f64,
}

impl Shared {
    pub fn new(params: CartPoleParams, cost: &CostSpec<4, 1>) -> Self {
        Self {
            params,
            q: [
                cost.q[(0, 0)],
                cost.q[(1, 1)],
                cost.q[(2, 2)],
                cost.q[(3, 3)],
            ],
            r_inv: 1.0 / cost.r[(0, 0)],
            g: -1.0 / cost.dtau,
            inv_g: -cost.dtau,
            inv_l: 1.0 / params.l,
            b2: 1.0 / params.m_cart,
            b3: -1.0 / (params.m_cart * params.l),
        }
    }
}

/// (a) By hand: the Jacobian entries derived on paper, and (Φᵀ + G) λ = r solved by
/// its structure. With Φ's rows 0 and 1 the constants [0, 0, 1, 0] and [0, 0, 0, 1] and
/// G = g I, the system is
///
/// ```text
/// [ g  0  0    0     ] λ0 = r0           → λ0 = r0 / g
/// [ 0  g  p21  p31   ] λ1   r1
/// [ 1  0  g    0     ] λ2 = r2           → λ2 = (r2 − λ0) / g
/// [ 0  1  p23  p33+g ] λ3   r3           → a 2 × 2 in (λ1, λ3)
/// ```
///
/// so one division for λ0, one for λ2 and Cramer's rule for the rest. `None` where the
/// 2 × 2 is singular or the input not finite (the checks the generated step makes).
#[inline(never)]
pub fn hand_written(s: &Shared, x: &SVector<f64, 4>) -> Option<f64> {
    // The state check every controller makes (a NaN state is an error, not an input).
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let p = &s.params;
    // θ measured modulo a turn (an angle state), as the generated step measures it.
    let (theta, v, omega) = (flop_runtime::angles::wrap_angle(x[1]), x[2], x[3]);
    let (sn, cs) = theta.sin_cos();
    let den = p.m_cart + p.m_pole * sn * sn;
    let inv_den = 1.0 / den;
    let t3 = p.l * omega * omega - p.g * cs;
    let phi2 = p.m_pole * sn * t3 * inv_den;
    // ∂φ2/∂θ, ∂φ2/∂ω, ∂φ3/∂θ, ∂φ3/∂ω.
    let p21 =
        (p.m_pole * cs * t3 + p.m_pole * p.g * sn * sn - 2.0 * p.m_pole * sn * cs * phi2) * inv_den;
    let p23 = 2.0 * p.m_pole * p.l * sn * omega * inv_den;
    let p31 = (p.g * cs + sn * phi2 - cs * p21) * s.inv_l;
    let p33 = -cs * p23 * s.inv_l;
    // γ_θ of eq 95.
    let (tp, tm) = (theta + PI, theta - PI);
    let gamma = 2.0 * p.k1 * p.a1 * theta * (-p.a1 * theta * theta).exp()
        - 2.0 * p.k2 * p.a2 * tp * (-p.a2 * tp * tp).exp()
        - 2.0 * p.k3 * p.a3 * tm * (-p.a3 * tm * tm).exp();
    let r0 = s.q[0] * x[0];
    let r1 = s.q[1] * theta + gamma;
    let r2 = s.q[2] * v;
    let r3 = s.q[3] * omega;
    let g = s.g;
    let l0 = r0 * s.inv_g;
    let l2 = (r2 - l0) * s.inv_g;
    let r1 = r1 - p21 * l2;
    let r3 = r3 - p23 * l2;
    let det = g * (p33 + g) - p31;
    if !(det.abs() > 1e-12 * (g * g).max(p31.abs())) {
        return None;
    }
    let l3 = (g * r3 - r1) / det;
    let l1 = (r1 - p31 * l3) * s.inv_g;
    let _ = l1; // B's first two entries are 0: λ0 and λ1 do not reach u.
    let u = s.r_inv * (s.b2 * l2 + s.b3 * l3);
    u.is_finite().then_some(u)
}

/// (a′) The hand-written Jacobians with the generic pivoted solve the generated
/// controller uses: separates what the structured solve buys from the rest.
#[inline(never)]
pub fn hand_written_generic_solve(s: &Shared, x: &SVector<f64, 4>) -> Option<f64> {
    let p = &s.params;
    let theta = x[1];
    let (sn, cs) = theta.sin_cos();
    let inv_den = 1.0 / (p.m_cart + p.m_pole * sn * sn);
    let t3 = p.l * x[3] * x[3] - p.g * cs;
    let phi2 = p.m_pole * sn * t3 * inv_den;
    let p21 =
        (p.m_pole * cs * t3 + p.m_pole * p.g * sn * sn - 2.0 * p.m_pole * sn * cs * phi2) * inv_den;
    let p23 = 2.0 * p.m_pole * p.l * sn * x[3] * inv_den;
    let mut phi = SMatrix::<f64, 4, 4>::zeros();
    phi[(0, 2)] = 1.0;
    phi[(1, 3)] = 1.0;
    phi[(2, 1)] = p21;
    phi[(2, 3)] = p23;
    phi[(3, 1)] = (p.g * cs + sn * phi2 - cs * p21) / p.l;
    phi[(3, 3)] = -cs * p23 / p.l;
    let (tp, tm) = (theta + PI, theta - PI);
    let gamma = 2.0 * p.k1 * p.a1 * theta * (-p.a1 * theta * theta).exp()
        - 2.0 * p.k2 * p.a2 * tp * (-p.a2 * tp * tp).exp()
        - 2.0 * p.k3 * p.a3 * tm * (-p.a3 * tm * tm).exp();
    finish(s, x, &phi, &SVector::from([0.0, gamma, 0.0, 0.0]))
}

/// The cart-pole's φ(x), written over any dual number (as in the derivative tests).
fn drift<D: DualNum<Primitive = f64> + Copy>(
    p: &CartPoleParams,
    x: &SVector<D, 4>,
) -> SVector<D, 4> {
    let (sn, cs) = x[1].sin_cos();
    let den = sn.powi(2) * p.m_pole + p.m_cart;
    let dv = sn * p.m_pole * (x[3].powi(2) * p.l - cs * p.g) / den;
    let domega = (sn * p.g - cs * dv) / p.l;
    SVector::from([x[2], x[3], dv, domega])
}

/// The penalty g(x) of eq 95 over any dual number.
fn penalty<D: DualNum<Primitive = f64> + Copy>(p: &CartPoleParams, x: &SVector<D, 4>) -> D {
    (x[1].powi(2) * -p.a1).exp() * -p.k1
        + ((x[1] + PI).powi(2) * -p.a2).exp() * p.k2
        + ((x[1] - PI).powi(2) * -p.a3).exp() * p.k3
}

/// The rest of the step, given Φ and γ, as the generated controller does it: the
/// generic pivoted solve of `flop_runtime::linalg`.
#[inline]
fn finish(
    s: &Shared,
    x: &SVector<f64, 4>,
    phi: &SMatrix<f64, 4, 4>,
    gamma: &SVector<f64, 4>,
) -> Option<f64> {
    let q = SVector::from(s.q);
    let rhs = q.component_mul(x) + gamma;
    let system = phi.transpose() + SMatrix::<f64, 4, 4>::identity() * s.g;
    let (lambda, pivot) = linalg::solve(system, rhs);
    if !(pivot > 1e-12 * phi.amax().max(s.g.abs())) {
        return None;
    }
    let u = s.r_inv * (s.b2 * lambda[2] + s.b3 * lambda[3]);
    u.is_finite().then_some(u)
}

/// (b) num-dual: Φ and γ by forward mode at run time (one tangent per state).
#[inline(never)]
pub fn num_dual(s: &Shared, x: &SVector<f64, 4>) -> Option<f64> {
    let p = s.params;
    let (_, phi) = jacobian(|y: SVector<DualSVec64<4>, 4>| drift(&p, &y), x);
    let (_, gamma) = gradient(|y: SVector<DualSVec64<4>, 4>| penalty(&p, &y), x);
    finish(s, x, &phi, &gamma)
}

/// (c) Central finite differences of the generated φ and g (h = 1e-6 · max(1, |x_k|)).
#[inline(never)]
pub fn finite_differences(s: &Shared, plant: &CartPole, x: &SVector<f64, 4>) -> Option<f64> {
    let mut phi = SMatrix::<f64, 4, 4>::zeros();
    let mut gamma = SVector::<f64, 4>::zeros();
    for k in 0..4 {
        let h = 1e-6 * x[k].abs().max(1.0);
        let (mut up, mut down) = (*x, *x);
        up[k] += h;
        down[k] -= h;
        phi.set_column(k, &((plant.drift(&up) - plant.drift(&down)) / (2.0 * h)));
        gamma[k] = (plant.penalty(&up) - plant.penalty(&down)) / (2.0 * h);
    }
    finish(s, x, &phi, &gamma)
}

/// (d) The floor: φ(x) and g(x) evaluated, nothing else (generated code).
#[inline(never)]
pub fn floor(plant: &CartPole, x: &SVector<f64, 4>) -> f64 {
    // black_box: every component counts, none may be optimised away.
    let f = std::hint::black_box(plant.drift(x));
    f[0] + std::hint::black_box(plant.penalty(x))
}

/// `count` states spread over where the swing-up goes: x ∈ [−2, 2], θ ∈ [−π, π],
/// ẋ ∈ [−3, 3], θ̇ ∈ [−6, 6], from a fixed seed.
pub fn states(count: usize) -> Vec<SVector<f64, 4>> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(20261213);
    (0..count)
        .map(|_| {
            SVector::from([
                rng.gen_range(-2.0..2.0),
                rng.gen_range(-PI..PI),
                rng.gen_range(-3.0..3.0),
                rng.gen_range(-6.0..6.0),
            ])
        })
        .collect()
}
