//! Property test of the engine's derivatives: random expression trees over every
//! supported function are written as DSL text, expanded by the engine, and their
//! generated derivatives (first and second order, evaluated through the engine's IR)
//! compared with num-dual's on the same tree.

use flop_engine::graph::Var;
use num_dual::{gradient, hessian, Dual2SVec64, DualNum, DualSVec64};
use proptest::prelude::*;
use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
use std::cell::Cell;

#[derive(Clone, Copy, Debug)]
enum Un {
    Neg,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Ln,
    Sqrt,
    Abs,
    Signum,
}

#[derive(Clone, Copy, Debug)]
enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Powf,
    Atan2,
    Hypot,
    Min,
    Max,
}

#[derive(Clone, Copy, Debug)]
enum Cmp {
    Lt,
    Ge,
}

/// An expression over three variables, as the test sees it.
#[derive(Clone, Debug)]
enum E {
    Const(f64),
    Var(usize),
    Un(Un, Box<E>),
    Bin(Bin, Box<E>, Box<E>),
    Powi(Box<E>, i32),
    If(Cmp, Box<E>, Box<E>, Box<E>, Box<E>),
}

fn hypot(a: E, b: f64) -> E {
    E::Bin(Bin::Hypot, Box::new(a), Box::new(E::Const(b)))
}

/// Keeps arguments inside the functions' domains, so that most cases are defined:
/// the guards are ordinary tree nodes, so both sides see the same expression.
fn guarded(op: Un, a: E) -> E {
    let a = match op {
        Un::Asin | Un::Acos => E::Bin(
            Bin::Mul,
            Box::new(E::Const(0.9)),
            Box::new(E::Un(Un::Tanh, Box::new(a))),
        ),
        Un::Ln | Un::Sqrt => hypot(a, 0.5),
        Un::Tan => E::Un(Un::Tanh, Box::new(a)),
        _ => a,
    };
    E::Un(op, Box::new(a))
}

fn expr() -> impl Strategy<Value = E> {
    let leaf = prop_oneof![
        (-20i32..=20)
            .prop_filter("nonzero", |v| *v != 0)
            .prop_map(|v| E::Const(f64::from(v) / 8.0)),
        (0usize..3).prop_map(E::Var),
    ];
    leaf.prop_recursive(5, 48, 4, |inner| {
        let un = prop_oneof![
            Just(Un::Neg),
            Just(Un::Sin),
            Just(Un::Cos),
            Just(Un::Tan),
            Just(Un::Asin),
            Just(Un::Acos),
            Just(Un::Atan),
            Just(Un::Sinh),
            Just(Un::Cosh),
            Just(Un::Tanh),
            Just(Un::Exp),
            Just(Un::Ln),
            Just(Un::Sqrt),
            Just(Un::Abs),
            Just(Un::Signum),
        ];
        let bin = prop_oneof![
            Just(Bin::Add),
            Just(Bin::Sub),
            Just(Bin::Mul),
            Just(Bin::Div),
            Just(Bin::Powf),
            Just(Bin::Atan2),
            Just(Bin::Hypot),
            Just(Bin::Min),
            Just(Bin::Max),
        ];
        prop_oneof![
            (un, inner.clone()).prop_map(|(op, a)| guarded(op, a)),
            (bin, inner.clone(), inner.clone()).prop_map(|(op, a, b)| match op {
                Bin::Powf => E::Bin(op, Box::new(hypot(a, 0.5)), Box::new(b)),
                _ => E::Bin(op, Box::new(a), Box::new(b)),
            }),
            (inner.clone(), -3i32..=4).prop_map(|(a, n)| E::Powi(Box::new(a), n)),
            (
                prop_oneof![Just(Cmp::Lt), Just(Cmp::Ge)],
                inner.clone(),
                inner.clone(),
                inner.clone(),
                inner
            )
                .prop_map(|(c, a, b, t, o)| E::If(
                    c,
                    Box::new(a),
                    Box::new(b),
                    Box::new(t),
                    Box::new(o)
                )),
        ]
    })
}

