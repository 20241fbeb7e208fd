//! The engine never panics: random and mutated DSL token streams are fed to it, and
//! every case must come back as generated code or as errors, both valid Rust.

use proptest::prelude::*;
use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
use std::cell::Cell;
use std::str::FromStr;

use crate::common;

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
];

/// The seed texts: every model's plant, and the test plants.
fn seeds() -> Vec<String> {
    let mut out: Vec<String> = ["scalar.rs", "cartpole.rs"]
        .iter()
        .flat_map(|f| common::plant_invocations(f))
        .map(|t| t.to_string())
        .collect();
    out.push(
        "Z { params { k: 2.0 } state { p, q } input { a, b } dynamics { let w = p.sin(); der(p) = w * k + a; \
         der(q) = if p > q { p.max(q) } else { q.min(p) } + der(p) * b; } cost { target { p: 1.0 } \
         Q = [[1.0, 0.0], [0.0, 1.0]]; R = diag(1.0, 2.0); penalty = p.powi(2); input_penalty = a.powi(4); dtau = 0.1; } }"
            .to_string(),
    );
    out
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
    Ok(())
}

/// Runs `strategy` until `target` cases have reached the engine (FLOP_FUZZ_CASES
/// overrides it: `.ci/run` runs 120,000 of each after the test suite's quick tier of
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
    println!("{} cases reached the engine", reached() - before);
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
