//! The engine never panics: random and mutated DSL token streams are fed to it, and
//! every case must come back as generated code or as errors, both valid Rust.

use proptest::prelude::*;
use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
use std::cell::Cell;
use std::str::FromStr;

/// Token texts mutations draw from: DSL keywords, names, operators and oddities.
const POOL: &[&str] = &[
    "params",
    "state",
    "input",
    "dynamics",
    "cost",
    "der",
    "let",
    "target",
    "Q",
    "S",
    "R",
    "penalty",
    "input_penalty",
    "dtau",
    "diag",
    "x",
    "theta",
    "v",
    "omega",
    "force",
    "u",
    "m",
    "PI",
    "E",
    "if",
    "else",
    "sin",
    "cos",
    "powi",
    "powf",
    "exp",
    "ln",
    "min",
    "max",
    "atan2",
    "hypot",
    "foo",
    "self",
    "state",
    "out",
    "t1",
    "r#type",
    "=",
    ";",
    ",",
    ":",
    ".",
    "+",
    "-",
    "*",
    "/",
    "^",
    "%",
    "!",
    "<",
    ">",
    "<=",
    "&&",
    "==",
    "?",
    "#",
    "&",
    "|",
    "0",
    "1",
    "2.5",
    "-3",
    "1e400",
    "0.0",
    "1e-300",
    "2147483648",
    "-2147483648",
    "\"s\"",
    "'c'",
    "1u8",
    "3.0f32",
    "()",
    "[]",
    "{}",
    "(x)",
    "[1.0]",
    "[[1.0]]",
    "{ x }",
    "diag()",
    "diag(1.0)",
    "der(x)",
    "x.powi(2)",
    "x.powi(2147483647)",
    "x.powi(-2147483648)",
    "x.powf(0.5)",
    // The constructs added since the first DSL: helpers, `shared`, angles, actuators,
    // tuples, named and guarded penalties.
    "fn",
    "shared",
    "angle",
    "actuator",
    "k",
    "_",
    "(a, b)",
    "(x, x)",
    "let (a, b) =",
    "fn f(a) = a * 2.0;",
    "fn two(a) = (a, a);",
    "f(x)",
    "two(x)",
    "theta: angle",
    "u: actuator(k = 10.0)",
    "actuator(k = 0.0)",
    "shared s { params { k: 1.0 } }",
    "penalty obstacle =",
    "w_obs",
    "w_obs * x",
    "obstacle",
    // Disturbance states (issue 36).
    "disturbance",
    "d: disturbance",
    "der(d) = 0.0;",
];

/// The seed texts: every plant of the project, each as an invocation of its own (with
/// its invocation's `shared` block): the models', the tests' and the examples', found in
/// every Rust file under `models/src`, `tests/tests` and `examples` (so that each
/// construct of `docs/dsl.md` a plant uses is mutated: helpers, `shared`, `angle`,
/// `disturbance`, actuators, tuple lets, named and guarded penalty terms), and one written here.
fn seeds() -> Vec<String> {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in ["models/src", "tests/tests", "examples"] {
        rust_files(&root.join(dir), &mut files);
    }
    files.sort();
    let mut out: Vec<String> = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        if !text.contains("plant!") {
            continue;
        }
        let found = flop_studies::expand::invocations(&text)
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        for invocation in found {
            let seed = invocation.tokens.to_string();
            // A seed must expand cleanly itself (a plant that fails on purpose, in a
            // compile-fail case, is left out), and is kept once.
            if flop_engine::analyse(invocation.tokens).is_ok() && !out.contains(&seed) {
                out.push(seed);
            }
        }
    }
    out.push(
        "Z { params { k: 2.0 } state { p, q } input { a, b } dynamics { let w = p.sin(); der(p) = w * k + a; \
         der(q) = if p > q { p.max(q) } else { q.min(p) } + der(p) * b; } cost { target { p: 1.0 } \
         Q = [[1.0, 0.0], [0.0, 1.0]]; R = diag(1.0, 2.0); penalty = p.powi(2); input_penalty = a.powi(4); dtau = 0.1; } }"
            .to_string(),
    );
    out
}