/// The tree as DSL text, over the given variable names, in both spellings the DSL
/// accepts (method and free function) depending on depth parity.
fn render(e: &E, vars: &[&str; 3], depth: usize) -> String {
    let r = |e: &E| render(e, vars, depth + 1);
    match e {
        E::Const(v) => format!("({v:?})"),
        E::Var(i) => vars[*i].to_string(),
        E::Un(Un::Neg, a) => format!("(-{})", r(a)),
        E::Un(op, a) => {
            let name = format!("{op:?}").to_lowercase();
            if depth.is_multiple_of(2) {
                format!("{}.{name}()", r(a))
            } else {
                format!("{name}({})", r(a))
            }
        }
        E::Bin(op, a, b) => match op {
            Bin::Add => format!("({} + {})", r(a), r(b)),
            Bin::Sub => format!("({} - {})", r(a), r(b)),
            Bin::Mul => format!("({} * {})", r(a), r(b)),
            Bin::Div => format!("({} / {})", r(a), r(b)),
            _ => {
                let name = format!("{op:?}").to_lowercase();
                if depth.is_multiple_of(2) {
                    format!("{}.{name}({})", r(a), r(b))
                } else {
                    format!("{name}({}, {})", r(a), r(b))
                }
            }
        },
        E::Powi(a, n) => format!("{}.powi({n})", r(a)),
        E::If(c, a, b, t, o) => {
            let op = match c {
                Cmp::Lt => "<",
                Cmp::Ge => ">=",
            };
            format!(
                "(if {} {op} {} {{ {} }} else {{ {} }})",
                r(a),
                r(b),
                r(t),
                r(o)
            )
        }
    }
}

thread_local! {
    /// Whether the last evaluation met a non-finite intermediate.
    static DEGENERATE: Cell<bool> = const { Cell::new(false) };
    /// The largest |engine − num-dual| / max(1, |num-dual|) seen, for the report.
    static WORST: Cell<f64> = const { Cell::new(0.0) };
    /// The largest magnitude of any intermediate value or derivative of the last
    /// evaluation: the scale of the rounding errors both sides make.
    static SCALE: Cell<f64> = const { Cell::new(0.0) };
}

/// Dual numbers whose parts the scale can read.
trait Magnitude {
    /// The largest |part| of the number.
    fn magnitude(&self) -> f64;
}

/// The largest |part|, NaN if any part is NaN (`f64::max` would drop it).
fn amax<M: IntoIterator<Item = f64>>(parts: Option<M>) -> f64 {
    parts.map_or(0.0, |p| {
        p.into_iter().fold(0.0, |a: f64, v| {
            if a.is_nan() || v.is_nan() {
                f64::NAN
            } else {
                a.max(v.abs())
            }
        })
    })
}

impl Magnitude for DualSVec64<3> {
    fn magnitude(&self) -> f64 {
        self.re.abs().max(amax(
            self.eps.0.map(|m| m.iter().copied().collect::<Vec<_>>()),
        ))
    }
}

impl Magnitude for Dual2SVec64<3> {
    fn magnitude(&self) -> f64 {
        let v1 = amax(self.v1.0.map(|m| m.iter().copied().collect::<Vec<_>>()));
        let v2 = amax(self.v2.0.map(|m| m.iter().copied().collect::<Vec<_>>()));
        if self.re.is_nan() || v1.is_nan() || v2.is_nan() {
            f64::NAN
        } else {
            self.re.abs().max(v1).max(v2)
        }
    }
}

/// Records the magnitude of an intermediate value and its derivatives: rounding errors
/// of both sides scale with the largest of them (a quotient rule that cancels, say).
fn note<D: DualNum<Primitive = f64> + Copy + Magnitude>(v: D) -> D {
    let m = v.magnitude();
    SCALE.with(|s| s.set(s.get().max(m)));
    if !m.is_finite() {
        // An intermediate overflowed or divided by zero (0⁻¹ is inf for the engine and
        // NaN inside num-dual's powi): both sides are right about nothing there.
        DEGENERATE.with(|d| d.set(true));
    }
    v
}

