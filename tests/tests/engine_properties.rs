//! Property test of the engine's derivatives: random expression trees over every
//! supported function are written as DSL text (the body of a helper, called by the
//! dynamics, the penalty and a guarded penalty term), expanded by the engine, and their
//! generated derivatives (first and second order, evaluated through the engine's IR)
//! compared with num-dual's on the same tree.

use flop_engine::graph::Var;
use flop_engine::ops::{Form, BINARY, SPECIAL, UNARY};
use num_dual::{gradient, hessian, Dual2SVec64, DualNum, DualSVec64};
use proptest::prelude::*;
use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
use std::cell::Cell;

#[derive(Clone, Copy, Debug)]
enum Cmp {
    Lt,
    Ge,
}

/// An expression over three variables, as the test sees it. Operators are named as in
/// the engine's table (`flop_engine::ops`), so that every operator the engine has is
/// generated, and one without an oracle here fails the test.
#[derive(Clone, Debug)]
enum E {
    Const(f64),
    Var(usize),
    /// A unary operator of the table: `neg` or a function.
    Un(&'static str, Box<E>),
    /// A binary operator of the table (`add` .. `hypot`), or `min` or `max`.
    Bin(&'static str, Box<E>, Box<E>),
    Powi(Box<E>, i32),
    If(Cmp, Box<E>, Box<E>, Box<E>, Box<E>),
}

fn un(name: &'static str, a: E) -> E {
    E::Un(name, Box::new(a))
}

fn bin(name: &'static str, a: E, b: E) -> E {
    E::Bin(name, Box::new(a), Box::new(b))
}

fn hypot(a: E, b: f64) -> E {
    bin("hypot", a, E::Const(b))
}

/// The unary operators of the engine's table.
fn unary_names() -> Vec<&'static str> {
    UNARY.iter().map(|r| r.name).collect()
}

/// The binary operators of the engine's table, and `min` and `max`.
fn binary_names() -> Vec<&'static str> {
    BINARY
        .iter()
        .map(|r| r.name)
        .chain(SPECIAL.iter().map(|r| r.name).filter(|&n| n != "powi"))
        .collect()
}

/// Keeps arguments inside the functions' domains, so that most cases are defined:
/// the guards are ordinary tree nodes, so both sides see the same expression.
fn guarded(op: &'static str, a: E) -> E {
    let a = match op {
        "asin" | "acos" => bin("mul", E::Const(0.9), un("tanh", a)),
        "ln" | "sqrt" => hypot(a, 0.5),
        "tan" => un("tanh", a),
        _ => a,
    };
    un(op, a)
}