/// Every `.rs` file under `dir`, outside build directories.
fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "target") {
                rust_files(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The constructs of `docs/dsl.md` that the seeds must hold between them, as the
/// token text that shows each (`to_string` of a token stream spaces its tokens).
const CONSTRUCTS: &[(&str, &str)] = &[
    ("params", "params {"),
    ("a helper", "fn "),
    ("a shared block", "shared "),
    ("an angle state", ": angle"),
    ("a disturbance state", ": disturbance"),
    ("an actuator", "actuator ("),
    ("a tuple let", "let ("),
    ("a named penalty", "penalty obstacle"),
    ("an input penalty", "input_penalty"),
    ("der on the right", "* der ("),
    ("an if", "if "),
    ("a target", "target {"),
    ("a full matrix", "[["),
    ("S", "S = "),
];

#[test]
fn the_seeds_hold_every_construct_of_the_dsl() {
    let seeds = seeds();
    assert!(seeds.len() >= 40, "only {} seeds", seeds.len());
    for (what, text) in CONSTRUCTS {
        assert!(
            seeds.iter().any(|s| s.contains(text)),
            "no seed holds {what} (`{text}`)"
        );
    }
    println!("{} seeds", seeds.len());
}

/// Splits text into token-sized pieces, with delimiters as their own pieces so that
/// mutations can unbalance them.
fn pieces(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for ch in text.chars() {
        if ch.is_whitespace() || "(){}[];,".contains(ch) {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            if !ch.is_whitespace() {
                out.push(ch.to_string());
            }
        } else {
            cur.push(ch);
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Insert(usize, usize),
    Replace(usize, usize),
    Swap(usize, usize),
    Duplicate(usize),
}

fn apply(mut toks: Vec<String>, muts: &[Mutation]) -> Vec<String> {
    for m in muts {
        if toks.is_empty() {
            break;
        }
        let n = toks.len();
        match *m {
            Mutation::Delete(i) => {
                toks.remove(i % n);
            }
            Mutation::Insert(i, p) => toks.insert(i % (n + 1), POOL[p % POOL.len()].to_string()),
            Mutation::Replace(i, p) => toks[i % n] = POOL[p % POOL.len()].to_string(),
            Mutation::Swap(i, j) => toks.swap(i % n, j % n),
            Mutation::Duplicate(i) => {
                let t = toks[i % n].clone();
                toks.insert(i % n, t);
            }
        }
    }
    toks
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), any::<usize>()).prop_map(|(i, p)| Mutation::Insert(i, p)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, p)| Mutation::Replace(i, p)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::Swap(i, j)),
        any::<usize>().prop_map(Mutation::Duplicate),
    ]
}

thread_local! {
    /// Cases of this test's thread that lexed and reached the engine.
    static REACHED: Cell<usize> = const { Cell::new(0) };
}

fn reached() -> usize {
    REACHED.with(Cell::get)
}

/// Expands `text` and checks the outcome: no panic, and the output is valid Rust (the
/// generated items, or `compile_error!`s and a stub). Text that does not lex is not a
/// macro input (rustc rejects it first) and is skipped.
fn expands_cleanly(text: &str) -> Result<(), TestCaseError> {
    let Ok(tokens) = proc_macro2::TokenStream::from_str(text) else {
        return Ok(());
    };
    REACHED.with(|r| r.set(r.get() + 1));
    let out = std::panic::catch_unwind(|| flop_engine::expand(tokens));
    let out = match out {
        Ok(out) => out,
        Err(_) => {
            return Err(TestCaseError::fail(format!(
                "the engine panicked on: {text}"
            )))
        }
    };
    prop_assert!(
        syn::parse2::<syn::File>(out).is_ok(),
        "the engine emitted invalid Rust for: {text}"
    );
    // Where it compiles, its derivatives are right.
    if let Ok(analysis) = flop_engine::analyse(proc_macro2::TokenStream::from_str(text).unwrap()) {
        COMPILED.with(|c| c.set(c.get() + 1));
        if derivatives_match_num_dual(&analysis, text)? {
            COMPARED.with(|c| c.set(c.get() + 1));
        }
    }
    Ok(())
}