/// The tree evaluated over any dual number, with f64 semantics for the kinks.
fn eval<D: DualNum<Primitive = f64> + Copy + Magnitude>(e: &E, x: &[D; 3]) -> D {
    let v = match e {
        E::Const(c) => D::from(*c),
        E::Var(i) => x[*i],
        E::Un(op, a) => {
            let a = eval(a, x);
            match op {
                Un::Neg => -a,
                Un::Sin => a.sin(),
                Un::Cos => a.cos(),
                Un::Tan => a.tan(),
                Un::Asin => a.asin(),
                Un::Acos => a.acos(),
                Un::Atan => a.atan(),
                Un::Sinh => a.sinh(),
                Un::Cosh => a.cosh(),
                // num-dual's tanh is sinh/cosh, whose derivative cancels
                // catastrophically in the tails (and overflows past |a| ≈ 710); there
                // 1 − 2/(e^{2a} + 1) is accurate, but it loses the value near 0.
                Un::Tanh if a.re().abs() > 1.0 => {
                    D::from(1.0) - (D::from(2.0) / ((a * 2.0).exp() + 1.0))
                }
                Un::Tanh => a.tanh(),
                Un::Exp => a.exp(),
                Un::Ln => a.ln(),
                Un::Sqrt => a.sqrt(),
                Un::Abs => {
                    if a.re() < 0.0 {
                        -a
                    } else {
                        a
                    }
                }
                Un::Signum => D::from(if a.re() < 0.0 { -1.0 } else { 1.0 }),
            }
        }
        E::Bin(op, a, b) => {
            let (a, b) = (eval(a, x), eval(b, x));
            // The quotient rule's terms are not nodes of the tree: note their size, the
            // scale of the cancellation in (a'b − ab')/b².
            let terms = match op {
                Bin::Div => a.magnitude() * b.magnitude() / (b.re() * b.re()),
                Bin::Atan2 => a.magnitude() * b.magnitude() / (a.re() * a.re() + b.re() * b.re()),
                _ => 0.0,
            };
            SCALE.with(|s| s.set(s.get().max(terms)));
            match op {
                Bin::Add => a + b,
                Bin::Sub => a - b,
                Bin::Mul => a * b,
                Bin::Div => a / b,
                Bin::Powf => a.powd(b),
                // num-dual's atan2 loses the second derivative near the axes (at
                // atan2(−0.125, 1.08e-4) its f'' is off by 2e-10 relative). The same
                // function through a ratio of magnitude ≤ 1 is accurate everywhere:
                Bin::Atan2 => {
                    let (y, x) = (a, b);
                    let pi = std::f64::consts::PI;
                    if x.re().abs() >= y.re().abs() {
                        let base = (y / x).atan();
                        match (x.re() < 0.0, y.re() < 0.0) {
                            (false, _) => base,
                            (true, false) => base + pi,
                            (true, true) => base - pi,
                        }
                    } else {
                        let half = if y.re() < 0.0 { -pi / 2.0 } else { pi / 2.0 };
                        -(x / y).atan() + half
                    }
                }
                Bin::Hypot => (a * a + b * b).sqrt(),
                Bin::Min => {
                    if a.re() < b.re() {
                        a
                    } else {
                        b
                    }
                }
                Bin::Max => {
                    if a.re() > b.re() {
                        a
                    } else {
                        b
                    }
                }
            }
        }
        E::Powi(a, n) => {
            let a = eval(a, x);
            match n {
                0 => D::from(1.0),
                _ => a.powi(*n),
            }
        }
        E::If(c, a, b, t, o) => {
            let (a, b) = (eval(a, x).re(), eval(b, x).re());
            let holds = match c {
                Cmp::Lt => a < b,
                Cmp::Ge => a >= b,
            };
            if holds {
                eval(t, x)
            } else {
                eval(o, x)
            }
        }
    };
    note(v)
}

fn plant_text(e: &E) -> String {
    let ex = render(e, &["x0", "x1", "x2"], 0);
    let eu = render(e, &["u0", "u1", "u2"], 0);
    format!(
        "T {{ state {{ x0, x1, x2 }} input {{ u0, u1, u2 }}
           dynamics {{ der(x0) = {ex} + u0; der(x1) = u1; der(x2) = u2; }}
           cost {{ Q = diag(1.0, 1.0, 1.0); R = diag(1.0, 1.0, 1.0); dtau = 1.0;
                   penalty = {ex}; input_penalty = {eu}; }} }}"
    )
}

