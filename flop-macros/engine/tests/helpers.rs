//! Helper functions, tuple lets, `shared` blocks and named penalty terms: what the
//! engine makes of them, and the errors for their misuse.

use flop_engine::graph::{Node, Var};

fn errors(src: &str) -> Vec<String> {
    match flop_engine::analyse(src.parse().expect("lexes")) {
        Ok(_) => Vec::new(),
        Err((errors, _)) => errors.iter().map(|e| e.to_string()).collect(),
    }
}

/// The expansion's text, and the errors it holds (`compile_error!`s).
fn expand(src: &str) -> (String, Vec<String>) {
    let out = flop_engine::expand(src.parse().expect("lexes"));
    let file: syn::File = syn::parse2(out.clone()).expect("the expansion is valid Rust");
    let mut errors = Vec::new();
    for item in &file.items {
        if let syn::Item::Macro(m) = item {
            if m.mac
                .path
                .segments
                .last()
                .is_some_and(|s| s.ident == "compile_error")
            {
                let lit: syn::LitStr = m.mac.parse_body().expect("a message");
                errors.push(lit.value());
            }
        }
    }
    (prettyplease::unparse(&file), errors)
}

/// A one-state plant with `extra` sections and the dynamics `der(x) = <rate>`.
fn plant(extra: &str, rate: &str, cost: &str) -> String {
    format!(
        "P {{ params {{ b: 10.0, c: 1.9, d: 1.0, e: 0.97 }} state {{ x }} input {{ u }} {extra} \
         dynamics {{ der(x) = {rate}; }} cost {{ Q = diag(1.0); R = diag(1.0); dtau = 0.1; {cost} }} }}"
    )
}

const MAGIC: &str =
    "fn magic(s, b, c, d, e) = d * (c * (b * s - e * (b * s - (b * s).atan())).atan()).sin();";

/// The plant's f and Φ at a few states, and the operations they take.
fn fingerprint(src: &str) -> (Vec<u64>, usize) {
    let a = flop_engine::analyse(src.parse().unwrap()).unwrap_or_else(|(e, _)| {
        panic!("{:?}", e.iter().map(|e| e.to_string()).collect::<Vec<_>>())
    });
    let mut roots = a.model.f.clone();
    roots.extend(a.derived.phi_jac.iter().flatten());
    let defaults = [10.0, 1.9, 1.0, 0.97];
    let mut bits = Vec::new();
    for x in [-0.3, 0.0, 0.02, 0.4] {
        let env = |v: Var| match v {
            Var::Param(i) => defaults[i],
            Var::State(_) => x,
            Var::Input(_) => 0.7,
        };
        bits.extend(a.model.graph.eval(&roots, &env).iter().map(|v| v.to_bits()));
    }
    (bits, a.model.graph.op_count(&roots))
}

#[test]
fn a_helper_is_inlined_into_the_very_nodes_it_stands_for() {
    let written = "d * (c * (b * x - e * (b * x - (b * x).atan())).atan()).sin() + u";
    let by_hand = fingerprint(&plant("", written, ""));
    // The same operations, bit for bit, as a function and as a method (the receiver
    // first).
    assert_eq!(
        fingerprint(&plant(MAGIC, "magic(x, b, c, d, e) + u", "")),
        by_hand
    );
    assert_eq!(
        fingerprint(&plant(MAGIC, "x.magic(b, c, d, e) + u", "")),
        by_hand
    );
    let (_, errors) = expand(&plant(MAGIC, "magic(x, b, c, d, e) + u", ""));
    assert!(errors.is_empty(), "{errors:?}");
}