thread_local! {
    /// Cases of this thread that compiled, and those whose derivatives were compared.
    static COMPILED: Cell<usize> = const { Cell::new(0) };
    static COMPARED: Cell<usize> = const { Cell::new(0) };
}

/// A number in [−2, 2) from a 64-bit state (splitmix64), for the point a case is
/// checked at: drawn from the case's text, so that a failure replays from it alone.
fn draw(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
}

/// The engine's derivatives of a plant that compiled (∂f/∂x at (x, u), h = ∂f/∂u, γ =
/// ∂g/∂x and ∂g(u)/∂u, evaluated through its IR) against num-dual's forward mode run
/// over the plant's own graph, node by node (the oracles of `engine_properties`, f64
/// semantics at the kinks), at a point drawn from the text: an independent derivative
/// of the same function. Entries where either side is not finite, or where the
/// function's intermediates pass 1e6 (where rounding, not the rule, decides), are not
/// compared; returns whether any entry was.
fn derivatives_match_num_dual(
    analysis: &flop_engine::Analysis,
    text: &str,
) -> Result<bool, TestCaseError> {
    use crate::engine_properties::{binary_oracle, unary_oracle};
    use flop_engine::graph::{Id, Node, Var};
    use num_dual::{Dual64, DualNum};
    use std::hash::{Hash, Hasher};
    let model = &analysis.model;
    let d = &analysis.derived;
    let (n, m) = (model.states.len(), model.inputs.len());
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    text.hash(&mut hasher);
    let mut state = hasher.finish();
    let x: Vec<f64> = (0..n).map(|_| draw(&mut state)).collect();
    let u: Vec<f64> = (0..m).map(|_| draw(&mut state)).collect();
    let value = |var: Var| match var {
        Var::State(i) => x[i],
        Var::Input(i) => u[i],
        Var::Param(i) => model.params[i].1,
    };
    let g = &model.graph;
    let mut roots: Vec<Id> = model.f.clone();
    roots.push(model.cost.penalty);
    roots.push(model.cost.input_penalty);
    let cone = g.cone(&roots);
    // num-dual along one direction: state k (k < n) or input k − n.
    let along = |direction: usize| -> Option<Vec<Dual64>> {
        let mut v: Vec<Dual64> = vec![Dual64::from(0.0); g.len()];
        for &id in &cone {
            let of = |c: Id| v[c.index()];
            v[id.index()] = match g.node(id) {
                Node::Const(bits) => Dual64::from(f64::from_bits(bits)),
                Node::Var(var) => {
                    let seeded = match var {
                        Var::State(i) => i == direction,
                        Var::Input(i) => n + i == direction,
                        Var::Param(_) => false,
                    };
                    Dual64::new(value(var), if seeded { 1.0 } else { 0.0 })
                }
                Node::Unary(op, a) => unary_oracle(op.rule().name, of(a))?,
                Node::Binary(op, a, b) => binary_oracle(op.rule().name, of(a), of(b))?,
                Node::Powi(a, k) => of(a).powi(k),
                Node::Select {
                    cmp,
                    lhs,
                    rhs,
                    then,
                    otherwise,
                } => {
                    if cmp.holds(of(lhs).re, of(rhs).re) {
                        of(then)
                    } else {
                        of(otherwise)
                    }
                }
                Node::Guard { weight, term } => {
                    if of(weight).re == 0.0 {
                        Dual64::from(0.0)
                    } else {
                        of(weight) * of(term)
                    }
                }
            };
        }
        Some(v)
    };
    let engine = |ids: &[Id]| g.eval(ids, &value);
    let mut compared = false;
    for direction in 0..n + m {
        let Some(dual) = along(direction) else {
            return Err(TestCaseError::fail(format!(
                "an operator without an oracle in: {text}"
            )));
        };
        let largest = cone
            .iter()
            .map(|id| dual[id.index()].re.abs())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        if largest > 1e6 {
            continue;
        }
        // (engine's entries, the roots num-dual differentiates)
        let (engine_entries, of_roots): (Vec<f64>, Vec<Id>) = if direction < n {
            let k = direction;
            let mut e: Vec<f64> =
                engine(&d.phi_tilde_jac.iter().map(|row| row[k]).collect::<Vec<_>>());
            e.push(engine(&[d.gamma[k]])[0]);
            let mut r = model.f.clone();
            r.push(model.cost.penalty);
            (e, r)
        } else {
            let j = direction - n;
            let mut e: Vec<f64> = engine(&d.h.iter().map(|row| row[j]).collect::<Vec<_>>());
            e.push(engine(&[d.gu_grad[j]])[0]);
            let mut r = model.f.clone();
            r.push(model.cost.input_penalty);
            (e, r)
        };
        for (entry, (&e, root)) in engine_entries.iter().zip(&of_roots).enumerate() {
            let exact = dual[root.index()].eps;
            if !(exact.is_finite() && e.is_finite()) {
                continue;
            }
            compared = true;
            let tolerance = 1e-9 * largest.max(exact.abs()).max(1.0);
            prop_assert!(
                (e - exact).abs() <= tolerance,
                "derivative {entry} along {direction}: engine {e:e}, num-dual {exact:e} at x = {x:?}, u = {u:?}, for: {text}"
            );
        }
    }
    Ok(compared)
}