/// Passes when |a − b| ≤ 1e-12 · max(1, |b|, scale of the intermediates).
///
/// Both sides round differently (num-dual's tanh is sinh/cosh, its quotient rule is
/// one expression, the engine shares and reorders), so the bound is relative to the
/// largest intermediate, and cases whose intermediates exceed 1e3 are skipped: there
/// the rounding of either side, not the derivative, decides the last digits
/// (for cos(x⁻³) at x = −0.19 the exact f'' is 12288.1390322930, the engine gives
/// 12288.1390322387 and num-dual 12288.1390321040).
fn close(a: f64, b: f64, scale: f64) -> Result<(), TestCaseError> {
    let bound = 1e-12 * b.abs().max(1.0).max(scale);
    let relative = (a - b).abs() / b.abs().max(1.0);
    WORST.with(|w| w.set(w.get().max(relative)));
    prop_assert!(
        (a - b).abs() <= bound,
        "engine {a:e} vs num-dual {b:e} (scale {scale:e})"
    );
    Ok(())
}

fn cases() -> u32 {
    std::env::var("FLOP_PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

/// One case: the tree `e` at the point `p`.
fn check_case(e: &E, p: [f64; 3]) -> Result<(), TestCaseError> {
    let text = plant_text(e);
    let tokens: proc_macro2::TokenStream = text.parse().expect("rendered DSL lexes");
    let analysis = match flop_engine::analyse(tokens) {
        Ok(a) => a,
        Err((errors, _)) => return Err(TestCaseError::fail(format!("{text}: {}", errors[0]))),
    };
    // num-dual: value, gradient and Hessian of the tree at p.
    SCALE.with(|s| s.set(0.0));
    DEGENERATE.with(|d| d.set(false));
    let pv = nalgebra::SVector::<f64, 3>::from(p);
    let (v, grad) = gradient(
        |d: nalgebra::SVector<DualSVec64<3>, 3>| eval(e, &[d[0], d[1], d[2]]),
        &pv,
    );
    let (_, _, hess) = hessian(
        |d: nalgebra::SVector<Dual2SVec64<3>, 3>| eval(e, &[d[0], d[1], d[2]]),
        &pv,
    );
    let scale = SCALE.with(|s| s.get()).max(grad.amax()).max(hess.amax());
    prop_assume!(
        !DEGENERATE.with(Cell::get)
            && v.is_finite()
            && grad.iter().chain(hess.iter()).all(|g| g.is_finite())
            && scale < 1e3
    );

    let g = &analysis.model.graph;
    let d = &analysis.derived;
    let env = |var: Var| match var {
        Var::State(i) | Var::Input(i) => p[i],
        Var::Param(_) => f64::NAN,
    };
    let penalty = g.eval(&[analysis.model.cost.penalty], &env)[0];
    close(penalty, v, scale)?;
    let phi_row = g.eval(&d.phi_jac[0], &env);
    let gamma = g.eval(&d.gamma, &env);
    let gu = g.eval(&d.gu_grad, &env);
    for k in 0..3 {
        close(phi_row[k], grad[k], scale)?;
        close(gamma[k], grad[k], scale)?;
        close(gu[k], grad[k], scale)?;
        let row = g.eval(&d.gu_hess[k], &env);
        for l in 0..3 {
            close(row[l], hess[(k, l)], scale)?;
        }
    }
    // The input matrix of der(x0) = e + u0 is e_0, exactly.
    let h = g.eval(&d.h[0], &env);
    prop_assert_eq!(h, vec![1.0, 0.0, 0.0]);
    Ok(())
}

#[test]
fn engine_derivatives_match_num_dual() {
    let config = ProptestConfig {
        cases: cases(),
        max_global_rejects: 1_000_000,
        ..ProptestConfig::default()
    };
    // A fixed seed: CI must not depend on luck. Set FLOP_PROPTEST_CASES higher locally
    // to search further.
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let strategy = (expr(), prop::array::uniform3(-1.5f64..1.5));
    if let Err(e) = runner.run(&strategy, |(e, p)| check_case(&e, p)) {
        panic!("{e}");
    }
    println!(
        "{} expression trees passed; largest |engine − num-dual| / max(1, |num-dual|) = {:e}",
        cases(),
        WORST.with(Cell::get)
    );
}