#[test]
fn tuple_results_bind_through_tuple_lets() {
    let rotate = "fn rotate(c, s, x, y) { let xr = c * x - s * y; (xr, s * x + c * y) }";
    let src = format!(
        "P {{ state {{ x, y, th }} input {{ u }} {rotate} \
         dynamics {{ let (vx, vy) = rotate(th.cos(), th.sin(), 1.0, 0.0); let (_, w) = (u, th); \
         der(x) = vx; der(y) = vy; der(th) = u + 0.0 * w; }} \
         cost {{ Q = diag(1.0, 1.0, 1.0); R = diag(1.0); dtau = 0.1; }} }}"
    );
    let a = flop_engine::analyse(src.parse().unwrap()).unwrap_or_else(|(e, _)| {
        panic!("{:?}", e.iter().map(|e| e.to_string()).collect::<Vec<_>>())
    });
    let g = &a.model.graph;
    let th = 0.7f64;
    let env = |v: Var| match v {
        Var::State(2) => th,
        Var::Input(0) => 0.3,
        _ => 0.0,
    };
    let f = g.eval(&a.model.f, &env);
    assert_eq!(f[0], th.cos());
    assert_eq!(f[1], th.sin());
    assert_eq!(f[2], 0.3);
}

#[test]
fn misuse_of_helpers_and_tuples_says_what_to_write() {
    let one = |extra: &str, rate: &str| errors(&plant(extra, rate, ""));
    assert_eq!(
        one(MAGIC, "magic(x, b, c) + u"),
        ["`magic` takes 5 argument(s), `magic(s, b, c, d, e)`, and is given 3"]
    );
    let pair = "fn pair(a) = (a, 2.0 * a);";
    assert_eq!(
        one(pair, "pair(x) + u"),
        ["`pair` returns 2 values, which cannot stand in an expression; bind them first: `let (a0, a1) = pair(..);`"]
    );
    assert_eq!(
        one("", "(x, u)"),
        ["a tuple `(a, b)` is the result of a helper or the value of `let (a, b) = ..;`; it cannot stand in an expression"]
    );
    let leaky = one("fn leaky(s) = s * b;", "leaky(x) + u");
    assert_eq!(leaky.len(), 1, "{leaky:?}");
    assert!(
        leaky[0].starts_with("unknown name `b`; a helper sees only its arguments")
            && leaky[0].ends_with("pass `b` as an argument"),
        "{leaky:?}"
    );
    // A mistake in a helper no plant calls is reported all the same, and once for a
    // helper called twice.
    assert_eq!(
        one("fn unused(s) = s.sinn();", "u").len(),
        1,
        "an unused helper is checked"
    );
    assert_eq!(
        one("fn twice(s) = s.sinn();", "twice(x) + twice(u)").len(),
        1
    );
    assert_eq!(
        one("fn sin(s) = s;", "u"),
        ["`sin` is a function of the DSL already; give the helper another name"]
    );
    assert_eq!(
        one("fn f(a, a) = a;", "f(x, x) + u"),
        ["the argument `a` of `f` is named twice; give it another name"]
    );
    let src = "P { state { x } input { u } dynamics { let (a, b) = x; der(x) = a + b + u; } \
               cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } }";
    assert_eq!(
        errors(src),
        ["this `let` binds 2 names, and its value is one number; write `let name = ..;`"]
    );
    let src = "P { state { x } input { u } fn two(a) = (a, a); dynamics { let (a, b, c) = two(x); der(x) = a + b + c + u; } \
               cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } }";
    assert_eq!(
        errors(src),
        ["this `let` binds 3 names and its value has 2; bind one name (or `_`) per value"]
    );
    // `let (a, a)` bound the last part without a word (issue 37, item 7).
    let src = "P { state { x } input { u } fn two(a) = (a, 2.0 * a); dynamics { let (a, a) = two(x); der(x) = a + u; } \
               cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } }";
    assert_eq!(
        errors(src),
        ["`a` is bound twice in this `let`; give each part its own name, or `_` for a part you do not use"]
    );
    let src = "P { state { x } input { u } fn three(a) = (a, a, a); dynamics { let (_, a, _) = three(x); der(x) = a + u; } \
               cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } }";
    assert!(errors(src).is_empty(), "`_` may come twice");
}