fn expr() -> impl Strategy<Value = E> {
    let leaf = prop_oneof![
        (-20i32..=20)
            .prop_filter("nonzero", |v| *v != 0)
            .prop_map(|v| E::Const(f64::from(v) / 8.0)),
        (0usize..3).prop_map(E::Var),
    ];
    leaf.prop_recursive(5, 48, 4, |inner| {
        prop_oneof![
            (prop::sample::select(unary_names()), inner.clone()).prop_map(|(op, a)| guarded(op, a)),
            (
                prop::sample::select(binary_names()),
                inner.clone(),
                inner.clone()
            )
                .prop_map(|(op, a, b)| match op {
                    "powf" => bin(op, hypot(a, 0.5), b),
                    _ => bin(op, a, b),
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

/// How the table writes operator `name`: its form, `Method` for `min` and `max`.
fn form(name: &str) -> Form {
    UNARY
        .iter()
        .find(|r| r.name == name)
        .map(|r| r.form)
        .or_else(|| BINARY.iter().find(|r| r.name == name).map(|r| r.form))
        .unwrap_or(Form::Method)
}

/// The tree as DSL text, over the given variable names, in both spellings the DSL
/// accepts (method and free function) depending on depth parity.
fn render(e: &E, vars: &[&str; 3], depth: usize) -> String {
    let r = |e: &E| render(e, vars, depth + 1);
    match e {
        E::Const(v) => format!("({v:?})"),
        E::Var(i) => vars[*i].to_string(),
        E::Un(name, a) => match form(name) {
            Form::Prefix(c) => format!("({c}{})", r(a)),
            _ if depth.is_multiple_of(2) => format!("{}.{name}()", r(a)),
            _ => format!("{name}({})", r(a)),
        },
        E::Bin(name, a, b) => match form(name) {
            Form::Infix(c, _) => format!("({} {c} {})", r(a), r(b)),
            _ if depth.is_multiple_of(2) => format!("{}.{name}({})", r(a), r(b)),
            _ => format!("{name}({}, {})", r(a), r(b)),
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

/// num-dual's value of unary operator `name`, with f64 semantics at the kinks; `None`
/// for an operator this test has no oracle for.
pub(crate) fn unary_oracle<D: DualNum<Primitive = f64> + Copy>(name: &str, a: D) -> Option<D> {
    Some(match name {
        "neg" => -a,
        "sin" => a.sin(),
        "cos" => a.cos(),
        "tan" => a.tan(),
        "asin" => a.asin(),
        "acos" => a.acos(),
        "atan" => a.atan(),
        "sinh" => a.sinh(),
        "cosh" => a.cosh(),
        // num-dual's tanh is sinh/cosh, whose derivative cancels catastrophically in
        // the tails (and overflows past |a| ≈ 710); there 1 − 2/(e^{2a} + 1) is
        // accurate, but it loses the value near 0.
        "tanh" if a.re().abs() > 1.0 => D::from(1.0) - (D::from(2.0) / ((a * 2.0).exp() + 1.0)),
        "tanh" => a.tanh(),
        "exp" => a.exp(),
        "ln" => a.ln(),
        "sqrt" => a.sqrt(),
        "abs" => {
            if a.re() < 0.0 {
                -a
            } else {
                a
            }
        }
        "signum" => D::from(if a.re() < 0.0 { -1.0 } else { 1.0 }),
        _ => return None,
    })
}

/// num-dual's value of binary operator `name`; `None` for an operator this test has
/// no oracle for.
pub(crate) fn binary_oracle<D: DualNum<Primitive = f64> + Copy>(
    name: &str,
    a: D,
    b: D,
) -> Option<D> {
    Some(match name {
        "add" => a + b,
        "sub" => a - b,
        "mul" => a * b,
        "div" => a / b,
        "powf" => a.powd(b),
        // num-dual's atan2 loses the second derivative near the axes (at
        // atan2(−0.125, 1.08e-4) its f'' is off by 2e-10 relative). The same function
        // through a ratio of magnitude ≤ 1 is accurate everywhere:
        "atan2" => {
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
        "hypot" => (a * a + b * b).sqrt(),
        "min" => {
            if a.re() < b.re() {
                a
            } else {
                b
            }
        }
        "max" => {
            if a.re() > b.re() {
                a
            } else {
                b
            }
        }
        _ => return None,
    })
}

/// The tree evaluated over any dual number, with f64 semantics for the kinks.
fn eval<D: DualNum<Primitive = f64> + Copy + Magnitude>(e: &E, x: &[D; 3]) -> D {
    let v = match e {
        E::Const(c) => D::from(*c),
        E::Var(i) => x[*i],
        E::Un(op, a) => {
            let a = eval(a, x);
            unary_oracle(op, a).unwrap_or_else(|| panic!("no num-dual oracle for `{op}`"))
        }
        E::Bin(op, a, b) => {
            let (a, b) = (eval(a, x), eval(b, x));
            // The quotient rule's terms are not nodes of the tree: note their size, the
            // scale of the cancellation in (a'b − ab')/b².
            let terms = match *op {
                "div" => a.magnitude() * b.magnitude() / (b.re() * b.re()),
                "atan2" => a.magnitude() * b.magnitude() / (a.re() * a.re() + b.re() * b.re()),
                _ => 0.0,
            };
            SCALE.with(|s| s.set(s.get().max(terms)));
            binary_oracle(op, a, b).unwrap_or_else(|| panic!("no num-dual oracle for `{op}`"))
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

/// The tree as a plant: a helper `tree` holding it, called by the dynamics and the
/// penalties; g(x) = tree(x) + w · tree(x), the second a term guarded by the parameter
/// w; g(u) = tree(u).
fn plant_text(e: &E) -> String {
    let tree = render(e, &["a", "b", "c"], 0);
    format!(
        "T {{ params {{ w: 0.0 }} state {{ x0, x1, x2 }} input {{ u0, u1, u2 }}
           fn tree(a, b, c) = {tree};
           dynamics {{ der(x0) = tree(x0, x1, x2) + u0; der(x1) = u1; der(x2) = u2; }}
           cost {{ Q = diag(1.0, 1.0, 1.0); R = diag(1.0, 1.0, 1.0); dtau = 1.0;
                   penalty = tree(x0, x1, x2); penalty guarded = w * tree(x0, x1, x2);
                   input_penalty = tree(u0, u1, u2); }} }}"
    )
}

/// The weight of the guarded term when it is switched on.
const W: f64 = 2.5;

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
    let at = |w: f64| {
        move |var: Var| match var {
            Var::State(i) | Var::Input(i) => p[i],
            Var::Param(_) => w,
        }
    };
    let (env, on) = (at(0.0), at(W));
    // The guarded term off: exactly g = tree; on: g = (1 + w) tree.
    let penalty = g.eval(&[analysis.model.cost.penalty], &env)[0];
    close(penalty, v, scale)?;
    let penalty_on = g.eval(&[analysis.model.cost.penalty], &on)[0];
    close(penalty_on, (1.0 + W) * v, (1.0 + W) * scale)?;
    let term_off = g.eval(&[analysis.model.cost.penalty_terms[0].1], &env)[0];
    prop_assert_eq!(term_off, 0.0);
    let phi_row = g.eval(&d.phi_jac[0], &env);
    let gamma = g.eval(&d.gamma, &env);
    let gamma_on = g.eval(&d.gamma, &on);
    let gu = g.eval(&d.gu_grad, &env);
    for k in 0..3 {
        close(phi_row[k], grad[k], scale)?;
        close(gamma[k], grad[k], scale)?;
        close(gamma_on[k], (1.0 + W) * grad[k], (1.0 + W) * scale)?;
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
        // A failure is printed as its tree and point, to be added to `REGRESSIONS`
        // below: proptest's own regression file is not read by a runner without a
        // source file, so it is not written either.
        failure_persistence: None,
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

/// The engine's value, first and second derivative of `e` along variable `k` at `p`,
/// read from the penalty g(x), its gradient and the Hessian of g(u) of `plant_text`.
fn engine_along(e: &E, p: [f64; 3], k: usize) -> [f64; 3] {
    let Ok(analysis) = flop_engine::analyse(plant_text(e).parse().expect("lexes")) else {
        panic!("the plant lowers");
    };
    // The guarded term off (w = 0): g is the tree itself.
    let env = |var: Var| match var {
        Var::State(i) | Var::Input(i) => p[i],
        Var::Param(_) => 0.0,
    };
    let g = &analysis.model.graph;
    let d = &analysis.derived;
    [
        g.eval(&[analysis.model.cost.penalty], &env)[0],
        g.eval(&d.gamma, &env)[k],
        g.eval(&d.gu_hess[k], &env)[k],
    ]
}

/// The cases the random search once shrank failures to, kept until now in a
/// `proptest-regressions` file that no runner read (a runner without a source file
/// reads none). Each is outside the scale the random comparison accepts (a quotient
/// near 0, intermediates past 1e3), so each is checked here against its value and
/// derivatives computed to 50 digits (mpmath, `diff(f, x, k)`, rounded to f64), to the
/// accuracy its
/// conditioning allows: `tolerance` on |engine − exact| / max(1, |exact|).
#[test]
fn cases_the_search_once_failed_on_pass() {
    let x = |i| E::Var(i);
    let cases = [
        // x / tan(tanh(x)) near 0, where the quotient rule's terms cancel (f ≈ 1 +
        // x⁴/15): the engine's f'' is the difference of terms ≈ 2.
        (
            bin("div", x(0), un("tan", un("tanh", x(0)))),
            [0.016280276844023354, 0.0, 0.0],
            0,
            [
                1.0000000046829283,
                1.1505262603900193e-6,
                0.0002119911028751969,
            ],
            1e-11,
        ),
        // tan(tanh(w)), w = x⁻³ ≈ −25: tanh w is −1 to the last bit, its derivatives
        // ≈ 1e-19 (the engine's 1 − tanh² w is 0 there).
        (
            un("tan", un("tanh", E::Powi(Box::new(x(0)), -3))),
            [-0.3409329151083198, 0.0, 0.0],
            0,
            [
                -1.5574077246549023,
                -3.671971941841209e-19,
                1.587621565113003e-16,
            ],
            1e-12,
        ),
        // cos(y⁻³) at y = −0.193: f'' ≈ 1.2e4, from terms of 4.7e6.
        (
            un("cos", E::Powi(Box::new(x(1)), -3)),
            [0.0, -0.19267150049951723, 0.0],
            1,
            [-0.012128732140915558, -2176.804317678017, 12288.13903227936],
            1e-11,
        ),
    ];
    for (e, p, k, exact, tolerance) in cases {
        assert!(
            matches!(check_case(&e, p), Err(TestCaseError::Reject(_))),
            "in the compared scale now: compare it with num-dual instead"
        );
        let got = engine_along(&e, p, k);
        for (g, x) in got.iter().zip(exact) {
            let error = (g - x).abs() / x.abs().max(1.0);
            println!(
                "{}: {g:e} vs {x:e}, {error:e}",
                render(&e, &["x0", "x1", "x2"], 0)
            );
            assert!(error <= tolerance, "{got:?} vs {exact:?}");
        }
    }
}

/// Every operator of the engine's table is generated above; each must have an oracle.
#[test]
fn every_operator_of_the_table_has_an_oracle() {
    let a = DualSVec64::<3>::from_re(0.3);
    let b = DualSVec64::<3>::from_re(0.7);
    for name in unary_names() {
        assert!(unary_oracle(name, a).is_some(), "no oracle for `{name}`");
    }
    for name in binary_names() {
        assert!(
            binary_oracle(name, a, b).is_some(),
            "no oracle for `{name}`"
        );
    }
    let listed: Vec<&str> = flop_engine::ops::functions().map(|f| f.name).collect();
    for name in listed {
        assert!(
            name == "powi" || unary_names().contains(&name) || binary_names().contains(&name),
            "`{name}` is not generated"
        );
    }
}
