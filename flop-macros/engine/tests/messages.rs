//! Error messages: one per mistake, in plain grammar, none spurious.

fn errors(src: &str) -> Vec<String> {
    match flop_engine::analyse(src.parse().expect("lexes")) {
        Ok(_) => Vec::new(),
        Err((errors, _)) => errors.iter().map(|e| e.to_string()).collect(),
    }
}

fn plant(sections: &str, cost: &str) -> String {
    format!("P {{ {sections} dynamics {{ der(x) = u; }} cost {{ Q = diag(1.0); R = diag(1.0); {cost} }} }}")
}

#[test]
fn each_mistake_is_reported_once() {
    let both = "state { x } input { u }";
    assert_eq!(
        errors(&plant(both, "dtau = 0.1; penalty = u * u;")),
        ["the input `u` cannot appear in `penalty`, which is g(x); put input terms in `input_penalty`"]
    );
    assert_eq!(
        errors(&plant(both, "dtau = 1.0 / 0.0;")),
        ["`dtau` must be a finite number"]
    );
    let tiny = errors(&plant(both, "dtau = 1e-310;"));
    assert!(tiny.len() == 1 && tiny[0].contains("1/dtau"), "{tiny:?}");
    assert_eq!(
        errors(&plant("state { x, x } input { u, u }", "dtau = 0.1;")),
        [
            "`x` is declared twice in `state { .. }`; remove one",
            "`u` is declared twice in `input { .. }`; remove one"
        ]
    );
    assert_eq!(
        errors(&plant(
            "params { u: 1.0 } state { x } input { u }",
            "dtau = 0.1;"
        )),
        ["`u` is already declared as a parameter; give this input another name"]
    );
    assert_eq!(
        errors(&plant("state { x, u } input { u }", "dtau = 0.1;"))[0],
        "`u` is already declared as a state; give this input another name"
    );
    assert_eq!(
        errors(&plant("state { x } input { x }", "dtau = 0.1;"))[0],
        "`x` is already declared as a state; give this input another name"
    );
    let f64_plant = errors("f64 { state { x } input { u } }");
    assert!(
        f64_plant[0].starts_with("a plant may not be named `f64`"),
        "{f64_plant:?}"
    );
}

#[test]
fn doc_comments_in_blocks_reach_the_generated_items() {
    let src = "#[allow(non_snake_case)] P {
        /// The parameters.
        params {
            /// The inertia.
            I: 2.0,
        }
        state {
            /// The position.
            x,
        }
        input { /// The push.
            u }
        dynamics {
            /// A shared term.
            let w = I * x;
            /// The rate.
            der(x) = w + u;
        }
        cost { /// Weights.
            Q = diag(1.0); R = diag(1.0); dtau = 0.1; }
    }";
    let out = flop_engine::expand(src.parse().expect("lexes")).to_string();
    assert!(!out.contains("compile_error"), "{out}");
    assert!(out.contains("\" The inertia.\""), "{out}");
    assert!(out.contains("- `x`: The position."), "{out}");
    assert!(out.contains("- `u`: The push."), "{out}");
    // The lint attribute reaches the parameter struct, whose field is `I`.
    let params = &out[..out.find("struct PParams").expect("params struct")];
    assert!(params.contains("allow (non_snake_case)"), "{params}");
}

#[test]
fn outputs_read_states_and_parameters_only_and_are_named_once() {
    let both = "params { l: 2.0 } state { x } input { u }";
    let with = |output: &str| {
        errors(&format!("P {{ {both} dynamics {{ der(x) = u; }} cost {{ Q = diag(1.0); R = diag(1.0); dtau = 0.1; }} {output} }}"))
    };
    assert!(with("output { y = l * x.sin(); let s = x * x; z = s; }").is_empty());
    assert_eq!(
        with("output { y = x + u; }"),
        ["the input `u` cannot appear in `output`, whose outputs are y = c(x) of the states and parameters; an output that the input moves at once is not one a reference can be given in"]
    );
    assert_eq!(
        with("output { let a = u; y = a; }"),
        ["the input `u` cannot appear in `output`, whose outputs are y = c(x) of the states and parameters; an output that the input moves at once is not one a reference can be given in"]
    );
    assert_eq!(
        with("output { y = x; y = 2.0 * x; }"),
        ["the output `y` is declared twice; give each output its own name"]
    );
    assert_eq!(
        with("output { }"),
        ["the `output` section declares no output; add one, as in `output { tip_x = l * q.cos(); }`, or remove the section"]
    );
    assert_eq!(
        with("output { y = x; } output { z = x; }"),
        ["`output` is given twice; merge the two sections into one"]
    );
    let unknown = with("output { y = w; }");
    assert!(
        unknown.len() == 1 && unknown[0].starts_with("unknown name `w`"),
        "{unknown:?}"
    );
    let no_equals = with("output { y x; }");
    assert_eq!(
        no_equals,
        ["expected `=` after the output `y`, as in `y = l * q.cos();`"]
    );
}