#[test]
fn recursion_is_named_as_a_cycle_and_blow_up_is_bounded() {
    let direct = errors(&plant("fn f(a) = f(a) + 1.0;", "f(x) + u", ""));
    assert_eq!(direct.len(), 1, "{direct:?}");
    assert!(
        direct[0].starts_with("the helper `f` calls itself (f → f)"),
        "{direct:?}"
    );
    let mutual = errors(&plant(
        "fn f(a) = g(a); fn g(a) = f(a) * 2.0;",
        "f(x) + u",
        "",
    ));
    assert!(
        mutual
            .iter()
            .any(|m| m.starts_with("the helper `f` calls itself (f → g → f)")),
        "{mutual:?}"
    );
    // h0 calls h1 twice, h1 calls h2 twice, ..: 2^40 inlined bodies if unbounded.
    let mut chain = String::new();
    for k in 0..40 {
        chain.push_str(&format!(
            "fn h{k}(a) = h{}(a) + h{}(a * 2.0);",
            k + 1,
            k + 1
        ));
    }
    chain.push_str("fn h40(a) = a.sin();");
    let blown = errors(&plant(&chain, "h0(x) + u", ""));
    assert!(
        blown
            .iter()
            .any(|m| m.contains("inlines more than 100000 helper calls")),
        "{blown:?}"
    );
}

#[test]
fn a_shared_block_gives_every_plant_its_parameters_and_helpers() {
    let src = format!(
        "pub shared tyre {{ params {{ b: 10.0, c: 1.9, d: 1.0, e: 0.97 }} /// Pacejka's magic formula.
         {MAGIC} fn both(s) = (magic(s, 10.0, 1.9, 1.0, 0.97), s); }}
         pub A {{ params {{ m: 2.0 }} state {{ x }} input {{ u }} dynamics {{ der(x) = magic(x, b, c, d, e) / m + u; }}
                  cost {{ Q = diag(1.0); R = diag(1.0); dtau = 0.1; }} }}
         pub B {{ state {{ y }} input {{ u }} dynamics {{ let (f, _) = both(y); der(y) = f + u; }}
                  cost {{ Q = diag(1.0); R = diag(1.0); dtau = 0.1; }} }}"
    );
    let (code, errors) = expand(&src);
    assert!(errors.is_empty(), "{errors:?}");
    assert!(code.contains("pub mod tyre {"), "{code}");
    assert!(
        code.contains("pub fn magic(s: f64, b: f64, c: f64, d: f64, e: f64) -> f64"),
        "{code}"
    );
    assert!(code.contains("pub fn both(s: f64) -> (f64, f64)"), "{code}");
    assert!(code.contains("pub struct A {") && code.contains("pub struct B {"));
    // Shared parameters first, then the plant's own.
    let a_params = &code[code.find("pub struct AParams").unwrap()..];
    let a_params = &a_params[..a_params.find('}').unwrap()];
    let order: Vec<usize> = ["pub b:", "pub c:", "pub d:", "pub e:", "pub m:"]
        .iter()
        .map(|f| {
            a_params
                .find(f)
                .unwrap_or_else(|| panic!("{f} in {a_params}"))
        })
        .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{a_params}");
    assert!(code.contains("pub struct BParams"));
}

#[test]
fn a_shared_block_is_misused_only_with_a_clear_message() {
    let (_, errs) = expand(
        "shared s { params { m: 1.0 } } P { params { m: 2.0 } state { x } input { u } \
         dynamics { der(x) = u / m; } cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } }",
    );
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(
        errs[0].starts_with("`m` is a parameter of the shared block `s`"),
        "{errs:?}"
    );
    let (_, errs) = expand("shared s { state { x } } P { }");
    assert!(errs[0].starts_with("`state` cannot be shared"), "{errs:?}");
    let (_, errs) = expand("shared s { params { m: 1.0 } }");
    assert!(errs[0].contains("none follows"), "{errs:?}");
    // A mistake in a shared helper two plants call is reported once.
    let (_, errs) = expand(
        "shared s { fn bad(a) = a.sinn(); } \
         P { state { x } input { u } dynamics { der(x) = bad(x) + u; } cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } } \
         Q2 { state { x } input { u } dynamics { der(x) = bad(x) + u; } cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } }",
    );
    assert_eq!(errs.len(), 1, "{errs:?}");
}

