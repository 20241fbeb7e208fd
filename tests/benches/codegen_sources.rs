//! The plants the size and compile-cost benches measure: the models' (the scalar plant,
//! the cart-pole, the car's two, the catamaran, the rocket and the micro-robot), the
//! 13-state rigid body of `tests/tests/common/rigid_body.rs`, and a synthetic family of
//! growing chains.

use proc_macro2::TokenStream;

/// One plant to measure. (`codegen.rs` reads the label and tokens only.)
#[allow(dead_code)]
pub struct Source {
    /// Its label in the tables.
    pub label: String,
    /// The body of its `plant!` invocation.
    pub tokens: TokenStream,
    /// Its type's name.
    pub type_name: String,
    /// States.
    pub n: usize,
    /// Inputs.
    pub m: usize,
}

/// The `plant!` invocations of a models source file.
fn invocations(source: &str) -> Vec<(String, TokenStream)> {
    let file = syn::parse_file(source).expect("models source parses");
    file.items
        .into_iter()
        .filter_map(|item| match item {
            syn::Item::Macro(m) if m.mac.path.is_ident("plant") => Some(m.mac.tokens),
            _ => None,
        })
        .flat_map(flop_engine::split)
        .collect()
}

/// A synthetic plant of `n` states and 2 inputs: each state driven by its neighbours
/// through sin, cos, tanh and products, a penalty of n Gaussians. Its structure grows
/// like a mechanical chain's (the MRI robot of the thesis has 13 states).
fn chain(n: usize) -> TokenStream {
    let states: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    let mut eqs = Vec::new();
    for i in 0..n {
        let prev = &states[(i + n - 1) % n];
        let next = &states[(i + 1) % n];
        let me = &states[i];
        let input = if i == n - 1 {
            " + u0"
        } else if i == n / 2 {
            " + u1 * (1.0 + 0.1 * x0.cos())"
        } else {
            ""
        };
        eqs.push(format!(
            "der({me}) = k * {next}.sin() * {prev} - c * {me}.tanh() + {prev}.cos() * {next}{input};"
        ));
    }
    let penalty: Vec<String> = states
        .iter()
        .map(|s| format!("(-(({s} - 0.5).powi(2))).exp()"))
        .collect();
    let ones = vec!["1.0"; n].join(", ");
    let src = format!(
        "Chain{n} {{ params {{ k: 0.5, c: 0.2 }} state {{ {} }} input {{ u0, u1 }} dynamics {{ {} }} \
         cost {{ Q = diag({ones}); R = diag(1.0, 1.0); penalty = {}; dtau = 0.1; }} }}",
        states.join(", "),
        eqs.join(" "),
        penalty.join(" + ")
    );
    src.parse().expect("synthetic plant tokenises")
}

/// A synthetic plant whose rate is one sum of `terms` distinct terms,
/// `c_j * (a_j * x + v).sin()`: the compile-time trend in the size of one equation (its
/// Jacobian row is another sum of as many terms).
fn sum(terms: usize) -> TokenStream {
    let body: Vec<String> = (1..=terms)
        .map(|j| {
            let c = j as f64 / terms as f64;
            let a = 1.0 + j as f64 / 64.0;
            format!("{c:?} * ({a:?} * x + v).sin()")
        })
        .collect();
    let src = format!(
        "Sum{terms} {{ state {{ x, v }} input {{ u }} dynamics {{ der(x) = v; der(v) = {} + u; }} \
         cost {{ Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; }} }}",
        body.join(" + ")
    );
    src.parse().expect("synthetic plant tokenises")
}

/// The cart-pole with its parameters written as literals, as a CasADi function of x
/// alone sees them: what constant folding can reach (with parameters, nothing is
/// constant but the literals of the equations).
fn cartpole_literal() -> TokenStream {
    "CartPoleLiteral { state { x, theta, v, omega } input { force } dynamics {
        let s = theta.sin();
        let c = theta.cos();
        let den = 1.0 + 0.1 * s.powi(2);
        der(x) = v;
        der(theta) = omega;
        der(v) = (force + 0.1 * s * (0.5 * omega.powi(2) - 9.81 * c)) / den;
        der(omega) = (9.81 * s - c * der(v)) / 0.5;
     } cost {
        Q = diag(10.0, 20.0, 8.0, 0.0); R = diag(1.0);
        penalty = -80.0 * (-0.125 * theta.powi(2)).exp()
                + 4.0 * (-50.0 * (theta + PI).powi(2)).exp()
                + 4.0 * (-50.0 * (theta - PI).powi(2)).exp();
        dtau = 0.26;
     } }"
    .parse()
    .expect("literal cart-pole tokenises")
}

/// The sizes of the `sum` family: the compile-time trend to 5,000 terms.
pub const SUM_TERMS: [usize; 6] = [250, 500, 1_000, 2_000, 3_000, 5_000];

/// Every plant, in the order of the tables.
pub fn plants() -> Vec<Source> {
    let mut out = Vec::new();
    let mut push = |label: String, tokens: TokenStream| {
        let analysis = match flop_engine::analyse(tokens.clone()) {
            Ok(a) => a,
            Err((errors, _)) => panic!("{label}: {}", errors[0]),
        };
        out.push(Source {
            label,
            tokens,
            type_name: analysis.model.name.to_string(),
            n: analysis.model.states.len(),
            m: analysis.model.inputs.len(),
        });
    };
    // Every plant of every study (the registry), labelled by its study's name, or by its
    // own where a study has several.
    for study in models::studies::all() {
        let plants = study.about().plants;
        for plant in plants {
            let label = if plants.len() == 1 {
                study.about().name.to_string()
            } else {
                plant.name.to_lowercase()
            };
            let tokens = invocations(plant.source)
                .into_iter()
                .find(|(name, _)| name == plant.name)
                .map(|(_, tokens)| tokens)
                .unwrap_or_else(|| panic!("{label}: no plant {} in its source", plant.name));
            push(label, tokens);
        }
    }
    // The 13-state rigid body of the tests, the point of the size trends.
    for (_, tokens) in invocations(include_str!("../tests/common/rigid_body.rs")) {
        push("rigid13".to_string(), tokens);
    }
    push("cartpole_lit".to_string(), cartpole_literal());
    for n in [2, 4, 8, 13, 16, 24] {
        push(format!("chain{n}"), chain(n));
    }
    for terms in SUM_TERMS {
        push(format!("sum{terms}"), sum(terms));
    }
    out
}