/// Runs `strategy` until `target` cases have reached the engine (FLOP_FUZZ_CASES
/// overrides it: `.ci/run` runs 60,000 of each after the test suite's quick tier of
/// 25,000 and 5,000), and asserts they all passed.
fn run<S: Strategy>(
    target: usize,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) {
    let target = std::env::var("FLOP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(target);
    // A fixed seed, so that CI does not depend on luck.
    let mut runner = TestRunner::new_with_rng(
        ProptestConfig {
            failure_persistence: None,
            ..ProptestConfig::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let before = reached();
    let mut rounds = 0;
    while reached() - before < target {
        let needed = target - (reached() - before);
        runner = TestRunner::new_with_rng(
            ProptestConfig {
                cases: needed as u32,
                failure_persistence: None,
                ..ProptestConfig::default()
            },
            runner.new_rng(),
        );
        if let Err(e) = runner.run(&strategy, &test) {
            panic!("{e}");
        }
        rounds += 1;
        assert!(rounds < 100, "too few cases reach the engine");
    }
    println!(
        "{} cases reached the engine; {} compiled, the derivatives of {} compared with num-dual",
        reached() - before,
        COMPILED.with(Cell::get),
        COMPARED.with(Cell::get)
    );
}

#[test]
fn mutated_plants_never_panic() {
    let seeds = seeds();
    let strategy = (0usize..seeds.len(), prop::collection::vec(mutation(), 1..6));
    run(25_000, strategy, |(seed, muts)| {
        let toks = pieces(&seeds[seed]);
        expands_cleanly(&apply(toks, &muts).join(" "))
    });
}

#[test]
fn random_token_soup_never_panics() {
    run(
        5_000,
        prop::collection::vec(any::<usize>(), 0..40),
        |picks| {
            let text = picks
                .iter()
                .map(|p| POOL[p % POOL.len()])
                .collect::<Vec<_>>()
                .join(" ");
            expands_cleanly(&format!("P {{ {text} }}"))
        },
    );
}