/// The message of an invocation's parse error and the column (0-based) it points at.
fn parse_error_at(src: &str) -> (String, usize) {
    let invocation = syn::parse_str::<flop_engine::ast::Invocation>(src).expect("parses");
    let clashes = flop_engine::ast::check_item_names(&invocation);
    assert_eq!(clashes.errors.len(), 1, "{src}");
    let e = &clashes.errors[0];
    (e.to_string(), e.span().start().column)
}

#[test]
fn items_of_one_name_are_refused_at_the_later_name() {
    // Issue 37, item 9: these gave a dozen rustc errors about conflicting definitions
    // inside the expansion; each now points at the user's token.
    let body = "{ state { x } input { u } dynamics { der(x) = u; } cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } }";
    let two = format!("A {body} A {body}");
    let (message, column) = parse_error_at(&two);
    assert_eq!(column, two.rfind(" A ").unwrap() + 1, "{message}");
    assert!(
        message.starts_with("`A` is already the name of the plant `A`"),
        "{message}"
    );
    let params = format!("A {body} AParams {body}");
    let (message, column) = parse_error_at(&params);
    assert_eq!(column, params.find("AParams").unwrap(), "{message}");
    assert!(
        message.contains("the parameters struct of the plant `A`"),
        "{message}"
    );
    for (shared, holds) in [
        ("A", "the plant `A`"),
        (
            "a_equations",
            "the module of the equations of the plant `A`",
        ),
        ("AParams", "the parameters struct of the plant `A`"),
        ("AStates", "the struct of state names of the plant `A`"),
    ] {
        let src = format!("shared {shared} {{ params {{ k: 1.0 }} }} A {body}");
        let (message, column) = parse_error_at(&src);
        assert_eq!(column, "shared ".len(), "{message}");
        assert!(
            message.starts_with(&format!(
                "the `shared` block becomes a module `{shared}`, and `{shared}` is already {holds}"
            )),
            "{message}"
        );
    }
    // The expansion reports the clash and still emits what does not clash: the first
    // `A`, and the plants of a refused `shared` name (without its module).
    let (code, errs) = expand(&two);
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert_eq!(
        code.matches("impl ::flop_runtime::Plant<1, 1> for A {")
            .count(),
        1,
        "{code}"
    );
    let (code, errs) = expand(&format!(
        "shared AParams {{ params {{ k: 1.0 }} }} A {body}"
    ));
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(
        code.contains("impl ::flop_runtime::Plant<1, 1> for A"),
        "{code}"
    );
    assert!(!code.contains("mod AParams"), "{code}");
    // `analyse` (one plant, as `flop expand` runs it) refuses the shared clash too.
    assert!(flop_engine::analyse(
        format!("shared AParams {{ params {{ k: 1.0 }} }} A {body}")
            .parse()
            .unwrap()
    )
    .is_err());
    // Distinct names pass, and the expansion has no error.
    let (_, errs) = expand(&format!(
        "shared tyre {{ params {{ k: 1.0 }} }} A {body} B {body}"
    ));
    assert!(errs.is_empty(), "{errs:?}");
}

#[test]
fn named_penalty_terms_sum_into_g_and_a_parameter_weight_guards_its_term() {
    let src = "P { params { w_obs: 0.0, x_obs: 1.0 } state { x, v } input { u } \
               dynamics { der(x) = v; der(v) = u; } \
               cost { Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; \
                      penalty = 0.5 * v * v; \
                      penalty obstacle = w_obs * (-(x - x_obs).powi(2)).exp() / (x - x_obs); \
                      penalty lane = (x * 3.0).cos(); } }";
    let a = flop_engine::analyse(src.parse().unwrap()).unwrap_or_else(|(e, _)| {
        panic!("{:?}", e.iter().map(|e| e.to_string()).collect::<Vec<_>>())
    });
    let m = &a.model;
    let names: Vec<String> = m
        .cost
        .penalty_terms
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    assert_eq!(names, ["obstacle", "lane"]);
    assert!(matches!(
        m.graph.node(m.cost.penalty_terms[0].1),
        Node::Guard { .. }
    ));
    let at = |w: f64, x: f64| {
        move |v: Var| match v {
            Var::Param(0) => w,
            Var::Param(1) => 1.0,
            Var::State(0) => x,
            Var::State(1) => 2.0,
            _ => 0.0,
        }
    };
    // Off, at the obstacle itself (0/0 in the term): exactly 0, no NaN.
    let off = m
        .graph
        .eval(&[m.cost.penalty, m.cost.penalty_terms[0].1], &at(0.0, 1.0));
    assert_eq!(off[1], 0.0);
    assert_eq!(off[0], 0.5 * 2.0 * 2.0 + 3.0f64.cos());
    let on = m
        .graph
        .eval(&[m.cost.penalty, m.cost.penalty_terms[0].1], &at(2.0, 1.5));
    let obstacle = 2.0 * (-(0.5f64).powi(2)).exp() / 0.5;
    assert!((on[1] - obstacle).abs() < 1e-15);
    assert!((on[0] - (2.0 + obstacle + 4.5f64.cos())).abs() < 1e-14);

    let (code, errors) = expand(src);
    assert!(errors.is_empty(), "{errors:?}");
    assert!(
        code.contains(r#"pub const PENALTY_TERM_NAMES: [&'static str; 2] = ["obstacle", "lane"];"#),
        "{code}"
    );
    assert!(
        code.contains(r#"const PENALTY_TERMS: &'static [&'static str] = &["obstacle", "lane"];"#)
    );
    // The gradient's guarded part is one block, skipped while the weight is 0.
    assert!(code.contains("if w_obs != 0.0 {"), "{code}");
}

#[test]
fn penalty_terms_are_named_once_and_unnamed_once() {
    let src = |cost: &str| {
        format!("P {{ state {{ x }} input {{ u }} dynamics {{ der(x) = u; }} cost {{ Q = diag(1.0); R = diag(1.0); dtau = 0.1; {cost} }} }}")
    };
    assert_eq!(
        errors(&src("penalty a = x; penalty a = x * x;")),
        ["the penalty term `a` is named twice; give each term its own name"]
    );
    let twice = errors(&src("penalty = x; penalty = x * x;"));
    assert!(
        twice[0].contains("name each, as in `penalty obstacle = ..;`"),
        "{twice:?}"
    );
    assert_eq!(
        errors(&src("penalty a = u;")),
        ["the input `u` cannot appear in `penalty`, which is g(x); put input terms in `input_penalty`"]
    );
}

#[test]
fn an_invocation_splits_into_plants_that_each_carry_the_shared_block() {
    let src = format!(
        "/// Data.
         pub shared tyre {{ params {{ b: 10.0, c: 1.9, d: 1.0, e: 0.97 }} {MAGIC} }}
         /// First.
         pub(crate) A {{ state {{ x }} input {{ u }} dynamics {{ der(x) = magic(x, b, c, d, e) + u; }}
                  cost {{ Q = diag(1.0); R = diag(1.0); dtau = 0.1; }} }}
         B {{ state {{ y }} input {{ u }} dynamics {{ der(y) = magic(y, b, c, d, e) + u; }}
                  cost {{ Q = diag(1.0); R = diag(1.0); dtau = 0.1; }} }}"
    );
    let parts = flop_engine::split(src.parse().unwrap());
    let names: Vec<&str> = parts.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["A", "B"]);
    for (name, tokens) in parts {
        let a = flop_engine::analyse(tokens).unwrap_or_else(|_| panic!("{name} analyses alone"));
        assert_eq!(a.model.name, name);
        assert_eq!(a.model.params.len(), 4);
    }
}
